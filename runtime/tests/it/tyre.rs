//! Tyre force element: TMsimple and slips against the thesis equations,
//! contact kinematics of the generated geometry, friction ellipse, and the
//! generalized force's power.

use generated::racebike::Model;
use nalgebra::Vector3;
use runtime::forces::tyre::{self, Contact, TyreParams, Wheel};

use crate::common::root;

fn params(id: &str) -> TyreParams {
    let f = model_spec::paramfile::ParamFile::parse(
        &std::fs::read_to_string(root("model-spec/racebike-forces.toml")).unwrap(),
        "racebike-forces.toml",
    )
    .unwrap();
    let r0 = if id == "H" {
        0.215 + 0.114
    } else {
        0.215 + 0.082
    };
    TyreParams::from_file(&f, id, r0).unwrap()
}

#[test]
fn tmsimple_has_its_slope_peak_and_saturation() {
    let p = params("H");
    let fz = 1500.0;
    let h = 1e-7;
    let slope = (tyre::tmsimple(&p, h, fz) - tyre::tmsimple(&p, -h, fz)) / (2.0 * h);
    assert!(
        (slope - p.dfx * fz).abs() < 1e-3 * p.dfx * fz,
        "initial slope dF_x: {slope}"
    );
    let peak = (1..20000)
        .map(|i| tyre::tmsimple(&p, i as f64 * 1e-4, fz))
        .fold(0.0, f64::max);
    assert!(
        (peak - p.fx_max * fz).abs() < 1e-3 * fz,
        "peak F_x,max: {peak}"
    );
    assert!(
        (tyre::tmsimple(&p, 50.0, fz) - p.fx_inf * fz).abs() < 1e-6 * fz,
        "saturation F_x,inf"
    );
    assert_eq!(tyre::tmsimple(&p, -0.05, fz), -tyre::tmsimple(&p, 0.05, fz));
    assert_eq!(tyre::tmsimple(&p, 0.0, fz), 0.0);
}

#[test]
fn slips_follow_eqs_3_43_to_3_47_and_stay_finite_at_standstill() {
    let re = 0.32;
    // Driving: r_e omega > v_x, Eq. 3.43 and 3.46.
    let (sx, sy) = tyre::slips(50.0, 1.0, 170.0, re, 0.5);
    assert!((sx - (re * 170.0 - 50.0) / (re * 170.0)).abs() < 1e-15);
    assert!((sy - 1.0 / (re * 170.0)).abs() < 1e-15);
    // Braking: Eq. 3.45 and 3.47; a locked wheel has slip -1.
    let (sx, sy) = tyre::slips(50.0, -2.0, 120.0, re, 0.5);
    assert!((sx - (re * 120.0 - 50.0) / 50.0).abs() < 1e-15 && (sy + 2.0 / 50.0).abs() < 1e-15);
    assert_eq!(tyre::slips(50.0, 0.0, 0.0, re, 0.5).0, -1.0);
    // A spinning wheel at standstill has drive slip 1; a resting one, 0.
    assert_eq!(tyre::slips(0.0, 0.0, 100.0, re, 0.5).0, 1.0);
    assert_eq!(tyre::slips(0.0, 0.0, 0.0, re, 0.5), (0.0, 0.0));
}

fn bike(z_c: f64, lean: f64, v: f64, spin: f64) -> ([f64; 12], [f64; 11]) {
    let mut y = [0.0; 12];
    y[2] = z_c;
    y[3] = (lean / 2.0).cos();
    y[4] = (lean / 2.0).sin();
    y[7] = (-12.0f64).to_radians();
    let mut z = [0.0; 11];
    z[0] = v;
    z[9] = spin;
    z[10] = spin;
    (y, z)
}

fn flat(m: &Model, y: &[f64; 12], z: &[f64; 11], w: Wheel, p: &TyreParams) -> Contact {
    tyre::contact(m, y, z, w, p, &Vector3::zeros(), &Vector3::z())
}

#[test]
fn contact_geometry_on_a_flat_road() {
    let m = Model::default();
    let (ph, pv) = (params("H"), params("V"));
    // Static pose with the rear contact 0.4475 m below C1: rear just touches,
    // the front contact is 4.9 mm above the road.
    let (y, z) = bike(0.4475, 0.0, 0.0, 0.0);
    let (h, v) = (
        flat(&m, &y, &z, Wheel::Rear, &ph),
        flat(&m, &y, &z, Wheel::Front, &pv),
    );
    assert!(
        h.deflection.abs() < 5e-5,
        "rear deflection {}",
        h.deflection
    );
    assert!(
        (v.deflection + 0.0049).abs() < 5e-5,
        "front deflection {}",
        v.deflection
    );
    assert_eq!(
        tyre::forces(&pv, &v).fz,
        0.0,
        "a tyre off the ground carries nothing"
    );
    // 10 mm lower: both loaded, with F_z = c_z * deflection at rest.
    let (y, z) = bike(0.4375, 0.0, 0.0, 0.0);
    let h = flat(&m, &y, &z, Wheel::Rear, &ph);
    let f = tyre::forces(&ph, &h);
    assert!((f.fz - ph.c_z * h.deflection).abs() < 1e-9 && (h.deflection - 0.01).abs() < 5e-5);
    assert!(
        (h.r_e - (ph.r0 - h.deflection / 3.0)).abs() < 1e-15,
        "Eq. 3.40"
    );
    assert!(
        h.point.z.abs() < 1e-12,
        "the deflected contact lies on the road"
    );
}

#[test]
fn free_rolling_wheels_have_no_slip_and_lean_gives_camber_thrust() {
    let m = Model::default();
    let ph = params("H");
    let v = 40.0;
    let (y, _) = bike(0.4375, 0.0, v, 0.0);
    let h0 = flat(&m, &y, &[0.0; 11], Wheel::Rear, &ph);
    let (y, z) = bike(0.4375, 0.0, v, v / h0.r_e);
    let h = flat(&m, &y, &z, Wheel::Rear, &ph);
    let f = tyre::forces(&ph, &h);
    assert!((h.v_x - v).abs() < 1e-12);
    assert!(f.slip_x.abs() < 0.01, "slip {}", f.slip_x);
    // The material point at the contact moves at v - r omega = v (1 - r/r_e).
    assert!((h.v_slip.0 - v * (1.0 - (ph.r0 - h.deflection) / h.r_e)).abs() < 1e-9);
    // Leaning right by 0.6 rad about the contact line: local lean +0.6, thrust to the right.
    let lean = 0.6;
    let (mut yl, zl) = bike(0.0, lean, v, v / h0.r_e);
    // Lower the bike so the rear wheel is 10 mm into the road again.
    let probe = flat(&m, &yl, &zl, Wheel::Rear, &ph);
    yl[2] -= 0.01 - probe.deflection;
    let hl = flat(&m, &yl, &zl, Wheel::Rear, &ph);
    assert!((hl.lean - lean).abs() < 1e-12, "local lean {}", hl.lean);
    assert!((hl.deflection - 0.01).abs() < 1e-9);
    let fl = tyre::forces(&ph, &hl);
    assert!(
        fl.fy < 0.0,
        "camber thrust points to the lean side (right, -y): {}",
        fl.fy
    );
}

#[test]
fn combined_forces_stay_inside_the_friction_ellipse() {
    let p = params("H");
    let (y, _) = bike(0.4375, 0.9, 30.0, 0.0);
    let m = Model::default();
    for k in 0..40 {
        let spin = 60.0 + 4.0 * k as f64; // from braking to spinning up
        let (mut y2, mut z) = (y, [0.0; 11]);
        z[0] = 30.0;
        z[10] = spin;
        let probe = flat(&m, &y2, &z, Wheel::Rear, &p);
        y2[2] -= 0.01 - probe.deflection;
        let c = flat(&m, &y2, &z, Wheel::Rear, &p);
        let f = tyre::forces(&p, &c);
        let fx0 = p.fx_max * f.fz;
        let fy0 = p.fy_max * f.fz;
        let e = (f.fx / fx0).powi(2) + (f.fy / fy0).powi(2);
        assert!(e <= 1.0 + 1e-12, "outside the ellipse: {e}");
        // Eq. 3.53-3.54: the lateral force is scaled by sqrt(1 - (F_x/F_x0)^2).
        let fy_alone = p.fy_max
            * f.fz
            * ((-f.fz * (p.k_y * c.lean + p.c_alpha * f.slip_angle)) / (p.fy_max * f.fz)).tanh();
        assert!((f.fy - (1.0 - (f.fx / fx0).powi(2)).sqrt() * fy_alone).abs() < 1e-9);
    }
}

#[test]
fn generalized_tyre_force_does_the_work_of_the_contact_force() {
    let m = Model::default();
    let p = params("V");
    let (mut y, mut z) = bike(0.43, 0.4, 35.0, 110.0);
    y[8] = 0.05;
    z[3] = 0.3;
    z[5] = -0.2;
    z[8] = 0.4;
    let probe = flat(&m, &y, &z, Wheel::Front, &p);
    y[2] -= 0.008 - probe.deflection;
    let c = flat(&m, &y, &z, Wheel::Front, &p);
    let f = tyre::forces(&p, &c);
    let q = tyre::generalized(&c, &f);
    let power_q: f64 = q.iter().zip(&z).map(|(a, b)| a * b).sum();
    let fv = c.axes[0] * f.fx + c.axes[1] * f.fy + c.axes[2] * f.fz;
    let mut v = [0.0; 3];
    generated::racebike::f_vV4I(
        &m,
        &y,
        &z,
        &[0.0, 0.0, 1.0],
        &[c.deflection.max(0.0)],
        &mut v,
    );
    let power_f = fv.dot(&Vector3::from(v)) + f.my * c.omega;
    assert!(
        (power_q - power_f).abs() < 1e-9 * power_f.abs().max(1.0),
        "{power_q} vs {power_f}"
    );
    assert!(f.fz > 0.0);
}

/// The fused generated tyre kinematics (`tyre_H4`/`tyre_V4`, used by the
/// force element) against the separate generated functions of the same
/// quantities, at deflected contacts on a tilted road and a leaning,
/// steering, pitching bike with spinning wheels.
#[test]
fn fused_tyre_kinematics_equal_the_separate_functions() {
    use generated::racebike as rb;
    let m = Model::default();
    let n = Vector3::new(0.05, -0.1, 1.0).normalize();
    let mut checked = 0;
    for (lean, steer, pitch, spin) in [
        (0.0, 0.0, 0.0, 60.0),
        (0.7, 0.1, -0.05, 90.0),
        (-0.9, -0.2, 0.08, 30.0),
    ] {
        let q = nalgebra::UnitQuaternion::from_euler_angles(lean, pitch, 0.3);
        let mut y = [0.0; 12];
        y[2] = 0.42;
        (y[3], y[4], y[5], y[6]) = (q.w, q.i, q.j, q.k);
        (y[7], y[8], y[9], y[10], y[11]) = (-0.2, steer, 0.03, 1.0, 2.0);
        let z = [
            30.0,
            1.0,
            -0.2,
            0.3,
            -0.1,
            0.4,
            0.2,
            -0.5,
            0.1,
            spin,
            spin * 1.1,
        ];
        for w in [Wheel::Rear, Wheel::Front] {
            let rear = w == Wheel::Rear;
            let p = params(if rear { "H" } else { "V" });
            // A road plane 10 mm above the undeformed contact: 10 mm deflection.
            let mut r0 = [0.0; 3];
            let contact_point = if rear { rb::f_rH4I } else { rb::f_rV4I };
            contact_point(&m, &y, &n.into(), &[0.0], &mut r0);
            let road = Vector3::from(r0) + n * 0.01;
            let c = tyre::contact(&m, &y, &z, w, &p, &road, &n);
            let s = [c.deflection];
            assert!((s[0] - 0.01).abs() < 1e-12);
            let (mut r, mut v, mut jac, mut vc, mut om, mut a, mut jw) = (
                [0.0; 3],
                [0.0; 3],
                [[0.0; 11]; 3],
                [0.0; 3],
                [0.0; 3],
                [[0.0; 3]; 3],
                [[0.0; 11]; 3],
            );
            let nn: [f64; 3] = n.into();
            if rear {
                rb::f_rH4I(&m, &y, &nn, &s, &mut r);
                rb::f_vH4I(&m, &y, &z, &nn, &s, &mut v);
                rb::J_vz_H4(&m, &y, &nn, &s, &mut jac);
                rb::f_vH1I(&m, &y, &z, &mut vc);
                rb::f_omIHH(&m, &y, &z, &mut om);
                rb::f_AIH(&m, &y, &mut a);
                rb::J_wz_H(&m, &y, &mut jw);
            } else {
                rb::f_rV4I(&m, &y, &nn, &s, &mut r);
                rb::f_vV4I(&m, &y, &z, &nn, &s, &mut v);
                rb::J_vz_V4(&m, &y, &nn, &s, &mut jac);
                rb::f_vV1I(&m, &y, &z, &mut vc);
                rb::f_omIVV(&m, &y, &z, &mut om);
                rb::f_AIV(&m, &y, &mut a);
                rb::J_wz_V(&m, &y, &mut jw);
            }
            let close = |x: f64, y: f64| (x - y).abs() < 1e-11 * (1.0 + y.abs());
            for i in 0..3 {
                assert!(close(c.point[i], r[i]), "contact point {i}");
                for k in 0..11 {
                    assert!(close(c.jacobian[i][k], jac[i][k]), "J[{i}][{k}]");
                }
            }
            let axle = Vector3::new(a[0][1], a[1][1], a[2][1]);
            let x_c = axle.cross(&n).normalize();
            let y_c = n.cross(&x_c);
            let v = Vector3::from(v);
            assert!(close(c.v_slip.0, v.dot(&x_c)) && close(c.v_slip.1, v.dot(&y_c)));
            assert!(close(c.deflection_rate, -v.dot(&n)));
            assert!(close(c.v_x, Vector3::from(vc).dot(&x_c)));
            assert!(close(c.omega, om[1]), "spin {} vs {}", c.omega, om[1]);
            for k in 0..11 {
                assert!(close(c.axle_jacobian[k], jw[1][k]), "axle Jacobian {k}");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
}
