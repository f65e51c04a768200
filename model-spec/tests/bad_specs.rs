//! Every spec in `tests/bad-specs/` is rejected with diagnostics that name
//! file, line and column and label the offending text; the rendered
//! messages are snapshotted.

use std::path::Path;

#[test]
fn bad_specs_are_rejected_with_snapshotted_diagnostics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-specs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "the bad-spec folder is complete");
    for f in files {
        let name = f.file_stem().unwrap().to_str().unwrap().to_string();
        let src = std::fs::read_to_string(&f).unwrap();
        let label = format!("tests/bad-specs/{name}.toml");
        let err = model_spec::parse(&src, &label).expect_err(&format!("{name} must be rejected"));
        let text = err.render_plain();
        assert!(
            text.contains(&format!("{label}:")),
            "{name}: no file:line:column in\n{text}"
        );
        insta::assert_snapshot!(name, text);
    }
}

#[test]
fn all_problems_of_a_file_are_reported_at_once() {
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-specs/many_problems.toml"),
    )
    .unwrap();
    let err = model_spec::parse(&src, "many_problems.toml").unwrap_err();
    assert!(err.problems.len() >= 4, "{:#?}", err.problems);
}

#[test]
fn the_racebike_spec_is_valid_and_converted_to_si() {
    let spec =
        model_spec::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("racebike.toml")).unwrap();
    assert_eq!(
        spec.bodies
            .iter()
            .map(|b| b.id.as_str())
            .collect::<Vec<_>>(),
        ["C", "S", "G", "L", "H", "V"]
    );
    assert_eq!(spec.n_y(), 12);
    assert_eq!(spec.n_z(), 11);
    let kappa = spec.params[spec.param_index("kappa").unwrap()].value;
    assert!((kappa - (-22.0f64).to_radians()).abs() < 1e-15);
    assert_eq!(spec.total_mass(), 224.0);
    assert_eq!(
        spec.coordinate_names(),
        [
            "x_C", "y_C", "z_C", "e0", "e1", "e2", "e3", "theta_S", "delta_L", "s_G", "theta_V",
            "theta_H"
        ]
    );
}
