//! Quasi-steady lap simulation of the racebike on a path: a g-g-v envelope
//! and the speed profile it allows, the minimum of the cornering limit and
//! forward (accelerating) and backward (braking) integrations around the
//! closed lap. It is the rider's plan: the reference speed of the forward
//! simulation and the lap time it is measured against.
//!
//! The envelope is the full model's where the race set-up gives its
//! tables (`sim::race::setup`): the lateral limit of the coasting turns
//! (drive off, `sim::trim::coasting_turns_from`) and, below it, the
//! steady turns' limit, where the most drive the rear can give just holds
//! the speed against the lean-dependent drag (Eq. B.1's shape); beyond
//! that the plan slows through the turn. The braking side of the g-g
//! diagram takes an exponent below the ellipse's 2 (trail braking), the
//! drive keeps the rider's front load for the curvature ahead, and the
//! lean's rate is limited. Without tables it is a point mass on a friction
//! ellipse (tyre friction, lean limit), with engine power through the best
//! gear, aerodynamic drag and rolling resistance, and the wheelie and
//! stoppie limits of the static geometry.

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
    /// Lateral limit over speed (m/s, m/s^2) where the full model's
    /// coasting turns set it (`Schedule::lateral_limit`, times the plan's
    /// share); empty: `mu_y g` at every speed.
    pub lateral: Vec<(f64, f64)>,
    /// The full model's steady-turn limit over speed (m/s, m/s^2): the
    /// lateral acceleration at which the most drive the rear can give just
    /// holds the speed; beyond it, out to the coasting limit, the bike
    /// slows. Empty: the point-mass friction ellipse on `lateral` alone
    /// sets the drive.
    pub steady: Vec<(f64, f64)>,
    /// The full model's coasting turns: at each speed (m/s), the
    /// longitudinal acceleration (m/s^2, negative) at lateral
    /// accelerations 0, 0.25, 0.5, ... m/s^2 (`Schedule::coasting_decel`).
    /// Where given, the drag, lift and rolling resistance the plan works
    /// against are these, not the point mass's (which at its lateral
    /// limit slows 30-37 % less than the coasting turn at 20-60 m/s: it
    /// leans less, by the tyres' width, and has no slip losses).
    pub coasting: Vec<(f64, Vec<f64>)>,
    /// Exponent of the braking side of the g-g diagram:
    /// `(a_x / a_x,max)^p + (a_y / a_y,max)^p <= 1`; 2 is the friction
    /// ellipse, below 2 the brake comes off sooner as the lean goes in.
    pub brake_exponent: f64,
    /// The rider's rule for the front's load under drive (none: the drive
    /// may unload the front to the wheelie limit).
    pub front_keep: Option<FrontKeep>,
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
    /// The rear contact's lateral lever about the CoG per unit sine of the
    /// lean, over the wheelbase, `(h - rho_H) / l` ([`FrontKeep::yaw_lever`]).
    pub drive_yaw_lever: f64,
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
            steady: Vec::new(),
            coasting: Vec::new(),
            brake_exponent: 2.0,
            front_keep: None,
            lean_rate_max: f64::INFINITY,
            tyre_rear: bike.tyre_h.clone(),
            rear_share: 1.0 - front_share,
            transfer: cog_height / wheelbase,
            drive_yaw_lever: (cog_height - p.rho_H) / wheelbase,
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

    /// The envelope with the full model's steady-turn limit `a_st(v)`
    /// tabulated over speed (see [`Envelope::steady`]).
    pub fn with_steady_limit(mut self, table: Vec<(f64, f64)>) -> Envelope {
        self.steady = table;
        self
    }

    /// The envelope with the full model's coasting decelerations (see
    /// [`Envelope::coasting`]).
    pub fn with_coasting(mut self, table: Vec<(f64, Vec<f64>)>) -> Envelope {
        // A speed without coasting turns has nothing to say.
        self.coasting = table.into_iter().filter(|(_, r)| !r.is_empty()).collect();
        self
    }

    /// `f(speed, row)` of the coasting table's rows, linear in speed
    /// between the two that bracket `v`, held beyond them (as
    /// `driveline::interpolate`); the table must not be empty.
    fn over_speeds(&self, v: f64, f: impl Fn(f64, &[f64]) -> f64) -> f64 {
        let t = &self.coasting;
        let at = |i: usize| f(t[i].0, &t[i].1);
        match t.iter().position(|(s, _)| v <= *s) {
            Some(0) => at(0),
            None => at(t.len() - 1),
            Some(j) => {
                let w = (v - t[j - 1].0) / (t[j].0 - t[j - 1].0);
                at(j - 1) + w * (at(j) - at(j - 1))
            }
        }
    }

    /// The resistances (drag, rolling resistance less the lift's share,
    /// slip losses) at speed `v` and lateral acceleration `a_y` as a force
    /// along the path, N: the full model's coasting turns' where tabulated
    /// (linear in lateral acceleration along each speed's row, held at its
    /// end), else the point mass's drag and rolling resistance.
    pub fn resistance(&self, v: f64, a_y: f64) -> f64 {
        let point_mass = |v: f64| {
            let normal = self.mass * self.g - self.lift(v, a_y);
            self.drag(v, a_y) + self.f_rr * normal
        };
        if self.coasting.is_empty() {
            return point_mass(v);
        }
        // The coasting turns' resistance over the point mass's at each grid
        // speed, interpolated in speed, times the point mass's at `v`: the
        // ratio is smooth in speed where the force (drag ~ v^2) is not:
        // interpolated itself, the force would lie on the chord between
        // grid speeds, 3 % high at 75 m/s between 70 and 82.
        let ratio = |speed: f64, r: &[f64]| {
            let x = (a_y.abs() / 0.25).min((r.len() - 1) as f64);
            let i = (x.floor() as usize).min(r.len().saturating_sub(2));
            let w = x - i as f64;
            let a_x = if r.len() == 1 {
                r[0]
            } else {
                r[i] * (1.0 - w) + r[i + 1] * w
            };
            -self.mass_eff * a_x / point_mass(speed)
        };
        self.over_speeds(v, ratio) * point_mass(v)
    }

    /// The coasting turns' lateral limit at speed `v` where tabulated (the
    /// end of each row of [`Envelope::coasting`]), else the lateral limit
    /// of [`Envelope::a_y_max_at`], m/s^2.
    pub fn coasting_limit(&self, v: f64) -> f64 {
        if self.coasting.is_empty() {
            return self.a_y_max_at(v);
        }
        self.over_speeds(v, |_, r| (r.len() - 1) as f64 * 0.25)
    }

    /// The envelope with the braking side's exponent `p` (see
    /// [`Envelope::brake_exponent`]).
    pub fn with_brake_exponent(mut self, p: f64) -> Envelope {
        self.brake_exponent = p;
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

    /// Largest forward acceleration at speed v and lateral acceleration a_y
    /// (negative where the bike cannot hold its speed in the turn).
    pub fn a_accel(&self, v: f64, a_y: f64) -> f64 {
        if self.steady.is_empty() {
            return self.a_accel_ellipse(v, a_y);
        }
        let normal = self.mass * self.g - self.lift(v, a_y);
        let resist = self.resistance(v, a_y);
        let a_st = runtime::forces::driveline::interpolate(&self.steady, v);
        if a_y >= a_st {
            // Beyond the steady turn the drive cannot hold the speed: from
            // the steady limit (the most drive, no acceleration) to the
            // coasting limit (no drive, slowing by drag and rolling
            // resistance alone), linearly.
            let a_lat = self.coasting_limit(v);
            let w = ((a_y - a_st) / (a_lat - a_st).max(1e-9)).clamp(0.0, 1.0);
            return -w * resist / self.mass_eff;
        }
        // Below it: the engine in the best gear (with the drive slip), and
        // the straight-line traction's net acceleration falling on an
        // ellipse to none at the steady limit.
        let grip = (self.mu_x * normal).min(self.wheelie * self.mass * self.g);
        let omega = v / self.r_rear;
        let slip = self.drive_slip(self.engine_force(omega).min(grip), v, a_y);
        let engine = (self.engine_force(omega / (1.0 - slip)).min(grip) - resist) / self.mass_eff;
        let traction = (grip - self.resistance(v, 0.0)) / self.mass_eff
            * (1.0 - (a_y / a_st).powi(2)).max(0.0).sqrt();
        engine.min(traction)
    }

    /// [`Envelope::a_accel`] of the point mass on the friction ellipse of
    /// `lateral` alone (no steady-turn table).
    fn a_accel_ellipse(&self, v: f64, a_y: f64) -> f64 {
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
        let p = self.brake_exponent;
        let u = (a_y / self.a_y_max_at(v)).clamp(0.0, 1.0);
        let share = (1.0 - u.powf(p)).max(0.0).powf(1.0 / p);
        let grip = (self.mu_x * normal).min(self.stoppie * self.mass * self.g) * share;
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

/// How much load the rider keeps on the front under drive
/// (`sim::race::rider`): at least `wheelie_share` of the static front
/// load, and `load_share` of it per unit of the front's lateral use
/// (`v^2 kappa / (g mu_front)`) at the tightest curvature within `window`
/// seconds ahead. The drive force it leaves is what unloads the front to
/// that floor through the load transfer (`F_x h / l`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontKeep {
    /// Look-ahead time, s.
    pub window: f64,
    /// Front load kept per unit lateral use ahead, share of the static front load.
    pub load_share: f64,
    /// Front load share of the static one below which no drive is given.
    pub wheelie_share: f64,
    /// Lateral friction limit of the front tyre, F_y,max / F_z.
    pub mu_front: f64,
    /// The drive's yaw moment in the rule, as the rear contact's lateral
    /// lever about the CoG per unit sine of the lean over the wheelbase
    /// (`(h - rho_H) / l`, [`Envelope::drive_yaw_lever`]); zero in the
    /// rider's rule, the static split of the side force. In a leaned bike
    /// the rear contact lies outside the CoG by `(h - rho_H) sin(lean)`,
    /// so the drive force there turns the bike into the corner and, by the
    /// moments about the CoG, takes `F_x (h - rho_H) sin(lean) / l` of
    /// side force off the front (the full model's races follow it:
    /// `sim/tests/it/drive_yaw.rs`). Only the plan honours it (an analysis,
    /// `plan_shares`: the rider does not follow such a plan within 4 %,
    /// README "The drive's yaw moment").
    pub yaw_lever: f64,
}

impl FrontKeep {
    /// The front load the drive may not go below, N, for a front whose
    /// static load is `front_static` (N) when the tightest lateral
    /// acceleration ahead is `a_y_ahead` (m/s^2): the rule of the plan and
    /// of `sim::race::Rider::command` alike.
    pub fn floor(&self, front_static: f64, a_y_ahead: f64, g: f64) -> f64 {
        let use_ahead = a_y_ahead / (g * self.mu_front);
        front_static * self.wheelie_share.max(self.load_share * use_ahead)
    }

    /// The most drive force (N) the rule leaves a bike at its static loads
    /// (the plan's view): the front, `front_static` N, unloaded by
    /// `transfer` (h / l) per unit drive down to [`FrontKeep::floor`] for
    /// `a_y_ahead` (m/s^2); with a [`FrontKeep::yaw_lever`], the side
    /// force's part of the floor less the drive's yaw moment at `lean`
    /// (rad): `F_s - F_x h / l >= load_share (F_s a_y / g - F_x lever
    /// sin(lean)) / mu`, solved for F_x.
    pub fn drive_cap(
        &self,
        front_static: f64,
        a_y_ahead: f64,
        lean: f64,
        g: f64,
        transfer: f64,
    ) -> f64 {
        if self.yaw_lever <= 0.0 {
            return (front_static - self.floor(front_static, a_y_ahead, g)).max(0.0) / transfer;
        }
        let need = self.load_share * front_static * a_y_ahead / (g * self.mu_front);
        let relief = self.load_share * self.yaw_lever * lean.sin().abs() / self.mu_front;
        let wheelie = front_static * (1.0 - self.wheelie_share) / transfer;
        let side = (front_static - need) / (transfer - relief).max(1e-9);
        side.min(wheelie).max(0.0)
    }
}

impl Envelope {
    /// The envelope with the rider's front-load rule under drive.
    pub fn with_front_keep(mut self, keep: FrontKeep) -> Envelope {
        self.front_keep = Some(keep);
        self
    }

    /// Largest forward acceleration at station `i` of a path with curvature
    /// `curvature` (stations `ds` apart) at speed `v`: [`Envelope::a_accel`],
    /// and no more drive than the front-load rule leaves for what lies
    /// within its window ahead.
    fn a_accel_at(&self, curvature: &[f64], i: usize, ds: f64, v: f64) -> f64 {
        let n = curvature.len();
        let a_y = v * v * curvature[i].abs();
        let a = self.a_accel(v, a_y);
        let Some(keep) = self.front_keep else {
            return a;
        };
        let ahead = ((v * keep.window / ds).ceil() as usize).clamp(1, n);
        let k_max = (0..=ahead)
            .map(|q| curvature[(i + q) % n].abs())
            .fold(0.0, f64::max);
        let front_static = (1.0 - self.rear_share) * (self.mass * self.g);
        // The point's steady lean: the point mass's, less than the bike's by
        // the tyres' width, so the yaw moment's relief is the smaller.
        let f_cap = keep.drive_cap(
            front_static,
            v * v * k_max,
            self.lean(a_y),
            self.g,
            self.transfer,
        );
        a.min((f_cap - self.resistance(v, a_y)) / self.mass_eff)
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
        // With the full model's tables the forward sweep may slow the bike
        // (a turn beyond the steady limit), otherwise the point mass holds
        // its speed at the limit.
        let a = env.a_accel_at(&curvature, i, ds, v[i]);
        let a = if env.steady.is_empty() { a.max(0.0) } else { a };
        let v_next = (v[i] * v[i] + 2.0 * a * ds).max(1.0).sqrt();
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
