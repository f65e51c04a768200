//! The race: the racing rider rides the full model round Sepang; the lap
//! completes, the energy balance closes, the telemetry looks like a Moto2
//! lap, the same seed gives the same files and bad arguments are refused.

use runtime::bike::lean_angle;
use runtime::race::Settings;
use runtime::race::setup::Race;

#[test]
fn a_lap_of_sepang_completes_with_closed_energy_balance() {
    let mut race = Race::new("Sepang", 7).expect("race setup");
    let (mut lean_min, mut lean_max, mut v_max) = (0.0f64, 0.0f64, 0.0f64);
    let m = race.bike.model.clone();
    let fin = race
        .run(
            1,
            &Settings::default(),
            &mut |s| {
                let mut a = [[0.0; 3]; 3];
                generated::racebike::f_AIC(&m, &s.state.y, &mut a);
                let a_ic = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
                let lean = lean_angle(&a_ic, &nalgebra::Vector3::z()).to_degrees();
                lean_min = lean_min.min(lean);
                lean_max = lean_max.max(lean);
                v_max = v_max.max(s.state.z[0].hypot(s.state.z[1]) * 3.6);
            },
            &mut |_| {},
        )
        .unwrap_or_else(|stop| panic!("{stop}"));
    assert_eq!(fin.lap_times.len(), 1);
    // Work of all non-gravitational forces = change of kinetic + potential
    // energy. The work is integrated with the same RK4 stages as the state,
    // so the balance is the augmented system's first integral and its error
    // is the integration error: measured 2.4e-8 of the gross work at
    // h = 1 ms and 2e-7 .. 2e-5 at the race's h = 5 ms (the O(h^4) growth,
    // 625x, plus the non-smooth events: tyres leaving the road, end stops).
    let change = fin.energy.1 - fin.energy.0;
    assert!(
        (change - fin.work).abs() < 1e-4 * fin.gross_work,
        "energy change {change} J, work {} J, gross {} J",
        fin.work,
        fin.gross_work
    );
    // Lean peaks of a Moto2 lap both ways (Table 5.1: 50-62 deg).
    assert!(
        (50.0..62.0).contains(&lean_max) && (-62.0..-50.0).contains(&lean_min),
        "lean {lean_min:.1} .. {lean_max:.1} deg"
    );
    // Table 5.1 has 282 km/h; Sepang's straights end near 255 km/h with
    // the default drag and engine (the plan itself peaks at 263 km/h).
    assert!(v_max > 240.0, "top speed {v_max:.1} km/h");
    // The rider uses the envelope it plans: each lap within 10 % of the plan.
    let plan = race.rider.plan.time;
    assert!(
        fin.lap_times[0] < 1.10 * plan,
        "lap {} s against the plan's {plan} s",
        fin.lap_times[0]
    );
}
