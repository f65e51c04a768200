//! The drive's yaw moment in the full model, against the moments about the
//! CoG (the physics behind `lapsim::FrontKeep::yaw_lever` and the README's
//! "The drive's yaw moment"): in a leaned bike the rear contact lies outside
//! the CoG by `(h - rho_H) sin(lean)` (the toroidal tyre's contact moves in
//! by its crown radius), so a drive force `F_x` there turns the bike into
//! the corner, and the front's share of the side force falls by
//! `F_x (h - rho_H) sin(lean) / (l F_y)`: slope -1 against that term. A
//! knife-edge contact (lever `h`) would give `-h / (h - rho_H)`, -1.25.

use runtime::bike::chassis_lean;
use sim::race::Settings;
use sim::race::setup::Race;

#[test]
fn the_drive_takes_side_force_off_the_front_as_the_moments_about_the_cog_say() {
    let mut race = Race::new("Silverstone", 1).expect("race setup");
    let lever = race.envelope.drive_yaw_lever;
    let m = race.bike.model.clone();
    // (moment term, front share) under drive in leaned turns.
    let mut samples: Vec<(f64, f64)> = Vec::new();
    race.run(
        1,
        &Settings::default(),
        &mut |s| {
            let (h, v) = (&s.loads.tyre_h, &s.loads.tyre_v);
            let fy = h.fy + v.fy;
            let lean = chassis_lean(&m, &s.state.y, &s.loads.contact_h.axes[2]);
            if h.fx > 200.0 && fy.abs() > 1500.0 && lean.abs() > 30f64.to_radians() {
                samples.push((h.fx * lever * lean.sin().abs() / fy.abs(), v.fy / fy));
            }
        },
        &mut |_| {},
    )
    .expect("a lap of Silverstone");
    assert!(samples.len() > 500, "{} samples", samples.len());
    // Least squares: share = a + b x.
    let n = samples.len() as f64;
    let (sx, sy) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = samples.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (x - mx), b + (x - mx) * (y - my))
    });
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rms = (samples
        .iter()
        .map(|(x, y)| (y - intercept - slope * x).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    // The moment balance says -1 (the front's share falls one for one).
    assert!(
        (slope + 1.0).abs() < 0.15,
        "slope {slope:.3} (intercept {intercept:.3}, rms {rms:.3}, {n} samples)"
    );
    // At no drive the side force splits about as the weight does (0.49 on
    // the front; the coasting turns' 0.52-0.55 with the rear's resistance
    // turning the bike out of the corner).
    assert!(
        (0.46..0.57).contains(&intercept),
        "intercept {intercept:.3} (slope {slope:.3}, rms {rms:.3})"
    );
    assert!(rms < 0.04, "rms {rms:.3} about the line");
}
