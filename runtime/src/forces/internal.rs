//! Force elements acting inside the racebike (thesis Sec. 4.5.7, MODEL.md):
//! rear suspension (moment about the swingarm axis between C and S), fork
//! (force along e_z(G) between G and L), drive torque (rear wheel against
//! the chassis), brakes (each wheel against its carrier), steering damper
//! and rider steering torque (about e_z(L) between C and G).
//!
//! A pair of equal and opposite forces along a joint's own axis does work
//! only through that joint's rate, so each element is a generalized force on
//! the joint coordinates it moves: the fork force on `s_G`, the suspension
//! moment on `theta_S`, the steering torques on `delta_L`, a brake on its
//! wheel's spin, and the drive torque (wheel vs chassis, relative rate
//! `thetadot_S + omega_H` about parallel axles) on both `theta_S` and the
//! rear spin.

use generated::racebike::N_Z;
use model_spec::paramfile::ParamFile;

/// Indices in z of the joint rates (racebike spec order).
pub const I_THETA_S: usize = 6;
/// Steering rate.
pub const I_DELTA: usize = 7;
/// Fork rate.
pub const I_S_G: usize = 8;
/// Front spin.
pub const I_OMEGA_V: usize = 9;
/// Rear spin.
pub const I_OMEGA_H: usize = 10;

/// A spring with preload, a linear damper and stiff end stops.
#[derive(Clone, Debug, PartialEq)]
pub struct Spring {
    /// Force (or moment) at zero travel, pushing towards extension.
    pub preload: f64,
    /// Stiffness per unit travel.
    pub stiffness: f64,
    /// Damping per unit travel rate.
    pub damping: f64,
    /// Travel at full extension (top-out stop).
    pub travel_min: f64,
    /// Travel at full compression (bottom-out stop).
    pub travel_max: f64,
    /// Stiffness of the end stops.
    pub stop_stiffness: f64,
}

impl Spring {
    /// Force resisting compression at `travel` and `rate` (positive =
    /// pushes towards extension). At full extension the preloaded spring
    /// rests on the top-out stop, which takes the preload: beyond it the
    /// stop's stiffness acts from the preload downwards (into tension), so
    /// the force is continuous in travel (a jump by the preload would make
    /// the top-out a discontinuity for the integrator and for trims).
    pub fn force(&self, travel: f64, rate: f64) -> f64 {
        let spring = if travel > self.travel_min {
            self.preload + self.stiffness * (travel - self.travel_min)
        } else {
            self.preload
        };
        let top = if travel < self.travel_min {
            self.stop_stiffness * (travel - self.travel_min)
        } else {
            0.0
        };
        let bottom = if travel > self.travel_max {
            self.stop_stiffness * (travel - self.travel_max)
        } else {
            0.0
        };
        spring + top + bottom + self.damping * rate
    }
}

/// Rider and drive-line inputs to the internal elements.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Drive torque on the rear wheel (reaction on the chassis), N m.
    pub drive_torque: f64,
    /// Front brake torque magnitude, N m.
    pub brake_front: f64,
    /// Rear brake torque magnitude, N m.
    pub brake_rear: f64,
    /// Rider steering torque about the steering axis, N m (positive turns the front wheel left).
    pub steer_torque: f64,
}

/// Suspension and steering parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Internal {
    /// Fork: travel = s_G (m), force along the fork (N).
    pub fork: Spring,
    /// Rear: travel = compression angle `theta_S - theta_S,ext` (rad), moment (N m).
    pub rear: Spring,
    /// Swingarm angle at full extension (rear top-out), rad.
    pub theta_s_ext: f64,
    /// Steering damper, N m s/rad.
    pub steer_damping: f64,
    /// Brake-torque smoothing rate: full torque above this spin rate, rad/s.
    pub brake_omega_reg: f64,
}

/// Generalized forces of the internal elements at joint coordinates `y`
/// (theta_S, delta, s_G at y[7..10]) and rates `z`.
pub fn generalized(p: &Internal, y: &[f64], z: &[f64], u: &Inputs) -> [f64; N_Z] {
    let mut q = [0.0; N_Z];
    // Fork: compression s_G > 0 is resisted (virtual work -F ds_G).
    q[I_S_G] -= p.fork.force(y[9], z[I_S_G]);
    // Rear: with A_CS = R_y(theta_S) the axle sits at z = -x_S12 sin(theta_S)
    // below C1, so it rises (the suspension compresses) as theta_S grows from
    // its negative static value: compression = theta_S - theta_ext.
    q[I_THETA_S] -= p.rear.force(y[7] - p.theta_s_ext, z[I_THETA_S]);
    // Steering: rider torque and damper about the steering axis.
    q[I_DELTA] += u.steer_torque - p.steer_damping * z[I_DELTA];
    // Drive torque on the wheel, reaction on the chassis.
    q[I_OMEGA_H] += u.drive_torque;
    q[I_THETA_S] += u.drive_torque;
    // Brakes oppose each wheel's spin relative to its carrier (smoothly through zero).
    q[I_OMEGA_V] -= u.brake_front * (z[I_OMEGA_V] / p.brake_omega_reg).tanh();
    q[I_OMEGA_H] -= u.brake_rear * (z[I_OMEGA_H] / p.brake_omega_reg).tanh();
    q
}

impl Spring {
    /// Reads `<prefix>_preload`, `_stiffness`, `_damping`, `_travel` and
    /// `_stop_stiffness`; `force` and `travel` are the units of the element
    /// (`"N"`, `"m"` for the fork; `"N m"`, `"rad"` for the swingarm).
    fn from_file(
        f: &ParamFile,
        prefix: &str,
        force: &str,
        travel: &str,
    ) -> Result<Spring, Box<model_spec::SpecError>> {
        let g = |n: &str, u: String| f.get(&format!("{prefix}_{n}"), &u);
        Ok(Spring {
            preload: g("preload", force.into())?,
            stiffness: g("stiffness", format!("{force}/{travel}"))?,
            damping: g("damping", format!("{force} s/{travel}"))?,
            travel_min: 0.0,
            travel_max: g("travel", travel.into())?,
            stop_stiffness: g("stop_stiffness", format!("{force}/{travel}"))?,
        })
    }
}

impl Internal {
    /// Reads the parameters from a parameter file (`fork_*`, `rear_*`, `steer_damping`, `brake_omega_reg`).
    pub fn from_file(f: &ParamFile) -> Result<Internal, Box<model_spec::SpecError>> {
        Ok(Internal {
            fork: Spring::from_file(f, "fork", "N", "m")?,
            rear: Spring::from_file(f, "rear", "N m", "rad")?,
            theta_s_ext: f.get("rear_theta_ext", "rad")?,
            steer_damping: f.get("steer_damping", "N m s/rad")?,
            brake_omega_reg: f.get("brake_omega_reg", "rad/s")?,
        })
    }
}
