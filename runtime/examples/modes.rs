//! Linear stability of straight running: eigenvalues of the linearised
//! equations of motion (central differences of the full state derivative,
//! all force elements included, no rider) at a settled upright state, for
//! speeds 10-80 m/s. Prints the seven eigenvalues with the largest real part.
//!
//! Run: `cargo run --release -p runtime --example modes`. Environment
//! switches for what-if studies: `KY`, `CA` (camber and cornering stiffness,
//! both tyres), `SD` (steering damper, N m s/rad), `PLAUSIBLE=1` (replace the
//! thesis inertias of swingarm and front assemblies by physically plausible
//! ones), `WHEELS=1` (with PLAUSIBLE: also wheel inertias that satisfy the
//! triangle inequality).
//!
//! Finding (2026-12-14): with the thesis inertias (Tables A.2-A.4) the weave
//! mode is unstable above ~30 m/s (+4.2 1/s at 60 m/s, 4.5 Hz); with
//! plausible inertias every oscillatory mode is stable to 80 m/s and only
//! the slow capsize mode (0.3 1/s at 60 m/s) remains, as on a real bike.
use nalgebra::DMatrix;
use runtime::bike::{Bike, FlatRoad};
use runtime::forces::internal::Inputs;
use runtime::integrate::{State, rk4_step_with, zdot};

fn settle(bike: &Bike, v0: f64) -> State {
    let mut y = [0.0; 12];
    y[2] = 0.44;
    y[3] = 1.0;
    y[7] = (-12.0f64).to_radians();
    y[9] = 0.022;
    let mut z = [0.0; 11];
    z[0] = v0;
    z[9] = v0 / 0.29;
    z[10] = v0 / 0.325;
    let mut s = State { y, z };
    let u = Inputs::default();
    // Settle the vertical modes while holding the speed (reset it each step).
    for k in 0..4000 {
        s = rk4_step_with(&bike.model, &s, 5e-4, k as f64 * 5e-4, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        })
        .unwrap();
        let f = v0 / s.z[0];
        s.z[0] = v0;
        s.z[9] *= f;
        s.z[10] *= f;
    }
    s
}

fn deriv(bike: &Bike, x: &[f64]) -> Vec<f64> {
    let s = State {
        y: x[..12].try_into().unwrap(),
        z: x[12..].try_into().unwrap(),
    };
    let mut yd = [0.0; 12];
    generated::racebike::ydot(&bike.model, &s.y, &s.z, &mut yd);
    let u = Inputs::default();
    let q = bike.loads(&s, &u, &FlatRoad).q;
    let zd = zdot(&bike.model, &s, &q, 0.0).unwrap();
    yd.iter().chain(zd.iter()).copied().collect()
}

fn main() {
    let mut bike = Bike::default_racebike();
    if let Ok(v) = std::env::var("KY") {
        let v: f64 = v.parse().unwrap();
        bike.tyre_v.k_y = v;
        bike.tyre_h.k_y = v;
    }
    if let Ok(v) = std::env::var("CA") {
        let v: f64 = v.parse().unwrap();
        bike.tyre_v.c_alpha = v;
        bike.tyre_h.c_alpha = v;
    }
    if let Ok(v) = std::env::var("SD") {
        bike.internal.steer_damping = v.parse().unwrap();
    }
    if std::env::var("PLAUSIBLE").is_ok() {
        let mut p = *bike.model.params();
        (p.Theta_Sxx, p.Theta_Syy, p.Theta_Szz) = (0.1, 0.3, 0.3);
        (p.Theta_Gxx, p.Theta_Gyy, p.Theta_Gzz) = (0.15, 0.15, 0.05);
        (p.Theta_Lxx, p.Theta_Lyy, p.Theta_Lzz) = (0.1, 0.1, 0.03);
        if std::env::var("WHEELS").is_ok() {
            (p.Theta_Hxx, p.Theta_Hyy, p.Theta_Hzz) = (0.35, 0.6, 0.35);
            (p.Theta_Vxx, p.Theta_Vyy, p.Theta_Vzz) = (0.25, 0.45, 0.25);
        }
        bike.model = generated::racebike::Model::new(p).unwrap();
    }
    for v0 in [10.0, 20.0, 40.0, 60.0, 80.0] {
        let s = settle(&bike, v0);
        let x: Vec<f64> = s.y.iter().chain(s.z.iter()).copied().collect();
        let n = x.len();
        let mut a = DMatrix::zeros(n, n);
        for j in 0..n {
            let h = 1e-6 * x[j].abs().max(1.0);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            let (fp, fm) = (deriv(&bike, &xp), deriv(&bike, &xm));
            for i in 0..n {
                a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let ev = a.complex_eigenvalues();
        let mut ev: Vec<_> = ev
            .iter()
            .filter(|e| e.re.abs() < 1e4)
            .map(|e| (e.re, e.im.abs()))
            .collect();
        ev.sort_by(|p, q| q.0.total_cmp(&p.0));
        ev.dedup_by(|p, q| (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9);
        print!("v {v0:>4}: ");
        for (re, im) in ev.iter().take(7) {
            print!(
                "{re:>8.2}{:+.2}i ({:.1} Hz)  ",
                im,
                im / std::f64::consts::TAU
            );
        }
        println!();
    }
}
