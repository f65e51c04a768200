//! The blocked mass-matrix solve against nalgebra's LU (an independent
//! factorisation) at random states, the fallback when the pivot block is
//! coupled, and the refusal of an indefinite matrix.

use generated::racebike::{self, Model, N_Y, N_Z};
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use runtime::mass_solve;

fn mass_matrix(y: &[f64]) -> [[f64; N_Z]; N_Z] {
    let y: [f64; N_Y] = y.try_into().unwrap();
    let mut mm = [[0.0; N_Z]; N_Z];
    racebike::mass_matrix(&Model::default(), &y, &mut mm);
    mm
}

fn lu_solve(m: &[[f64; N_Z]; N_Z], b: &[f64; N_Z]) -> [f64; N_Z] {
    let a = SMatrix::<f64, N_Z, N_Z>::from_fn(|i, j| m[i][j]);
    let x = a
        .lu()
        .solve(&SVector::<f64, N_Z>::from_column_slice(b))
        .unwrap();
    std::array::from_fn(|i| x[i])
}

/// Relative residual of a solution, |M x - b| / |b|.
fn residual(m: &[[f64; N_Z]; N_Z], x: &[f64; N_Z], b: &[f64; N_Z]) -> f64 {
    let r: f64 = (0..N_Z)
        .map(|i| {
            let mx: f64 = (0..N_Z).map(|j| m[i][j] * x[j]).sum();
            (mx - b[i]).powi(2)
        })
        .sum();
    r.sqrt() / b.iter().map(|v| v * v).sum::<f64>().sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn blocked_solve_equals_lu((y, z) in crate::common::state()) {
        let mm = mass_matrix(&y);
        // The generated M has the block structure the fast path needs:
        // translations and wheel spins uncoupled among themselves.
        for &i in &[0usize, 1, 2, 9, 10] {
            for &j in &[0usize, 1, 2, 9, 10] {
                if i != j {
                    prop_assert_eq!(mm[i][j], 0.0, "M[{}][{}]", i, j);
                }
            }
        }
        let b: [f64; N_Z] = std::array::from_fn(|i| z[i] * 37.0 + i as f64);
        let mut x = b;
        prop_assert!(mass_solve::solve(&mm, &mut x));
        let reference = lu_solve(&mm, &b);
        crate::common::close(&x, &reference, 1e-10, "x");
        prop_assert!(residual(&mm, &x, &b) < 1e-13);
    }
}

#[test]
fn a_coupled_pivot_block_takes_the_full_cholesky() {
    let mut mm = mass_matrix(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -0.2, 0.1, 0.01, 0.0, 0.0]);
    // An unbalanced rear wheel would couple its spin to the translations.
    mm[0][10] = 0.3;
    mm[10][0] = 0.3;
    let b: [f64; N_Z] = std::array::from_fn(|i| (i as f64 - 4.0) * 10.0);
    let mut x = b;
    assert!(mass_solve::solve(&mm, &mut x));
    assert!(residual(&mm, &x, &b) < 1e-13, "{}", residual(&mm, &x, &b));
    crate::common::close(&x, &lu_solve(&mm, &b), 1e-10, "x");
}

#[test]
fn an_indefinite_matrix_is_refused() {
    let mut mm = mass_matrix(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -0.2, 0.1, 0.01, 0.0, 0.0]);
    // A negative steering inertia in the 6x6 Schur complement.
    mm[7][7] = -1.0;
    let mut x = [1.0; N_Z];
    assert!(!mass_solve::solve(&mm, &mut x));
    let mut m2 = mm;
    m2[7][7] = 1.715;
    m2[9][9] = -0.4;
    assert!(!mass_solve::solve(&m2, &mut x));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn the_generated_diagonal_block_is_diagonal_and_maximal((y, _z) in crate::common::state()) {
        use generated::racebike::{M_DIAGONAL, M_REST};
        let yy: [f64; 12] = y.clone().try_into().unwrap();
        let mut m = [[0.0; 11]; 11];
        racebike::mass_matrix(&Model::default(), &yy, &mut m);
        for (k, &i) in M_DIAGONAL.iter().enumerate() {
            for &j in &M_DIAGONAL[k + 1..] {
                prop_assert_eq!(m[i][j], 0.0);
            }
        }
        // Every other velocity couples to a member before it (the block is
        // grown greedily in index order, so it is maximal in that order).
        for &r in &M_REST {
            prop_assert!(M_DIAGONAL.iter().any(|&i| i < r && m[i][r] != 0.0), "{}", r);
        }
        prop_assert_eq!(M_DIAGONAL.len() + M_REST.len(), 11);
    }
}
