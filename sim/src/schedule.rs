//! Gain schedule of the racing rider: steady and coasting turn trims of
//! the full model (`sim::trim`) on a grid of speed and lateral
//! acceleration, each with a discrete linear-quadratic regulator on the
//! steering torque.
//!
//! The regulator works in *path coordinates*: the state is moved into the
//! frame of the reference path at the bike's projection onto it (origin at
//! the path point, x along the path), so a bike exactly on the path has no
//! along-path error and only lateral offset, height, the three Euler angles
//! (roll, pitch, yaw relative to the path heading), the joint angles and
//! the eleven velocities remain: 19 coordinates. The linearisation is that
//! of the sampled closed map (RK4 over one control period, then back into
//! path coordinates about the trim's own circle), so A_d and B_d come from
//! one central difference each, with no continuous-time detour.
//!
//! Speed is the longitudinal controller's business (`sim::race`): the
//! steering law ignores errors in height, pitch, suspension, forward and
//! vertical speed and wheel spins ([`LONGITUDINAL`]), and the schedule
//! checks at every grid point that the loop stays stable with them ignored.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

use crate::trim::{self, Trim};
use runtime::bike::{Bike, FlatRoad};
use runtime::forces::internal::Inputs;
use runtime::integrate::{State, rk4_step_with};

/// Number of path coordinates.
pub const N_E: usize = 19;

/// Path coordinates the steering law ignores: height, pitch, swingarm angle,
/// fork travel, forward and vertical speed, their rates and the wheel spins.
pub const LONGITUDINAL: [usize; 10] = [1, 3, 5, 7, 8, 10, 14, 16, 17, 18];

/// Largest integration step inside the control period when linearising, s
/// (RK4 at 2.5 ms resolves every mode of the trims, the wheel spins' 424
/// 1/s at 10 m/s included, to |lambda h| <= 1.1; the map's Jacobian agrees
/// with that at 1 ms to ~1e-4, the finite differences' own level).
const H_LIN: f64 = 2.5e-3;

/// Weight of the steering torque per control period in the regulators'
/// cost, 1/(N m)^2: 1e-3 at the 200 Hz of the first rider, and inversely
/// with the period, so that a slower rider keeps the faster one's stiffness
/// in roll. With the same weight per period, the regulators for 100 Hz come
/// out with roll gains 8-12 % below the 200 Hz ones at every grid speed (a
/// command held twice as long is, at the optimum, asked for less): that
/// rider leaned 1.5 deg more in the flicks and stopped 1 of 236 21-lap
/// races (seeds 1-20, 14 circuits; Hockenheim seed 1, off the track at
/// 64 deg); at 0.7 of the weight 1 of 280 (Budapest seed 15, a capsize).
/// At half (this law) its roll gains are 12-21 % above the 200 Hz ones and
/// all 280 finish, lean peaks -61.3 / 62.0 deg (the 200 Hz rider: 62.4 deg
/// on seeds 11-20).
pub fn steer_weight(period: f64) -> f64 {
    1e-3 * 5e-3 / period
}

/// The state in path coordinates relative to the path point `origin` with
/// tangent heading `heading` (rad from the inertial x axis):
/// `[n, z, roll, pitch, yaw, theta_S, delta, s_G, z_0 .. z_10]` with the
/// velocity of C1 in path axes.
pub fn coords(s: &State, origin: &Vector3<f64>, heading: f64) -> [f64; N_E] {
    let back = UnitQuaternion::from_euler_angles(0.0, 0.0, -heading);
    let p = back * (Vector3::new(s.y[0], s.y[1], s.y[2]) - origin);
    let q = back * s.attitude();
    let (roll, pitch, yaw) = q.euler_angles();
    let v = back * Vector3::new(s.z[0], s.z[1], s.z[2]);
    let mut x = [0.0; N_E];
    x[0] = p.y;
    x[1] = p.z;
    (x[2], x[3], x[4]) = (roll, pitch, yaw);
    x[5..8].copy_from_slice(&s.y[7..10]);
    (x[8], x[9], x[10]) = (v.x, v.y, v.z);
    x[11..].copy_from_slice(&s.z[3..]);
    x
}

/// The state at path coordinates `x` on a path through the origin along +x
/// (spin angles zero: nothing depends on them).
pub fn state_at(x: &[f64; N_E]) -> State {
    let q = UnitQuaternion::from_euler_angles(x[2], x[3], x[4]);
    let mut y = [0.0; 12];
    (y[1], y[2]) = (x[0], x[1]);
    runtime::integrate::set_attitude(&mut y, &q);
    y[7..10].copy_from_slice(&x[5..8]);
    let mut z = [0.0; 11];
    z[..3].copy_from_slice(&x[8..11]);
    z[3..].copy_from_slice(&x[11..]);
    State { y, z }
}

/// The path point nearest to horizontal position (x, y) and the tangent
/// heading there, for the circle of curvature `kappa` through the origin
/// along +x (a straight line along x for kappa = 0).
pub fn circle_frame(kappa: f64, x: f64, y: f64) -> (Vector3<f64>, f64) {
    if kappa == 0.0 {
        return (Vector3::new(x, 0.0, 0.0), 0.0);
    }
    let c = Vector3::new(0.0, 1.0 / kappa, 0.0);
    let d = (Vector3::new(x, y, 0.0) - c).normalize();
    let point = c + d / kappa.abs();
    let t = Vector3::new(-d.y, d.x, 0.0) * kappa.signum();
    (point, t.y.atan2(t.x))
}

/// Discrete algebraic Riccati equation `X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q`
/// by the structure-preserving doubling algorithm (Chu, Fan, Lin 2005:
/// quadratic convergence, a few dozen iterations where plain Riccati
/// iteration takes thousands); returns the gain `(R + B'XB)^-1 B'XA`.
pub fn dlqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * r.clone().try_inverse()? * b.transpose();
    let mut hk = q.clone();
    for _ in 0..100 {
        let w = (&eye + &gk * &hk).try_inverse()?;
        let a_next = &ak * &w * &ak;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        let change = (&h_next - &hk).amax() / h_next.amax().max(1e-300);
        (ak, gk, hk) = (a_next, g_next, h_next);
        if !change.is_finite() {
            return None;
        }
        if change < 1e-13 {
            break;
        }
    }
    let x = hk;
    (r + b.transpose() * &x * b)
        .try_inverse()
        .map(|s| s * b.transpose() * &x * a)
}

/// One scheduled operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Trim in path coordinates.
    pub x0: [f64; N_E],
    /// Trim steering torque, N m.
    pub steer: f64,
    /// Trim drive torque, N m.
    pub drive: f64,
    /// Steering gain on the path-coordinate error (zero on [`LONGITUDINAL`]).
    pub gain: [f64; N_E],
}

impl Point {
    /// The steering torque for path coordinates `x` (before the rider's limit).
    pub fn steer_torque(&self, x: &[f64; N_E]) -> f64 {
        self.steer
            - (0..N_E)
                .map(|i| self.gain[i] * (x[i] - self.x0[i]))
                .sum::<f64>()
    }
}

/// Trims and gains over speed and lateral acceleration.
///
/// Each speed's row runs from the right-hand limit through straight
/// running to the left-hand one, out to `reach` of the coasting turns'
/// limit (drive off, slowing by drag: `sim::trim::coasting_turns_from`),
/// which at speed lies far beyond the steady turns' (at 60 m/s 14.75
/// against 8.75 m/s^2: the steady turn's rear spends its grip on the drive
/// against the lean-dependent drag): steady turns (constant speed, the
/// drive holding it) as far as they reach, coasting turns beyond.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// Grid speeds, m/s, ascending.
    pub speeds: Vec<f64>,
    /// Grid lateral accelerations of each row, m/s^2, ascending (speed-major,
    /// `2 n_side + 1` per row).
    pub lateral: Vec<f64>,
    /// Largest lateral acceleration with a trim at each grid speed, m/s^2:
    /// the coasting turns' limit (the grid goes to `reach` of it).
    pub limit: Vec<f64>,
    /// Largest lateral acceleration with a steady (constant-speed) turn at
    /// each grid speed, m/s^2.
    pub steady_limit: Vec<f64>,
    /// Longitudinal acceleration of the coasting turns at each grid speed
    /// (m/s^2, negative), at lateral accelerations 0, 0.25, 0.5, ... m/s^2
    /// out to the coasting limit: the full model's resistances (drag at
    /// the trim's own lean, lift, rolling resistance, the tyres' slip
    /// losses) over its effective mass.
    pub coasting_decel: Vec<Vec<f64>>,
    /// Share of the trim limits the grid spans.
    pub reach: f64,
    /// Control period the regulators were designed for, s.
    pub period: f64,
    /// Operating points, speed-major, in the order of `lateral`.
    pub points: Vec<Point>,
    /// Largest closed-loop eigenvalue modulus (per period) at each point,
    /// with the longitudinal errors ignored (below 1: stable).
    pub poles: Vec<f64>,
}

/// The steady-turn trim of `t` as an operating point with its regulator.
fn design(bike: &Bike, t: &Trim, kappa: f64, period: f64) -> Option<(Point, f64)> {
    let x0 = coords(&t.state, &Vector3::zeros(), 0.0);
    let steps = (period / H_LIN).ceil().max(1.0) as usize;
    let h = period / steps as f64;
    let map = |x: &[f64; N_E], du: f64| -> DVector<f64> {
        let mut s = state_at(x);
        let u = Inputs {
            steer_torque: t.inputs.steer_torque + du,
            drive_torque: t.inputs.drive_torque,
            ..Default::default()
        };
        for k in 0..steps {
            s = rk4_step_with(&bike.model, &s, h, k as f64 * h, &mut |_, st| {
                bike.loads(st, &u, &FlatRoad).q
            })
            .expect("one control period from a trim stays finite");
        }
        let (origin, heading) = circle_frame(kappa, s.y[0], s.y[1]);
        DVector::from_column_slice(&coords(&s, &origin, heading))
    };
    let mut a = DMatrix::zeros(N_E, N_E);
    for j in 0..N_E {
        let h = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        a.set_column(j, &((map(&xp, 0.0) - map(&xm, 0.0)) / (2.0 * h)));
    }
    let b = (map(&x0, 0.1) - map(&x0, -0.1)) / 0.2;
    let b = DMatrix::from_column_slice(N_E, 1, b.as_slice());
    // Weights: lateral offset, roll, yaw, steer angle, lateral speed, roll, yaw and steer rates.
    let mut q = DMatrix::from_diagonal_element(N_E, N_E, 1e-4);
    // Roll is weighted most: on a real circuit the transients are lean
    // changes of 100 deg in a second, and a loose roll loop overshoots into
    // a capsize (tested on Sepang: roll weight 25 falls at the first
    // left-right flick, 400 rides the lap).
    for (i, w) in [
        (0, 4.0),
        (2, 400.0),
        (4, 10.0),
        (6, 10.0),
        (9, 1.0),
        (11, 10.0),
        (13, 10.0),
        (15, 1.0),
    ] {
        q[(i, i)] = w;
    }
    let r = DMatrix::from_element(1, 1, steer_weight(period));
    let k = dlqr(&a, &b, &q, &r)?;
    let mut gain = [0.0; N_E];
    for i in 0..N_E {
        if !LONGITUDINAL.contains(&i) {
            gain[i] = k[(0, i)];
        }
    }
    let kz = DMatrix::from_row_slice(1, N_E, &gain);
    let pole = (&a - &b * kz)
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    Some((
        Point {
            x0,
            steer: t.inputs.steer_torque,
            drive: t.inputs.drive_torque,
            gain,
        },
        pole,
    ))
}

/// Why the gain schedule cannot be built: the bike has no steady motion
/// to linearise about at some point of the grid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// No straight running at a grid speed.
    #[error("no straight running at {speed} m/s")]
    NoStraight {
        /// Speed, m/s.
        speed: f64,
    },
    /// No steady turn at all at a grid speed.
    #[error("no steady turn at {speed} m/s")]
    NoTurn {
        /// Speed, m/s.
        speed: f64,
    },
    /// The steady turns end before the grid's lateral accelerations.
    #[error("trims at {speed} m/s stop at {found} of {needed}")]
    TrimsEnd {
        /// Speed, m/s.
        speed: f64,
        /// Turns found on one side.
        found: usize,
        /// Turns the grid needs on each side.
        needed: usize,
    },
    /// No stabilising regulator at a grid point.
    #[error("no regulator at {speed} m/s, {lateral} m/s^2")]
    NoRegulator {
        /// Speed, m/s.
        speed: f64,
        /// Lateral acceleration (positive left), m/s^2.
        lateral: f64,
    },
}

/// The schedule's points at the C1 path curvatures `ks` (outwards on the
/// probes' side; the first `n_steady` steady turns, the rest coasting
/// ones), each continued from the last trim of the limit probe inside it
/// (`steady_probe` and `coasting`, at the curvatures `probe` and, for the
/// coasting list, straight coasting first), or from straight running
/// where the probe has none inside it. Ends at the first point without a
/// trim.
fn from_probes(
    bike: &Bike,
    straight: &Trim,
    probe: &[f64],
    steady_probe: &[Trim],
    coasting: &[Trim],
    ks: &[f64],
    n_steady: usize,
) -> Vec<Trim> {
    let mut out = Vec::new();
    for (i, &k) in ks.iter().enumerate() {
        let is_steady = i < n_steady;
        // Probe points at or inside k, and the trims found at them.
        let inside = probe.iter().take_while(|&&p| p <= k).count();
        let found = if is_steady {
            steady_probe.len()
        } else {
            coasting.len().saturating_sub(1)
        };
        let j = inside.min(found);
        let (from, k0) = match (j, is_steady) {
            (0, true) => (straight, 0.0),
            (0, false) => match coasting.first() {
                Some(c) => (c, 0.0),
                None => return out,
            },
            (j, true) => (&steady_probe[j - 1], probe[j - 1]),
            (j, false) => (&coasting[j], probe[j - 1]),
        };
        match trim::turns_near(bike, from, k0, &[k], !is_steady).pop() {
            Some(t) => out.push(t),
            None => return out,
        }
    }
    out
}

impl Schedule {
    /// Trims the bike at every grid speed and designs the regulators for
    /// control period `period`. Each speed's limits are found by
    /// continuation in steps of 0.25 m/s^2: the steady turns' and the
    /// coasting turns'. The row has `n_side` points each way, evenly out to
    /// `reach` of the coasting limit: a steady turn where one exists within
    /// `reach` of the steady limit, a coasting turn beyond; on the side the
    /// probes ran (left), each continued one step from the probe's trim
    /// inside it, on the other from straight running. (A grid denser
    /// in the steady branch, with coasting points added beyond it, rode
    /// worse: 21 of 28 three-lap races against 28; interpolating between
    /// a trim near the steady fold, whose rear spends its grip on the
    /// drive, and a coasting one is a poor regulator.)
    pub fn build(
        bike: &Bike,
        speeds: &[f64],
        n_side: usize,
        reach: f64,
        period: f64,
    ) -> Result<Schedule, ScheduleError> {
        let mut straight = trim::straight(bike, speeds[0])
            .ok_or(ScheduleError::NoStraight { speed: speeds[0] })?;
        let (mut limit, mut steady_limit) = (Vec::new(), Vec::new());
        let (mut lateral, mut points, mut poles) = (Vec::new(), Vec::new(), Vec::new());
        let mut coasting_decel = Vec::new();
        for &v in speeds {
            straight = trim::straight_from(bike, &straight, v)
                .ok_or(ScheduleError::NoStraight { speed: v })?;
            let probe: Vec<f64> = (1..=80).map(|j| j as f64 * 0.25 / (v * v)).collect();
            let steady_probe = trim::turns_from(bike, &straight, &probe);
            let a_st = steady_probe.len() as f64 * 0.25;
            if a_st == 0.0 {
                return Err(ScheduleError::NoTurn { speed: v });
            }
            // The coasting turns from straight coasting out to their limit;
            // the drive only takes grip, so that lies at or beyond the
            // steady one.
            let from_straight: Vec<f64> =
                std::iter::once(0.0).chain(probe.iter().copied()).collect();
            let coasting = trim::coasting_turns_from(bike, &straight, &from_straight);
            let a_co = (coasting.len().saturating_sub(1) as f64 * 0.25).max(a_st);
            steady_limit.push(a_st);
            limit.push(a_co);
            coasting_decel.push(coasting.iter().map(|t| t.a_x).collect());
            // Lateral accelerations of one side, outwards, and how many of
            // them are steady turns.
            let side_a: Vec<f64> = (1..=n_side)
                .map(|j| reach * a_co * j as f64 / n_side as f64)
                .collect();
            let n_steady = side_a.iter().filter(|&&a| a <= reach * a_st).count();
            let side = |sign: f64| -> Result<Vec<Trim>, ScheduleError> {
                let ks: Vec<f64> = side_a.iter().map(|a| sign * a / (v * v)).collect();
                let mut t = if sign > 0.0 {
                    // The probes ran this way: each point from the probe's
                    // last trim inside it (the bike is not symmetric, so the
                    // other side is continued afresh).
                    from_probes(
                        bike,
                        &straight,
                        &probe,
                        &steady_probe,
                        &coasting,
                        &ks,
                        n_steady,
                    )
                } else {
                    trim::turns_from(bike, &straight, &ks[..n_steady])
                };
                if sign < 0.0 && t.len() == n_steady {
                    t.extend(trim::coasting_turns_from(bike, &straight, &ks[n_steady..]));
                }
                if t.len() < n_side {
                    return Err(ScheduleError::TrimsEnd {
                        speed: v,
                        found: t.len(),
                        needed: n_side,
                    });
                }
                Ok(t)
            };
            let (left, right) = (side(1.0)?, side(-1.0)?);
            let row: Vec<&Trim> = right
                .iter()
                .rev()
                .chain(std::iter::once(&straight))
                .chain(left.iter())
                .collect();
            let row_a: Vec<f64> = side_a
                .iter()
                .rev()
                .map(|a| -a)
                .chain(std::iter::once(0.0))
                .chain(side_a.iter().copied())
                .collect();
            for (t, &a) in row.iter().zip(&row_a) {
                let (p, pole) =
                    design(bike, t, a / (v * v), period).ok_or(ScheduleError::NoRegulator {
                        speed: v,
                        lateral: a,
                    })?;
                poles.push(pole);
                points.push(p);
            }
            lateral.extend(row_a);
        }
        Ok(Schedule {
            speeds: speeds.to_vec(),
            lateral,
            limit,
            steady_limit,
            coasting_decel,
            reach,
            period,
            points,
            poles,
        })
    }

    /// Points per speed row.
    fn row_len(&self) -> usize {
        self.lateral.len() / self.speeds.len()
    }

    /// Largest lateral acceleration with a trim (the coasting turns') at
    /// speed `v` (interpolated between grid speeds, held beyond them), m/s^2.
    pub fn lateral_limit(&self, v: f64) -> f64 {
        let (i, w) = bracket(&self.speeds, v);
        self.limit[i] * (1.0 - w) + self.limit[i + 1] * w
    }

    /// Largest lateral acceleration with a steady turn at speed `v`, m/s^2.
    pub fn steady_lateral_limit(&self, v: f64) -> f64 {
        let (i, w) = bracket(&self.speeds, v);
        self.steady_limit[i] * (1.0 - w) + self.steady_limit[i + 1] * w
    }

    /// The operating point at speed `v` and lateral acceleration `a_y`
    /// (positive left): linear along each of the two bracketing speed rows
    /// (each in its own lateral grid), then between the rows; held at the
    /// grid's edges.
    pub fn at(&self, v: f64, a_y: f64) -> Point {
        let (i, wv) = bracket(&self.speeds, v);
        let nf = self.row_len();
        let mut out = Point {
            x0: [0.0; N_E],
            steer: 0.0,
            drive: 0.0,
            gain: [0.0; N_E],
        };
        for (row, w_row) in [(i, 1.0 - wv), (i + 1, wv)] {
            if w_row == 0.0 {
                continue;
            }
            let (j, wf) = bracket(&self.lateral[row * nf..(row + 1) * nf], a_y);
            for (c, w) in [
                (&self.points[row * nf + j], w_row * (1.0 - wf)),
                (&self.points[row * nf + j + 1], w_row * wf),
            ] {
                for k in 0..N_E {
                    out.x0[k] += w * c.x0[k];
                    out.gain[k] += w * c.gain[k];
                }
                out.steer += w * c.steer;
                out.drive += w * c.drive;
            }
        }
        out
    }
}

/// Index of the grid interval holding `x` and the weight of its upper end
/// (clamped to the grid).
fn bracket(grid: &[f64], x: f64) -> (usize, f64) {
    let n = grid.len();
    if n == 1 {
        return (0, 0.0);
    }
    let i = grid.iter().rposition(|&g| g <= x).unwrap_or(0).min(n - 2);
    let w = ((x - grid[i]) / (grid[i + 1] - grid[i])).clamp(0.0, 1.0);
    (i, w)
}
