//! The crate rules of ARCHITECTURE.md, enforced: every dependency each
//! workspace crate declares (normal, dev, build; from `cargo metadata`) must
//! be allowed by its row of the table there, and no library may turn on
//! miette's fancy terminal output. A second test checks that the check
//! fails when a forbidden edge is added.

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

/// What one crate may depend on, per dependency kind.
#[derive(Debug, Default)]
struct Rule {
    normal: BTreeSet<String>,
    dev: BTreeSet<String>,
    build: BTreeSet<String>,
}

fn workspace_file(name: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The crate names in backticks of one table cell.
fn names(cell: &str) -> BTreeSet<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The rules from ARCHITECTURE.md's table: rows `| \`crate\` | job | may
/// depend on | dev may add | build may use |`.
fn rules(architecture: &str) -> BTreeMap<String, Rule> {
    let mut out = BTreeMap::new();
    for line in architecture.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // ["", crate, job, normal, dev, build, ""]
        if cells.len() != 7 || !cells[1].starts_with('`') {
            continue;
        }
        let krate = cells[1].trim_matches('`').to_string();
        let normal = names(cells[3]);
        let dev = &normal | &names(cells[4]);
        out.insert(
            krate,
            Rule {
                normal,
                dev,
                build: names(cells[5]),
            },
        );
    }
    out
}

fn metadata() -> Value {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Every edge of the workspace the rules do not allow, as readable lines.
fn violations(meta: &Value, rules: &BTreeMap<String, Rule>) -> Vec<String> {
    let mut bad = Vec::new();
    for pkg in meta["packages"].as_array().expect("packages") {
        let name = pkg["name"].as_str().expect("package name");
        let Some(rule) = rules.get(name) else {
            bad.push(format!("crate `{name}` has no row in ARCHITECTURE.md"));
            continue;
        };
        for dep in pkg["dependencies"].as_array().expect("dependencies") {
            let dep_name = dep["name"].as_str().expect("dependency name");
            let kind = dep["kind"].as_str().unwrap_or("normal");
            let allowed = match kind {
                "dev" => &rule.dev,
                "build" => &rule.build,
                _ => &rule.normal,
            };
            if !allowed.contains(dep_name) {
                bad.push(format!(
                    "`{name}` has a {kind} dependency on `{dep_name}`, which ARCHITECTURE.md does not allow"
                ));
            }
            let fancy = dep["features"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(Value::as_str)
                .any(|f| f == "fancy" || f == "fancy-no-backtrace");
            if dep_name == "miette" && fancy && name != "bike-aim" {
                bad.push(format!(
                    "`{name}` turns on miette's fancy terminal output (only the binary may)"
                ));
            }
        }
    }
    bad
}

#[test]
fn every_crate_depends_only_on_what_architecture_md_allows() {
    let rules = rules(&workspace_file("ARCHITECTURE.md"));
    // The table covers the whole workspace (a parse failure would pass vacuously).
    for krate in [
        "model-spec",
        "codegen",
        "generated",
        "runtime",
        "telemetry",
        "sim",
        "identify",
        "report",
        "bike-aim",
        "reference",
    ] {
        assert!(rules.contains_key(krate), "no rule for {krate}");
    }
    assert!(rules["identify"].normal.contains("telemetry"));
    let bad = violations(&metadata(), &rules);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn a_forbidden_edge_fails_the_check() {
    let rules = rules(&workspace_file("ARCHITECTURE.md"));
    let mut meta = metadata();
    let add = |meta: &mut Value, krate: &str, dep: Value| {
        let pkg = meta["packages"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .find(|p| p["name"] == krate)
            .unwrap();
        pkg["dependencies"].as_array_mut().unwrap().push(dep);
    };
    // The identification reaching into the simulator, the engine into the
    // generator, and a library with the fancy terminal output.
    add(
        &mut meta,
        "identify",
        serde_json::json!({"name": "sim", "kind": null, "features": []}),
    );
    add(
        &mut meta,
        "runtime",
        serde_json::json!({"name": "codegen", "kind": null, "features": []}),
    );
    add(
        &mut meta,
        "model-spec",
        serde_json::json!({"name": "miette", "kind": null, "features": ["fancy-no-backtrace"]}),
    );
    let bad = violations(&meta, &rules);
    assert_eq!(bad.len(), 3, "{bad:#?}");
    assert!(
        bad.iter()
            .any(|b| b.contains("`identify` has a normal dependency on `sim`"))
    );
    assert!(
        bad.iter()
            .any(|b| b.contains("`runtime` has a normal dependency on `codegen`"))
    );
    assert!(
        bad.iter()
            .any(|b| b.contains("`model-spec` turns on miette's fancy"))
    );
}
