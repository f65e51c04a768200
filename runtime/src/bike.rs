//! The racebike with its force elements: everything that turns a state and
//! the rider's inputs into generalized forces (gravity, tyres, aerodynamics,
//! suspension, drive, brakes, steering), on a road given as a surface.

use generated::racebike::{self, Model, N_Y, N_Z};
use model_spec::paramfile::ParamFile;
use nalgebra::{Matrix3, Vector3};

use crate::forces::aero::{self, AeroCoefficients, Air, DefaultAero};
use crate::forces::internal::{self, Inputs, Internal};
use crate::forces::tyre::{self, Contact, TyreForces, TyreParams, Wheel};
use crate::integrate::State;

/// The road surface under a horizontal position.
pub trait Road {
    /// A point of the road and its unit normal near (x, y).
    fn patch(&self, x: f64, y: f64) -> (Vector3<f64>, Vector3<f64>);

    /// The patch when it is the same everywhere (a level plane), so that
    /// callers need not locate the wheels first.
    fn everywhere(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        None
    }
}

/// A flat, level road at z = 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct FlatRoad;

impl Road for FlatRoad {
    fn patch(&self, x: f64, y: f64) -> (Vector3<f64>, Vector3<f64>) {
        (Vector3::new(x, y, 0.0), Vector3::z())
    }

    fn everywhere(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        Some((Vector3::zeros(), Vector3::z()))
    }
}

/// The racebike with its force-element parameters.
#[derive(Clone, Debug)]
pub struct Bike {
    /// Generated equations and multibody parameters.
    pub model: Model,
    /// Rear tyre.
    pub tyre_h: TyreParams,
    /// Front tyre.
    pub tyre_v: TyreParams,
    /// Suspension, steering damper, brakes.
    pub internal: Internal,
    /// Aerodynamic coefficient curves.
    pub aero: AeroCoefficients,
    /// Ambient air.
    pub air: Air,
}

/// Everything the forces were made of at one instant (for telemetry and truth).
#[derive(Clone, Debug)]
pub struct Loads {
    /// Total generalized force besides q_app and q_gyro (without gravity
    /// from [`Bike::applied_loads`]).
    pub q: [f64; N_Z],
    /// Its gravitational part (for energy balances; zero from
    /// [`Bike::applied_loads`]).
    pub q_grav: [f64; N_Z],
    /// Rear contact.
    pub contact_h: Contact,
    /// Front contact.
    pub contact_v: Contact,
    /// Rear tyre forces.
    pub tyre_h: TyreForces,
    /// Front tyre forces.
    pub tyre_v: TyreForces,
    /// Aerodynamic load.
    pub aero: aero::AeroLoad,
}

/// The force-element parameters shipped with the racebike spec.
pub const FORCES_FILE: &str = include_str!("../../model-spec/racebike-forces.toml");
/// How diagnostics name [`FORCES_FILE`].
pub const FORCES_LABEL: &str = "model-spec/racebike-forces.toml";

/// [`FORCES_FILE`], parsed once per process (the bike, the rider, the
/// logger and the identification all read it).
pub fn shipped_forces() -> Result<&'static ParamFile, &'static model_spec::SpecError> {
    static PARSED: std::sync::OnceLock<Result<ParamFile, Box<model_spec::SpecError>>> =
        std::sync::OnceLock::new();
    ParamFile::parse_once(&PARSED, FORCES_FILE, FORCES_LABEL)
}

impl Bike {
    /// The racebike with the parameters of `model-spec/racebike-forces.toml`.
    pub fn from_file(f: &ParamFile) -> Result<Bike, Box<model_spec::SpecError>> {
        Bike::from_file_and_model(f, Model::default())
    }

    /// The racebike of `model` (its multibody parameters) with the force
    /// elements of `f`.
    pub fn from_file_and_model(
        f: &ParamFile,
        model: Model,
    ) -> Result<Bike, Box<model_spec::SpecError>> {
        let p = model.params();
        Ok(Bike {
            tyre_h: TyreParams::from_file(f, "H", p.r_H())?,
            tyre_v: TyreParams::from_file(f, "V", p.r_V())?,
            internal: Internal::from_file(f)?,
            aero: AeroCoefficients::Default(DefaultAero::from_file(f)?),
            air: Air {
                temperature: f.get("air_temperature", "K")?,
                pressure: f.get("air_pressure", "Pa")?,
                wind: Vector3::new(f.get("wind_east", "m/s")?, f.get("wind_north", "m/s")?, 0.0),
            },
            model,
        })
    }

    /// The built-in racebike.
    pub fn default_racebike() -> Bike {
        let f = shipped_forces().expect("shipped parameter file is valid (tested)");
        Bike::from_file(f).expect("shipped parameter file is complete (tested)")
    }

    /// The static geometry of the bike's model (computed, not cached: a
    /// few dozen generated evaluations).
    pub fn static_geometry(&self) -> crate::geometry::StaticGeometry {
        crate::geometry::StaticGeometry::of(&self.model)
    }

    /// Swingarm pivot to rear axle, m (what the logger's rear stroke is
    /// converted with).
    pub fn swingarm_length(&self) -> f64 {
        self.static_geometry().swingarm_length
    }

    /// All generalized forces at a state with the rider's inputs.
    pub fn loads(&self, s: &State, u: &Inputs, road: &dyn Road) -> Loads {
        let mut l = self.applied_loads(s, u, road);
        racebike::q_grav(&self.model, &s.y, &mut l.q_grav);
        for j in 0..N_Z {
            l.q[j] += l.q_grav[j];
        }
        l
    }

    /// [`Bike::loads`] without gravity (`q` holds tyres, aerodynamics and
    /// the internal forces; `q_grav` is zero): for the integrator that
    /// takes gravity from the fused dynamics (`integrate::Gravity::Added`).
    pub fn applied_loads(&self, s: &State, u: &Inputs, road: &dyn Road) -> Loads {
        let m = &self.model;
        let (y, z) = (&s.y, &s.z);
        let contact = |w: Wheel, p: &TyreParams, centre: fn(&Model, &[f64; N_Y], &mut [f64; 3])| {
            let (point, normal) = road.everywhere().unwrap_or_else(|| {
                let mut c = [0.0; 3];
                centre(m, y, &mut c);
                road.patch(c[0], c[1])
            });
            tyre::contact(m, y, z, w, p, &point, &normal)
        };
        // Built in place: the contacts (with their 3 x 11 Jacobians) are
        // not moved between structs on the way out.
        let mut l = Loads {
            q: [0.0; N_Z],
            q_grav: [0.0; N_Z],
            contact_h: contact(Wheel::Rear, &self.tyre_h, racebike::f_rH1I),
            contact_v: contact(Wheel::Front, &self.tyre_v, racebike::f_rV1I),
            tyre_h: TyreForces::default(),
            tyre_v: TyreForces::default(),
            aero: aero::AeroLoad::default(),
        };
        l.tyre_h = tyre::forces(&self.tyre_h, &l.contact_h);
        l.tyre_v = tyre::forces(&self.tyre_v, &l.contact_v);
        let mut q = [0.0; N_Z];
        for (c, f) in [(&l.contact_h, &l.tyre_h), (&l.contact_v, &l.tyre_v)] {
            let qt = tyre::generalized(c, f);
            for j in 0..N_Z {
                q[j] += qt[j];
            }
        }
        // Aerodynamics at C1, with the lean relative to the rear contact's
        // road normal (the patch axes made once for both).
        let mut a = [[0.0; 3]; 3];
        racebike::f_AIC(m, y, &mut a);
        let a_ic = Matrix3::from_fn(|i, j| a[i][j]);
        let a_ip = aero::patch_axes(&a_ic, &l.contact_h.axes[2]);
        let lean = lean_in_patch(&a_ic, &a_ip);
        let l_ref = (l.contact_v.point - l.contact_h.point).norm();
        l.aero = aero::load_in_patch(
            &self.aero,
            &self.air,
            &a_ic,
            &a_ip,
            &Vector3::new(z[0], z[1], z[2]),
            lean,
            l_ref,
        );
        let qa = aero::generalized(&l.aero);
        let qi = internal::generalized(&self.internal, y, z, u);
        for j in 0..N_Z {
            q[j] += qa[j] + qi[j];
        }
        l.q = q;
        l
    }

    /// The moment of the front tyre's longitudinal force about the steering
    /// axis (positive about the axis as the steering torque is, N m), at the
    /// state `s` the loads `l` were made at: the pull a rider feels at the
    /// bars on the brakes in a corner. Upright the contact lies on the
    /// axis's plane and the moment vanishes; leaned, the toroidal crown
    /// puts the contact beside the axis (42 mm at 36 deg), and 1,453 N of
    /// braking turns the steering by 60 N m.
    pub fn front_fx_steer_moment(&self, s: &State, l: &Loads) -> f64 {
        let m = &self.model;
        let mut head = [0.0; 3];
        racebike::f_rC2I(m, &s.y, &mut head);
        let mut a = [[0.0; 3]; 3];
        racebike::f_AIG(m, &s.y, &mut a);
        // The steering axis is G's z axis through the steering head C2.
        let axis = Vector3::new(a[0][2], a[1][2], a[2][2]);
        let c = &l.contact_v;
        let arm = c.point - Vector3::from(head);
        l.tyre_v.fx * arm.cross(&c.axes[0]).dot(&axis)
    }
}

/// Lean angle of the chassis relative to a road normal: the rotation about
/// the patch x axis that brings the normal onto the chassis z axis
/// (positive: leaning right, DIN ISO 8855).
pub fn lean_angle(a_ic: &Matrix3<f64>, n: &Vector3<f64>) -> f64 {
    lean_in_patch(a_ic, &aero::patch_axes(a_ic, n))
}

/// [`lean_angle`] in the road-patch axes `a_ip` already made ([`aero::patch_axes`]).
fn lean_in_patch(a_ic: &Matrix3<f64>, a_ip: &Matrix3<f64>) -> f64 {
    // Only e_z's y and z in patch axes are needed.
    let c = a_ic.column(2);
    let (ey, ez) = (a_ip.column(1).dot(&c), a_ip.column(2).dot(&c));
    (-ey).atan2(ez)
}

/// The chassis's lean angle at coordinates `y` relative to road normal
/// `n` ([`lean_angle`] of the generated `A_IC`), rad.
pub fn chassis_lean(m: &Model, y: &[f64; N_Y], n: &Vector3<f64>) -> f64 {
    let mut a = [[0.0; 3]; 3];
    racebike::f_AIC(m, y, &mut a);
    lean_angle(&Matrix3::from_fn(|i, j| a[i][j]), n)
}
