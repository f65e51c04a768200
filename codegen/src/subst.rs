//! Substitution of variables by expressions on the DAG: the expressions of
//! a function of `z` rebuilt as functions of whatever `z` is made of (Kane's
//! elimination writes the dependent speeds in terms of the independent
//! ones, [`crate::model`]'s `kane_dynamics`).

use rustc_hash::FxHashMap;

use crate::expr::{Graph, Id, Node};

impl Graph {
    /// Each root with the variables of `subs` replaced by their
    /// expressions. Nodes are rebuilt through the builders, so the usual
    /// local rewrites (constant folding, `0 * x`, ...) apply to the result;
    /// a node none of whose children changed is kept as it is.
    pub fn substitute(&mut self, roots: &[Id], subs: &FxHashMap<u32, Id>) -> Vec<Id> {
        let need = self.reachable(roots);
        let mut new: Vec<Option<Id>> = vec![None; need.len()];
        for i in 0..need.len() {
            if !need[i] {
                continue;
            }
            let id = self.id_at(i);
            let node = self.node(id);
            let m = |c: Id| new[c.index()].expect("children are rebuilt first");
            let out = match node {
                Node::Var(v) => subs.get(&v).copied().unwrap_or(id),
                _ if node.children().all(|c| m(c) == c) => id,
                Node::Const(_) | Node::Param(_) => id,
                Node::Add(a, b) => self.add(m(a), m(b)),
                Node::Sub(a, b) => self.sub(m(a), m(b)),
                Node::Mul(a, b) => self.mul(m(a), m(b)),
                Node::Div(a, b) => self.div(m(a), m(b)),
                Node::Neg(a) => self.neg(m(a)),
                Node::Sin(a) => self.sin(m(a)),
                Node::Cos(a) => self.cos(m(a)),
                Node::Sqrt(a) => self.sqrt(m(a)),
                Node::Atan2(a, b) => self.atan2(m(a), m(b)),
            };
            new[i] = Some(out);
        }
        roots
            .iter()
            .map(|r| new[r.index()].expect("roots are rebuilt"))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substitution_rebuilds_through_the_builders() {
        let mut g = Graph::new(vec![]);
        let (x, y, u) = (g.new_var("x"), g.new_var("y"), g.new_var("u"));
        // f = x*y + sin(x) - y, with x -> 2u and y -> 0.
        let xy = g.mul(x, y);
        let s = g.sin(x);
        let a = g.add(xy, s);
        let f = g.sub(a, y);
        let two = g.constant(2.0);
        let two_u = g.mul(two, u);
        let zero = g.zero();
        let mut subs = FxHashMap::default();
        subs.insert(g.var_index(x).unwrap(), two_u);
        subs.insert(g.var_index(y).unwrap(), zero);
        let untouched = g.cos(u);
        let out = g.substitute(&[f, untouched], &subs);
        // x*y and y folded away: sin(2u) alone.
        let expect = g.sin(two_u);
        assert_eq!(out, vec![expect, untouched]);
        let v = g.eval_many(&out, &|k| [0.0, 0.0, 0.3][k as usize], &|_| 0.0);
        assert_eq!(v, vec![(0.6f64).sin(), (0.3f64).cos()]);
    }
}
