//! The constrained dynamics in minimal speeds, Kane's way: the velocity
//! constraints `B z = 0` solved for `NC` dependent speeds in terms of the
//! `NU = NZ - NC` independent ones `u`, so `z = N(y) u`, and the equations
//! of motion projected on the independent directions,
//!
//! ```text
//! (N^T M N) udot = N^T (q + q_ext - M zdot_p),   zdot = N udot + zdot_p,
//! ```
//!
//! with `zdot_p` the dependent accelerations the velocity term `b` asks
//! (`B zdot_p + b = 0`, zero in the independent slots). Kane's equations
//! are these (Kane and Levinson 1985, Ch. 6: generalized active and inertia
//! forces for the independent speeds, the nonholonomic partial velocities
//! the columns of `N`).
//!
//! Everything is symbolic, so a whole right-hand side (`kane_dynamics`:
//! ydot and udot from y and u) is one flat program like the rest: the
//! elimination is Gauss-Jordan with its pivots fixed at generation time, the
//! structural zeros and unit entries of `B` (a root's own translational
//! speeds in its wheel's rolling rows) fold away, and the `NU x NU` system
//! is solved by a symbolic LDL^T. The velocity constraints hold by
//! construction; only the holonomic residuals `phi(y)` drift with the
//! integration error, for the runtime to correct.
//!
//! The independent speeds are those the spec names (`[model]
//! independent_speeds`), else chosen by complete pivoting on `B` at the
//! spec's static pose (or, where `B` is rank deficient there, at a generic
//! pose): the best conditioned choice at the pose a model is written
//! about. The choice is listed in the generated docs and in
//! `KANE_INDEPENDENT`. A fixed choice is singular where det B_d passes
//! zero; `kane_dynamics` returns the pivots' product for the runtime to
//! watch.

use rustc_hash::FxHashMap;

use super::{ModelBuilder, vector};
use crate::expr::{Graph, Id};
use crate::program::{FnDef, Input};

/// One step of the recorded Gauss-Jordan elimination, replayed on the
/// velocity term `b` once `b` is written in the independent speeds.
enum RowOp {
    /// row[r] *= inv
    Scale(usize, Id),
    /// row[r] -= f * row[p]
    Sub(usize, usize, Id),
}

impl ModelBuilder<'_> {
    /// `kane_speeds` and `kane_dynamics`, given the constraint matrix `jac`
    /// (`NC x NZ`) and velocity term `bias` of the constraints; nothing when
    /// the constraints are dependent (no dependent speeds can be chosen).
    pub(super) fn kane_definitions(
        &self,
        g: &mut Graph,
        defs: &mut Vec<FnDef>,
        jac: &[Vec<Id>],
        bias: &[Id],
    ) {
        let nz = self.kin.z.len();
        let Some(pivots) = self.choose_pivots(g, jac) else {
            return;
        };
        let dependent: Vec<usize> = pivots.iter().map(|&(_, c)| c).collect();
        let independent: Vec<usize> = (0..nz).filter(|i| !dependent.contains(i)).collect();
        let z_names = self.spec.rate_names();
        let u_names: Vec<String> = independent.iter().map(|&i| z_names[i].clone()).collect();
        let u: Vec<Id> = u_names
            .iter()
            .map(|n| g.new_var(format!("u_{n}")))
            .collect();
        let q_ext: Vec<Id> = z_names
            .iter()
            .map(|n| g.new_var(format!("q_ext_{n}")))
            .collect();

        // Gauss-Jordan on B with the chosen pivots, recorded for b.
        let mut a: Vec<Vec<Id>> = jac.to_vec();
        let mut ops = Vec::new();
        let (zero, one) = (g.zero(), g.one());
        // The product of the pivots: det B_d up to the sign of the row
        // order, which is fixed; the runtime watches its sign.
        let mut det = one;
        for &(r, c) in &pivots {
            det = g.mul(det, a[r][c]);
            let inv = g.div(one, a[r][c]);
            for j in 0..nz {
                a[r][j] = if j == c { one } else { g.mul(a[r][j], inv) };
            }
            ops.push(RowOp::Scale(r, inv));
            for other in 0..a.len() {
                let f = a[other][c];
                if other == r || g.is_zero(f) {
                    continue;
                }
                for j in 0..nz {
                    a[other][j] = if j == c {
                        zero
                    } else {
                        let t = g.mul(f, a[r][j]);
                        g.sub(a[other][j], t)
                    };
                }
                ops.push(RowOp::Sub(other, r, f));
            }
        }
        // N: z = N u; the dependent rows are -(eliminated B) on the
        // independent columns.
        let mut n = vec![vec![zero; u.len()]; nz];
        for (j, &i) in independent.iter().enumerate() {
            n[i][j] = one;
        }
        for &(r, c) in &pivots {
            for (j, &i) in independent.iter().enumerate() {
                n[c][j] = g.neg(a[r][i]);
            }
        }
        let z_of_u: Vec<Id> = n
            .iter()
            .map(|row| {
                let t: Vec<Id> = row
                    .iter()
                    .zip(&u)
                    .map(|(&nij, &uj)| g.mul(nij, uj))
                    .collect();
                g.sum(t)
            })
            .collect();
        let subs: FxHashMap<u32, Id> = self
            .kin
            .z
            .iter()
            .zip(&z_of_u)
            .map(|(&v, &e)| (g.var_index(v).expect("z are variables"), e))
            .collect();

        // zdot_p = -B_d^-1 b in the dependent slots, b at z = N u.
        let mut b = g.substitute(bias, &subs);
        for op in &ops {
            match *op {
                RowOp::Scale(r, inv) => b[r] = g.mul(b[r], inv),
                RowOp::Sub(r, p, f) => {
                    let t = g.mul(f, b[p]);
                    b[r] = g.sub(b[r], t);
                }
            }
        }
        let mut zdot_p = vec![zero; nz];
        for &(r, c) in &pivots {
            zdot_p[c] = g.neg(b[r]);
        }

        // M, q = q_app + q_gyro + q_grav + q_ext at z = N u.
        let dynamics = defs
            .iter()
            .find(|d| d.name == "dynamics")
            .expect("the dynamics are defined before the constraints");
        let m_upper = &dynamics.outputs[0].entries;
        let m = |i: usize, j: usize| m_upper[i.min(j) * nz + i.max(j)];
        let q_parts: Vec<Id> = dynamics.outputs[1..4]
            .iter()
            .flat_map(|o| o.entries.clone())
            .collect();
        let q_parts = g.substitute(&q_parts, &subs);
        let q: Vec<Id> = (0..nz)
            .map(|i| {
                let t = [q_parts[i], q_parts[nz + i], q_parts[2 * nz + i], q_ext[i]];
                g.sum(t)
            })
            .collect();
        // M N, then M_r = N^T (M N) and f_r = N^T q - (M N)^T zdot_p (M
        // symmetric; zdot_p is zero in the independent slots).
        let nu = u.len();
        let mn: Vec<Vec<Id>> = (0..nz)
            .map(|i| {
                (0..nu)
                    .map(|j| {
                        let t: Vec<Id> = (0..nz).map(|k| g.mul(m(i, k), n[k][j])).collect();
                        g.sum(t)
                    })
                    .collect()
            })
            .collect();
        let mut m_r = vec![vec![zero; nu]; nu];
        for a_ in 0..nu {
            for b_ in a_..nu {
                let t: Vec<Id> = (0..nz).map(|k| g.mul(n[k][a_], mn[k][b_])).collect();
                m_r[a_][b_] = g.sum(t);
                m_r[b_][a_] = m_r[a_][b_];
            }
        }
        let f_r: Vec<Id> = (0..nu)
            .map(|j| {
                let t: Vec<Id> = (0..nz).map(|k| g.mul(n[k][j], q[k])).collect();
                let nq = g.sum(t);
                let t: Vec<Id> = dependent
                    .iter()
                    .map(|&c| g.mul(mn[c][j], zdot_p[c]))
                    .collect();
                let mz = g.sum(t);
                g.sub(nq, mz)
            })
            .collect();
        let udot = ldlt_solve(g, &m_r, &f_r);
        let ydot = self.ydot(g);
        let ydot = g.substitute(&ydot, &subs);

        let chosen = format!(
            "independent speeds u = ({}); dependent ({})",
            u_names.join(", "),
            dependent
                .iter()
                .map(|&i| z_names[i].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let u_in = Input {
            name: "u".into(),
            doc: format!("{chosen} [SI, as z]"),
            vars: u.clone(),
        };
        let q_in = Input {
            name: "q_ext".into(),
            doc: "generalized forces added to q (a steer torque, a push), as z, SI".into(),
            vars: q_ext,
        };
        let y = &self.y_in;
        defs.push(self.def(
            "kane_speeds".into(),
            format!("All generalized velocities z = N(y) u from the independent ones, so that B z = 0 ({chosen})."),
            "Kane and Levinson (1985) Sec. 6.2: the dependent speeds from the velocity constraints",
            vec![y.clone(), u_in.clone()],
            vec![vector("z", "generalized velocities, as z, SI", z_of_u)],
        ));
        defs.push(self.def(
            "kane_dynamics".into(),
            format!("Constrained right-hand side in minimal speeds: ydot and udot from (N^T M N) udot = N^T (q + q_ext - M zdot_p), z = N u, B zdot_p + b = 0 ({chosen})."),
            "Kane and Levinson (1985) Sec. 6.3, Kane's equations for nonholonomic systems; Sec. 4.5.6-4.5.7",
            vec![y.clone(), u_in, q_in],
            vec![
                vector("ydot", "time derivative of y", ydot),
                vector("udot", "time derivative of u, SI", udot),
                vector(
                    "det",
                    "product of the elimination's pivots, +-det B_d: through zero the independent speeds stop being independent",
                    vec![det],
                ),
            ],
        ));
    }

    /// The (row, column) pivots of the elimination: the dependent columns
    /// those the spec leaves when it names the independent speeds, else
    /// those of complete pivoting on `B` at the static pose (a generic pose
    /// where that is rank deficient), eliminated in the order
    /// [`sparse_order`] gives; None when `B` has dependent rows at both, or
    /// the spec's dependent columns are structurally singular.
    fn choose_pivots(&self, g: &Graph, jac: &[Vec<Id>]) -> Option<Vec<(usize, usize)>> {
        let spec = self.spec;
        let flat: Vec<Id> = jac.concat();
        let params = |k: u32| spec.params[k as usize].value;
        let (pose, quaternion_at) = crate::static_pose(spec);
        let pose: Vec<f64> = pose
            .iter()
            .map(|v| match v {
                crate::Value::Const(c) => *c,
                crate::Value::Param(n) => {
                    spec.params[spec.param_index(n).expect("a spec parameter")].value
                }
            })
            .collect();
        // A generic pose: every coordinate moved by a different small
        // amount (the quaternion kept unit).
        let mut generic = pose.clone();
        for (k, v) in generic.iter_mut().enumerate() {
            *v += 0.1 * (0.7 * k as f64 + 0.3).sin();
        }
        if let Some(at) = quaternion_at {
            let n = generic[at..at + 4]
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt();
            generic[at..at + 4].iter_mut().for_each(|e| *e /= n);
        }
        let var_of: FxHashMap<u32, usize> = self
            .kin
            .y
            .iter()
            .enumerate()
            .map(|(k, &v)| (g.var_index(v).expect("y are variables"), k))
            .collect();
        [pose, generic].into_iter().find_map(|y| {
            let vals = g.eval_many(&flat, &|v| var_of.get(&v).map_or(0.0, |&k| y[k]), &params);
            let nz = self.kin.z.len();
            let a: Vec<Vec<f64>> = vals.chunks(nz).map(|r| r.to_vec()).collect();
            let columns: Vec<usize> = if spec.independent_speeds.is_empty() {
                complete_pivots(a.clone())?.iter().map(|p| p.1).collect()
            } else {
                (0..nz)
                    .filter(|i| !spec.independent_speeds.contains(i))
                    .collect()
            };
            let structure = jac
                .iter()
                .map(|r| r.iter().map(|&e| Entry::of(g, e)).collect())
                .collect();
            sparse_order(a, structure, &columns)
        })
    }
}

/// What an entry of `B` is structurally.
#[derive(Clone, Copy, PartialEq)]
enum Entry {
    Zero,
    /// The literal 1 or -1: a pivot without a division.
    Unit,
    Other,
}

impl Entry {
    fn of(g: &Graph, e: Id) -> Entry {
        match g.as_const(e) {
            Some(0.0) => Entry::Zero,
            Some(v) if v.abs() == 1.0 => Entry::Unit,
            _ => Entry::Other,
        }
    }
}

/// The order in which to eliminate the dependent `columns` of `a` (values
/// at a pose, `structure` its symbolic pattern) so that the generated
/// elimination stays short: at each step the pivot with the fewest fill-ins
/// (Markowitz's count, (row nonzeros - 1) x (column nonzeros - 1)), a unit
/// pivot before others, among the entries at least a tenth of their
/// column's largest (threshold pivoting, for stability; any structural
/// nonzero where the column vanishes at this pose). None when no
/// structurally nonzero pivot is left: the columns cannot be solved for.
fn sparse_order(
    mut a: Vec<Vec<f64>>,
    mut structure: Vec<Vec<Entry>>,
    columns: &[usize],
) -> Option<Vec<(usize, usize)>> {
    let nc = a.first().map_or(0, |r| r.len());
    let mut rows: Vec<usize> = (0..a.len()).collect();
    let mut cols = columns.to_vec();
    let mut order = Vec::new();
    while !cols.is_empty() {
        let count = |s: &Vec<Vec<Entry>>, r: usize, c: usize| {
            let in_row = (0..nc).filter(|&j| s[r][j] != Entry::Zero).count();
            let in_col = rows.iter().filter(|&&o| s[o][c] != Entry::Zero).count();
            (in_row - 1) * (in_col - 1)
        };
        let mut best: Option<((usize, bool, f64), usize, usize)> = None;
        for &c in &cols {
            let largest = rows.iter().fold(0.0f64, |m, &r| m.max(a[r][c].abs()));
            for &r in &rows {
                if structure[r][c] == Entry::Zero || a[r][c].abs() < 0.1 * largest {
                    continue;
                }
                let key = (
                    count(&structure, r, c),
                    structure[r][c] != Entry::Unit,
                    -a[r][c].abs(),
                );
                if best.is_none_or(|(k, ..)| key < k) {
                    best = Some((key, r, c));
                }
            }
        }
        let (_, r, c) = best?;
        rows.retain(|&x| x != r);
        cols.retain(|&x| x != c);
        for &o in &rows {
            if structure[o][c] == Entry::Zero {
                continue;
            }
            let f = if a[r][c] == 0.0 {
                0.0
            } else {
                a[o][c] / a[r][c]
            };
            for j in 0..nc {
                a[o][j] -= f * a[r][j];
                if structure[r][j] != Entry::Zero {
                    structure[o][j] = Entry::Other;
                }
            }
            structure[o][c] = Entry::Zero;
        }
        order.push((r, c));
    }
    Some(order)
}

/// Pivots (row, column) of Gaussian elimination with complete pivoting; the
/// first of equal candidates in row, then column order. None when a pivot
/// falls below 1e-9 of the largest entry (dependent rows).
fn complete_pivots(mut a: Vec<Vec<f64>>) -> Option<Vec<(usize, usize)>> {
    let scale = a.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    let (nr, nc) = (a.len(), a.first().map_or(0, |r| r.len()));
    let mut rows: Vec<usize> = (0..nr).collect();
    let mut cols: Vec<usize> = (0..nc).collect();
    let mut pivots = Vec::new();
    for _ in 0..nr {
        let mut best = (0.0, 0, 0);
        for &r in &rows {
            for &c in &cols {
                // Strictly larger by a relative margin: ties keep the first.
                if a[r][c].abs() > best.0 * (1.0 + 1e-12) {
                    best = (a[r][c].abs(), r, c);
                }
            }
        }
        let (p, r, c) = best;
        if !(p > 1e-9 * scale) {
            return None;
        }
        rows.retain(|&x| x != r);
        cols.retain(|&x| x != c);
        for &o in &rows {
            let f = a[o][c] / a[r][c];
            for j in 0..nc {
                a[o][j] -= f * a[r][j];
            }
        }
        pivots.push((r, c));
    }
    Some(pivots)
}

/// x with `A x = f` for the symmetric positive definite `A`, by a symbolic
/// LDL^T (no square roots; one division per pivot).
fn ldlt_solve(g: &mut Graph, a: &[Vec<Id>], f: &[Id]) -> Vec<Id> {
    let n = f.len();
    let zero = g.zero();
    let one = g.one();
    let mut l = vec![vec![zero; n]; n];
    let mut d_inv = vec![zero; n];
    let mut d = vec![zero; n];
    for j in 0..n {
        let t: Vec<Id> = (0..j)
            .map(|k| {
                let ll = g.mul(l[j][k], l[j][k]);
                g.mul(ll, d[k])
            })
            .collect();
        let s = g.sum(t);
        d[j] = g.sub(a[j][j], s);
        d_inv[j] = g.div(one, d[j]);
        for i in j + 1..n {
            let t: Vec<Id> = (0..j)
                .map(|k| {
                    let ll = g.mul(l[i][k], l[j][k]);
                    g.mul(ll, d[k])
                })
                .collect();
            let s = g.sum(t);
            let e = g.sub(a[i][j], s);
            l[i][j] = g.mul(e, d_inv[j]);
        }
    }
    // L w = f, then x = L^-T D^-1 w.
    let mut w = f.to_vec();
    for i in 0..n {
        let t: Vec<Id> = (0..i).map(|k| g.mul(l[i][k], w[k])).collect();
        let s = g.sum(t);
        w[i] = g.sub(w[i], s);
    }
    let mut x: Vec<Id> = (0..n).map(|i| g.mul(w[i], d_inv[i])).collect();
    for i in (0..n).rev() {
        let t: Vec<Id> = (i + 1..n).map(|k| g.mul(l[k][i], x[k])).collect();
        let s = g.sum(t);
        x[i] = g.sub(x[i], s);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complete_pivoting_takes_the_largest_and_reports_dependence() {
        // Row 1 is twice row 0 plus nothing new: dependent.
        assert_eq!(
            complete_pivots(vec![vec![1.0, 2.0, 0.0], vec![2.0, 4.0, 0.0]]),
            None
        );
        let p = complete_pivots(vec![vec![1.0, 0.5, 0.0], vec![0.2, 3.0, 1.0]]).unwrap();
        // 3.0 first (row 1, column 1), then row 0's largest remaining entry
        // after elimination, column 0 (1 - 0.5 * 0.2 / 3 = 0.967 against
        // 0 - 0.5 / 3 = -0.167 in column 2).
        assert_eq!(p, vec![(1, 1), (0, 0)]);
    }

    #[test]
    fn ldlt_solves_a_symmetric_system() {
        let mut g = Graph::new(vec![]);
        let vals = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.2], [0.5, -0.2, 2.0]];
        let a: Vec<Vec<Id>> = vals
            .iter()
            .map(|r| r.iter().map(|&v| g.new_var(format!("{v}"))).collect())
            .collect();
        let f: Vec<Id> = (0..3).map(|i| g.new_var(format!("f{i}"))).collect();
        let x = ldlt_solve(&mut g, &a, &f);
        let fv = [1.0, -2.0, 0.5];
        let var = |k: u32| {
            let k = k as usize;
            if k < 9 { vals[k / 3][k % 3] } else { fv[k - 9] }
        };
        let xv = g.eval_many(&x, &var, &|_| 0.0);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| vals[i][j] * xv[j]).sum();
            assert!((r - fv[i]).abs() < 1e-14, "row {i}: {r} against {}", fv[i]);
        }
    }
}
