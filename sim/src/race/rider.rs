//! The racing rider: follows a race line at the speed of the quasi-steady
//! lap plan, as a rider does.
//!
//! - Steering: the gain-scheduled regulator of `sim::schedule` about the
//!   steady (or, beyond the steady limit, coasting) turn of the current
//!   speed and the line's curvature a preview time ahead, averaged over a
//!   stretch around that point (the rider looks ahead and leans in before
//!   the apex), with the error measured in the line's frame at the bike's
//!   projection onto it. Beyond a lean guard the rider stands the bike up
//!   and runs wide rather than lean further.
//!   The torque is countersteering by construction: the regulator's only
//!   input is the steering torque. A slow integral of the line's offset
//!   takes out what the steady-turn regulators leave under drive or braking.
//! - Speed: the plan's acceleration plus a proportional correction of the
//!   speed error, turned into drive torque through throttle and gear, or
//!   into engine braking and front/rear brake pressures. Traction control
//!   and anti-wheelie cut the throttle when the rear slip or the front load
//!   says so, and the drive keeps the front loaded for the curvature of the
//!   next 1.5 s; running wide in a corner the rider rolls off the throttle;
//!   the front brake is eased at once when the rear lifts (its load as
//!   felt through the seat, not the wheel hop) and given back gradually.
//! - Gears: the gear with the most wheel torque at full throttle, at most
//!   one shift per `shift_time`.
//! - Variation: each lap the rider's pace (share of the planned braking
//!   and cornering speeds; the straights are ridden flat out) and
//!   a lateral offset of the line are drawn from a seeded normal
//!   distribution, so laps differ as they do on track.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

use crate::lapsim::Lap;
use crate::schedule::{Schedule, coords};
use model_spec::paramfile::ParamFile;
use runtime::bike::Loads;
use runtime::forces::driveline::Driveline;
use runtime::forces::internal::Inputs;
use runtime::integrate::State;
use runtime::track::{CurvatureTable, Track};

/// The racing rider's tunables, as shipped in `model-spec/racebike-rider.toml`.
pub const RIDER_FILE: &str = include_str!("../../../model-spec/racebike-rider.toml");
/// How diagnostics name [`RIDER_FILE`].
pub const RIDER_LABEL: &str = "model-spec/racebike-rider.toml";

/// [`RIDER_FILE`], parsed once per process.
pub fn shipped_rider() -> Result<&'static ParamFile, &'static model_spec::SpecError> {
    static PARSED: std::sync::OnceLock<Result<ParamFile, Box<model_spec::SpecError>>> =
        std::sync::OnceLock::new();
    ParamFile::parse_once(&PARSED, RIDER_FILE, RIDER_LABEL)
}

/// How the rider rides: every tunable of the racing rider, SI. The values,
/// their units and why they are what they are live in
/// `model-spec/racebike-rider.toml` (the one [`Default`]); a team or a test
/// changes a field, or loads another file with [`RiderStyle::from_file`].
#[derive(Clone, Debug, PartialEq)]
pub struct RiderStyle {
    /// Share of the full model's coasting-turn lateral limit the plan corners at.
    pub grip_share: f64,
    /// Largest planned lateral acceleration, m/s^2.
    pub lateral_cap: f64,
    /// Share of each speed's coasting-turn limit the gain schedule's grid reaches.
    pub schedule_reach: f64,
    /// Grid points of the gain schedule on each side of straight running
    /// (steady turns where they exist, coasting ones beyond).
    pub schedule_points: usize,
    /// Exponent of the plan's braking side of the g-g diagram (2: the
    /// friction ellipse; below 2 the brake comes off sooner with the lean).
    pub trail_brake_exponent: f64,
    /// Deceleration the plan uses, m/s^2.
    pub decel_max: f64,
    /// Share of the planned speed, mean over laps.
    pub pace: f64,
    /// Lap-to-lap standard deviation of the pace.
    pub pace_sd: f64,
    /// Lap-to-lap standard deviation of the line's lateral offset, m.
    pub line_sd: f64,
    /// Largest rate of the planned steady lean, rad/s.
    pub lean_rate_max: f64,
    /// Preview time of the curvature, s.
    pub preview: f64,
    /// Half-width of the stretch around the preview point over which the
    /// curvature is averaged, share of the preview distance.
    pub preview_spread: f64,
    /// Roll (from the line's frame) beyond which the rider stands the bike up, rad.
    pub lean_guard: f64,
    /// Steering torque per radian of roll beyond the guard, N m/rad.
    pub lean_guard_gain: f64,
    /// Share of the front brake's pull at the bars the rider holds against.
    pub bar_hold: f64,
    /// Distance outside the line, in a corner, beyond which the rider rolls
    /// off the throttle, m.
    pub wide_roll_off: f64,
    /// Further distance over which the throttle is rolled off to closed, m.
    pub wide_band: f64,
    /// Time over which the integral of the line's offset is corrected, s.
    pub line_integral_time: f64,
    /// Largest integral of the line's offset, m s.
    pub line_integral_bound: f64,
    /// Speed error gain, 1/s.
    pub speed_gain: f64,
    /// Largest steering torque, N m.
    pub steer_limit: f64,
    /// Time constant of throttle and brake application, s.
    pub lag: f64,
    /// Time constant of the front load as the rider feels it, s.
    pub front_feel: f64,
    /// Time constant of the rear load as the rider feels it, s.
    pub rear_feel: f64,
    /// Shortest time between gear shifts, s.
    pub shift_time: f64,
    /// Engine speed share of the rev limit at which the rider upshifts.
    pub upshift_rev_share: f64,
    /// Largest engine speed share of the rev limit after a downshift.
    pub downshift_rev_share: f64,
    /// Rear slip above which traction control cuts the throttle upright
    /// (and beyond which, braking, a wheel feels locked).
    pub slip_limit: f64,
    /// Traction control's slip target at the lean limit.
    pub corner_slip: f64,
    /// Slip band over which throttle or brake are eased to zero.
    pub slip_band: f64,
    /// Share of the rear's lateral limit at which no drive is left.
    pub lateral_reserve: f64,
    /// Share of the rear's longitudinal friction used for drive.
    pub drive_share: f64,
    /// Front load share of the static load below which anti-wheelie caps the drive.
    pub wheelie_share: f64,
    /// Look-ahead time of the front's load for steering, s.
    pub front_steer_window: f64,
    /// Front load kept (share of the static) per unit lateral use of the front ahead.
    pub front_steer_load: f64,
    /// Share of the braking force on the front.
    pub front_brake_share: f64,
    /// Share of the rear's friction the rider uses for braking.
    pub rear_brake_share: f64,
    /// Lowest share of the rear's braking budget near the lean limit.
    pub rear_brake_min_free: f64,
    /// Rear load (share of the static front load) with the front brake released.
    pub stoppie_floor: f64,
    /// Rear load band above the floor over which the front brake returns.
    pub stoppie_band: f64,
    /// Time constant with which the front brake comes back after the
    /// stoppie guard eased it, s (it is eased at once).
    pub stoppie_return: f64,
}

impl RiderStyle {
    /// The tunables of a rider parameter file (the format of
    /// `model-spec/racebike-rider.toml`); a missing parameter or a wrong
    /// unit names the file, line and column.
    pub fn from_file(f: &ParamFile) -> Result<RiderStyle, Box<model_spec::SpecError>> {
        let one = |n: &str| f.get(n, "1");
        Ok(RiderStyle {
            grip_share: one("rider_grip_share")?,
            lateral_cap: f.get("rider_lateral_cap", "m/s^2")?,
            schedule_reach: one("rider_schedule_reach")?,
            schedule_points: f.get_count("rider_schedule_points")?,
            trail_brake_exponent: one("rider_trail_brake_exponent")?,
            decel_max: f.get("rider_decel_max", "m/s^2")?,
            pace: one("rider_pace")?,
            pace_sd: one("rider_pace_sd")?,
            line_sd: f.get("rider_line_sd", "m")?,
            lean_rate_max: f.get("rider_lean_rate_max", "rad/s")?,
            preview: f.get("rider_preview", "s")?,
            preview_spread: one("rider_preview_spread")?,
            lean_guard: f.get("rider_lean_guard", "rad")?,
            lean_guard_gain: f.get("rider_lean_guard_gain", "N m/rad")?,
            bar_hold: one("rider_bar_hold")?,
            wide_roll_off: f.get("rider_wide_roll_off", "m")?,
            wide_band: f.get("rider_wide_band", "m")?,
            line_integral_time: f.get("rider_line_integral_time", "s")?,
            line_integral_bound: f.get("rider_line_integral_bound", "m s")?,
            speed_gain: f.get("rider_speed_gain", "1/s")?,
            steer_limit: f.get("rider_steer_limit", "N m")?,
            lag: f.get("rider_lag", "s")?,
            front_feel: f.get("rider_front_feel", "s")?,
            rear_feel: f.get("rider_rear_feel", "s")?,
            shift_time: f.get("rider_shift_time", "s")?,
            upshift_rev_share: one("rider_upshift_rev_share")?,
            downshift_rev_share: one("rider_downshift_rev_share")?,
            slip_limit: one("rider_slip_limit")?,
            corner_slip: one("rider_corner_slip")?,
            slip_band: one("rider_slip_band")?,
            lateral_reserve: one("rider_lateral_reserve")?,
            drive_share: one("rider_drive_share")?,
            wheelie_share: one("rider_wheelie_share")?,
            front_steer_window: f.get("rider_front_steer_window", "s")?,
            front_steer_load: one("rider_front_steer_load")?,
            front_brake_share: one("rider_front_brake_share")?,
            rear_brake_share: one("rider_rear_brake_share")?,
            rear_brake_min_free: one("rider_rear_brake_min_free")?,
            stoppie_floor: one("rider_stoppie_floor")?,
            stoppie_band: one("rider_stoppie_band")?,
            stoppie_return: f.get("rider_stoppie_return", "s")?,
        })
    }
}

impl RiderStyle {
    /// The front-load rule under drive ([`crate::lapsim::FrontKeep`]) for a
    /// front tyre whose lateral limit is `mu_front` (F_y,max / F_z).
    pub fn front_keep(&self, mu_front: f64) -> crate::lapsim::FrontKeep {
        crate::lapsim::FrontKeep {
            window: self.front_steer_window,
            load_share: self.front_steer_load,
            wheelie_share: self.wheelie_share,
            mu_front,
            yaw_lever: 0.0,
        }
    }
}

impl Default for RiderStyle {
    /// The shipped rider (`model-spec/racebike-rider.toml`, compiled in and
    /// checked by the tests).
    fn default() -> Self {
        let f = shipped_rider().expect("shipped rider file parses (tested)");
        RiderStyle::from_file(f).expect("shipped rider file is complete (tested)")
    }
}

/// What the rider does at one instant (the drive line's view of it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Torques on the model.
    pub inputs: Inputs,
    /// Engaged gear.
    pub gear: usize,
    /// Throttle 0..1.
    pub throttle: f64,
    /// Brake line pressures (front, rear), Pa.
    pub p_brake: (f64, f64),
    /// Station of the bike on the race line, m.
    pub s_line: f64,
    /// Lateral offset from the (shifted) race line, m (positive left).
    pub n_line: f64,
}

/// The racing rider.
#[derive(Clone, Debug)]
pub struct Rider {
    /// Gain schedule.
    pub schedule: Schedule,
    /// The race line (the curvature the rider reads is tabulated from it
    /// in [`Rider::new`]).
    pub line: Track,
    /// The lap plan along the line.
    pub plan: Lap,
    /// Engine, gears, brakes.
    pub driveline: Driveline,
    /// Riding style.
    pub style: RiderStyle,
    /// What the rider knows of the bike.
    pub bike: BikeFacts,
    rng: StdRng,
    pace: f64,
    offset: f64,
    gear: usize,
    last_shift: f64,
    hint: Option<f64>,
    last_t: f64,
    smooth: (f64, f64, f64),
    front_feel: f64,
    rear_feel: f64,
    /// The stoppie guard's share of the front brake (1: no guard).
    stoppie_guard: f64,
    n_integral: f64,
    /// The line's curvature on a 0.25 m grid: the preview and the
    /// front-steer window read it twelve times per command.
    kappa: CurvatureTable,
}

/// A load as the rider feels it: `was` followed to `now` with a first-order
/// lag of time constant `tau` over `dt`; `now` itself at the start (`was`
/// not yet finite).
fn felt(was: f64, now: f64, dt: f64, tau: f64) -> f64 {
    if was.is_finite() {
        was + (1.0 - (-dt / tau).exp()) * (now - was)
    } else {
        now
    }
}

/// What the rider knows of the bike: mass, static load split and geometry,
/// the rear tyre's friction limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BikeFacts {
    /// Total mass plus the wheels' rotational equivalent, kg.
    pub mass_eff: f64,
    /// Static front load, N.
    pub front_static: f64,
    /// Wheelbase of the static pose (load transfer), m.
    pub wheelbase: f64,
    /// CoG height of the static pose, m.
    pub cog_height: f64,
    /// Longitudinal friction limit of the rear tyre, F_x,max / F_z.
    pub fx_max: f64,
    /// Lateral friction limit of the rear tyre, F_y,max / F_z.
    pub fy_max: f64,
    /// Lateral friction limit of the front tyre, F_y,max / F_z.
    pub fy_max_front: f64,
    /// Gravity, m/s^2.
    pub g: f64,
}

/// Spacing of the rider's curvature table, m (within 2e-7 1/m of the
/// spine's own on average: `runtime/tests/it/track.rs`).
const CURVATURE_GRID_M: f64 = 0.25;

/// Points at which the rider looks along the front-steer window.
const STEER_SAMPLES: usize = 6;

/// Linear interpolation of a periodic station table.
fn at_station(lap: &Lap, values: &[f64], s: f64) -> f64 {
    let n = lap.s.len();
    let ds = lap.s[1] - lap.s[0];
    let x = s / ds;
    let i = (x.floor() as isize).rem_euclid(n as isize) as usize;
    let w = x - x.floor();
    values[i] * (1.0 - w) + values[(i + 1) % n] * w
}

impl Rider {
    /// A rider for `line` with its plan, seeded for the lap-to-lap variation.
    pub fn new(
        schedule: Schedule,
        line: Track,
        plan: Lap,
        driveline: Driveline,
        style: RiderStyle,
        bike: BikeFacts,
        seed: u64,
    ) -> Rider {
        let mut r = Rider {
            kappa: CurvatureTable::new(&line, CURVATURE_GRID_M),
            schedule,
            line,
            plan,
            driveline,
            style,
            bike,
            rng: StdRng::seed_from_u64(seed),
            pace: 0.0,
            offset: 0.0,
            gear: 1,
            last_shift: f64::NEG_INFINITY,
            hint: None,
            last_t: 0.0,
            smooth: (0.0, 0.0, 0.0),
            front_feel: f64::NAN,
            rear_feel: f64::NAN,
            stoppie_guard: 1.0,
            n_integral: 0.0,
        };
        r.new_lap();
        r
    }

    /// Draws the pace and line offset of the next lap.
    pub fn new_lap(&mut self) {
        let pace = Normal::new(self.style.pace, self.style.pace_sd).expect("finite sd");
        let line = Normal::new(0.0, self.style.line_sd).expect("finite sd");
        self.pace = pace.sample(&mut self.rng).min(1.0);
        self.offset = line.sample(&mut self.rng);
    }

    /// Speed the rider aims for at station `s` and the acceleration along
    /// that aim, (m/s, m/s^2). The pace scales the braking curve (braking
    /// points and corner speeds) but not the straights: out of a corner the
    /// rider goes flat out to the plan's speed, as riders do, and brakes
    /// where the paced braking curve falls below it. The minimum of the two
    /// curves is continuous, so the aim has no step at the braking point.
    pub fn target(&self, s: f64) -> (f64, f64) {
        let plan = &self.plan;
        let v_flat = at_station(plan, &plan.v, s);
        let v_paced = self.pace * at_station(plan, &plan.v_brake, s);
        if v_flat <= v_paced {
            (v_flat, at_station(plan, &plan.a_x, s))
        } else {
            let a = at_station(plan, &plan.a_brake, s);
            (v_paced, self.pace * self.pace * a)
        }
    }

    /// Speed the rider aims for at station `s`, m/s.
    pub fn target_speed(&self, s: f64) -> f64 {
        self.target(s).0
    }

    /// The line's curvature the rider steers for from station `s_line` at
    /// speed `v`, 1/m: its mean over five points spread evenly over
    /// `preview_spread` of the preview distance either side of the preview
    /// point. A race line's curvature ripples (Shanghai's long Turn 7-8
    /// bend, 500 m radius, by +-20 % over ~65 m); followed point by point at
    /// 210 km/h it drove the lean loop into a growing oscillation.
    pub fn preview_curvature(&self, s_line: f64, v: f64) -> f64 {
        let (d, h) = (v * self.style.preview, self.style.preview_spread);
        [-1.0, -0.5, 0.0, 0.5, 1.0]
            .iter()
            .map(|k| self.kappa.at(s_line + d * (1.0 + k * h)))
            .sum::<f64>()
            / 5.0
    }

    /// Engages `gear` (for the start).
    pub fn set_gear(&mut self, gear: usize) {
        self.gear = gear.clamp(1, 6);
    }

    /// The rider's command at time `t` for state `s`; `last` are the loads
    /// of the previous instant (slip and wheel loads the rider feels) and
    /// `bar_pull` the moment of their front longitudinal force about the
    /// steering axis (`Bike::front_fx_steer_moment`, N m).
    pub fn command(&mut self, t: f64, s: &State, last: &Loads, bar_pull: f64) -> Command {
        let dt = (t - self.last_t).clamp(0.0, 1.0);
        self.last_t = t;
        // The front load as the rider feels it, through the bars and the
        // pitch, not the tyre's wheel-hop ripple (first order over the style's
        // front_feel).
        self.front_feel = felt(self.front_feel, last.tyre_v.fz, dt, self.style.front_feel);
        // The rear load likewise, through the seat: the stoppie guard eases
        // the front brake on the rear going light, not on its wheel hop (on
        // the raw load the guard chattered with the hop under hard braking,
        // 3-10 bar from one sample to the next, and the bike arrived fast).
        self.rear_feel = felt(self.rear_feel, last.tyre_h.fz, dt, self.style.rear_feel);
        // From the last station moved on by the distance ridden since
        // (within millimetres of the new one: two Newton steps, not three).
        let ridden = s.z[0].hypot(s.z[1]) * dt;
        let (s_line, n) = self
            .line
            .project(s.y[0], s.y[1], self.hint.map(|h| h + ridden));
        self.hint = Some(s_line);
        let (position, heading, normal) = self.line.pose(s_line);
        let origin = position + normal * self.offset;
        let origin = Vector3::new(origin.x, origin.y, 0.0);
        let v = s.z[0].hypot(s.z[1]);
        // Steering about the steady turn a preview ahead.
        let kappa = self.preview_curvature(s_line, v);
        let point = self.schedule.at(v, v * v * kappa);
        let x = coords(s, &origin, heading);
        // The regulators hold no integral: on a long corner under drive or
        // braking (no steady turn of the schedule) the line's offset settles
        // beside it (1.5 m at Budapest's Turn 4 exit, off the track), so the
        // rider also corrects its integral, over `line_integral_time`,
        // through the offset's own gain. Bounded: a rider does not wind up
        // a correction while running wide.
        let dn = x[0] - point.x0[0];
        let bound = self.style.line_integral_bound;
        self.n_integral = (self.n_integral + dt * dn).clamp(-bound, bound);
        // Beyond the guard's roll the rider stands the bike up (and runs
        // wide) rather than lean further on tyres near their limit: a
        // positive steering torque leans the bike right (countersteering).
        let guard = self.style.lean_guard;
        let beyond = (x[2] - guard).max(0.0) - (-x[2] - guard).max(0.0);
        // On the brakes in a corner the front's braking force, at a contact
        // beside the steering axis, pulls at the bars (60 N m at 36 deg with
        // 1,453 N); the schedule's trims coast, so the rider holds against
        // the pull on top of them, as the braking turn's torque does
        // (`sim::trim::braking_from`).
        let steer = (point.steer_torque(&x)
            - self.style.bar_hold * bar_pull
            - self.style.lean_guard_gain * beyond
            - point.gain[0] * self.n_integral / self.style.line_integral_time)
            .clamp(-self.style.steer_limit, self.style.steer_limit);
        // Speed: planned acceleration plus the error correction.
        let (v_ref, a_plan) = self.target(s_line);
        let a_des = a_plan + self.style.speed_gain * (v_ref - v);
        // Resistances the rider overcomes: drag and rolling resistance now.
        let resist = -last.aero.force_i.dot(&Vector3::new(s.z[0], s.z[1], 0.0)) / v.max(1.0)
            + (last.tyre_h.my / last.contact_h.r_e + last.tyre_v.my / last.contact_v.r_e).abs();
        let force = self.bike.mass_eff * a_des + resist;
        let r = last.contact_h.r_e;
        let omega = last.contact_h.omega.max(1.0);
        // Gears: up at the shift light (engine speed from the wheel, which
        // includes the drive slip: the limiter cuts there), down by road
        // speed (a locking rear does not shift) when the lower gear has more
        // torque and stays below the limiter; one shift per shift_time.
        let d = &self.driveline;
        let road = v / r;
        if t - self.last_shift > self.style.shift_time {
            if self.gear < 6
                && d.engine_speed(omega.max(road), self.gear)
                    > self.style.upshift_rev_share * d.rev_limit
            {
                self.gear += 1;
                self.last_shift = t;
            } else if self.gear > 1
                && d.engine_speed(road, self.gear - 1)
                    < self.style.downshift_rev_share * d.rev_limit
                && d.wheel_torque(road, self.gear - 1, 1.0) > d.wheel_torque(road, self.gear, 1.0)
            {
                self.gear -= 1;
                self.last_shift = t;
            }
        }
        let gear = self.gear;
        let closed = d.wheel_torque(omega, gear, 0.0);
        let wot = d.wheel_torque(omega, gear, 1.0);
        let want = force * r;
        // Drive within the rear's friction ellipse around the lateral force it
        // carries now (the rider's feel for the rear; traction control below
        // catches what gets past).
        let fz_r = last.tyre_h.fz;
        let used_y = (last.tyre_h.fy.abs() / (self.bike.fy_max * fz_r).max(1.0)).min(1.0);
        // (The tyre's lateral force saturates smoothly, so the rider keeps a
        // share of it in reserve.)
        let reserve = (used_y / self.style.lateral_reserve).min(1.0);
        let drive_max =
            self.style.drive_share * self.bike.fx_max * fz_r * (1.0 - reserve * reserve).sqrt() * r;
        let want = want.min(drive_max.max(closed));
        let mut throttle = if wot > closed {
            ((want - closed) / (wot - closed)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // Grip the rear has for longitudinal force while it also corners:
        // the rider keeps a share of the friction ellipse free for the
        // lateral force the turn needs (more the closer to the lean limit).
        let a_lim = self.schedule.lateral_limit(v);
        let corner = (v * v * kappa.abs() / a_lim).min(1.0);
        let free = (1.0 - corner * corner).max(0.0).sqrt();
        let slip_target =
            self.style.corner_slip + (self.style.slip_limit - self.style.corner_slip) * free;
        // Running wide in a corner the rider rolls off the throttle rather
        // than drive on: the load goes onto the front and the line tightens
        // (Oschersleben's tightening left-hander at 1,360-1,550 m: 2.2 m
        // wide at 55 deg with the throttle opening to 0.45 against a speed
        // 4 km/h under the plan, and off the outside). Outside is right of
        // the line in a left-hand corner (the offset is positive left). The
        // corner share weighs it, so that a straight's offset does not.
        let outside = -kappa.signum() * dn - self.style.wide_roll_off;
        if outside > 0.0 {
            throttle *= (1.0 - corner * outside / self.style.wide_band).clamp(0.0, 1.0);
        }
        // Traction control and anti-wheelie.
        let slip = last.tyre_h.slip_x;
        if slip > slip_target {
            throttle *= (1.0 - (slip - slip_target) / self.style.slip_band).max(0.0);
        }
        // Anti-wheelie: the drive force may grow only by what the front load
        // above its floor can give up through the load transfer
        // (dF_z,front = -dF_x h / l); a cap, not a cut, so that the pitch
        // does not oscillate against the throttle lag.
        // The front keeps load for what the line asks of it ahead: the
        // steering torque of a flick and the next corner's side force come
        // from the front tyre, so the drive may not unload it below
        // `front_steer_load` of its static load times the lateral use (at
        // the current speed) of the tightest curvature within
        // `front_steer_window` (Nuerburgring's S-bend after Turn 7 ran
        // wide on an unloaded front). Never below anti-wheelie's floor.
        let window = v * self.style.front_steer_window;
        let a_ahead = (0..=STEER_SAMPLES)
            .map(|k| {
                let ahead = s_line + window * k as f64 / STEER_SAMPLES as f64;
                v * v * self.kappa.at(ahead).abs()
            })
            .fold(0.0, f64::max);
        let floor = self.style.front_keep(self.bike.fy_max_front).floor(
            self.bike.front_static,
            a_ahead,
            self.bike.g,
        );
        let f_now = last.tyre_h.fx.max(0.0);
        let f_cap = f_now + (self.front_feel - floor) * self.bike.wheelbase / self.bike.cog_height;
        let cap = d.wheel_torque(omega, gear, 0.0).max(f_cap * r);
        if d.wheel_torque(omega, gear, throttle) > cap && wot > closed {
            throttle = throttle.min(((cap - closed) / (wot - closed)).clamp(0.0, 1.0));
        }
        // Braking: engine braking and the rear brake together stay within
        // the rear's budget (the rider blips the throttle against the
        // slipper clutch when it is exceeded); the front takes the rest.
        let rear_budget = self.style.rear_brake_share
            * free.max(self.style.rear_brake_min_free)
            * self.bike.fx_max
            * last.tyre_h.fz
            * r;
        let brake = (closed - want).max(0.0);
        if want < closed && -closed > rear_budget {
            throttle = ((-rear_budget - closed) / (wot - closed)).clamp(0.0, 1.0);
        }
        let drive = d.wheel_torque(omega, gear, throttle);
        let mut t_rear = (brake * (1.0 - self.style.front_brake_share))
            .min((rear_budget + drive.min(0.0)).max(0.0));
        let mut t_front = brake - t_rear;
        // Ease the front brake as the rear wheel unloads (stoppie): none at
        // the floor's share of the static front load, full a band above it.
        // At once on the way down, gradually on the way back: a brake
        // reapplied as soon as the rear lands lifts it again, and the pitch
        // settles into a cycle (drawn bikes at Sepang's last hairpin: the
        // rear off the ground every 0.24 s, 2.5-10 bar, to the turn-in).
        let rear = self.rear_feel / self.bike.front_static;
        let guard = ((rear - self.style.stoppie_floor) / self.style.stoppie_band).clamp(0.0, 1.0);
        self.stoppie_guard = if guard < self.stoppie_guard {
            guard
        } else {
            felt(self.stoppie_guard, guard, dt, self.style.stoppie_return)
        };
        t_front *= self.stoppie_guard;
        // The rider feels a wheel starting to lock and eases that brake.
        let limit = self.style.slip_limit;
        let band = self.style.slip_band;
        let ease = |slip: f64| (1.0 + (slip + limit) / band).clamp(0.0, 1.0);
        t_front *= ease(last.tyre_v.slip_x.min(0.0));
        t_rear *= ease(last.tyre_h.slip_x.min(0.0));
        // Hands and feet are not switches: throttle and brake torques follow
        // the wish with a first-order lag.
        let lag = 1.0 - (-dt / self.style.lag).exp();
        self.smooth.0 += lag * (throttle - self.smooth.0);
        self.smooth.1 += lag * (t_front - self.smooth.1);
        self.smooth.2 += lag * (t_rear - self.smooth.2);
        let (throttle, t_front, t_rear) = self.smooth;
        let drive = d.wheel_torque(omega, gear, throttle);
        Command {
            inputs: Inputs {
                drive_torque: drive,
                brake_front: t_front,
                brake_rear: t_rear,
                steer_torque: steer,
            },
            gear,
            throttle,
            p_brake: (t_front / d.brake_gain_front, t_rear / d.brake_gain_rear),
            s_line,
            n_line: n - self.offset,
        }
    }
}
