//! Regenerates the models' equations of motion from their specs on every
//! spec change: `model-spec/racebike.toml` -> `$OUT_DIR/racebike.rs` and the
//! Whipple benchmark bicycle `tests/models/whipple.toml` ->
//! `$OUT_DIR/whipple.rs`. A bad spec fails the build with the spec's own
//! diagnostics; its warnings become cargo warnings.

use std::path::Path;

/// The specs (relative to this crate), how the generated header names them
/// (relative to the workspace root), and the output file.
const SPECS: [(&str, &str, &str); 2] = [
    (
        "../model-spec/racebike.toml",
        "model-spec/racebike.toml",
        "racebike.rs",
    ),
    (
        "../tests/models/whipple.toml",
        "tests/models/whipple.toml",
        "whipple.rs",
    ),
];

fn main() {
    let out_dir = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    for (spec_path, label, out) in SPECS {
        println!("cargo:rerun-if-changed={spec_path}");
        let src = std::fs::read_to_string(spec_path).unwrap_or_else(|e| {
            eprintln!("cannot read {spec_path}: {e}");
            std::process::exit(1);
        });
        let spec = match model_spec::parse(&src, label) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{}", e.render_plain());
                std::process::exit(1);
            }
        };
        for w in &spec.warnings {
            println!(
                "cargo:warning={}",
                model_spec::WarningReport::one_line(w, label, &src)
            );
        }
        let model = codegen::generate(&spec, label);
        std::fs::write(Path::new(&out_dir).join(out), model.rust()).expect("write generated code");
    }
}
