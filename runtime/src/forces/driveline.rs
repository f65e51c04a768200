//! Drive line and brakes: the engine's crank-torque curves at wide-open and
//! closed throttle (engine braking), a rev limiter, six overall gear ratios
//! with a drive-line efficiency, and brake torques from line pressure.

use model_spec::paramfile::ParamFile;

/// Piecewise-linear interpolation in a table of increasing x, clamped at the ends.
pub fn interpolate(t: &[(f64, f64)], x: f64) -> f64 {
    if x <= t[0].0 {
        return t[0].1;
    }
    for w in t.windows(2) {
        if x <= w[1].0 {
            let f = (x - w[0].0) / (w[1].0 - w[0].0);
            return w[0].1 + f * (w[1].1 - w[0].1);
        }
    }
    t[t.len() - 1].1
}

/// Engine, gearbox and brakes.
#[derive(Clone, Debug, PartialEq)]
pub struct Driveline {
    /// Crank torque at wide-open throttle over engine speed (rad/s, N m).
    pub torque_wot: Vec<(f64, f64)>,
    /// Crank torque at closed throttle (engine braking, negative).
    pub torque_closed: Vec<(f64, f64)>,
    /// Largest back-torque the slipper clutch passes from the wheel to the crank, N m.
    pub slipper_torque: f64,
    /// Engine speed above which fuel is cut, rad/s.
    pub rev_limit: f64,
    /// Overall engine-to-wheel ratios, first to sixth gear.
    pub ratios: [f64; 6],
    /// Efficiency of gearbox and chain.
    pub efficiency: f64,
    /// Front brake torque per line pressure, N m/Pa.
    pub brake_gain_front: f64,
    /// Rear brake torque per line pressure, N m/Pa.
    pub brake_gain_rear: f64,
}

impl Driveline {
    /// Reads the drive line from a parameter file.
    pub fn from_file(f: &ParamFile) -> Result<Driveline, Box<model_spec::SpecError>> {
        let mut ratios = [0.0; 6];
        for (i, r) in ratios.iter_mut().enumerate() {
            *r = f.get(&format!("gear_ratio_{}", i + 1), "1")?;
        }
        Ok(Driveline {
            torque_wot: f.table("engine_torque_wot", "rad/s", "N m")?,
            torque_closed: f.table("engine_torque_closed", "rad/s", "N m")?,
            slipper_torque: f.get("slipper_clutch_torque", "N m")?,
            rev_limit: f.get("engine_rev_limit", "rad/s")?,
            ratios,
            efficiency: f.get("driveline_efficiency", "1")?,
            brake_gain_front: f.get("brake_gain_front", "N m/Pa")?,
            brake_gain_rear: f.get("brake_gain_rear", "N m/Pa")?,
        })
    }

    /// Engine speed for a wheel spin rate in `gear` (1-6), rad/s.
    pub fn engine_speed(&self, wheel_omega: f64, gear: usize) -> f64 {
        wheel_omega * self.ratios[gear - 1]
    }

    /// Crank torque at engine speed `n` (rad/s) and throttle 0..1: a blend
    /// of the closed and wide-open curves; fuel cut above the rev limit.
    pub fn crank_torque(&self, n: f64, throttle: f64) -> f64 {
        let closed = interpolate(&self.torque_closed, n);
        if n > self.rev_limit {
            return closed;
        }
        let th = throttle.clamp(0.0, 1.0);
        closed + th * (interpolate(&self.torque_wot, n) - closed)
    }

    /// Torque on the rear wheel (clutch engaged; engine braking limited by
    /// the slipper clutch), N m.
    pub fn wheel_torque(&self, wheel_omega: f64, gear: usize, throttle: f64) -> f64 {
        let r = self.ratios[gear - 1];
        self.crank_torque(wheel_omega * r, throttle)
            .max(-self.slipper_torque)
            * r
            * self.efficiency
    }

    /// Brake torques (front, rear) from line pressures, Pa.
    pub fn brake_torques(&self, p_front: f64, p_rear: f64) -> (f64, f64) {
        (
            self.brake_gain_front * p_front.max(0.0),
            self.brake_gain_rear * p_rear.max(0.0),
        )
    }

    /// The gear with the largest wheel torque at full throttle for a wheel
    /// spin rate, among those below the rev limit (first gear otherwise).
    pub fn best_gear(&self, wheel_omega: f64) -> usize {
        (1..=6)
            .filter(|&g| self.engine_speed(wheel_omega, g) <= self.rev_limit)
            .max_by(|&a, &b| {
                self.wheel_torque(wheel_omega, a, 1.0)
                    .total_cmp(&self.wheel_torque(wheel_omega, b, 1.0))
            })
            .unwrap_or(6)
    }
}
