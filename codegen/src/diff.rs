//! Exact forward-mode differentiation on the DAG.
//!
//! [`Graph::tangents`] pushes seed tangents of variables through every node
//! reachable from the roots (memoised, so shared subexpressions are
//! differentiated once). A partial derivative is the special case of one
//! seed equal to 1; a directional derivative `J ydot` seeds each coordinate
//! with its rate, which is how apparent accelerations are formed without
//! building whole Jacobians.

use std::collections::HashMap;

use crate::expr::{Graph, Id, Node};

impl Graph {
    /// Tangent of each root given the tangent of each seeded variable
    /// (unseeded variables and parameters have tangent 0).
    pub fn tangents(&mut self, roots: &[Id], seeds: &HashMap<u32, Id>) -> Vec<Id> {
        let need = self.reachable(roots);
        let max = need.len() - 1;
        let zero = self.zero();
        // Dense by node index (the nodes up to the largest root; tangent
        // nodes built on the way come after them and need no entry).
        let mut t: Vec<Id> = vec![zero; max + 1];
        for i in 0..=max {
            if !need[i] {
                continue;
            }
            let id = self.id_at(i);
            let d = |t: &Vec<Id>, c: Id| t[c.index()];
            let tan = match self.node(id) {
                Node::Const(_) | Node::Param(_) => zero,
                Node::Var(v) => seeds.get(&v).copied().unwrap_or(zero),
                Node::Add(a, b) => {
                    let (da, db) = (d(&t, a), d(&t, b));
                    self.add(da, db)
                }
                Node::Sub(a, b) => {
                    let (da, db) = (d(&t, a), d(&t, b));
                    self.sub(da, db)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (d(&t, a), d(&t, b));
                    let x = self.mul(da, b);
                    let y = self.mul(a, db);
                    self.add(x, y)
                }
                Node::Div(a, b) => {
                    // (a/b)' = (a' - (a/b) b') / b
                    let (da, db) = (d(&t, a), d(&t, b));
                    let q = self.mul(id, db);
                    let n = self.sub(da, q);
                    self.div(n, b)
                }
                Node::Neg(a) => {
                    let da = d(&t, a);
                    self.neg(da)
                }
                Node::Sin(a) => {
                    let da = d(&t, a);
                    let c = self.cos(a);
                    self.mul(c, da)
                }
                Node::Cos(a) => {
                    let da = d(&t, a);
                    let s = self.sin(a);
                    let m = self.mul(s, da);
                    self.neg(m)
                }
                Node::Sqrt(a) => {
                    // (sqrt a)' = a' / (2 sqrt a)
                    let da = d(&t, a);
                    let two = self.constant(2.0);
                    let den = self.mul(two, id);
                    self.div(da, den)
                }
                Node::Atan2(a, b) => {
                    // atan2(a, b)' = (b a' - a b') / (a^2 + b^2)
                    let (da, db) = (d(&t, a), d(&t, b));
                    let x = self.mul(b, da);
                    let y = self.mul(a, db);
                    let n = self.sub(x, y);
                    let aa = self.mul(a, a);
                    let bb = self.mul(b, b);
                    let den = self.add(aa, bb);
                    self.div(n, den)
                }
            };
            t[i] = tan;
        }
        roots.iter().map(|r| t[r.index()]).collect()
    }

    /// Partial derivatives of `roots` with respect to the variable node `var`.
    pub fn partial(&mut self, roots: &[Id], var: Id) -> Vec<Id> {
        let v = self
            .var_index(var)
            .expect("partial derivative with respect to a non-variable");
        let one = self.one();
        self.tangents(roots, &HashMap::from([(v, one)]))
    }

    /// Jacobian d roots / d vars, row per root.
    pub fn jacobian(&mut self, roots: &[Id], vars: &[Id]) -> Vec<Vec<Id>> {
        let cols: Vec<Vec<Id>> = vars.iter().map(|&v| self.partial(roots, v)).collect();
        (0..roots.len())
            .map(|i| cols.iter().map(|c| c[i]).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::Graph;

    #[test]
    fn derivatives_match_finite_differences() {
        let mut g = Graph::new(vec![]);
        let x = g.new_var("x");
        let y = g.new_var("y");
        // f = sin(x*y) / sqrt(x) + cos(y) - x
        let xy = g.mul(x, y);
        let s = g.sin(xy);
        let r = g.sqrt(x);
        let q = g.div(s, r);
        let c = g.cos(y);
        let a = g.add(q, c);
        let f = g.sub(a, x);
        let d = g.jacobian(&[f], &[x, y]);
        let at = |vx: f64, vy: f64, e| g.eval(e, &|v| if v == 0 { vx } else { vy }, &|_| 0.0);
        let (x0, y0, h) = (0.7, -1.3, 1e-6);
        let fd_x = (at(x0 + h, y0, f) - at(x0 - h, y0, f)) / (2.0 * h);
        let fd_y = (at(x0, y0 + h, f) - at(x0, y0 - h, f)) / (2.0 * h);
        assert!((at(x0, y0, d[0][0]) - fd_x).abs() < 1e-8);
        assert!((at(x0, y0, d[0][1]) - fd_y).abs() < 1e-8);
    }
}
