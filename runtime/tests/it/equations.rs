//! The generated equations against the independent numeric route of
//! `reference` (nalgebra chain composition, dual-number
//! derivatives, literal Jourdain sums), at random states.

use generated::racebike::{self, Model};
use nalgebra::DMatrix;
use proptest::prelude::*;
use reference;
use runtime::evaluator::{Compiled, Evaluator};

use crate::common::{close, spec, state};

fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
    v.try_into().unwrap()
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn positions_velocities_and_rates_match_the_numeric_chain((y, z) in state()) {
        let spec = spec();
        let e = Compiled::default().evaluate(&y, &z);
        let r = reference::cog_positions(&spec, &y);
        let (v, w) = reference::velocities(&spec, &y, &z);
        for b in 0..6 {
            close(&e.r_cog[b], r[b].as_slice(), 1e-12, "r_cog");
            close(&e.v_cog[b], v[b].as_slice(), 1e-11, "v_cog");
            close(&e.omega[b], w[b].as_slice(), 1e-11, "omega");
        }
        for (i, (name, rp, vp)) in e.points.iter().enumerate() {
            close(rp, reference::point_position(&spec, &y, i).as_slice(), 1e-12, name);
            close(vp, reference::point_velocity(&spec, &y, &z, i).as_slice(), 1e-11, name);
        }
        close(&e.ydot, &reference::ydot(&spec, &y, &z), 1e-14, "ydot");
        let frames = reference::frames(&spec, &y);
        let yy: [f64; 12] = y.clone().try_into().unwrap();
        for (b, f) in racebike::BODY_ORIENTATIONS.iter().enumerate() {
            let mut a = [[0.0; 3]; 3];
            f(&Model::default(), &yy, &mut a);
            let want: Vec<f64> = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| frames[b].a[(i, j)]).collect();
            close(&a.concat(), &want, 1e-13, "A_IB");
        }
    }

    #[test]
    fn every_body_jacobian_matches_dual_numbers((y, z) in state()) {
        let spec = spec();
        let m = Model::default();
        let (yy, zz) = (arr::<12>(&y), arr::<11>(&z));
        let jz = reference::jacobians_z(&spec, &y);
        let jy = reference::jacobians_y(&spec, &y, &z);
        type Jz = fn(&Model, &[f64; 12], &mut [[f64; 11]; 3]);
        type Jy = fn(&Model, &[f64; 12], &[f64; 11], &mut [[f64; 12]; 3]);
        let fz: [(Jz, Jz); 6] = [
            (racebike::J_vz_C, racebike::J_wz_C), (racebike::J_vz_S, racebike::J_wz_S),
            (racebike::J_vz_G, racebike::J_wz_G), (racebike::J_vz_L, racebike::J_wz_L),
            (racebike::J_vz_H, racebike::J_wz_H), (racebike::J_vz_V, racebike::J_wz_V),
        ];
        let fy: [(Jy, Jy); 6] = [
            (racebike::J_vy_C, racebike::J_wy_C), (racebike::J_vy_S, racebike::J_wy_S),
            (racebike::J_vy_G, racebike::J_wy_G), (racebike::J_vy_L, racebike::J_wy_L),
            (racebike::J_vy_H, racebike::J_wy_H), (racebike::J_vy_V, racebike::J_wy_V),
        ];
        for b in 0..6 {
            let (mut a, mut c) = ([[0.0; 11]; 3], [[0.0; 11]; 3]);
            fz[b].0(&m, &yy, &mut a);
            fz[b].1(&m, &yy, &mut c);
            close(&a.concat(), &flat(&jz[b].0), 1e-11, "J_vz");
            close(&c.concat(), &flat(&jz[b].1), 1e-11, "J_wz");
            let (mut a, mut c) = ([[0.0; 12]; 3], [[0.0; 12]; 3]);
            fy[b].0(&m, &yy, &zz, &mut a);
            fy[b].1(&m, &yy, &zz, &mut c);
            for (ours, theirs, what) in [(&a, &jy[b].0, "J_vy"), (&c, &jy[b].1, "J_wy")] {
                // Columns of the position and joint coordinates compare directly.
                for k in (0..3).chain(7..12) {
                    close(&[ours[0][k], ours[1][k], ours[2][k]], theirs.column(k).as_slice(), 1e-10, what);
                }
                // The quaternion columns compare along tangents of the unit sphere,
                // the only directions ydot takes (the thesis quantities are not defined
                // off the sphere): the actual pdot and tangents built from the state.
                let p = nalgebra::Vector4::new(y[3], y[4], y[5], y[6]);
                let yd = reference::ydot(&spec, &y, &z);
                let a4 = nalgebra::Vector4::new(1.0, -2.0, 0.5, 3.0);
                let b4 = nalgebra::Vector4::new(-0.3, 0.7, 2.0, -1.0);
                let tangents = [nalgebra::Vector4::new(yd[3], yd[4], yd[5], yd[6]), a4 - p * p.dot(&a4), b4 - p * p.dot(&b4)];
                for t in tangents {
                    let dir = |mat: &dyn Fn(usize, usize) -> f64| -> Vec<f64> { (0..3).map(|i| (0..4).map(|k| mat(i, 3 + k) * t[k]).sum()).collect() };
                    close(&dir(&|i, k| ours[i][k]), &dir(&|i, k| theirs[(i, k)]), 1e-10, what);
                }
            }
        }
    }

    #[test]
    fn mass_matrix_and_forces_match_the_literal_jourdain_sums((y, z) in state()) {
        let spec = spec();
        let e = Compiled::default().evaluate(&y, &z);
        let d = reference::dynamics(&spec, &y, &z);
        close(&e.m.concat(), &flat(&d.m), 1e-11, "M");
        close(&e.q_app, d.q_app.as_slice(), 1e-10, "q_app");
        close(&e.q_gyro, d.q_gyro.as_slice(), 1e-10, "q_gyro");
        close(&e.q_grav, d.q_grav.as_slice(), 1e-11, "q_grav");
    }

    #[test]
    fn inverse_dynamics_matches_the_literal_jourdain_sums_times_the_acceleration(
        (y, z) in state(),
        zdot in proptest::collection::vec(-20.0..20.0f64, 11),
    ) {
        // The generated body-by-body form never builds M; the reference
        // builds M, q_app, q_gyro and q_grav from its own chain.
        let spec = spec();
        let d = reference::dynamics(&spec, &y, &z);
        let want = &d.m * nalgebra::DVector::from_column_slice(&zdot) - &d.q_app - &d.q_gyro - &d.q_grav;
        let (mut q, mut q_grav) = ([0.0; 11], [0.0; 11]);
        racebike::inverse_dynamics(&Model::default(), &arr(&y), &arr(&z), &arr(&zdot), &mut q, &mut q_grav);
        close(&q, want.as_slice(), 1e-10, "M zdot - q_app - q_gyro - q_grav");
        close(&q_grav, d.q_grav.as_slice(), 1e-11, "q_grav");
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_with_the_total_mass_block((y, z) in state()) {
        let e = Compiled::default().evaluate(&y, &z);
        let m = DMatrix::from_fn(11, 11, |i, j| e.m[i][j]);
        prop_assert!(m.clone().cholesky().is_some(), "M not positive definite at {y:?}");
        for i in 0..11 {
            for j in 0..11 {
                prop_assert_eq!(m[(i, j)], m[(j, i)]);
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                prop_assert_eq!(m[(i, j)], if i == j { 224.0 } else { 0.0 });
            }
        }
        // 1/2 z^T M z equals the sum of body kinetic energies from body velocities.
        let zv = nalgebra::DVector::from_vec(z.clone());
        let t_m = 0.5 * (zv.transpose() * &m * &zv)[0];
        let spec = spec();
        let (v, w) = reference::velocities(&spec, &y, &z);
        let t_b: f64 = (0..6)
            .map(|b| {
                let mass = spec.value(spec.bodies[b].mass);
                0.5 * mass * v[b].norm_squared() + 0.5 * w[b].dot(&(reference::inertia(&spec, b) * w[b]))
            })
            .sum();
        prop_assert!((t_m - t_b).abs() <= 1e-11 * t_b.max(1.0), "{t_m} vs {t_b}");
        prop_assert!((e.kinetic_energy - t_b).abs() <= 1e-11 * t_b.max(1.0));
    }

    #[test]
    fn tyre_contacts_are_wheel_material_points((y, z) in state(), n in prop::array::uniform3(-1.0..1.0f64), s in 0.0..0.02f64) {
        let spec = spec();
        let m = Model::default();
        let (yy, zz) = (arr::<12>(&y), arr::<11>(&z));
        let nn = {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-3);
            [n[0] / l, n[1] / l, n[2] / l]
        };
        type R = fn(&Model, &[f64; 12], &[f64; 3], &[f64; 1], &mut [f64; 3]);
        type V = fn(&Model, &[f64; 12], &[f64; 11], &[f64; 3], &[f64; 1], &mut [f64; 3]);
        type J = fn(&Model, &[f64; 12], &[f64; 3], &[f64; 1], &mut [[f64; 11]; 3]);
        let cases: [(usize, &str, &str, R, V, J); 2] = [
            (4, "r_cH", "rho_H", racebike::f_rH4I, racebike::f_vH4I, racebike::J_vz_H4),
            (5, "r_cV", "rho_V", racebike::f_rV4I, racebike::f_vV4I, racebike::J_vz_V4),
        ];
        let frames = reference::frames(&spec, &y);
        for (b, rc, rho, fr, fv, fj) in cases {
            let (rc, rho) = (spec.params[spec.param_index(rc).unwrap()].value, spec.params[spec.param_index(rho).unwrap()].value);
            let f = frames[b];
            let a = f.a.column(1).into_owned();
            let nv = nalgebra::Vector3::from(nn);
            let d = (nv - a * nv.dot(&a)).normalize();
            let p_ref = f.r - d * rc - nv * (rho - s);
            let mut p = [0.0; 3];
            fr(&m, &yy, &nn, &[s], &mut p);
            close(&p, p_ref.as_slice(), 1e-12, "contact point");
            // Velocity of the wheel-fixed point that coincides with the contact now.
            let body_offset = f.a.transpose() * (p_ref - f.r);
            let yd = reference::ydot(&spec, &y, &z);
            let yh: Vec<num_dual::Dual64> = y.iter().zip(&yd).map(|(a, b)| num_dual::Dual64::new(*a, *b)).collect();
            let fh = reference::frames(&spec, &yh)[b];
            let off = body_offset.map(num_dual::Dual64::from_re);
            let v_ref = (fh.r + fh.a * off).map(|e| e.eps);
            let mut v = [0.0; 3];
            fv(&m, &yy, &zz, &nn, &[s], &mut v);
            close(&v, v_ref.as_slice(), 1e-10, "contact material velocity");
            // The Jacobian reproduces the velocity (v is linear in z) column by column.
            let mut jac = [[0.0; 11]; 3];
            fj(&m, &yy, &nn, &[s], &mut jac);
            for k in 0..11 {
                let mut e = [0.0; 11];
                e[k] = 1.0;
                let mut col = [0.0; 3];
                fv(&m, &yy, &e, &nn, &[s], &mut col);
                close(&[jac[0][k], jac[1][k], jac[2][k]], &col, 1e-12, "J_vz contact");
            }
        }
    }
}

#[test]
fn spin_angles_do_not_enter_the_mass_matrix() {
    let m = Model::default();
    let mut y = [0.0; 12];
    y[3] = 1.0;
    y[7] = -0.2;
    let (mut a, mut b) = ([[0.0; 11]; 11], [[0.0; 11]; 11]);
    racebike::mass_matrix(&m, &y, &mut a);
    y[10] = 1.234;
    y[11] = -2.5;
    racebike::mass_matrix(&m, &y, &mut b);
    assert_eq!(a, b);
}

#[test]
fn aim_extraction_recovers_a_force_applied_at_c1() {
    // q = J_vz(C1)^T F + J_wz(C)^T M_C for a force F (inertial) and moment M_C
    // (chassis axes) at C1; the extraction must return them, rotated into the patch axes.
    let spec = spec();
    let m = Model::default();
    let y: [f64; 12] = [
        1.0, 2.0, 0.3, 0.9, 0.1, -0.3, 0.2, -0.2, 0.1, 0.02, 0.0, 0.0,
    ];
    let n = y[3..7].iter().map(|e| e * e).sum::<f64>().sqrt();
    let mut y = y;
    for e in &mut y[3..7] {
        *e /= n;
    }
    let f = nalgebra::Vector3::new(-310.0, 25.0, 120.0);
    let mc = nalgebra::Vector3::new(12.0, -40.0, 5.0);
    let mut q = [0.0; 11];
    q[..3].copy_from_slice(f.as_slice());
    q[3..6].copy_from_slice(mc.as_slice());
    let a_ip = nalgebra::Rotation3::from_euler_angles(0.0, 0.03, 0.7);
    let a_ip_rows: [f64; 9] = std::array::from_fn(|i| a_ip[(i / 3, i % 3)]);
    let (mut fi, mut m1, mut m0, mut fp, mut mp) =
        ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    racebike::aim_forces(
        &m, &y, &q, &a_ip_rows, &mut fi, &mut m1, &mut m0, &mut fp, &mut mp,
    );
    let a_ic = reference::quaternion_matrix([y[3], y[4], y[5], y[6]]);
    close(&fi, f.as_slice(), 1e-14, "F_I");
    close(&m1, mc.as_slice(), 1e-14, "M_C1");
    close(
        &fp,
        (a_ip.matrix().transpose() * f).as_slice(),
        1e-13,
        "F_p",
    );
    close(
        &mp,
        (a_ip.matrix().transpose() * a_ic * mc).as_slice(),
        1e-13,
        "M_p",
    );
    // Eq. 4.46: about C0 the moment gains r_C0C1 x F_C.
    let c0 = nalgebra::Vector3::from(spec.vec3(&spec.bodies[0].cog));
    close(
        &m0,
        (mc + (-c0).cross(&(a_ic.transpose() * f))).as_slice(),
        1e-13,
        "M_C0",
    );
}
