//! The Whipple bicycle of the Meijaard et al. (2007) benchmark, written as
//! a spec from the benchmark's own parameters (`tests/models/whipple.toml`):
//! its linearised matrices, eigenvalues and critical speeds against the
//! published numbers (`../shared/data/whipple_benchmark/benchmark.json`),
//! and a steer-axis tilt edited in the spec alone.

use bike_aim::interpreted::Interpreted;
use bike_aim::linearise::{Benchmark, Layout, benchmark};
use serde_json::Value;

use crate::common::root;

pub fn whipple() -> model_spec::Spec {
    model_spec::load(root("tests/models/whipple.toml")).expect("the Whipple spec is valid")
}

pub fn published() -> Value {
    let text = std::fs::read_to_string(root("../shared/data/whipple_benchmark/benchmark.json"))
        .expect("the benchmark's numbers are in ../shared/data");
    serde_json::from_str(&text).unwrap()
}

fn matrix(v: &Value) -> [[f64; 2]; 2] {
    let r = |i: usize, j: usize| v[i][j].as_f64().unwrap();
    [[r(0, 0), r(0, 1)], [r(1, 0), r(1, 1)]]
}

pub fn linearised(spec: &model_spec::Spec) -> Benchmark {
    let ev = Interpreted::new(spec);
    let layout = Layout::of(spec, None).unwrap();
    benchmark(&ev, &layout).unwrap()
}

#[test]
fn matrices_match_the_benchmark_to_1e_12() {
    let b = linearised(&whipple());
    let p = published();
    for (name, ours) in [("M", b.m), ("C1", b.c1), ("K0", b.k0), ("K2", b.k2)] {
        let theirs = matrix(&p[name]);
        // Relative to the matrix's largest entry (C1 and K2 have exact zeros).
        let scale = theirs.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for i in 0..2 {
            for j in 0..2 {
                let (a, t) = (ours[i][j], theirs[i][j]);
                assert!(
                    (a - t).abs() <= 1e-12 * t.abs().max(1e-3 * scale),
                    "{name}[{i}][{j}]: {a:.16e} vs the benchmark's {t:.16e}"
                );
            }
        }
    }
    assert!(
        b.form_check < 1e-13,
        "K = g K0 + v^2 K2, C = v C1: {:e}",
        b.form_check
    );
}

/// "a+-bi" or "a" of the benchmark's table as the eigenvalues they stand for.
fn parse_eigen(s: &str) -> Vec<(f64, f64)> {
    match s.split_once("+-") {
        Some((a, b)) => {
            let (a, b): (f64, f64) = (a.parse().unwrap(), b.trim_end_matches('i').parse().unwrap());
            vec![(a, -b), (a, b)]
        }
        None => vec![(s.parse().unwrap(), 0.0)],
    }
}

#[test]
fn eigenvalues_match_table_2_to_1e_10() {
    let b = linearised(&whipple());
    let p = published();
    let table = p["table2_eigenvalues_by_speed"].as_object().unwrap();
    assert_eq!(table.len(), 11);
    for (v, list) in table {
        let v: f64 = v.parse().unwrap();
        let mut theirs: Vec<(f64, f64)> = list
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|s| parse_eigen(s.as_str().unwrap()))
            .collect();
        theirs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        let ours = b.eigenvalues(v);
        assert_eq!(ours.len(), theirs.len(), "v = {v}");
        for (o, t) in ours.iter().zip(&theirs) {
            assert!(
                (o.0 - t.0).abs() < 1e-10 && (o.1 - t.1).abs() < 1e-10,
                "v = {v}: {o:?} vs the benchmark's {t:?}"
            );
        }
    }
}

#[test]
fn weave_and_capsize_speeds_match_the_benchmark() {
    let b = linearised(&whipple());
    let p = published();
    let speeds = &p["speeds_m_per_s"];
    let bounds = b.stability_bounds(0.1, 10.0, 0.05);
    assert_eq!(bounds.len(), 2, "{bounds:?}");
    let (vw, vc) = (bounds[0], bounds[1]);
    assert!(
        vw.1 && !vc.1,
        "stable from the weave speed to the capsize speed"
    );
    let weave = speeds["weave_vw"].as_f64().unwrap();
    let capsize = speeds["capsize_vc"].as_f64().unwrap();
    assert!((vw.0 - weave).abs() < 1e-10, "{} vs {weave}", vw.0);
    assert!((vc.0 - capsize).abs() < 1e-10, "{} vs {capsize}", vc.0);
    // At the weave speed the weave pair is purely imaginary, at the
    // benchmark's frequency.
    let at = b.eigenvalues(weave);
    let im = at.iter().map(|e| e.1).fold(0.0f64, f64::max);
    let expected = p["eigen_at_special_speeds"]["vw_weave_imag"]
        .as_f64()
        .unwrap();
    assert!((im - expected).abs() < 1e-9, "{im} vs {expected}");
}

#[test]
fn a_steer_axis_tilt_edited_in_the_spec_alone_keeps_both_wheels_on_the_ground() {
    let text = std::fs::read_to_string(root("tests/models/whipple.toml")).unwrap();
    for tilt in ["20 deg", "5 deg", "30 deg"] {
        let edited = text.replace("lambda = \"18 deg\"", &format!("lambda = \"{tilt}\""));
        assert_ne!(edited, text);
        let spec = model_spec::parse(&edited, "tilted.toml").unwrap();
        assert!(spec.warnings.is_empty(), "{:?}", spec.warnings);
        // Upright, straight ahead, rear wheel centre at rR: both contacts on
        // the ground, and the front one w ahead of the rear.
        let ev = Interpreted::new(&spec);
        let mut y = spec.static_pose();
        y[2] = 0.3;
        let phi = ev.run("constraint_residual", &[&y]);
        assert!(
            phi[0].iter().all(|h| h.abs() < 1e-15),
            "{tilt}: contact heights {:?}",
            phi[0]
        );
        let n4 = |name: &str| {
            let n = [0.0, 0.0, 1.0];
            ev.run(&format!("f_r{name}I"), &[&y, &n, &[0.0]])[0].clone()
        };
        let (rear, front) = (n4("R4"), n4("F4"));
        assert!(
            (front[0] - rear[0] - 1.02).abs() < 1e-15,
            "{tilt}: wheelbase {}",
            front[0] - rear[0]
        );
        // ... and the linearisation still has the benchmark's form.
        assert!(linearised(&spec).form_check < 1e-12);
    }
}

/// Roll and steer of a Whipple state in the benchmark's signs, and their
/// rates: (phi, delta, phi', delta').
fn roll_steer(m: &generated::whipple::Model, y: &[f64; 10], z: &[f64; 9]) -> [f64; 4] {
    let mut a = [[0.0; 3]; 3];
    generated::whipple::f_AIB(m, y, &mut a);
    let phi = a[2][1].asin();
    // phi' cos(phi) = -A_20 omega_z + A_22 omega_x.
    let phid = (-a[2][0] * z[5] + a[2][2] * z[3]) / phi.cos();
    [phi, -y[8], phid, -z[7]]
}

#[test]
fn the_constrained_simulation_follows_the_linearisation_for_small_motions() {
    // Two independent routes: the compiled model's constrained RK4
    // (runtime::constrained) from a small roll push, against exp(A t) of
    // the interpreted model's linearisation. At 5 m/s the weave decays, at
    // 3 m/s it grows; both must agree to the push's second order.
    use runtime::constrained::{ConstrainedModel, State};
    let b = linearised(&whipple());
    let m = generated::whipple::Model::default();
    for v in [5.0, 3.0] {
        let mut y = [0.0; 10];
        y[2] = 0.3;
        y[3] = 1.0;
        let mut z = [0.0; 9];
        (z[0], z[3], z[6], z[8]) = (v, 1e-3, v / 0.3, v / 0.35);
        let mut s = State { y, z };
        m.project(&mut s).unwrap();
        let x0 = nalgebra::Vector4::from(roll_steer(&m, &s.y, &s.z));
        let a = b.state_matrix(v);
        let h = 1e-3;
        let mut worst = 0.0f64;
        let mut peak = 0.0f64;
        for k in 1..=2000 {
            m.step(&mut s, h, &[0.0; 9]).unwrap();
            if k % 250 == 0 {
                let lin = (a * (k as f64 * h)).exp() * x0;
                let sim = roll_steer(&m, &s.y, &s.z);
                for i in 0..2 {
                    worst = worst.max((sim[i] - lin[i]).abs());
                    peak = peak.max(lin[i].abs());
                }
            }
        }
        // Measured: 3.5e-11 of a 1.7e-4 peak at 5 m/s, 2.6e-7 of 6.3e-3 at 3 m/s.
        assert!(worst < 1e-4 * peak, "v = {v}: {worst:e} off, peak {peak:e}");
    }
}

#[test]
fn linearise_as_a_command_prints_and_writes_the_benchmark_form() {
    let dir = std::env::temp_dir().join(format!("bike-aim-linearise-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("whipple.json");
    let _ = std::fs::remove_file(&json);
    let args = [
        "linearise",
        "--spec",
        "tests/models/whipple.toml",
        "--speeds",
        "0:10:0.5",
        "--json",
        json.to_str().unwrap(),
    ];
    let (ok, out, err) = crate::cli::bike_aim(&args, "");
    assert!(ok, "{err}");
    assert!(
        out.contains("stable from 4.29238253634")
            && out.contains("unstable again from 6.02426201538"),
        "{out}"
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["speeds"].as_array().unwrap().len(), 21);
    let b = linearised(&whipple());
    assert_eq!(v["m"][1][1].as_f64().unwrap(), b.m[1][1]);
    assert_eq!(
        v["stable_from"][0].as_f64().unwrap(),
        b.stability_bounds(0.0, 10.0, 0.05)[0].0
    );
    // Never overwrites; a spec without the bicycle's structure is refused.
    let (ok, _, err) = crate::cli::bike_aim(&args, "");
    assert!(!ok && err.contains("already exists"), "{err}");
    let (ok, _, err) =
        crate::cli::bike_aim(&["linearise", "--spec", "model-spec/racebike.toml"], "");
    assert!(
        !ok && err.contains("exactly two constraints, both `rolling`"),
        "{err}"
    );
    let (ok, _, err) = crate::cli::bike_aim(
        &[
            "linearise",
            "--spec",
            "tests/models/whipple.toml",
            "--speeds",
            "0:10",
        ],
        "",
    );
    assert!(!ok && err.contains("expected LO:HI:STEP"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The racebike with its suspension locked (swingarm at theta_S0, fork
/// fully extended: `type = "fixed"` joints) and both toroidal tyres rolling
/// without slip: an edit of the shipped spec alone.
pub fn rigid_racebike() -> model_spec::Spec {
    let text = generated::RACEBIKE_SPEC
        .replace(
            "type = \"revolute\"\nparent = \"C\"\nchild = \"S\"\norigin = \"C1\"\naxis = [0, 1, 0]\ncoordinate = \"theta_S\"\nrate = \"thetadot_S\"\nstatic = \"theta_S0\"",
            "type = \"fixed\"\nparent = \"C\"\nchild = \"S\"\norigin = \"C1\"\npre_rotation = [{ axis = \"y\", angle = \"theta_S0\" }]",
        )
        .replace(
            "type = \"prismatic\"\nparent = \"G\"\nchild = \"L\"\norigin = \"G3\"\naxis = [0, 0, 1]\ncoordinate = \"s_G\"\nrate = \"sdot_G\"",
            "type = \"fixed\"\nparent = \"G\"\nchild = \"L\"\norigin = \"G3\"",
        );
    let text = format!(
        "{text}\n[[constraint]]\nname = \"rear\"\ntype = \"rolling\"\ntyre = \"H4\"\n\n[[constraint]]\nname = \"front\"\ntype = \"rolling\"\ntyre = \"V4\"\n"
    );
    let spec = model_spec::parse(&text, "racebike-rigid.toml").unwrap();
    assert_eq!(
        (spec.n_y(), spec.n_z()),
        (10, 9),
        "the suspension is locked"
    );
    spec
}

#[test]
fn fixed_joints_match_the_reference() {
    // The rigid racebike's tree dynamics against the reference route at
    // a few states (the fixed joints compose as the pre-rotation alone).
    let spec = rigid_racebike();
    let ev = Interpreted::new(&spec);
    for k in 0..8 {
        let t = k as f64;
        let q = [1.0, 0.1 * t.sin(), 0.2 * t.cos(), -0.1];
        let n = q.iter().map(|e| e * e).sum::<f64>().sqrt();
        let y = [
            0.3 * t,
            -0.2,
            0.5,
            q[0] / n,
            q[1] / n,
            q[2] / n,
            q[3] / n,
            0.4 * t.sin(),
            t,
            -t,
        ];
        let z = [20.0, 1.0, -0.5, 0.3, -0.2, 0.5 * t.cos(), 1.5, 60.0, 61.0];
        let e = runtime::evaluator::Evaluator::evaluate(&ev, &y, &z);
        let d = reference::dynamics(&spec, &y, &z);
        let m_ref: Vec<f64> = (0..81).map(|i| d.m[(i / 9, i % 9)]).collect();
        crate::common::close(&e.m.concat(), &m_ref, 1e-13, "M");
        crate::common::close(&e.q_gyro, d.q_gyro.as_slice(), 1e-12, "q_gyro");
        crate::common::close(&e.q_app, d.q_app.as_slice(), 1e-12, "q_app");
    }
}

/// The weave of the full racebike on its compliant tyres (all force
/// elements, `sim::stability`, central differences about the settled
/// straight run): (growth, frequency), 1/s and rad/s.
fn compliant_weave(v: f64) -> (f64, f64) {
    use runtime::bike::{Bike, FlatRoad};
    use sim::stability::{linearise, modes, straight_running};
    let bike = Bike::default_racebike();
    let (a, _) = linearise(
        &bike,
        &FlatRoad,
        &straight_running(&bike, &FlatRoad, v).unwrap(),
    );
    modes(&a)
        .into_iter()
        .filter(|m| m.1 > 1.0 && m.1 < 60.0)
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |acc, m| if m.0 > acc.0 { m } else { acc },
        )
}

#[test]
fn the_racebike_on_rigid_rolling_wheels_against_its_compliant_tyres() {
    // The racebike with its suspension locked and its toroidal tyres
    // rolling without slip has the benchmark's form; its weave is damped
    // at every speed, where the full model on its compliant tyres (with the
    // thesis's inertias) weaves unstably above ~30 m/s: the instability
    // lives in the tyres' slip, not in the rigid-body geometry.
    let spec = rigid_racebike();
    let layout = Layout::of(&spec, None).unwrap();
    assert_eq!(layout.steer, "steering_head");
    let b = benchmark(&Interpreted::new(&spec), &layout).unwrap();
    assert!(b.form_check < 1e-12, "{:e}", b.form_check);
    let weave = |v: f64| {
        b.eigenvalues(v).into_iter().filter(|e| e.1 > 0.0).fold(
            (f64::NEG_INFINITY, 0.0),
            |acc, e| if e.0 > acc.0 { e } else { acc },
        )
    };
    let capsize = |v: f64| {
        b.eigenvalues(v)
            .into_iter()
            .filter(|e| e.1 == 0.0)
            .map(|e| e.0)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut last_freq = 0.0;
    for v in [10.0, 20.0, 40.0, 60.0, 80.0] {
        let (re, im) = weave(v);
        // Measured: -2.6 1/s at 1.0 Hz (10 m/s) to -17.2 1/s at 8.3 Hz (80 m/s).
        assert!(re < -2.0, "rigid weave at {v} m/s: {re} 1/s");
        assert!(im > last_freq, "its frequency rises with speed");
        last_freq = im;
        // The capsize mode: slowly unstable, slower with speed (1.6 to 0.2 1/s).
        let c = capsize(v);
        assert!((0.0..2.0).contains(&c), "capsize at {v} m/s: {c}");
    }
    let (rigid, _) = weave(60.0);
    let (compliant, freq) = compliant_weave(60.0);
    // Measured: -12.95 1/s rigid against about +4 1/s at 4.5 Hz compliant.
    assert!(
        compliant > 1.0 && rigid < -10.0,
        "60 m/s: compliant {compliant} 1/s at {} Hz, rigid {rigid} 1/s",
        freq / std::f64::consts::TAU
    );
}
