//! Characterisation of straight running (the finding behind issue 3's rider):
//! with the thesis inertias the weave is unstable at racing speed; with
//! physically plausible swingarm and front-assembly inertias it is stable and
//! only the slow capsize mode remains.

use runtime::bike::{Bike, FlatRoad};
use sim::stability::{linearise, modes, straight_running};

fn oscillatory_growth(bike: &Bike, v: f64) -> f64 {
    let (a, _) = linearise(
        bike,
        &FlatRoad,
        &straight_running(bike, &FlatRoad, v).unwrap(),
    );
    modes(&a)
        .into_iter()
        .filter(|m| m.1 > 1.0)
        .map(|m| m.0)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn weave_is_unstable_with_the_thesis_inertias_and_stable_with_plausible_ones() {
    let bike = Bike::default_racebike();
    let thesis = oscillatory_growth(&bike, 60.0);
    assert!(
        thesis > 1.0,
        "weave growth with Tables A.2-A.4: {thesis} 1/s"
    );
    let mut plausible = bike.clone();
    let mut p = *plausible.model.params();
    (p.Theta_Sxx, p.Theta_Syy, p.Theta_Szz) = (0.1, 0.3, 0.3);
    (p.Theta_Gxx, p.Theta_Gyy, p.Theta_Gzz) = (0.15, 0.15, 0.05);
    (p.Theta_Lxx, p.Theta_Lyy, p.Theta_Lzz) = (0.1, 0.1, 0.03);
    plausible.model = generated::racebike::Model::new(p).unwrap();
    let g = oscillatory_growth(&plausible, 60.0);
    assert!(
        g < 0.0,
        "oscillatory modes with plausible inertias: {g} 1/s"
    );
    // The capsize mode stays slowly unstable, as on a real motorcycle.
    let (a, _) = linearise(
        &plausible,
        &FlatRoad,
        &straight_running(&plausible, &FlatRoad, 60.0).unwrap(),
    );
    let capsize = modes(&a)
        .into_iter()
        .filter(|m| m.1 < 1e-6)
        .map(|m| m.0)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((0.0..1.0).contains(&capsize), "capsize {capsize} 1/s");
}

/// `sim::race::wheel_spin_rate` (`tyre::spin_rate` of the faster wheel),
/// what the race's substeps are chosen by, against the
/// linearised bike: the faster wheel's estimate is within 12 % below the
/// fastest real eigenvalue of straight running (the wheel-spin modes, which
/// couple through the chassis's surge and so run a little faster than
/// each wheel alone; the race adds 10 % for that) at 10, 40 and 80 m/s.
#[test]
fn the_spin_rate_estimate_follows_the_wheel_spin_eigenvalues() {
    let bike = Bike::default_racebike();
    for v in [10.0, 40.0, 80.0] {
        let s = straight_running(&bike, &FlatRoad, v).expect("the bike settles");
        let (a, _) = linearise(&bike, &FlatRoad, &s);
        let fastest = a
            .complex_eigenvalues()
            .iter()
            .filter(|e| e.im.abs() < 1e-9)
            .map(|e| -e.re)
            .fold(0.0, f64::max);
        let l = bike.loads(&s, &Default::default(), &FlatRoad);
        let est = sim::race::wheel_spin_rate(&bike, &l);
        eprintln!("{v} m/s: estimate {est:.1} 1/s, fastest real eigenvalue {fastest:.1} 1/s");
        assert!(
            (0.88..1.0).contains(&(est / fastest)),
            "{v} m/s: {est} against {fastest}"
        );
    }
}
