//! Symbolic 3-vectors and 3x3 matrices over a [`Graph`], the vocabulary of
//! the kinematics: rotations, cross products, matrix products.

use crate::expr::{Graph, Id};

/// A symbolic 3-vector.
pub type V3 = [Id; 3];
/// A symbolic 3x3 matrix, row-major.
pub type M3 = [[Id; 3]; 3];

impl Graph {
    /// Literal vector.
    pub fn v_const(&mut self, v: [f64; 3]) -> V3 {
        [
            self.constant(v[0]),
            self.constant(v[1]),
            self.constant(v[2]),
        ]
    }

    /// Zero vector.
    pub fn v_zero(&mut self) -> V3 {
        self.v_const([0.0; 3])
    }

    /// True when every entry is the literal 0.
    pub fn v_is_zero(&self, v: &V3) -> bool {
        v.iter().all(|&e| self.is_zero(e))
    }

    /// a + b
    pub fn v_add(&mut self, a: &V3, b: &V3) -> V3 {
        [
            self.add(a[0], b[0]),
            self.add(a[1], b[1]),
            self.add(a[2], b[2]),
        ]
    }

    /// a - b
    pub fn v_sub(&mut self, a: &V3, b: &V3) -> V3 {
        [
            self.sub(a[0], b[0]),
            self.sub(a[1], b[1]),
            self.sub(a[2], b[2]),
        ]
    }

    /// s * a
    pub fn v_scale(&mut self, s: Id, a: &V3) -> V3 {
        [self.mul(s, a[0]), self.mul(s, a[1]), self.mul(s, a[2])]
    }

    /// a . b
    pub fn dot(&mut self, a: &V3, b: &V3) -> Id {
        let t: Vec<Id> = (0..3).map(|i| self.mul(a[i], b[i])).collect();
        self.sum(t)
    }

    /// a x b
    pub fn cross(&mut self, a: &V3, b: &V3) -> V3 {
        let mut c = [a[0]; 3];
        for (i, (j, k)) in [(1, 2), (2, 0), (0, 1)].into_iter().enumerate() {
            let p = self.mul(a[j], b[k]);
            let q = self.mul(a[k], b[j]);
            c[i] = self.sub(p, q);
        }
        c
    }

    /// A v
    pub fn mat_vec(&mut self, a: &M3, v: &V3) -> V3 {
        [self.dot(&a[0], v), self.dot(&a[1], v), self.dot(&a[2], v)]
    }

    /// A^T v
    pub fn mat_t_vec(&mut self, a: &M3, v: &V3) -> V3 {
        let t = transpose(a);
        self.mat_vec(&t, v)
    }

    /// A B
    pub fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        let bt = transpose(b);
        let mut r = *a;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = self.dot(&a[i], &bt[j]);
            }
        }
        r
    }

    /// Identity matrix.
    pub fn m_identity(&mut self) -> M3 {
        let (o, z) = (self.one(), self.zero());
        [[o, z, z], [z, o, z], [z, z, o]]
    }

    /// Elementary rotation about axis `k` (0 = x, 1 = y, 2 = z) by an angle
    /// given through its cosine and sine; right-handed, `R_y` as thesis Eq. 4.19.
    pub fn elementary_rotation(&mut self, k: usize, c: Id, s: Id) -> M3 {
        let (o, z) = (self.one(), self.zero());
        let ns = self.neg(s);
        match k {
            0 => [[o, z, z], [z, c, ns], [z, s, c]],
            1 => [[c, z, s], [z, o, z], [ns, z, c]],
            _ => [[c, ns, z], [s, c, z], [z, z, o]],
        }
    }

    /// Rotation by angle (cos c, sin s) about a unit axis `a` (Rodrigues); uses
    /// the elementary form when `a` is a coordinate axis so no `c + (1 - c)`
    /// terms appear.
    pub fn axis_rotation(&mut self, a: [f64; 3], c: Id, s: Id) -> M3 {
        for k in 0..3 {
            if a[k] == 1.0 {
                return self.elementary_rotation(k, c, s);
            }
        }
        let one = self.one();
        let omc = self.sub(one, c);
        let av = self.v_const(a);
        let mut r = self.m_identity();
        for i in 0..3 {
            for j in 0..3 {
                let aa = self.mul(av[i], av[j]);
                let t1 = self.mul(omc, aa);
                let diag = if i == j { c } else { self.zero() };
                // [a]x entries: (i, j) -> -eps_ijk a_k
                let skew = match (i, j) {
                    (0, 1) => -a[2],
                    (1, 0) => a[2],
                    (0, 2) => a[1],
                    (2, 0) => -a[1],
                    (1, 2) => -a[0],
                    (2, 1) => a[0],
                    _ => 0.0,
                };
                let sk = self.constant(skew);
                let t2 = self.mul(s, sk);
                let d = self.add(diag, t1);
                r[i][j] = self.add(d, t2);
            }
        }
        r
    }

    /// Rotation by angle (cos c, sin s) about the unit axis `a` given as
    /// nodes (an axis the parameters set): `c I + s [a]x + (1 - c) a a^T`.
    pub fn axis_rotation_sym(&mut self, a: V3, c: Id, s: Id) -> M3 {
        let one = self.one();
        let omc = self.sub(one, c);
        let zero = self.zero();
        let skew = [
            [zero, self.neg(a[2]), a[1]],
            [a[2], zero, self.neg(a[0])],
            [self.neg(a[1]), a[0], zero],
        ];
        let mut r = self.m_identity();
        for i in 0..3 {
            for j in 0..3 {
                let aa = self.mul(a[i], a[j]);
                let t1 = self.mul(omc, aa);
                let diag = if i == j { c } else { zero };
                let t2 = self.mul(s, skew[i][j]);
                let d = self.add(diag, t1);
                r[i][j] = self.add(d, t2);
            }
        }
        r
    }

    /// `v / |v|`.
    pub fn v_normalize(&mut self, v: &V3) -> V3 {
        let vv = self.dot(v, v);
        let n = self.sqrt(vv);
        [self.div(v[0], n), self.div(v[1], n), self.div(v[2], n)]
    }

    /// Rotation matrix `A_IC(p)` of a quaternion p = (e0, e1, e2, e3), thesis Eq. 4.3.
    pub fn quaternion_matrix(&mut self, p: [Id; 4]) -> M3 {
        let [e0, e1, e2, e3] = p;
        let sq: Vec<Id> = p.iter().map(|&e| self.mul(e, e)).collect();
        let two = self.constant(2.0);
        let prod = |g: &mut Graph, a: Id, b: Id| {
            let m = g.mul(a, b);
            g.mul(two, m)
        };
        let (e1e2, e0e3, e0e2, e1e3, e2e3, e0e1) = (
            prod(self, e1, e2),
            prod(self, e0, e3),
            prod(self, e0, e2),
            prod(self, e1, e3),
            prod(self, e2, e3),
            prod(self, e0, e1),
        );
        let diag = |g: &mut Graph, s: [f64; 4]| {
            let t: Vec<Id> = (0..4)
                .map(|i| if s[i] > 0.0 { sq[i] } else { g.neg(sq[i]) })
                .collect();
            let a = g.add(t[0], t[1]);
            let b = g.add(t[2], t[3]);
            g.add(a, b)
        };
        let d0 = diag(self, [1.0, 1.0, -1.0, -1.0]);
        let d1 = diag(self, [1.0, -1.0, 1.0, -1.0]);
        let d2 = diag(self, [1.0, -1.0, -1.0, 1.0]);
        [
            [d0, self.sub(e1e2, e0e3), self.add(e0e2, e1e3)],
            [self.add(e0e3, e1e2), d1, self.sub(e2e3, e0e1)],
            [self.sub(e1e3, e0e2), self.add(e0e1, e2e3), d2],
        ]
    }
}

/// Transpose.
pub fn transpose(a: &M3) -> M3 {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}
