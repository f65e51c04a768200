//! The trajectory reconstruction and the route it opens, on a race with
//! exact sensors (no noise, quantisation or zeros: what is measured is the
//! method): the reconstructed heading against the simulator's, and every
//! identified curve against the applied coefficients fitted the same way
//! over the same samples, on the reconstruction route and on the closure
//! route (whose c_Y = 0 assumption the reconstruction replaces).

use identify::analysis::average_laps;
use identify::fit;
use identify::pipeline::{Curve, Method, identify_log};
use identify::rate::at_analysis_rate;
use identify::reconstruct::{TUNING, reconstruct};
use runtime::team::team_bike;

/// Largest difference over the checkpoints (c_D: relative, at zero lean)
/// of every identified curve from the applied coefficients' same fit.
fn errors(
    id: &identify::Identification,
    averaging: &identify::representative::Averaging,
    dir: &std::path::Path,
) -> Vec<(String, f64)> {
    let table = sim::truth_table::read(dir).unwrap();
    let columns: Vec<Vec<f64>> = ["c_x", "c_y", "c_z", "c_mx", "c_my", "c_mz"]
        .iter()
        .map(|c| average_laps(&table.column(c).unwrap(), &averaging.ranges))
        .collect();
    let truth: Vec<identify::AimSample> = id
        .samples
        .iter()
        .map(|s| {
            let k = ((s.t / 0.01).round() as usize).min(columns[0].len() - 1);
            let mut t = s.clone();
            t.c_force = [columns[0][k], columns[1][k], columns[2][k]];
            t.c_moment = [columns[3][k], columns[4][k], columns[5][k]];
            t
        })
        .collect();
    id.fits
        .iter()
        .filter(|r| r.equation != "6.1")
        .filter_map(|r| {
            let curve = Curve::of(r)?;
            // Compare in the reported curve's form, or (c_Y on the closure
            // route, not reported) in B.2's.
            let (x, yi) = curve.data(&id.samples);
            let (_, yt) = curve.data(&truth);
            let fi = fit::fit(curve.form, &x, &yi).ok()?;
            let ft = fit::fit(curve.form, &x, &yt).ok()?;
            let e = if r.quantity == "c_D" {
                (fi.eval(0.0) / ft.eval(0.0) - 1.0).abs()
            } else {
                [0.0, 0.4, 0.8, -0.4, -0.8]
                    .iter()
                    .filter(|l: &&f64| l.abs() <= x.iter().fold(0.0f64, |m, v| m.max(v.abs())))
                    .map(|&l| (fi.eval(l) - ft.eval(l)).abs())
                    .fold(0.0, f64::max)
            };
            Some((r.quantity.clone(), e))
        })
        .collect()
}

#[test]
fn the_reconstruction_identifies_the_side_force_with_exact_sensors() {
    let (_race, rec, tel, dir) = crate::identify::simulated("recon", 5, 3, false, 0.0, &mut |_| {});
    let team = team_bike(None).unwrap();
    let (tel, _) = at_analysis_rate(&tel);
    strapdown_follows_the_truth(&tel, &team.bike.model, &dir);
    // The heading against the simulator's, above 30 m/s.
    let r = reconstruct(&tel, &team.bike.model, &rec.setup, &TUNING).unwrap();
    let truth = sim::truth_table::read(&dir)
        .unwrap()
        .ground_motion()
        .unwrap();
    let (mut sum, mut count) = (0.0, 0);
    for (g, heading) in truth.iter().zip(&r.heading) {
        if g.speed < 30.0 {
            continue;
        }
        sum += sim::truth_table::wrap(heading - g.heading).powi(2);
        count += 1;
    }
    let rms = (sum / count as f64).sqrt().to_degrees();
    eprintln!("heading rms error {rms:.4} deg over {count} samples");
    assert!(rms < 0.01, "heading rms {rms} deg");
    // Exact sensors: every zero found to be nothing.
    for e in r.acc_zero {
        assert!(e.value.abs() < 0.003, "{e:?}");
    }
    for e in r.rate_zero {
        assert!(e.value.abs() < 0.003, "{e:?}");
    }
    // Every curve within 0.003 of the truth (c_D(0) within 1 %); the
    // closure route misses the side force by more than 0.01, and lift by
    // more than the reconstruction does.
    let (id, averaging) = identify_log(&tel, &team, None, Method::Reconstruction, 0).unwrap();
    assert!(id.reconstruction.is_some() && id.reconstruction_refused.is_none());
    let got = errors(&id, &averaging, &dir);
    let (closure, averaging_c) = identify_log(&tel, &team, None, Method::Closure, 0).unwrap();
    let base = errors(&closure, &averaging_c, &dir);
    eprintln!("reconstruction: {got:?}\nclosure: {base:?}");
    assert_eq!(got.len(), 6, "{got:?}");
    for (name, e) in &got {
        let tolerance = if name == "c_D" { 0.01 } else { 0.003 };
        assert!(e < &tolerance, "{name} off by {e}");
    }
    let of = |v: &[(String, f64)], n: &str| v.iter().find(|(q, _)| q == n).map(|x| x.1);
    assert!(of(&base, "c_Y").unwrap() > 0.01, "{base:?}");
    assert!(of(&got, "c_L").unwrap() < of(&base, "c_L").unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The strapdown alone, started at the true state of the IMU point and
/// driven by the logged (exact) accelerometers and gyros, against the
/// simulator's truth for 20 s: the IMU's readings and the navigation
/// equations agree (a wrong axis, sign, gravity or lever arm would be off
/// by metres within seconds).
fn strapdown_follows_the_truth(
    tel: &telemetry::Telemetry,
    m: &generated::racebike::Model,
    dir: &std::path::Path,
) {
    use identify::reconstruct::ins;
    use nalgebra::Vector3;
    let table = sim::truth_table::read(dir).unwrap();
    let rows = &table.rows;
    let (iy, iz) = (table.index("y0").unwrap(), table.index("z0").unwrap());
    let truth = |k: usize| {
        let y: [f64; 12] = std::array::from_fn(|i| rows[k][iy + i]);
        let z: [f64; 11] = std::array::from_fn(|i| rows[k][iz + i]);
        let (mut r, mut v) = ([0.0; 3], [0.0; 3]);
        generated::racebike::f_rIMUI(m, &y, &mut r);
        generated::racebike::f_vIMUI(m, &y, &z, &mut v);
        (
            Vector3::from(r),
            Vector3::from(v),
            runtime::integrate::attitude_of(&y),
        )
    };
    let (p, v, q) = truth(0);
    let mut x = ins::Nominal {
        p,
        v,
        q,
        b_a: Vector3::zeros(),
        b_g: Vector3::zeros(),
        b_lean: 0.0,
    };
    let c = |n: &str| tel.column(n).unwrap();
    let imu = |k: usize| ins::Imu {
        f: Vector3::new(c("IMU_AccX")[k], c("IMU_AccY")[k], c("IMU_AccZ")[k]),
        w: Vector3::new(c("IMU_RateX")[k], c("IMU_RateY")[k], c("IMU_RateZ")[k])
            .map(f64::to_radians),
    };
    for k in 0..2000 {
        let (a, b) = (imu(k), imu(k + 1));
        let mean = ins::Imu {
            f: (a.f + b.f) * 0.5,
            w: (a.w + b.w) * 0.5,
        };
        x = ins::propagate(&x, &mean, m.params().g, 0.01);
    }
    let (p, v, q) = truth(2000);
    let (dp, dv, dq) = (
        (x.p - p).norm(),
        (x.v - v).norm(),
        (x.q * q.inverse()).angle().to_degrees(),
    );
    eprintln!("strapdown after 20 s: {dp:.3} m, {dv:.4} m/s, {dq:.4} deg");
    assert!(
        dp < 0.5 && dv < 0.05 && dq < 0.02,
        "{dp} m, {dv} m/s, {dq} deg"
    );
}
