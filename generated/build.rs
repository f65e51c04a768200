//! Regenerates the racebike's equations of motion from the spec on every
//! spec change: `model-spec/racebike.toml` -> `$OUT_DIR/racebike.rs`.
//! A bad spec fails the build with the spec's own diagnostics.

use std::path::Path;

/// The spec, and how the generated header names it (relative to the workspace root).
const SPEC: &str = "../model-spec/racebike.toml";
const SPEC_LABEL: &str = "model-spec/racebike.toml";

fn main() {
    println!("cargo:rerun-if-changed={SPEC}");
    let src = std::fs::read_to_string(SPEC).unwrap_or_else(|e| {
        eprintln!("cannot read {SPEC}: {e}");
        std::process::exit(1);
    });
    let spec = match model_spec::parse(&src, SPEC_LABEL) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}", e.render_plain());
            std::process::exit(1);
        }
    };
    for w in &spec.warnings {
        println!(
            "cargo:warning={}",
            model_spec::WarningReport::one_line(w, SPEC_LABEL, &src)
        );
    }
    let model = codegen::generate(&spec, SPEC_LABEL);
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("racebike.rs");
    std::fs::write(&out, model.rust()).expect("write generated code");
}
