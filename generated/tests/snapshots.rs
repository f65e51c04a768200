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
fn compiled_code_matches_spec_on_disk() {
    // The compiled-in spec is the one on disk: build.rs reran after the last edit.
    let on_disk = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model-spec/racebike.toml"
    ))
    .unwrap();
    assert_eq!(on_disk, generated::RACEBIKE_SPEC);
}
