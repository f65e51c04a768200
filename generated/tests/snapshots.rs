//! Freshness of the generated equations: regenerates the racebike in memory
//! and compares with the checked-in snapshots (instruction listing and Rust
//! source). After an intended spec or generator change, review and accept
//! with `cargo insta review` (or `INSTA_UPDATE=always cargo test`).

fn regenerate() -> codegen::Generated {
    let spec = model_spec::parse(generated::RACEBIKE_SPEC, "model-spec/racebike.toml")
        .expect("spec is valid");
    codegen::generate(&spec, "model-spec/racebike.toml")
}

#[test]
fn listing_snapshot_is_fresh() {
    insta::assert_snapshot!("racebike_listing", regenerate().listing());
}

#[test]
fn rust_snapshot_is_fresh() {
    insta::assert_snapshot!("racebike_rs", regenerate().rust());
}

#[test]
fn compiled_code_is_the_spec_on_disk_regenerated() {
    // The code build.rs wrote and the crate compiled, against the code the
    // spec on disk generates now: fails when build.rs generated from
    // another spec or with other settings than the snapshot path.
    let compiled = include_str!(concat!(env!("OUT_DIR"), "/racebike.rs"));
    let on_disk = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model-spec/racebike.toml"
    ))
    .unwrap();
    let spec = model_spec::parse(&on_disk, "model-spec/racebike.toml").expect("spec is valid");
    let fresh = codegen::generate(&spec, "model-spec/racebike.toml").rust();
    assert!(
        compiled == fresh,
        "generated code is stale: rebuild the generated crate"
    );
}
