//! A team's own bike at run time (`identify --params FILE`): the file's
//! entries override the spec's and the force file's parameters, units are
//! checked against the defaults', unknown names get the closest known one,
//! the generated code's assumptions are enforced, and coefficients.json
//! lists every parameter used with where it came from.

use model_spec::paramfile::ParamFile;
use runtime::team::{TeamError, team_bike};

const TEAM: &str = "[parameters]\nm_C = { value = \"190 kg\", source = \"scales, with rider\" }\ntyre_H_c_z = \"210 kN/m\"\nrear_shock_ratio = \"2.8\"\n";

fn file(text: &str) -> ParamFile {
    ParamFile::parse(text, "team.toml").unwrap()
}

#[test]
fn team_values_replace_the_defaults_and_are_listed() {
    let shipped = team_bike(None).unwrap();
    let n_model = generated::racebike::Params::NAMES.len();
    assert_eq!(shipped.used.len(), n_model + shipped.forces.params.len());
    assert_eq!(shipped.bike.model, generated::racebike::Model::default());
    let team = team_bike(Some(&file(TEAM))).unwrap();
    assert_eq!(team.bike.model.params().m_C, 190.0);
    assert_eq!(team.forces.get("tyre_H_c_z", "N/m").unwrap(), 210e3);
    assert_eq!(team.forces.get("rear_shock_ratio", "1").unwrap(), 2.8);
    // Everything else as shipped.
    assert_eq!(
        team.bike.model.params().m_S,
        shipped.bike.model.params().m_S
    );
    assert_eq!(
        team.forces.get("tyre_V_c_z", "N/m").unwrap(),
        shipped.forces.get("tyre_V_c_z", "N/m").unwrap()
    );
    // The bike's static geometry follows the mass.
    let (g0, g1) = (shipped.bike.static_geometry(), team.bike.static_geometry());
    assert!(
        (g1.mass - g0.mass - 10.0).abs() < 1e-9,
        "{} -> {}",
        g0.mass,
        g1.mass
    );
    let from_team: Vec<&str> = team
        .used
        .iter()
        .filter(|u| u.source.starts_with("team.toml"))
        .map(|u| u.name.as_str())
        .collect();
    assert_eq!(from_team, vec!["m_C", "tyre_H_c_z", "rear_shock_ratio"]);
    let m_c = team.used.iter().find(|u| u.name == "m_C").unwrap();
    assert_eq!(
        (m_c.value, m_c.unit.as_str(), m_c.source.as_str()),
        (190.0, "kg", "team.toml: scales, with rider")
    );
}

#[test]
fn bad_team_files_name_the_entry_and_what_is_wrong() {
    let err = |text: &str| match team_bike(Some(&file(text))) {
        Err(TeamError::File(e)) => format!("{:?}", miette::Report::new(*e)),
        Err(e) => e.to_string(),
        Ok(_) => panic!("{text} was accepted"),
    };
    let e = err("[parameters]\nm_CC = \"190 kg\"\n");
    assert!(
        e.contains("unknown parameter `m_CC`")
            && e.contains("did you mean `m_C`?")
            && e.contains("team.toml:2:1"),
        "{e}"
    );
    let e = err("[parameters]\nm_C = \"190 m\"\n");
    assert!(e.contains("`m_C` is in m but the default is in kg"), "{e}");
    let e = err("[parameters]\ntyre_H_c_z = \"210 kN\"\n");
    assert!(e.contains("`tyre_H_c_z` is in"), "{e}");
    // Two problems at once: both reported.
    let e = err("[parameters]\nm_X = \"1 kg\"\nrear_shock_ratoi = \"2\"\n");
    assert!(
        e.contains("m_X") && e.contains("did you mean `rear_shock_ratio`?"),
        "{e}"
    );
    // A derived parameter follows its definition: a value for it is refused.
    let e = err("[parameters]\nm_C = \"190 kg\"\nr_H = \"0.33 m\"\n");
    assert!(
        e.contains("`r_H` is derived in the spec (`r_cH + rho_H`)") && e.contains("team.toml:3:1"),
        "{e}"
    );
    // The generated code's assumption: the wheels are axisymmetric.
    let e = err("[parameters]\nTheta_Vxx = \"0.9 kg m^2\"\n");
    assert!(
        e.contains(
            "team.toml: the bike's parameters cannot be used: Theta_Vxx and Theta_Vzz must be equal"
        ),
        "{e}"
    );
}

#[test]
fn identify_uses_and_records_the_team_parameters() {
    let race = crate::race::sepang();
    let dir = race.dir.join("params");
    std::fs::create_dir_all(&dir).unwrap();
    let team = dir.join("team.toml");
    std::fs::write(&team, TEAM).unwrap();
    let out = dir.join("aim");
    let tel = race.dir.join("telemetry.csv");
    let args = [
        "identify",
        tel.to_str().unwrap(),
        "--params",
        team.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (ok, stdout, err) = crate::cli::bike_aim(&args, "");
    assert!(ok, "{err}");
    assert!(stdout.contains("3 parameters from"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("coefficients.json")).unwrap())
            .unwrap();
    let params = json["parameters"].as_array().unwrap();
    let m_c = params.iter().find(|p| p["name"] == "m_C").unwrap();
    assert_eq!(m_c["value"], 190.0);
    assert!(
        m_c["source"]
            .as_str()
            .unwrap()
            .ends_with("team.toml: scales, with rider")
    );
    assert!(params.len() > 100, "every parameter: {}", params.len());
    // A bad file fails before the telemetry is read, naming its line.
    std::fs::write(&team, "[parameters]\nm_CC = \"190 kg\"\n").unwrap();
    let (ok, _, err) = crate::cli::bike_aim(
        &[
            "identify",
            "no-such.csv",
            "--params",
            team.to_str().unwrap(),
        ],
        "",
    );
    assert!(
        !ok && err.contains("did you mean `m_C`?") && err.contains("team.toml:2:1"),
        "{err}"
    );
}
