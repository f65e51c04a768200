//! The dynamics terms of the Jourdain formulation: M, the inverse
//! dynamics, q_gyro, q_grav, q_app, ydot and the kinetic energy (thesis
//! Secs. 3.1.4, 4.5.6-4.5.7; the formulation is in the parent module).

use super::ModelBuilder;
use crate::expr::{Graph, Id};
use crate::kinematics::{combine, scalar};
use crate::linalg::V3;
use crate::program::Input;

impl ModelBuilder<'_> {
    pub(super) fn mass_weighted_columns(&self, g: &mut Graph) -> Vec<V3> {
        let nz = self.kin.z.len();
        (0..nz)
            .map(|j| {
                let mut acc = g.v_zero();
                for bk in &self.kin.bodies {
                    if !g.v_is_zero(&bk.jc[j]) {
                        let t = g.v_scale(bk.mass, &bk.jc[j]);
                        acc = g.v_add(&acc, &t);
                    }
                }
                acc
            })
            .collect()
    }

    pub(super) fn total_mass(&self, g: &mut Graph) -> Id {
        let ms: Vec<Id> = self.kin.bodies.iter().map(|b| b.mass).collect();
        g.sum(ms)
    }

    /// Number of leading z entries that are the root translation.
    pub(super) fn n_trans(&self) -> usize {
        if self.kin.floating { 3 } else { 0 }
    }

    pub(super) fn mass_matrix(&self, g: &mut Graph) -> Vec<Vec<Id>> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let zero = g.zero();
        let mut m = vec![vec![zero; nz]; nz];
        let m_tot = self.total_mass(g);
        let mj = self.mass_weighted_columns(g);
        // T_b J_w columns, shared between rows.
        let tj: Vec<Vec<V3>> = self
            .kin
            .bodies
            .iter()
            .map(|bk| bk.jw_w.iter().map(|c| g.mat_vec(&bk.inertia, c)).collect())
            .collect();
        for i in 0..nz {
            for j in i..nz {
                let e = if i < nt {
                    if j < nt {
                        if i == j { m_tot } else { zero }
                    } else {
                        let row = self.kin.a_ir[i];
                        g.dot(&row, &mj[j])
                    }
                } else {
                    let mut terms = Vec::new();
                    for (b, bk) in self.kin.bodies.iter().enumerate() {
                        let d = g.dot(&bk.jc[i], &bk.jc[j]);
                        if !g.is_zero(d) {
                            terms.push(g.mul(bk.mass, d));
                        }
                        let r = g.dot(&bk.jw_w[i], &tj[b][j]);
                        terms.push(r);
                    }
                    g.sum(terms)
                };
                m[i][j] = e;
                m[j][i] = e;
            }
        }
        m
    }

    /// `M zdot - q_app - q_gyro - q_grav` with `zdot` a new input, the
    /// inertia term body by body: with the CoG acceleration columns
    /// `a_b = sum_j J_c,b[j] zdot_j` and `alpha_b = sum_j J_w,b[j] zdot_j`,
    /// row i is `sum_b m_b J_c,b[i] . (a_b + a_0) + J_w,b[i] . T_b alpha_b`
    /// (`a_0` the root's translational acceleration in root axes); the
    /// root-translation rows are `m zdot_i + A_IR[i] . sum_b m_b a_b`. The
    /// same numbers as [`Self::mass_matrix`] times zdot, at about a third
    /// of the operations: M itself is never formed.
    pub(super) fn inverse_dynamics(
        &self,
        g: &mut Graph,
        q_app: &[Id],
        q_gyro: &[Id],
        q_grav: &[Id],
    ) -> (Input, Vec<Id>) {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let zdot: Vec<Id> = (0..nz).map(|i| g.new_var(format!("zdot{i}"))).collect();
        let input = Input {
            name: "zdot".into(),
            doc: "time derivative of z, SI (same order and axes as z)".into(),
            vars: zdot.clone(),
        };
        // Root acceleration in root axes: A_IR^T zdot[0..3].
        let mut a0 = g.v_zero();
        for j in 0..nt {
            let row = self.kin.a_ir[j];
            let t = g.v_scale(zdot[j], &row);
            a0 = g.v_add(&a0, &t);
        }
        let per_body: Vec<(V3, V3, V3)> = self
            .kin
            .bodies
            .iter()
            .map(|bk| {
                let a = combine(g, &bk.jc, &zdot);
                let alpha = combine(g, &bk.jw_w, &zdot);
                let t_alpha = g.mat_vec(&bk.inertia, &alpha);
                let total = g.v_add(&a, &a0);
                (a, total, t_alpha)
            })
            .collect();
        let m_tot = self.total_mass(g);
        let mut m_a = g.v_zero();
        for (bk, (a, _, _)) in self.kin.bodies.iter().zip(&per_body) {
            let t = g.v_scale(bk.mass, a);
            m_a = g.v_add(&m_a, &t);
        }
        let q = (0..nz)
            .map(|i| {
                let inertia = if i < nt {
                    let own = g.mul(m_tot, zdot[i]);
                    let row = self.kin.a_ir[i];
                    let rest = g.dot(&row, &m_a);
                    g.add(own, rest)
                } else {
                    let mut terms = Vec::new();
                    for (bk, (_, total, t_alpha)) in self.kin.bodies.iter().zip(&per_body) {
                        if !g.v_is_zero(&bk.jc[i]) {
                            let d = g.dot(&bk.jc[i], total);
                            terms.push(g.mul(bk.mass, d));
                        }
                        terms.push(g.dot(&bk.jw_w[i], t_alpha));
                    }
                    g.sum(terms)
                };
                let forces = g.sum([q_app[i], q_gyro[i], q_grav[i]]);
                g.sub(inertia, forces)
            })
            .collect();
        (input, q)
    }

    /// Angular velocity in the working frame of the rotational terms.
    pub(super) fn omega_work(&self, g: &mut Graph, b: usize) -> V3 {
        combine(g, &self.kin.bodies[b].jw_w, &self.kin.z)
    }

    pub(super) fn q_gyro(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let mut h: Vec<V3> = Vec::new();
        for b in 0..self.kin.bodies.len() {
            let w = self.omega_work(g, b);
            let tw = g.mat_vec(&self.kin.bodies[b].inertia, &w);
            h.push(g.cross(&w, &tw));
        }
        (0..nz)
            .map(|j| {
                let terms: Vec<Id> = self
                    .kin
                    .bodies
                    .iter()
                    .zip(&h)
                    .map(|(bk, hb)| g.dot(&bk.jw_w[j], hb))
                    .collect();
                let s = g.sum(terms);
                g.neg(s)
            })
            .collect()
    }

    pub(super) fn q_grav(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let grav = scalar(g, self.spec.gravity);
        let ng = g.neg(grav);
        // g in root axes: A_IR^T (0, 0, -g).
        let a = &self.kin.a_ir;
        let g_r = [g.mul(ng, a[2][0]), g.mul(ng, a[2][1]), g.mul(ng, a[2][2])];
        let m_tot = self.total_mass(g);
        let mj = self.mass_weighted_columns(g);
        (0..nz)
            .map(|j| {
                if j < nt {
                    if j == 2 { g.mul(ng, m_tot) } else { g.zero() }
                } else {
                    g.dot(&mj[j], &g_r)
                }
            })
            .collect()
    }

    pub(super) fn q_app(&self, g: &mut Graph) -> Vec<Id> {
        let nz = self.kin.z.len();
        let nt = self.n_trans();
        let seeds = self.kin.joint_seeds(g);
        let mut acc_terms: Vec<(V3, V3)> = Vec::new(); // (m a_b, T alpha_b)
        for (b, bk) in self.kin.bodies.iter().enumerate() {
            // Apparent CoG acceleration in root axes: omega_R x w + D(w).
            let w = combine(g, &bk.jc, &self.kin.z);
            let dw = g.tangents(&w, &seeds);
            let dw = [dw[0], dw[1], dw[2]];
            let rot = g.cross(&self.kin.omega_r, &w);
            let a = g.v_add(&rot, &dw);
            let ma = g.v_scale(bk.mass, &a);
            // Apparent angular acceleration in the working frame.
            let om = self.omega_work(g, b);
            let dom = g.tangents(&om, &seeds);
            let mut alpha = [dom[0], dom[1], dom[2]];
            if let Some(sp) = &bk.spin {
                // W is the carrier frame: J_wz^T T J_wy ydot = J_w^T T (D(omega_W) - thetadot a x omega_W).
                let ax = g.v_const(sp.axis);
                let axw = g.cross(&ax, &om);
                let corr = g.v_scale(self.kin.z[sp.col], &axw);
                alpha = g.v_sub(&alpha, &corr);
            }
            let ta = g.mat_vec(&bk.inertia, &alpha);
            acc_terms.push((ma, ta));
        }
        let mut total_ma = g.v_zero();
        for (ma, _) in &acc_terms {
            total_ma = g.v_add(&total_ma, ma);
        }
        let total_ma_i = g.mat_vec(&self.kin.a_ir, &total_ma);
        (0..nz)
            .map(|j| {
                let s = if j < nt {
                    total_ma_i[j]
                } else {
                    let mut terms = Vec::new();
                    for (bk, (ma, ta)) in self.kin.bodies.iter().zip(&acc_terms) {
                        terms.push(g.dot(&bk.jc[j], ma));
                        terms.push(g.dot(&bk.jw_w[j], ta));
                    }
                    g.sum(terms)
                };
                g.neg(s)
            })
            .collect()
    }

    pub(super) fn ydot(&self, g: &mut Graph) -> Vec<Id> {
        let (y, z) = (&self.kin.y, &self.kin.z);
        let mut out = Vec::new();
        let mut oz = 0;
        if self.kin.floating {
            out.extend_from_slice(&z[0..3]);
            // pdot = 1/2 L(p)^T omega, L as thesis Eq. 3.9.
            let [e0, e1, e2, e3] = [y[3], y[4], y[5], y[6]];
            let n = |g: &mut Graph, x: Id| g.neg(x);
            let l = [
                [n(g, e1), e0, e3, n(g, e2)],
                [n(g, e2), n(g, e3), e0, e1],
                [n(g, e3), e2, n(g, e1), e0],
            ];
            let half = g.constant(0.5);
            for c in 0..4 {
                let col = [l[0][c], l[1][c], l[2][c]];
                let d = g.dot(&col, &[z[3], z[4], z[5]]);
                out.push(g.mul(half, d));
            }
            oz = 6;
        }
        out.extend_from_slice(&z[oz..]);
        out
    }

    pub(super) fn kinetic_energy(&self, g: &mut Graph) -> Id {
        let mut terms = Vec::new();
        for b in 0..self.kin.bodies.len() {
            let v = self.cog_velocity(g, b);
            let v2 = g.dot(&v, &v);
            let bk = &self.kin.bodies[b];
            let mv2 = g.mul(bk.mass, v2);
            let w = self.kin.omega_body(g, b);
            let tw = g.mat_vec(&bk.inertia, &w);
            let wtw = g.dot(&w, &tw);
            terms.push(g.add(mv2, wtw));
        }
        let s = g.sum(terms);
        let half = g.constant(0.5);
        g.mul(half, s)
    }
}
