//! Coast-down on a flat straight: the full model (tyres with rolling
//! resistance, aerodynamics, suspension, gravity, RK4) against the
//! one-dimensional balance `m_eff dv/dt = -D(v) - f_rr (m g - L(v))` of the
//! same parameters.

use runtime::bike::{Bike, FlatRoad};
use runtime::forces::aero;
use runtime::forces::internal::Inputs;
use runtime::integrate::{State, rk4_step_with};

#[test]
fn coast_down_follows_drag_and_rolling_resistance() {
    let bike = Bike::default_racebike();
    let v0 = 60.0;
    let mut s = sim::stability::upright(&bike, v0);
    let (h, u) = (5e-4, Inputs::default());
    // Let the suspension and tyres settle for 1 s, then compare 10 s of coasting.
    let mut t = 0.0;
    let step = |s: &mut State, t: &mut f64| {
        *s = rk4_step_with(&bike.model, s, h, *t, &mut |_, st| {
            bike.loads(st, &u, &FlatRoad).q
        })
        .expect("coasting stays finite");
        *t += h;
    };
    while t < 1.0 {
        step(&mut s, &mut t);
    }
    let p = bike.model.params();
    let l = bike.loads(&s, &u, &FlatRoad);
    let m_eff =
        224.0 + p.Theta_Hyy / l.contact_h.r_e.powi(2) + p.Theta_Vyy / l.contact_v.r_e.powi(2);
    let rho = bike.air.density();
    let resist = |v: f64| {
        let (cf, _) = aero::coefficients(&bike.aero, v, 0.0);
        let q = 0.5 * rho * v * v;
        q * cf[0] + bike.tyre_h.f_rr * (224.0 * p.g - q * cf[2])
    };
    let mut v_pred = s.z[0];
    let t0 = t;
    while t < t0 + 10.0 {
        step(&mut s, &mut t);
        // RK4 on the 1-D balance with the same step.
        let f = |v: f64| -resist(v) / m_eff;
        let (k1, k2) = (f(v_pred), f(v_pred + h / 2.0 * f(v_pred)));
        let k3 = f(v_pred + h / 2.0 * k2);
        let k4 = f(v_pred + h * k3);
        v_pred += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let v_sim = s.z[0];
    eprintln!("coast-down 60 m/s, 10 s: simulated {v_sim:.4} m/s, 1-D balance {v_pred:.4} m/s");
    let dv_sim = 60.0 - v_sim;
    assert!(dv_sim > 15.0, "the bike slowed down from drag: {v_sim} m/s");
    // The balance ignores the small longitudinal slip losses and pitch
    // changes: agreement to 1.5 % of the speed lost.
    assert!(
        ((v_sim - v_pred) / (60.0 - v_pred)).abs() < 0.015,
        "simulated {v_sim} m/s, balance {v_pred} m/s"
    );
    // Still upright and on both wheels, the loads carry the weight less the lift.
    let l = bike.loads(&s, &u, &FlatRoad);
    let lift = 0.5 * rho * v_sim * v_sim * aero::coefficients(&bike.aero, v_sim, 0.0).0[2];
    let fz = l.tyre_h.fz + l.tyre_v.fz;
    assert!(
        (fz - (224.0 * p.g - lift)).abs() < 0.01 * fz,
        "tyre loads {fz} N"
    );
    assert!(
        s.y[4].abs() < 1e-12 && s.y[6].abs() < 1e-12,
        "a symmetric bike coasts straight and upright"
    );
}
