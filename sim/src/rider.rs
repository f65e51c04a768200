//! A rider that holds a steady turn: the trim of the full model
//! (`sim::trim`) plus a full-state linear-quadratic regulator on the
//! steering and drive torques about the trim trajectory. The state error is
//! taken in the frame that turns with the trim (the equations of motion are
//! invariant to yaw about the circle's centre on a level road), so one
//! frozen-time gain holds the whole circle. This is the building block of
//! the racing rider (gain-scheduled over speed and lean along the lap).

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

use crate::stability::{discretise, linearise_with};
use crate::trim::{self, Trim};
use runtime::bike::{Bike, Road};
use runtime::forces::internal::Inputs;
use runtime::integrate::State;

/// The state turned by `angle` about the vertical through `centre`.
pub fn turned(s0: &State, angle: f64, centre: &Vector3<f64>) -> State {
    let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, angle);
    let p = rot * (Vector3::new(s0.y[0], s0.y[1], s0.y[2]) - centre) + centre;
    let q = rot * s0.attitude();
    let v = rot * Vector3::new(s0.z[0], s0.z[1], s0.z[2]);
    let mut s = *s0;
    (s.y[0], s.y[1], s.y[2]) = (p.x, p.y, p.z);
    runtime::integrate::set_attitude(&mut s.y, &q);
    (s.z[0], s.z[1], s.z[2]) = (v.x, v.y, v.z);
    s
}

pub use crate::schedule::dlqr;

/// A rider holding the steady turn of `trim` around `centre`.
#[derive(Clone, Debug)]
pub struct CircleRider {
    /// The steady turn.
    pub trim: Trim,
    /// Centre of the C1 circle, inertial axes.
    pub centre: Vector3<f64>,
    /// State-feedback gain (2 x 23: steering torque, drive torque).
    pub gain: DMatrix<f64>,
    /// Largest steering torque the rider applies, N m.
    pub steer_limit: f64,
}

impl CircleRider {
    /// Trims the bike for speed `v` on a C1 radius `radius` (positive: left)
    /// and designs the regulator (control period 2 ms).
    pub fn new(bike: &Bike, road: &dyn Road, v: f64, radius: f64) -> Option<CircleRider> {
        let trim = trim::steady_turn(bike, v, radius)?;
        let u0 = [trim.inputs.steer_torque, trim.inputs.drive_torque];
        let (a, b) = linearise_with(bike, road, &trim.state, u0);
        let n = a.nrows();
        let (ad, bd) = discretise(&a, &b, 2e-3);
        // Weights: lateral position, orientation, joint angles, rates and speed.
        let mut q = DMatrix::zeros(n, n);
        for (i, w) in [
            (1, 1.0),
            (4, 100.0),
            (5, 100.0),
            (6, 10.0),
            (8, 10.0),
            (12, 1.0),
            (13, 1.0),
            (15, 10.0),
            (17, 10.0),
            (19, 1.0),
        ] {
            q[(i, i)] = w;
        }
        let r = DMatrix::from_diagonal(&DVector::from_vec(vec![1e-3, 1e-5]));
        let gain = dlqr(&ad, &bd, &q, &r)?;
        let centre = Vector3::new(trim.state.y[0], trim.state.y[1] + radius, 0.0);
        Some(CircleRider {
            trim,
            centre,
            gain,
            steer_limit: 80.0,
        })
    }

    /// The rider's torques at time `t` (the trim started at t = 0).
    pub fn control(&self, s: &State, t: f64) -> Inputs {
        let x0 = &self.trim.state;
        let back = turned(s, -self.trim.yaw_rate * t, &self.centre);
        let mut e: Vec<f64> = back
            .y
            .iter()
            .chain(back.z.iter())
            .zip(x0.y.iter().chain(x0.z.iter()))
            .map(|(a, b)| a - b)
            .collect();
        // A quaternion and its negative are the same orientation; spin angles do not matter.
        if back.y[3..7]
            .iter()
            .zip(&x0.y[3..7])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            < 0.0
        {
            for k in 3..7 {
                e[k] = -back.y[k] - x0.y[k];
            }
        }
        e[10] = 0.0;
        e[11] = 0.0;
        let du = &self.gain * DVector::from_vec(e);
        Inputs {
            steer_torque: (self.trim.inputs.steer_torque - du[0])
                .clamp(-self.steer_limit, self.steer_limit),
            drive_torque: self.trim.inputs.drive_torque - du[1],
            ..Default::default()
        }
    }
}
