//! Solving `M(y) zdot = q` for the generalized accelerations: the hot inner
//! solve of the forward simulation (four per RK4 step).
//!
//! The racebike's mass matrix has a diagonal block that needs no
//! factorisation: the three translational velocities of C1 (chassis axes:
//! `m I`) and the two wheel spins (each wheel symmetric about its axle:
//! `Theta_yy`, coupled to the chassis, swingarm and steering rates only)
//! are uncoupled among themselves. The generator reads that block off the
//! symbolic M (`racebike::M_DIAGONAL`, structural zeros) and this module
//! takes it from there. Eliminating those five first leaves a 6x6 Schur
//! complement for the chassis rates, swingarm, steering and fork, so the
//! factorisation's serial chain (one division per column in the
//! square-root-free L D L^T form) is 6 long instead of 11 (the chain, not
//! the flops, bounds an 11x11 factorisation at this size). The block is
//! still checked on every call (ten comparisons, a guard on the table);
//! a matrix that couples them takes the full factorisation instead.

use generated::racebike::{self, N_Z};

/// Velocities whose block of M is structurally diagonal, from the generated
/// tables (for the racebike u, v, w of C1 and the wheel spins).
const PIVOTS: [usize; NP] = racebike::M_DIAGONAL;
/// The rest (chassis rates, swingarm, steering, fork).
const REST: [usize; NR] = racebike::M_REST;
const NP: usize = racebike::M_DIAGONAL.len();
const NR: usize = racebike::M_REST.len();

/// Solves `m x = b` in place (`b` becomes x) for a symmetric positive
/// definite `m`, eliminating the diagonal block of `racebike::M_DIAGONAL` first when it
/// is diagonal; false when `m` is not positive definite. `m` is left as it
/// was.
pub fn solve(m: &[[f64; N_Z]; N_Z], b: &mut [f64; N_Z]) -> bool {
    if !pivots_uncoupled(m) {
        let mut full = *m;
        return cholesky_solve(&mut full, b);
    }
    let mut inv = [0.0; NP];
    for (k, &i) in PIVOTS.iter().enumerate() {
        if !(m[i][i] > 0.0) {
            return false;
        }
        inv[k] = 1.0 / m[i][i];
    }
    // Schur complement S = M_rr - M_rp diag(1/p) M_pr and c = b_r - M_rp b_p / p.
    let mut s = [[0.0; NR]; NR];
    let mut c = [0.0; NR];
    for (a, &r) in REST.iter().enumerate() {
        let w: [f64; NP] = std::array::from_fn(|k| m[r][PIVOTS[k]] * inv[k]);
        for (bb, &q) in REST.iter().enumerate().take(a + 1) {
            let mut v = m[r][q];
            for (k, &p) in PIVOTS.iter().enumerate() {
                v -= w[k] * m[p][q];
            }
            s[a][bb] = v;
        }
        let mut v = b[r];
        for (k, &p) in PIVOTS.iter().enumerate() {
            v -= w[k] * b[p];
        }
        c[a] = v;
    }
    if !cholesky_solve(&mut s, &mut c) {
        return false;
    }
    // Back-substitute the eliminated velocities: x_p = (b_p - M_pr x_r) / p.
    for (k, &p) in PIVOTS.iter().enumerate() {
        let mut v = b[p];
        for (a, &r) in REST.iter().enumerate() {
            v -= m[p][r] * c[a];
        }
        b[p] = v * inv[k];
    }
    for (a, &r) in REST.iter().enumerate() {
        b[r] = c[a];
    }
    true
}

/// True when the block of M on [`PIVOTS`] has no off-diagonal entry.
fn pivots_uncoupled(m: &[[f64; N_Z]; N_Z]) -> bool {
    PIVOTS.iter().enumerate().all(|(k, &i)| {
        PIVOTS[k + 1..]
            .iter()
            .all(|&j| m[i][j] == 0.0 && m[j][i] == 0.0)
    })
}

/// Solves `m x = b` in place for a symmetric positive definite `m` by the
/// square-root-free Cholesky factorisation `m = L D L^T` (its strict lower
/// triangle is overwritten by L, `b` by x); false when `m` is not positive
/// definite (a pivot of D not positive). Without square roots the serial
/// chain per column is one division. Written out for fixed sizes:
/// nalgebra's generic static Cholesky plus the copy into its matrix type
/// took a quarter of a race's run time (perf, Sepang lap), this ~4x less.
pub fn cholesky_solve<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) -> bool {
    let mut inv_d = [0.0; N];
    let mut d = [0.0; N];
    for j in 0..N {
        // v_k = L_jk d_k, shared by the pivot and the column below it.
        let mut v = [0.0; N];
        let mut dj = m[j][j];
        for k in 0..j {
            v[k] = m[j][k] * d[k];
            dj -= m[j][k] * v[k];
        }
        if !(dj > 0.0) {
            return false;
        }
        d[j] = dj;
        inv_d[j] = 1.0 / dj;
        for i in j + 1..N {
            let mut a = m[i][j];
            for k in 0..j {
                a -= m[i][k] * v[k];
            }
            m[i][j] = a * inv_d[j];
        }
    }
    // L y = b, D z = y, L^T x = z (L has a unit diagonal).
    for i in 0..N {
        let mut v = b[i];
        for k in 0..i {
            v -= m[i][k] * b[k];
        }
        b[i] = v;
    }
    for i in 0..N {
        b[i] *= inv_d[i];
    }
    for i in (0..N).rev() {
        let mut v = b[i];
        for k in i + 1..N {
            v -= m[k][i] * b[k];
        }
        b[i] = v;
    }
    true
}
