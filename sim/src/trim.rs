//! Steady cornering trim: the state and controls in which the racebike runs
//! a circle at constant speed on a level road, found by Newton's method on
//! the full equations of motion. In a steady turn the chassis rates (body
//! axes), joint coordinates and wheel spins are constant and the velocity of
//! C1 turns with the yaw rate, so `zdot` must equal
//! `(Omega e_z x v_C1, 0, ..., 0)`: eleven equations for lean, pitch, C1
//! height, swingarm angle, steer angle, fork compression, sideslip velocity,
//! the two wheel spins, the steering torque and the drive torque.
//!
//! A *coasting* turn ([`coasting_turns_from`]) is the quasi-steady turn
//! with the drive off: the bike slows by drag and rolling resistance alone,
//! so the eleventh unknown is the longitudinal acceleration instead of the
//! drive torque. Its lateral limit is the g-g-v envelope's at that
//! deceleration: above ~40 m/s it is far above the steady turn's, whose
//! rear tyre spends its friction ellipse on the drive that holds the speed
//! against the lean-dependent drag.
//!
//! A *braking* turn ([`braking_from`]) is a coasting turn with a front
//! brake torque on as well: the steering torque and attitude a brake asks
//! of a turn (the schedule does not use them yet; README, "The rider on
//! every circuit").

use generated::racebike::N_Z;
use nalgebra::{DMatrix, DVector, Rotation3, UnitQuaternion, Vector3};

use runtime::bike::{Bike, FlatRoad};
use runtime::forces::internal::Inputs;
use runtime::integrate::{State, zdot};

/// A steady turn.
#[derive(Clone, Debug, PartialEq)]
pub struct Trim {
    /// The state at the instant the bike heads along +x.
    pub state: State,
    /// Steering and drive torques holding it.
    pub inputs: Inputs,
    /// Lean angle (positive right), rad.
    pub lean: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Largest residual of the equations at the solution.
    pub residual: f64,
    /// Longitudinal acceleration along the velocity, m/s^2: 0 in a steady
    /// turn, the drag's deceleration in a coasting one.
    pub a_x: f64,
}

/// What the eleventh unknown is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// The drive torque, at constant speed.
    Steady,
    /// The longitudinal acceleration (m/s^2, along the velocity), with the
    /// drive off.
    Coasting,
    /// The longitudinal acceleration with the drive off and this front
    /// brake torque (N m) on.
    Braking(f64),
}

impl Mode {
    /// Whether the eleventh unknown is the longitudinal acceleration (the
    /// bike slowing).
    fn slows(self) -> bool {
        !matches!(self, Mode::Steady)
    }
}

/// Unknowns: lean, pitch, z_C, theta_S, delta, s_G, sideslip, omega_V,
/// omega_H, steer torque, and the drive torque (steady) or the
/// longitudinal acceleration (coasting).
fn state_of(u: &[f64], v: f64, curvature: f64, mode: Mode) -> (State, Inputs, f64) {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(u[0], u[1], 0.0));
    let mut y = [0.0; 12];
    y[2] = u[2];
    runtime::integrate::set_attitude(&mut y, &q);
    y[7] = u[3];
    y[8] = u[4];
    y[9] = u[5];
    let vel = Vector3::new(v, u[6], 0.0);
    let omega = vel.norm() * curvature;
    let w_c = q.inverse() * Vector3::new(0.0, 0.0, omega);
    let mut z = [0.0; 11];
    z[0] = vel.x;
    z[1] = vel.y;
    z[3] = w_c.x;
    z[4] = w_c.y;
    z[5] = w_c.z;
    z[9] = u[7];
    z[10] = u[8];
    (
        State { y, z },
        Inputs {
            steer_torque: u[9],
            drive_torque: if mode == Mode::Steady { u[10] } else { 0.0 },
            brake_front: if let Mode::Braking(b) = mode { b } else { 0.0 },
            ..Default::default()
        },
        omega,
    )
}

/// The equations of motion less the accelerations the trim moves with:
/// the velocity of C1 turning at the yaw rate and, coasting, growing at
/// `a_x / v` of itself; the chassis rates (fixed by the yaw rate) and the
/// wheel spins (fixed by the speed) changing in proportion; joint rates
/// constant.
fn residual(bike: &Bike, u: &[f64], v: f64, curvature: f64, mode: Mode) -> Option<DVector<f64>> {
    let (s, inp, omega) = state_of(u, v, curvature, mode);
    let q = bike.loads(&s, &inp, &FlatRoad).q;
    let zd = zdot(&bike.model, &s, &q, 0.0).ok()?;
    let vel = Vector3::new(s.z[0], s.z[1], s.z[2]);
    let want = Vector3::new(0.0, 0.0, omega).cross(&vel);
    let mut r = DVector::from_column_slice(&zd);
    for i in 0..3 {
        r[i] -= want[i];
    }
    if mode.slows() {
        let rate = u[10] / vel.norm();
        for i in [0, 1, 2, 3, 4, 5, 9, 10] {
            r[i] -= s.z[i] * rate;
        }
    }
    Some(r)
}

/// Newton's method with a damped step from the guess `u`, a fresh
/// Jacobian at every step.
fn solve(bike: &Bike, u: Vec<f64>, v: f64, curvature: f64, mode: Mode) -> Option<(Vec<f64>, f64)> {
    newton(bike, u, v, curvature, mode, &mut None, false)
}

/// The Jacobian of the residual kept between the solves of a
/// continuation, with its factorisation.
struct Factored {
    jacobian: DMatrix<f64>,
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl Factored {
    fn new(jacobian: DMatrix<f64>) -> Factored {
        let lu = jacobian.clone().lu();
        Factored { jacobian, lu }
    }

    /// Broyden's (1965) rank-one update after the step `s` changed the
    /// residual by `y`: the secant condition `J s = y` then holds, so the
    /// kept Jacobian follows the continuation instead of going stale.
    fn update(&mut self, s: &DVector<f64>, y: &DVector<f64>) {
        let ss = s.dot(s);
        if ss > 0.0 {
            let err = y - &self.jacobian * s;
            self.jacobian += err * (s.transpose() / ss);
            self.lu = self.jacobian.clone().lu();
        }
    }
}

/// [`solve`] that starts from the factorised Jacobian `jac` when it holds
/// one (a neighbouring trim's), updates it by Broyden's rule after every
/// step and leaves it there. The kept route is cheap and gives up early:
/// its fresh Jacobians are forward differences (the residual at the
/// iterate is known already), a kept one is replaced as soon as a step
/// with it needs damping or leaves more than half the residual,
/// and after 15 iterations, or a fresh Jacobian that makes no progress,
/// the continuation falls back to [`solve`] (Newton afresh with central
/// differences, which alone decides where the trims end). A continuation
/// step costs about ten residuals instead of 23 per Newton iteration.
fn solve_reusing(
    bike: &Bike,
    u: Vec<f64>,
    v: f64,
    curvature: f64,
    mode: Mode,
    jac: &mut Option<Factored>,
) -> Option<(Vec<f64>, f64)> {
    newton(bike, u, v, curvature, mode, jac, true)
}

/// Damped Newton from `u`; with `keep`, the kept route of
/// [`solve_reusing`], without, a fresh central-difference Jacobian at
/// every step.
fn newton(
    bike: &Bike,
    mut u: Vec<f64>,
    v: f64,
    curvature: f64,
    mode: Mode,
    jac: &mut Option<Factored>,
    keep: bool,
) -> Option<(Vec<f64>, f64)> {
    let mut r = residual(bike, &u, v, curvature, mode)?;
    let iterations = if keep { 15 } else { 40 };
    for _ in 0..iterations {
        if r.amax() < 1e-9 {
            break;
        }
        if !keep {
            *jac = None;
        }
        // Whether the Jacobian in `jac` was made at this iterate.
        let fresh = jac.is_none();
        if fresh {
            let j = if keep {
                forward_jacobian(bike, &u, &r, v, curvature, mode)?
            } else {
                jacobian(bike, &u, v, curvature, mode)?
            };
            *jac = Some(Factored::new(j));
        }
        let Some(step) = jac.as_ref().and_then(|f| f.lu.solve(&(-&r))) else {
            if fresh {
                return None;
            }
            *jac = None;
            continue;
        };
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = u.iter().zip(step.iter()).map(|(a, d)| a + t * d).collect();
            if let Some(rt) =
                residual(bike, &trial, v, curvature, mode).filter(|rt| rt.norm() < r.norm())
            {
                if keep {
                    if !fresh && (t < 1.0 || rt.norm() > 0.5 * r.norm()) {
                        // A kept Jacobian gone stale: a fresh one next.
                        *jac = None;
                    } else if let Some(f) = jac.as_mut() {
                        f.update(&(t * &step), &(&rt - &r));
                    }
                }
                u = trial;
                r = rt;
                break;
            }
            t *= 0.5;
            if keep && !fresh && t < 0.25 {
                // The kept Jacobian is too far off here: start again from
                // this iterate with a fresh one.
                *jac = None;
                break;
            }
            if t < 1e-6 || (keep && t < 1e-2) {
                // No further progress: converged to the differencing noise,
                // or stuck (the kept route leaves that to Newton afresh).
                return (r.amax() < 1e-7).then(|| (u.clone(), r.amax()));
            }
        }
    }
    Some((u, r.amax()))
}

/// The residual's Jacobian in the unknowns by forward differences from
/// the residual `r` at `u` (the kept route's: it steers the iteration,
/// the converged trim is the residual's zero either way).
fn forward_jacobian(
    bike: &Bike,
    u: &[f64],
    r: &DVector<f64>,
    v: f64,
    curvature: f64,
    mode: Mode,
) -> Option<DMatrix<f64>> {
    let mut j = DMatrix::zeros(N_Z, N_Z);
    for k in 0..N_Z {
        let mut up = u.to_vec();
        up[k] += SCALE[k];
        j.set_column(
            k,
            &((residual(bike, &up, v, curvature, mode)? - r) / SCALE[k]),
        );
    }
    Some(j)
}

/// Difference steps of the unknowns.
const SCALE: [f64; N_Z] = [
    1e-4, 1e-4, 1e-5, 1e-4, 1e-5, 1e-5, 1e-4, 1e-3, 1e-3, 1e-3, 1e-2,
];

/// The residual's Jacobian in the unknowns by central differences.
fn jacobian(bike: &Bike, u: &[f64], v: f64, curvature: f64, mode: Mode) -> Option<DMatrix<f64>> {
    let mut j = DMatrix::zeros(N_Z, N_Z);
    for k in 0..N_Z {
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        up[k] += SCALE[k];
        um[k] -= SCALE[k];
        j.set_column(
            k,
            &((residual(bike, &up, v, curvature, mode)?
                - residual(bike, &um, v, curvature, mode)?)
                / (2.0 * SCALE[k])),
        );
    }
    Some(j)
}

/// The unknowns of straight running at speed `v`: the settled upright
/// state and the drive torque that balances drag and rolling resistance.
fn straight_guess(bike: &Bike, v: f64) -> Option<Vec<f64>> {
    let s0 = crate::stability::straight_running(bike, &FlatRoad, v).ok()?;
    let q = s0.attitude();
    let (_, pitch, _) = q.euler_angles();
    let l = bike.loads(&s0, &Inputs::default(), &FlatRoad);
    let resist = -l.aero.force_i.x + bike.tyre_h.f_rr * (l.tyre_h.fz + l.tyre_v.fz);
    Some(vec![
        0.0,
        pitch,
        s0.y[2],
        s0.y[7],
        s0.y[8],
        s0.y[9],
        0.0,
        s0.z[9],
        s0.z[10],
        0.0,
        resist * l.contact_h.r_e,
    ])
}

fn trim_of(u: &[f64], v: f64, curvature: f64, residual: f64, mode: Mode) -> Trim {
    let (state, inputs, yaw_rate) = state_of(u, v, curvature, mode);
    Trim {
        state,
        inputs,
        lean: u[0],
        yaw_rate,
        residual,
        a_x: if mode.slows() { u[10] } else { 0.0 },
    }
}

/// Straight running at speed `v` as a trim (drive torque balancing the
/// resistances), by Newton from the settled upright state.
pub fn straight(bike: &Bike, v: f64) -> Option<Trim> {
    let (u, r) = solve(bike, straight_guess(bike, v)?, v, 0.0, Mode::Steady)?;
    Some(trim_of(&u, v, 0.0, r, Mode::Steady))
}

/// The unknowns of a trim, for continuation.
fn unknowns_of(t: &Trim) -> Vec<f64> {
    let s = &t.state;
    let q = s.attitude();
    let (roll, pitch, _) = q.euler_angles();
    vec![
        roll,
        pitch,
        s.y[2],
        s.y[7],
        s.y[8],
        s.y[9],
        s.z[1],
        s.z[9],
        s.z[10],
        t.inputs.steer_torque,
        t.inputs.drive_torque,
    ]
}

/// Straight running at speed `v`, continued from straight running `from`
/// at a nearby speed (above ~65 m/s Newton does not converge from the
/// settled free-rolling state, whose rear slip is far from the driven one).
pub fn straight_from(bike: &Bike, from: &Trim, v: f64) -> Option<Trim> {
    let v0 = from.state.z[0];
    let mut u = unknowns_of(from);
    let steps = ((v - v0).abs() / 2.0).ceil().max(1.0) as usize;
    let (mut res, mut v_prev) = (0.0, v0);
    for k in 1..=steps {
        let vk = v0 + (v - v0) * k as f64 / steps as f64;
        // Wheel spins and the resisting torque scale with speed and its square.
        u[7] *= vk / v_prev;
        u[8] *= vk / v_prev;
        u[10] *= (vk / v_prev).powi(2);
        v_prev = vk;
        let (sol, r) = solve(bike, u, vk, 0.0, Mode::Steady)?;
        u = sol;
        res = r;
    }
    Some(trim_of(&u, v, 0.0, res, Mode::Steady))
}

/// Steady turns at the speed of the straight-running trim `straight` for
/// the C1 path curvatures `curvatures` (1/m, positive: left), which must
/// run outwards from 0 in one direction. Each is continued from the
/// previous one in steps of at most 0.25 m/s^2 of lateral acceleration,
/// from a secant predictor with the last Jacobian kept and updated by
/// Broyden's rule (`solve_reusing`; Newton afresh from
/// the previous trim where that fails); the list ends early at the first
/// curvature without a trim: the fold of the steady turns, the grip limit.
pub fn turns_from(bike: &Bike, straight: &Trim, curvatures: &[f64]) -> Vec<Trim> {
    steady_turns(bike, straight, curvatures, Solver::Kept)
}

/// [`turns_from`] with every step by Newton afresh from the previous trim,
/// the route the trims were found by before the kept Jacobian (3x the
/// time then): the independent path the continuation is tested against.
/// Both end at the same grid step at every speed of the gain schedule,
/// both ways, on the shipped bike and five drawn ones (seeds 1, 3, 4, 5
/// and 18, checked again with Broyden's updates; seed 2's cannot be
/// scheduled either way).
pub fn newton_turns_from(bike: &Bike, straight: &Trim, curvatures: &[f64]) -> Vec<Trim> {
    steady_turns(bike, straight, curvatures, Solver::Afresh)
}

/// Steady turns continued from straight running by `solver`.
fn steady_turns(bike: &Bike, straight: &Trim, curvatures: &[f64], solver: Solver) -> Vec<Trim> {
    let v = straight.state.z[0];
    continued(
        bike,
        unknowns_of(straight),
        0.0,
        v,
        curvatures,
        Mode::Steady,
        solver,
    )
}

/// Coasting turns (the drive off, the bike slowing by drag and rolling
/// resistance: [`Trim::a_x`] < 0) at the speed of the straight-running
/// trim `straight`, for curvatures as in [`turns_from`]; the first
/// curvature may be 0 (coasting straight). The list ends at the first
/// curvature the tyres cannot carry: the lateral limit of the g-g-v
/// envelope where no drive is asked of the rear.
pub fn coasting_turns_from(bike: &Bike, straight: &Trim, curvatures: &[f64]) -> Vec<Trim> {
    let v = straight.state.z[0];
    let mut u = unknowns_of(straight);
    // The drive that held the speed, as the deceleration it leaves.
    let mass: f64 = bike.model.body_masses().iter().sum();
    u[10] = -straight.inputs.drive_torque / (bike.tyre_h.r0 * mass);
    let Some((u, _)) = solve(bike, u, v, 0.0, Mode::Coasting) else {
        return Vec::new();
    };
    continued(bike, u, 0.0, v, curvatures, Mode::Coasting, Solver::Kept)
}

/// The turn of trim `t` (at its C1 path curvature `curvature`) with the
/// front brake on at `brake_front` (N m) as well, the drive off: a
/// braking turn, slowing at the brakes' and the resistances' rate, by
/// Newton from `t` in two steps of the brake. None where the tyres cannot
/// carry it.
pub fn braking_from(bike: &Bike, t: &Trim, curvature: f64, brake_front: f64) -> Option<Trim> {
    let v = t.state.z[0];
    let mut u = unknowns_of(t);
    let mass: f64 = bike.model.body_masses().iter().sum();
    // The deceleration guess: the trim's own, the drive it had taken off,
    // and the brake's.
    u[10] = t.a_x - (t.inputs.drive_torque + brake_front) / (bike.tyre_h.r0 * mass);
    let mut res = 0.0;
    for k in 1..=2 {
        let b = brake_front * k as f64 / 2.0;
        let (sol, r) = solve(bike, u, v, curvature, Mode::Braking(b))?;
        u = sol;
        res = r;
    }
    Some(trim_of(&u, v, curvature, res, Mode::Braking(brake_front)))
}

/// Turns continued from the turn `from` at C1 path curvature
/// `from_curvature` (a coasting one if `coasting`, else steady) to the
/// curvatures, which must run on outwards from it, as [`turns_from`] and
/// [`coasting_turns_from`] continue from straight running. The schedule
/// takes its points on the side its limit probes ran from the probes'
/// trims this way, instead of continuing from straight running again.
pub fn turns_near(
    bike: &Bike,
    from: &Trim,
    from_curvature: f64,
    curvatures: &[f64],
    coasting: bool,
) -> Vec<Trim> {
    let mode = if coasting {
        Mode::Coasting
    } else {
        Mode::Steady
    };
    let mut u = unknowns_of(from);
    if coasting {
        u[10] = from.a_x;
    }
    let v = from.state.z[0];
    continued(bike, u, from_curvature, v, curvatures, mode, Solver::Kept)
}

/// How a continuation solves each step.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Solver {
    /// Secant predictor and the kept Jacobian, Newton afresh where they fail.
    Kept,
    /// Newton afresh from the previous trim at every step.
    Afresh,
}

/// Trims at the curvatures, each continued from the previous one (the
/// first from the trim `u` at curvature `kappa`) in steps of at most 0.25
/// m/s^2 of lateral acceleration, until the first that fails.
fn continued(
    bike: &Bike,
    mut u: Vec<f64>,
    mut kappa: f64,
    v: f64,
    curvatures: &[f64],
    mode: Mode,
    solver: Solver,
) -> Vec<Trim> {
    let mut out = Vec::new();
    let mut jac = None;
    // The previous solution and its curvature, for a secant predictor.
    let mut before: Option<(Vec<f64>, f64)> = None;
    let mut at = kappa;
    for &target in curvatures {
        let steps = ((target - kappa).abs() * v * v / 0.25).ceil().max(1.0) as usize;
        let mut res = 0.0;
        for k in 1..=steps {
            let kk = kappa + (target - kappa) * k as f64 / steps as f64;
            let guess = match &before {
                Some((prev, k_prev)) if (at - k_prev).abs() > 0.0 => {
                    let f = (kk - at) / (at - k_prev);
                    u.iter().zip(prev).map(|(a, b)| a + f * (a - b)).collect()
                }
                _ => u.clone(),
            };
            // From the predictor with the kept Jacobian; where that does
            // not converge, Newton afresh from the last trim, as without them.
            let kept = match solver {
                Solver::Kept => solve_reusing(bike, guess, v, kk, mode, &mut jac),
                Solver::Afresh => None,
            };
            let solved = kept.filter(|(_, r)| *r < 1e-9).or_else(|| {
                jac = None;
                solve(bike, u.clone(), v, kk, mode)
            });
            match solved {
                Some((sol, r)) => {
                    before = Some((std::mem::replace(&mut u, sol), at));
                    at = kk;
                    res = r;
                }
                None => return out,
            }
        }
        kappa = target;
        out.push(trim_of(&u, v, target, res, mode));
    }
    out
}

/// Steady turns at speed `v` (see [`turns_from`]), from straight running.
pub fn turns(bike: &Bike, v: f64, curvatures: &[f64]) -> Vec<Trim> {
    match straight(bike, v) {
        Some(s) => turns_from(bike, &s, curvatures),
        None => Vec::new(),
    }
}

/// Finds the steady turn of C1 path radius `radius` (positive: turning
/// left) at speed `v`, by continuation in curvature from straight running.
pub fn steady_turn(bike: &Bike, v: f64, radius: f64) -> Option<Trim> {
    turns(bike, v, &[1.0 / radius]).pop()
}
