//! The race: the racing rider rides the full model round a circuit for a
//! number of laps with RK4 at a fixed step (the wheel spins by ETDRK4
//! where their slip mode is too fast for it), and the loop watches for what ends a race early
//! (capsize, wheelie or stoppie beyond a limit, leaving the
//! track, a non-finite state), reporting time, track position and cause.
//!
//! Every `1 / log_rate` seconds the loop hands a [`Snapshot`] (state, its
//! acceleration, the loads, the rider's command, lap bookkeeping) to the
//! caller, who writes telemetry and truth from it; nothing is kept in memory
//! per sample. The work of all non-gravitational forces is integrated with
//! the same RK4 stages as the state, so `T + V - W` is a first integral of
//! the augmented system and its drift measures the integration error (in
//! the exponential steps, also the gap between the power's RK4 quadrature
//! and the spins' exponential update, [`Settings`]).

pub mod output;
pub mod rider;
pub mod setup;

use generated::racebike::{self, N_Z};
use nalgebra::Vector3;

use crate::schedule::{N_E, state_at};
pub use rider::{Command, Rider, RiderStyle};
use runtime::bike::{Bike, FlatRoad, Loads, Road, lean_angle};
use runtime::forces::tyre;
use runtime::integrate::{
    Gravity, State, StepError, Stiff, etd_rk4_step_gravity, kinetic_energy, potential_energy,
};
use runtime::track::Track;

/// Integration and logging settings.
///
/// The default step of 10 ms (the loggers' 100 Hz tick; the rider
/// commands at every step, on regulators designed for that period) sits
/// inside RK4's stability limit (|lambda h| < 2.78 on the real axis, 2.83
/// on the imaginary) for every fast mode of the bike at racing speed but
/// one: tyre radial spring on the unsprung masses ~90 rad/s (|lambda h| =
/// 0.9), fork and shock end stops ~160 rad/s (1.6), fork damping on the
/// front unsprung mass ~100 1/s (1.0). The one is the wheel spin damped by
/// the slip force, whose rate is `dF_x/ds F_z r_e^2 / (I v)` (424 1/s at
/// 10 m/s, 100 at 40 m/s upright, twice that on a front tyre under full
/// braking; `tyre::spin_rate`): where it would pass `spin_limit / step`
/// (at 10 ms: the braking zones and slow corners; at 5 ms below ~12 m/s,
/// and below ~20 m/s on a front under full braking) the two wheel spins
/// are integrated exponentially (ETDRK4 with their local slip-damping
/// rates, `integrate::etd_rk4_step_gravity`), which is stable for any
/// such rate, and only beyond `spin_exponential_limit` is the step split
/// into substeps (the command held, nothing logged in between). Before
/// the exponential step the race split every such step into classical
/// substeps within `spin_limit` (35 % more stages at Sepang; 1.28x the
/// run time). Accuracy against 1 ms with the same control period
/// (`sim/tests/it/race.rs`): a lap of Shanghai to 0.01 s, the energy
/// balance closed to 2.2e-5 of the gross work (the power's quadrature,
/// not the motion; the split step's 8.7e-7), 5 ms with the rider at 200
/// Hz: 0.01 s, 1.4e-7.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// RK4 step, s (split into substeps where the wheel-spin mode asks).
    pub step: f64,
    /// Steps per rider command (the rider's control period is `step * control_every`).
    pub control_every: usize,
    /// Snapshots per second.
    pub log_rate: f64,
    /// Largest estimated |lambda h| of the wheel-spin mode per classical
    /// RK4 step; beyond it the wheel spins are integrated exponentially.
    pub spin_limit: f64,
    /// Largest estimated |lambda h| of the wheel-spin mode per step when it
    /// is integrated exponentially (ETDRK4); beyond it the step is split
    /// into substeps. `None`: no exponential integration, the step split
    /// at `spin_limit` (the integrator before 2026-12-24).
    pub spin_exponential_limit: Option<f64>,
    /// Lean beyond which the bike has capsized, rad.
    pub capsize_lean: f64,
    /// Pitch (either way) beyond which a wheelie or stoppie ends the race, rad.
    pub pitch_limit: f64,
    /// Margin beyond the track edge (C1 horizontal position) that counts as off track, m.
    pub off_track_margin: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            step: 10e-3,
            control_every: 1,
            log_rate: 100.0,
            spin_limit: 2.0,
            spin_exponential_limit: Some(SPIN_EXPONENTIAL_LIMIT),
            capsize_lean: 70f64.to_radians(),
            pitch_limit: 30f64.to_radians(),
            off_track_margin: 1.0,
        }
    }
}

/// Why a race ended early.
#[derive(Clone, Debug, PartialEq)]
pub enum Cause {
    /// Lean angle beyond the capsize limit, rad.
    Capsize(f64),
    /// Pitch up beyond the limit, rad.
    Wheelie(f64),
    /// Pitch down beyond the limit, rad.
    Stoppie(f64),
    /// C1 beyond the track edge by this much, m (positive: left edge).
    OffTrack(f64),
    /// The state is NaN or infinite, or M lost definiteness.
    Integration(StepError),
}

/// Where and why a race ended early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("race stopped at t = {time:.3} s, lap {lap}, {s:.1} m along the track: {cause}")]
pub struct Stop {
    /// Race time, s.
    pub time: f64,
    /// Lap (1-based).
    pub lap: u32,
    /// Station on the track centre line, m.
    pub s: f64,
    /// Cause.
    pub cause: Cause,
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cause::Capsize(l) => write!(f, "capsize (lean {:.1} deg)", l.to_degrees()),
            Cause::Wheelie(p) => write!(
                f,
                "wheelie beyond the limit (pitch {:.1} deg)",
                p.to_degrees()
            ),
            Cause::Stoppie(p) => write!(
                f,
                "stoppie beyond the limit (pitch {:.1} deg)",
                p.to_degrees()
            ),
            Cause::OffTrack(d) => write!(
                f,
                "left the track ({:.2} m beyond the {} edge)",
                d.abs(),
                if *d > 0.0 { "left" } else { "right" }
            ),
            Cause::Integration(e) => write!(f, "{e}"),
        }
    }
}

/// What the loop hands out at each logging instant.
#[derive(Clone, Debug)]
pub struct Snapshot<'a> {
    /// Race time, s.
    pub time: f64,
    /// Lap (1-based) and time since it started, s.
    pub lap: u32,
    /// Time since the lap started, s.
    pub lap_time: f64,
    /// State.
    pub state: &'a State,
    /// Its generalized acceleration.
    pub zdot: [f64; N_Z],
    /// Loads at the state with the rider's inputs, without gravity (`Bike::applied_loads`).
    pub loads: &'a Loads,
    /// The rider's command in force.
    pub command: &'a Command,
    /// Track centre-line station and lateral offset of C1, m.
    pub track_s: f64,
    /// Lateral offset from the centre line, m (positive left).
    pub track_n: f64,
    /// Distance ridden (C1 path length), m.
    pub distance: f64,
    /// Work of all forces except gravity since the start, J.
    pub work: f64,
}

/// A finished race.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    /// Lap times, s (the first from the rolling start at the line's station 0).
    pub lap_times: Vec<f64>,
    /// Race time, s.
    pub time: f64,
    /// Distance ridden by C1, m.
    pub distance: f64,
    /// Kinetic and potential energy at the start and the end, J.
    pub energy: (f64, f64),
    /// Work of all non-gravitational forces, J.
    pub work: f64,
    /// Integral of |power| of those forces (the scale of the energy balance), J.
    pub gross_work: f64,
}

/// The state at path coordinates `x` placed at `origin` with heading `heading`.
pub fn place(x: &[f64; N_E], origin: &Vector3<f64>, heading: f64) -> State {
    let mut s = crate::rider::turned(&state_at(x), heading, &Vector3::zeros());
    for k in 0..3 {
        s.y[k] += origin[k];
    }
    s
}

/// The rolling start: the rider's trim at the target speed of station 0,
/// on the race line, with the wheels rolling.
pub fn rolling_start(rider: &Rider) -> State {
    let v = rider.target_speed(0.0);
    let kappa = rider.line.curvature(0.0);
    let p = rider.schedule.at(v, v * v * kappa);
    let mut x = p.x0;
    // The trim was made at the grid speed: scale to the target speed.
    let f = v / x[8].hypot(x[9]);
    for k in [8, 9, 10, 17, 18] {
        x[k] *= f;
    }
    place(
        &x,
        &Vector3::new(rider.line.position(0.0).x, rider.line.position(0.0).y, 0.0),
        rider.line.heading(0.0),
    )
}

/// The default `Settings::spin_exponential_limit`.
pub const SPIN_EXPONENTIAL_LIMIT: f64 = 30.0;

/// How a step `h` from a state whose loads are `l` integrates the wheel
/// spins: the number of substeps and whether they are exponential. With
/// the faster wheel's slip-damped spin mode ([`tyre::spin_rate`], 10 %
/// added for its coupling through the chassis) within `spin_limit` of
/// |lambda h|, one classical RK4 step; beyond it, both wheel spins by
/// ETDRK4, in as many substeps as keep |lambda h| within the exponential
/// limit (or, without one, classical substeps within `spin_limit`).
fn spin_plan(bike: &Bike, l: &Loads, h: f64, settings: &Settings) -> (usize, Option<[Stiff; 2]>) {
    let lambda_h = 1.1 * wheel_spin_rate(bike, l) * h;
    let split = |limit: f64| ((lambda_h / limit).ceil() as usize).clamp(1, 64);
    match settings.spin_exponential_limit {
        _ if lambda_h <= settings.spin_limit => (1, None),
        None => (split(settings.spin_limit), None),
        Some(limit) => (split(limit), Some(spin_stiff(bike, l))),
    }
}

/// The two wheel spins as the exponential step takes them: their local
/// decay rates ([`tyre::spin_rate_local`], at the slips they run at), so
/// that its linear part is the mode's.
pub fn spin_stiff(bike: &Bike, l: &Loads) -> [Stiff; 2] {
    let p = bike.model.params();
    [
        Stiff {
            index: OMEGA_V,
            rate: tyre::spin_rate_local(&bike.tyre_v, &l.contact_v, &l.tyre_v, p.Theta_Vyy),
        },
        Stiff {
            index: OMEGA_H,
            rate: tyre::spin_rate_local(&bike.tyre_h, &l.contact_h, &l.tyre_h, p.Theta_Hyy),
        },
    ]
}

/// Entries of z of the front (V) and rear (H) wheel spins.
const OMEGA_V: usize = 9;
const OMEGA_H: usize = 10;
const _: () = assert!(
    matches!(racebike::Z_NAMES[OMEGA_V].as_bytes(), b"omega_V")
        && matches!(racebike::Z_NAMES[OMEGA_H].as_bytes(), b"omega_H")
);

/// The two wheels' slip-damped spin rates ([`tyre::spin_rate`]), front
/// and rear, 1/s.
pub fn wheel_spin_rates(bike: &Bike, l: &Loads) -> [f64; 2] {
    let p = bike.model.params();
    [
        tyre::spin_rate(&bike.tyre_v, &l.contact_v, &l.tyre_v, p.Theta_Vyy),
        tyre::spin_rate(&bike.tyre_h, &l.contact_h, &l.tyre_h, p.Theta_Hyy),
    ]
}

/// The faster wheel's slip-damped spin rate ([`tyre::spin_rate`]) under
/// the loads `l`, 1/s.
pub fn wheel_spin_rate(bike: &Bike, l: &Loads) -> f64 {
    let [v, h] = wheel_spin_rates(bike, l);
    h.max(v)
}

/// Rides `laps` laps from the rolling start. `snap` receives every logged
/// instant, `progress` the race time after each logged instant.
pub fn run(
    bike: &Bike,
    track: &Track,
    rider: &mut Rider,
    laps: u32,
    settings: &Settings,
    snap: &mut dyn FnMut(&Snapshot),
    progress: &mut dyn FnMut(f64),
) -> Result<Finished, Stop> {
    // The level plane when the circuit is level (no projection per
    // contact), else the track's surface with its elevation and banking.
    let (flat, surface) = (FlatRoad, runtime::track::TrackRoad::new(track));
    let road: &dyn Road = if track.is_level() { &flat } else { &surface };
    let m = &bike.model;
    let h = settings.step;
    let mut s = rolling_start(rider);
    rider.set_gear(rider.driveline.best_gear(s.z[10]));
    let e0 = kinetic_energy(m, &s) + potential_energy(m, &s);
    // The loads the rider feels: those of the last step's first stage (one
    // step of latency, no extra evaluation).
    let mut felt = bike.loads(&s, &Default::default(), road);
    // The front brake's pull at the bars in the loads felt (at the state
    // they were made at).
    let mut bar_pull = bike.front_fx_steer_moment(&s, &felt);
    let mut cmd = rider.command(0.0, &s, &felt, bar_pull);
    let log_every = (1.0 / (settings.log_rate * h)).round().max(1.0) as usize;
    let (mut t, mut lap, mut lap_start) = (0.0, 1u32, 0.0);
    let mut lap_times = Vec::new();
    let (mut work, mut gross, mut distance) = (0.0, 0.0, 0.0);
    let line_length = rider.line.length();
    let mut prev_s_line = cmd.s_line;
    let mut track_hint = None;
    let (mut ts, mut tn) = (0.0, 0.0);
    let (mut w_right, mut w_left) = (f64::INFINITY, f64::INFINITY);
    let mut step = 0usize;
    loop {
        let control = step % settings.control_every == 0;
        let log = step % log_every == 0;
        if control {
            cmd = rider.command(t, &s, &felt, bar_pull);
            // A new lap when the line station wraps round.
            if cmd.s_line < prev_s_line - 0.5 * line_length {
                // To the microsecond: the difference of two step-count times
                // carries binary noise (129.0250000000001 s), which a lap
                // time in summary.json should not.
                lap_times.push(((t - lap_start) * 1e6).round() / 1e6);
                lap_start = t;
                if lap == laps {
                    break;
                }
                lap += 1;
                rider.new_lap();
            }
            prev_s_line = cmd.s_line;
        }
        // Track position for the off-track check and the log, at the log rate.
        if log {
            (ts, tn) = track.project(s.y[0], s.y[1], track_hint);
            // The next projection's start: this station moved on by the
            // distance to be ridden until it (see `Rider::command`).
            track_hint = Some(ts + s.z[0].hypot(s.z[1]) * h * log_every as f64);
            (w_right, w_left) = track.half_widths(ts);
        }
        let stop = |cause| Stop {
            time: t,
            lap,
            s: ts,
            cause,
        };
        // Checks on the state about to be integrated.
        let mut a = [[0.0; 3]; 3];
        racebike::f_AIC(m, &s.y, &mut a);
        let a_ic = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
        let lean = lean_angle(&a_ic, &Vector3::z());
        if lean.abs() > settings.capsize_lean {
            return Err(stop(Cause::Capsize(lean)));
        }
        // Nose-up angle of the chassis x axis.
        let nose_up = a_ic[(2, 0)].clamp(-1.0, 1.0).asin();
        if nose_up > settings.pitch_limit {
            return Err(stop(Cause::Wheelie(nose_up)));
        }
        if nose_up < -settings.pitch_limit {
            return Err(stop(Cause::Stoppie(-nose_up)));
        }
        if tn > w_left + settings.off_track_margin {
            return Err(stop(Cause::OffTrack(tn - w_left)));
        }
        if tn < -(w_right + settings.off_track_margin) {
            return Err(stop(Cause::OffTrack(tn + w_right)));
        }
        // One step of RK4 in `n` substeps; the stage powers integrate the
        // work with the same weights, and the first stage is the instant's
        // loads and acceleration.
        let (n, stiff) = spin_plan(bike, &felt, h, settings);
        let hs = h / n as f64;
        let inputs = cmd.inputs;
        // The instant's work and distance, logged with its state below.
        let (work_t, distance_t) = (work, distance);
        let mut first = None;
        let mut k1_z = [0.0; N_Z];
        let mut next = s;
        for k in 0..n {
            let mut stage = 0usize;
            let mut powers = [0.0; 4];
            let t_k = t + k as f64 * hs;
            // The stage forces exclude gravity (the fused dynamics adds it),
            // so their power is that of the non-gravitational forces directly.
            let mut force = |_: f64, st: &State| {
                let l = bike.applied_loads(st, &inputs, road);
                powers[stage] = (0..N_Z).map(|i| st.z[i] * l.q[i]).sum();
                stage += 1;
                let q = l.q;
                if first.is_none() {
                    first = Some(l);
                }
                q
            };
            let (after, k1) = match &stiff {
                None => etd_rk4_step_gravity(m, &next, hs, t_k, Gravity::Added, &[], &mut force),
                Some(w) => etd_rk4_step_gravity(m, &next, hs, t_k, Gravity::Added, w, &mut force),
            }
            .map_err(|e| stop(Cause::Integration(e)))?;
            if k == 0 {
                k1_z = k1.z;
            }
            let p = (powers[0] + 2.0 * powers[1] + 2.0 * powers[2] + powers[3]) / 6.0;
            work += hs * p;
            gross += hs * p.abs();
            distance += hs * 0.5 * (next.z[0].hypot(next.z[1]) + after.z[0].hypot(after.z[1]));
            next = after;
        }
        felt = first.expect("RK4 evaluates its first stage");
        if (step + 1) % settings.control_every == 0 {
            // Only the next command reads it.
            bar_pull = bike.front_fx_steer_moment(&s, &felt);
        }
        if log {
            // On the logger's clock ticks (k / log_rate, as a logger's file
            // and a `.ld`'s implicit time base have them); the lap timer
            // counts the same ticks.
            let tick = |x: f64| (x * settings.log_rate).round() / settings.log_rate;
            snap(&Snapshot {
                time: (step / log_every) as f64 / settings.log_rate,
                lap,
                lap_time: tick(t - lap_start),
                state: &s,
                zdot: k1_z,
                loads: &felt,
                command: &cmd,
                track_s: ts,
                track_n: tn,
                distance: distance_t,
                work: work_t,
            });
            progress(t);
        }
        s = next;
        step += 1;
        // Time from the step count, not summed step by step: a logger's
        // clock ticks exactly, and a sum drifts (3e-10 s after 437 s at
        // 1 kHz), which a `.ld`'s implicit time base (sample / rate) would
        // not reproduce.
        t = step as f64 * h;
    }
    Ok(Finished {
        lap_times,
        time: (t * 1e6).round() / 1e6,
        distance,
        energy: (e0, kinetic_energy(m, &s) + potential_energy(m, &s)),
        work,
        gross_work: gross,
    })
}
