//! Quasi-steady lap simulation of the racebike on a path: a g-g-v envelope
//! from tyre friction (friction ellipse, lean limit), engine power through
//! the best gear, aerodynamic drag (including its growth with lean, Eq. B.1
//! shape) and rolling resistance, and the wheelie and stoppie limits of the
//! static geometry; the speed profile is the minimum of the cornering limit
//! and forward (accelerating) and backward (braking) integrations around the
//! closed lap. It is the rider's plan: the reference speed of the forward
//! simulation and the lap time it is measured against.

use runtime::bike::Bike;
use runtime::forces::aero;
use runtime::forces::driveline::Driveline;
use runtime::forces::tyre::{self, TyreParams};
use runtime::track::Track;

/// What limits the bike, as point-mass accelerations.
#[derive(Clone, Debug)]
pub struct Envelope {
    /// Total mass, kg.
    pub mass: f64,
    /// Mass plus wheel spin inertias over rolling radius squared, kg.
    pub mass_eff: f64,
    /// Gravity, m/s^2.
    pub g: f64,
    /// Longitudinal friction limit F_x0 / F_z.
    pub mu_x: f64,
    /// Lateral friction limit F_y0 / F_z (sets the lean limit atan(mu_y)).
    pub mu_y: f64,
    /// Rolling resistance coefficient.
    pub f_rr: f64,
    /// Horizontal distance rear contact to combined CoG over CoG height (wheelie limit a_x / g).
    pub wheelie: f64,
    /// Horizontal distance combined CoG to front contact over CoG height (stoppie limit).
    pub stoppie: f64,
    /// Rear rolling radius, m.
    pub r_rear: f64,
    /// Air density, kg/m^3.
    pub rho: f64,
    /// Aerodynamic coefficients.
    pub aero: aero::AeroCoefficients,
    /// Engine and gearbox.
    pub driveline: Driveline,
    /// Largest total deceleration the rider uses, m/s^2.
    pub decel_max: f64,
    /// Lateral limit over speed (m/s, m/s^2) where the full model's steady
    /// turns set it (`Schedule::lateral_limit`); empty: `mu_y g` at every speed.
    pub lateral: Vec<(f64, f64)>,
    /// Largest rate of change of the steady lean along the path, rad/s
    /// (infinite: none). A flick from one lean to the other takes time:
    /// where the curvature changes fast (chicanes, S-bends) the plan slows
    /// until the lean's rate at its speed stays below this.
    pub lean_rate_max: f64,
    /// The rear tyre (its drive slip sets the engine speed).
    pub tyre_rear: TyreParams,
    /// Static rear load share of the weight.
    pub rear_share: f64,
    /// CoG height over wheelbase (load transfer per unit longitudinal force).
    pub transfer: f64,
}

impl Envelope {
    /// The envelope of a bike whose static geometry (CoG height, load split)
    /// is `cog_height` above the ground and `front_share` of the weight on the front.
    pub fn new(
        bike: &Bike,
        driveline: &Driveline,
        decel_max: f64,
        wheelbase: f64,
        cog_height: f64,
        front_share: f64,
    ) -> Envelope {
        let p = bike.model.params();
        let mass: f64 = bike.model.body_masses().iter().sum();
        let (rh, rv) = (bike.tyre_h.r0, bike.tyre_v.r0);
        Envelope {
            mass,
            mass_eff: mass + p.Theta_Hyy / (rh * rh) + p.Theta_Vyy / (rv * rv),
            g: p.g,
            mu_x: bike.tyre_h.fx_max.min(bike.tyre_v.fx_max),
            mu_y: bike.tyre_h.fy_max.min(bike.tyre_v.fy_max),
            f_rr: bike.tyre_h.f_rr,
            wheelie: front_share * wheelbase / cog_height,
            stoppie: (1.0 - front_share) * wheelbase / cog_height,
            r_rear: rh,
            rho: bike.air.density(),
            aero: bike.aero.clone(),
            driveline: driveline.clone(),
            decel_max,
            lateral: Vec::new(),
            lean_rate_max: f64::INFINITY,
            tyre_rear: bike.tyre_h.clone(),
            rear_share: 1.0 - front_share,
            transfer: cog_height / wheelbase,
        }
    }

    /// Drive slip of the rear tyre carrying drive force `f_x` at speed `v`
    /// and lateral acceleration `a_y` (its static load plus the load
    /// transfer, less its share of the lift): TMsimple (Eqs. 3.50-3.51)
    /// inverted on its rising branch, at most the slip of its peak.
    pub fn drive_slip(&self, f_x: f64, v: f64, a_y: f64) -> f64 {
        let fz = (self.rear_share * (self.mass * self.g - self.lift(v, a_y)) + f_x * self.transfer)
            .max(1.0);
        tyre::tmsimple_slip(&self.tyre_rear, f_x, fz)
    }

    /// The engine's force at the rear contact at full throttle in the best
    /// gear for rear-wheel speed `omega`, none beyond the rev limit, N.
    fn engine_force(&self, omega: f64) -> f64 {
        let gear = self.driveline.best_gear(omega);
        if self.driveline.engine_speed(omega, gear) <= self.driveline.rev_limit {
            self.driveline.wheel_torque(omega, gear, 1.0) / self.r_rear
        } else {
            0.0
        }
    }

    /// The envelope with a limit on the rate of the steady lean, rad/s.
    pub fn with_lean_rate_limit(mut self, rate: f64) -> Envelope {
        self.lean_rate_max = rate;
        self
    }

    /// Rate of the steady lean at speed `v` on curvature `kappa` changing
    /// along the path by `dkappa_ds` (1/m^2), rad/s: d/dt atan(v^2 kappa / g)
    /// at constant speed.
    pub fn lean_rate(&self, v: f64, kappa: f64, dkappa_ds: f64) -> f64 {
        let tan = v * v * kappa / self.g;
        v * v * v * dkappa_ds.abs() / (self.g * (1.0 + tan * tan))
    }

    /// The fastest speed up to `v_cap` from which every slower speed keeps
    /// the steady lean's rate within [`Envelope::lean_rate_max`], m/s
    /// (scanned upwards in steps of 0.25 m/s from 5 m/s).
    pub fn lean_rate_speed(&self, kappa: f64, dkappa_ds: f64, v_cap: f64) -> f64 {
        if !self.lean_rate_max.is_finite() {
            return v_cap;
        }
        let mut v = 5.0f64.min(v_cap);
        while v < v_cap {
            let next = (v + 0.25).min(v_cap);
            if self.lean_rate(next, kappa, dkappa_ds) > self.lean_rate_max {
                break;
            }
            v = next;
        }
        v
    }

    /// The envelope with the lateral limit `a_y_max(v)` tabulated over speed.
    pub fn with_lateral_limit(mut self, table: Vec<(f64, f64)>) -> Envelope {
        self.lateral = table;
        self
    }

    /// Largest lateral acceleration at speed `v`, m/s^2.
    pub fn a_y_max_at(&self, v: f64) -> f64 {
        if self.lateral.is_empty() {
            self.a_y_max()
        } else {
            runtime::forces::driveline::interpolate(&self.lateral, v)
        }
    }

    /// The fastest steady speed on curvature `kappa` (capped at `v_cap`).
    pub fn corner_speed(&self, kappa: f64, v_cap: f64) -> f64 {
        let k = kappa.abs().max(1e-9);
        // Fixed point of v^2 k = a_y_max(v); the limit falls with speed, so it contracts.
        let mut v = (self.a_y_max() / k).sqrt().min(v_cap);
        for _ in 0..50 {
            let next = (self.a_y_max_at(v) / k).sqrt().min(v_cap);
            if (next - v).abs() < 1e-9 {
                break;
            }
            v = 0.5 * (v + next);
        }
        v
    }

    /// Largest lateral acceleration without a speed table (tyre limit = lean limit), m/s^2.
    pub fn a_y_max(&self) -> f64 {
        self.mu_y * self.g
    }

    /// Lean angle for lateral acceleration `a_y` in steady cornering (Eq. 1.1: tan phi = a_y / g).
    pub fn lean(&self, a_y: f64) -> f64 {
        (a_y / self.g).atan()
    }

    fn drag(&self, v: f64, a_y: f64) -> f64 {
        0.5 * self.rho * v * v * aero::coefficients(&self.aero, v, self.lean(a_y)).0[0]
    }

    fn lift(&self, v: f64, a_y: f64) -> f64 {
        0.5 * self.rho * v * v * aero::coefficients(&self.aero, v, self.lean(a_y)).0[2]
    }

    /// Share of the friction ellipse left for longitudinal use at `a_y`.
    fn ellipse(&self, v: f64, a_y: f64) -> f64 {
        (1.0 - (a_y / self.a_y_max_at(v)).powi(2)).max(0.0).sqrt()
    }

    /// Largest forward acceleration at speed v and lateral acceleration a_y.
    pub fn a_accel(&self, v: f64, a_y: f64) -> f64 {
        let normal = self.mass * self.g - self.lift(v, a_y);
        // Rear traction (the rear carries the load transfer), wheelie limit, both inside the ellipse.
        let grip =
            (self.mu_x * normal).min(self.wheelie * self.mass * self.g) * self.ellipse(v, a_y);
        // The rear wheel turns faster than the road by the drive slip its
        // force needs (slip = (r omega - v) / (r omega)): the engine meets
        // its rev limit below the slip-free speed (~7 % at Monza's top
        // speed, where the rider reached the limiter 3 % below the plan).
        // One pass: the slip of the slip-free force.
        let omega = v / self.r_rear;
        let slip = self.drive_slip(self.engine_force(omega).min(grip), v, a_y);
        let f_engine = self.engine_force(omega / (1.0 - slip));
        (f_engine.min(grip) - self.drag(v, a_y) - self.f_rr * normal) / self.mass_eff
    }

    /// Largest deceleration (positive number) at speed v and lateral acceleration a_y.
    pub fn a_brake(&self, v: f64, a_y: f64) -> f64 {
        let normal = self.mass * self.g - self.lift(v, a_y);
        let grip =
            (self.mu_x * normal).min(self.stoppie * self.mass * self.g) * self.ellipse(v, a_y);
        ((grip + self.drag(v, a_y) + self.f_rr * normal) / self.mass_eff).min(self.decel_max)
    }

    /// Top speed on a straight: where the forward acceleration vanishes, m/s.
    pub fn top_speed(&self) -> f64 {
        let (mut lo, mut hi) = (10.0, 150.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.a_accel(mid, 0.0) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    }
}

/// A planned lap.
#[derive(Clone, Debug)]
pub struct Lap {
    /// Stations along the path, m.
    pub s: Vec<f64>,
    /// Planned speed, m/s.
    pub v: Vec<f64>,
    /// Path curvature, 1/m.
    pub curvature: Vec<f64>,
    /// Lean angle of steady cornering at the planned speed, rad (positive right).
    pub lean: Vec<f64>,
    /// Planned longitudinal acceleration, m/s^2.
    pub a_x: Vec<f64>,
    /// Braking curve alone: the cornering limit and the backward (braking)
    /// integration without the forward one, m/s. Above `v` on the straights,
    /// equal to it where the plan brakes or corners at the limit.
    pub v_brake: Vec<f64>,
    /// Longitudinal acceleration along `v_brake`, m/s^2.
    pub a_brake: Vec<f64>,
    /// Lap time, s.
    pub time: f64,
}

/// Half-length of the path over which the lean rate's curvature change is
/// measured, m.
pub const LEAN_RATE_SPAN_M: f64 = 6.0;

/// Plans the fastest quasi-steady lap along `path` with stations every `ds` metres.
pub fn plan(env: &Envelope, path: &Track, ds: f64) -> Lap {
    let l = path.length();
    let n = (l / ds).ceil() as usize;
    let ds = l / n as f64;
    let s: Vec<f64> = (0..n).map(|i| i as f64 * ds).collect();
    let curvature: Vec<f64> = s.iter().map(|&x| path.curvature(x)).collect();
    let v_top = env.top_speed();
    // The curvature's rate along the path over +-LEAN_RATE_SPAN_M (the
    // rider's flick is a transition of that length, not one station's
    // step), and the speed it allows held over the same span each side, so
    // the plan rides a flick at one speed instead of braking and driving
    // between its stations.
    let span = ((LEAN_RATE_SPAN_M / ds).round() as usize).max(1);
    let v_rate: Vec<f64> = (0..n)
        .map(|i| {
            let dk = (curvature[(i + span) % n] - curvature[(i + n - span) % n])
                / (2.0 * span as f64 * ds);
            env.lean_rate_speed(curvature[i], dk, v_top)
        })
        .collect();
    let v_corner: Vec<f64> = (0..n)
        .map(|i| {
            let held = (0..=2 * span)
                .map(|k| v_rate[(i + n + k - span) % n])
                .fold(f64::INFINITY, f64::min);
            env.corner_speed(curvature[i], v_top).min(held)
        })
        .collect();
    // Start the sweeps at the slowest corner, where the speed is known.
    let start = (0..n)
        .min_by(|&a, &b| v_corner[a].total_cmp(&v_corner[b]))
        .unwrap();
    let mut v = v_corner.clone();
    let v_brake = backward(env, &curvature, v_corner, start, ds);
    // Forward: accelerate as hard as the envelope allows (twice round, to close the loop).
    for k in 0..2 * n {
        let i = (start + k) % n;
        let j = (i + 1) % n;
        let a_y = v[i] * v[i] * curvature[i].abs();
        let v_next = (v[i] * v[i] + 2.0 * env.a_accel(v[i], a_y).max(0.0) * ds).sqrt();
        v[j] = v[j].min(v_next);
    }
    // Backward: brake as hard as the envelope allows.
    let v = backward(env, &curvature, v, start, ds);
    let accel = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (v[(i + 1) % n].powi(2) - v[i].powi(2)) / (2.0 * ds))
            .collect()
    };
    let a_x = accel(&v);
    let a_brake = accel(&v_brake);
    // Right-hand corners (negative curvature) lean right (positive lean).
    let lean = (0..n)
        .map(|i| -env.lean(v[i] * v[i] * curvature[i]))
        .collect();
    let time = (0..n).map(|i| 2.0 * ds / (v[i] + v[(i + 1) % n])).sum();
    Lap {
        s,
        v,
        curvature,
        lean,
        a_x,
        v_brake,
        a_brake,
        time,
    }
}

/// The backward (braking) sweep of `v` from `start`, twice round the closed lap.
fn backward(env: &Envelope, curvature: &[f64], mut v: Vec<f64>, start: usize, ds: f64) -> Vec<f64> {
    let n = v.len();
    for k in 0..2 * n {
        let i = (start + n - (k % n)) % n;
        let j = (i + n - 1) % n;
        let a_y = v[i] * v[i] * curvature[i].abs();
        let v_prev = (v[i] * v[i] + 2.0 * env.a_brake(v[i], a_y) * ds).sqrt();
        v[j] = v[j].min(v_prev);
    }
    v
}
