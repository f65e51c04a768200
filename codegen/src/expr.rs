//! The expression DAG: a hash-consed arena of scalar nodes.
//!
//! Invariant (as in egg's `RecExpr`): a node's children always have smaller
//! ids than the node, so the arena is already in topological order and a
//! lowering pass is one linear sweep. Every node is stored once (hash-consing),
//! so equal subexpressions are shared by construction; that is the common
//! subexpression elimination of this crate.
//!
//! The invariant is guarded as egg guards it: [`Id`]'s field is private, so
//! an id exists only for a node of its graph ([`Graph::id_at`] checks the
//! bound), and interning asserts (debug builds) that the children precede
//! the node.
//!
//! The builders ([`Graph::add`], [`Graph::mul`], ...) apply only local
//! rewrites that are always cheap: constant folding, identities with 0 and
//! 1, moving negations outwards and cancelling `x - x`. They are exact for
//! finite operands; they are not IEEE-exact when an operand is infinite or
//! NaN (`0 * x -> 0` and `x - x -> 0` would be NaN there) and may change the
//! sign of a zero result. The generated code assumes finite states and
//! parameters (`Model::new` rejects non-finite ones). There is no global
//! `simplify`.

use std::collections::HashMap;

use rustc_hash::FxHashMap;

use model_spec::expr::{BinOp, Func, ParamExpr};

/// Index of a node in a [`Graph`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(u32);

impl Id {
    /// Position in the arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One scalar operation.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A literal, stored as the bits of a finite f64 (`-0.0` is stored as `0.0`).
    Const(u64),
    /// An input variable of a generated function (an entry of y, z, ...).
    Var(u32),
    /// A model parameter (index into the spec's parameter list).
    Param(u32),
    /// a + b
    Add(Id, Id),
    /// a - b
    Sub(Id, Id),
    /// a * b
    Mul(Id, Id),
    /// a / b
    Div(Id, Id),
    /// -a
    Neg(Id),
    /// sin a
    Sin(Id),
    /// cos a
    Cos(Id),
    /// sqrt a
    Sqrt(Id),
    /// atan2(a, b), the angle of the point (b, a)
    Atan2(Id, Id),
}

impl Node {
    /// Children of the node.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Var(_) | Node::Param(_) => (None, None),
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Atan2(a, b) => (Some(a), Some(b)),
            Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sqrt(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }

    /// True for constants, variables and parameters.
    pub fn is_atom(&self) -> bool {
        matches!(self, Node::Const(_) | Node::Var(_) | Node::Param(_))
    }
}

/// The arena of nodes plus the names of variables and parameters.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    lookup: FxHashMap<Node, Id>,
    /// Per node: depends on parameters and constants only.
    param_only: Vec<bool>,
    var_names: Vec<String>,
    param_names: Vec<String>,
    /// Per parameter: its definition, when it is derived from others.
    definitions: Vec<Option<ParamExpr>>,
    /// Derived parameters already expanded, and their nodes.
    expanded: HashMap<usize, Id>,
}

impl Graph {
    /// An empty graph whose parameters are called `param_names`.
    pub fn new(param_names: Vec<String>) -> Self {
        Graph {
            param_names,
            ..Default::default()
        }
    }

    /// An empty graph whose parameters are those of `params`: a derived
    /// parameter becomes the graph of its definition in terms of the base
    /// ones ([`Graph::param`]), so generated code recomputes it.
    pub fn for_params(params: &[model_spec::Param]) -> Self {
        Graph {
            param_names: params.iter().map(|p| p.name.clone()).collect(),
            definitions: params.iter().map(|p| p.expr.clone()).collect(),
            ..Default::default()
        }
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// True when the node depends on parameters and constants only.
    pub fn is_param_only(&self, id: Id) -> bool {
        self.param_only[id.index()]
    }

    /// Name of variable `v`.
    pub fn var_name(&self, v: u32) -> &str {
        &self.var_names[v as usize]
    }

    /// Name of parameter `p`.
    pub fn param_name(&self, p: u32) -> &str {
        &self.param_names[p as usize]
    }

    /// The id of the node at arena position `i` (a sweep in topological
    /// order); panics when there is no such node.
    pub fn id_at(&self, i: usize) -> Id {
        assert!(
            i < self.nodes.len(),
            "node {i} of a graph of {}",
            self.nodes.len()
        );
        Id(i as u32)
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.lookup.get(&n) {
            return id;
        }
        debug_assert!(
            n.children().all(|c| c.index() < self.nodes.len()),
            "children precede the node (topological order)"
        );
        let id = Id(self.nodes.len() as u32);
        let po = match n {
            Node::Const(_) | Node::Param(_) => true,
            Node::Var(_) => false,
            _ => n.children().all(|c| self.param_only[c.index()]),
        };
        self.nodes.push(n);
        self.param_only.push(po);
        self.lookup.insert(n, id);
        id
    }

    /// A new input variable; returns its id.
    pub fn new_var(&mut self, name: impl Into<String>) -> Id {
        let v = self.var_names.len() as u32;
        self.var_names.push(name.into());
        self.intern(Node::Var(v))
    }

    /// Variable index of a `Var` node.
    pub fn var_index(&self, id: Id) -> Option<u32> {
        match self.node(id) {
            Node::Var(v) => Some(v),
            _ => None,
        }
    }

    /// The node of parameter `p`: a parameter node for a base parameter,
    /// the expanded definition for a derived one.
    pub fn param(&mut self, p: usize) -> Id {
        if let Some(&id) = self.expanded.get(&p) {
            return id;
        }
        match self.definitions.get(p).cloned().flatten() {
            Some(def) => {
                let id = self.expand(&def);
                self.expanded.insert(p, id);
                id
            }
            None => self.intern(Node::Param(p as u32)),
        }
    }

    /// The graph of a parameter expression. The inverse functions are
    /// written with `atan2`, the one inverse the graph has (exact identities
    /// on their domains).
    fn expand(&mut self, e: &ParamExpr) -> Id {
        match e {
            ParamExpr::Num(v) => self.constant(*v),
            ParamExpr::Param(i) => self.param(*i),
            ParamExpr::Neg(a) => {
                let a = self.expand(a);
                self.neg(a)
            }
            ParamExpr::Bin(op, a, b) => {
                let (a, b) = (self.expand(a), self.expand(b));
                match op {
                    BinOp::Add => self.add(a, b),
                    BinOp::Sub => self.sub(a, b),
                    BinOp::Mul => self.mul(a, b),
                    BinOp::Div => self.div(a, b),
                }
            }
            ParamExpr::Powi(a, n) => {
                let a = self.expand(a);
                let mut acc = self.one();
                for _ in 0..n.unsigned_abs() {
                    acc = self.mul(acc, a);
                }
                if *n < 0 {
                    let one = self.one();
                    self.div(one, acc)
                } else {
                    acc
                }
            }
            ParamExpr::Call(f, args) => {
                let x = self.expand(&args[0]);
                // sqrt(1 - x^2), the cosine of asin x.
                let cofactor = |g: &mut Graph| {
                    let one = g.one();
                    let xx = g.mul(x, x);
                    let d = g.sub(one, xx);
                    g.sqrt(d)
                };
                match f {
                    Func::Sin => self.sin(x),
                    Func::Cos => self.cos(x),
                    Func::Tan => {
                        let (s, c) = (self.sin(x), self.cos(x));
                        self.div(s, c)
                    }
                    Func::Asin => {
                        let c = cofactor(self);
                        self.atan2(x, c)
                    }
                    Func::Acos => {
                        let c = cofactor(self);
                        self.atan2(c, x)
                    }
                    Func::Atan => {
                        let one = self.one();
                        self.atan2(x, one)
                    }
                    Func::Atan2 => {
                        let b = self.expand(&args[1]);
                        self.atan2(x, b)
                    }
                    Func::Sqrt => self.sqrt(x),
                }
            }
        }
    }

    /// A literal.
    pub fn constant(&mut self, v: f64) -> Id {
        assert!(
            v.is_finite(),
            "non-finite literal {v} in a symbolic expression"
        );
        let v = if v == 0.0 { 0.0 } else { v };
        self.intern(Node::Const(v.to_bits()))
    }

    /// The literal value of a node, if it is one.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// True when the node is the literal 0.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_const(id) == Some(0.0)
    }

    /// Literal 0.
    pub fn zero(&mut self) -> Id {
        self.constant(0.0)
    }

    /// Literal 1.
    pub fn one(&mut self) -> Id {
        self.constant(1.0)
    }

    /// a + b
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(x), _) if x == 0.0 => return b,
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Node::Neg(x) = self.node(b) {
            return self.sub(a, x);
        }
        if let Node::Neg(x) = self.node(a) {
            return self.sub(b, x);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// a - b
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            return self.zero();
        }
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(x), _) if x == 0.0 => return self.neg(b),
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Node::Neg(x) = self.node(b) {
            return self.add(a, x);
        }
        if let Node::Neg(x) = self.node(a) {
            let s = self.add(x, b);
            return self.neg(s);
        }
        self.intern(Node::Sub(a, b))
    }

    /// a * b
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (Some(x), _) | (_, Some(x)) if x == 0.0 => return self.zero(),
            (Some(x), _) if x == 1.0 => return b,
            (_, Some(y)) if y == 1.0 => return a,
            (Some(x), _) if x == -1.0 => return self.neg(b),
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        if let Node::Neg(x) = self.node(a) {
            let m = self.mul(x, b);
            return self.neg(m);
        }
        if let Node::Neg(y) = self.node(b) {
            let m = self.mul(a, y);
            return self.neg(m);
        }
        // Keep literals in front so `2 * (3 * x)` folds to `6 * x`.
        let (a, b) = match (self.as_const(a), self.as_const(b)) {
            (None, Some(_)) => (b, a),
            (Some(_), None) => (a, b),
            _ if a <= b => (a, b),
            _ => (b, a),
        };
        if let (Some(x), Node::Mul(c, y)) = (self.as_const(a), self.node(b))
            && let Some(cv) = self.as_const(c)
        {
            let k = self.constant(x * cv);
            return self.mul(k, y);
        }
        self.intern(Node::Mul(a, b))
    }

    /// a / b
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) if y != 0.0 => return self.constant(x / y),
            (Some(x), _) if x == 0.0 => return self.zero(),
            (_, Some(y)) if y == 1.0 => return a,
            // Division by a power of two is an exact multiplication.
            (_, Some(y)) if y != 0.0 && (1.0 / y).is_finite() && y.abs().log2().fract() == 0.0 => {
                let r = self.constant(1.0 / y);
                return self.mul(r, a);
            }
            _ => {}
        }
        if a == b {
            return self.one();
        }
        self.intern(Node::Div(a, b))
    }

    /// -a
    pub fn neg(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_const(a) {
            return self.constant(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// sin a
    pub fn sin(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_const(a) {
            return self.constant(x.sin());
        }
        if let Node::Neg(x) = self.node(a) {
            let s = self.sin(x);
            return self.neg(s);
        }
        self.intern(Node::Sin(a))
    }

    /// cos a
    pub fn cos(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_const(a) {
            return self.constant(x.cos());
        }
        if let Node::Neg(x) = self.node(a) {
            return self.cos(x);
        }
        self.intern(Node::Cos(a))
    }

    /// sqrt a
    pub fn sqrt(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_const(a)
            && x >= 0.0
        {
            return self.constant(x.sqrt());
        }
        self.intern(Node::Sqrt(a))
    }

    /// atan2(a, b)
    pub fn atan2(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x.atan2(y));
        }
        self.intern(Node::Atan2(a, b))
    }

    /// Sum of many terms (left fold, zeros dropped).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut acc = self.zero();
        for t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// Evaluates a node numerically (slow, recursive-free; for tests and folding checks).
    pub fn eval(&self, id: Id, vars: &dyn Fn(u32) -> f64, params: &dyn Fn(u32) -> f64) -> f64 {
        self.eval_many(&[id], vars, params)[0]
    }

    /// The value of every root, the variables and parameters given by
    /// `vars` and `params`, in one sweep (for tests, and for choices made at
    /// generation time from a reference state).
    pub fn eval_many(
        &self,
        roots: &[Id],
        vars: &dyn Fn(u32) -> f64,
        params: &dyn Fn(u32) -> f64,
    ) -> Vec<f64> {
        let max = roots.iter().map(|r| r.index()).max().unwrap_or(0);
        let mut val = vec![0.0; max + 1];
        for i in 0..=max {
            let v = |c: Id| val[c.index()];
            val[i] = match self.nodes[i] {
                Node::Const(b) => f64::from_bits(b),
                Node::Var(k) => vars(k),
                Node::Param(k) => params(k),
                Node::Add(a, b) => v(a) + v(b),
                Node::Sub(a, b) => v(a) - v(b),
                Node::Mul(a, b) => v(a) * v(b),
                Node::Div(a, b) => v(a) / v(b),
                Node::Neg(a) => -v(a),
                Node::Sin(a) => v(a).sin(),
                Node::Cos(a) => v(a).cos(),
                Node::Sqrt(a) => v(a).sqrt(),
                Node::Atan2(a, b) => v(a).atan2(v(b)),
            };
        }
        roots.iter().map(|r| val[r.index()]).collect()
    }

    /// Per node up to the largest root: reachable from a root (ids are
    /// topologically ordered, so one backward sweep finds them).
    pub fn reachable(&self, roots: &[Id]) -> Vec<bool> {
        let max = roots.iter().map(|r| r.index()).max().unwrap_or(0);
        let mut need = vec![false; max + 1];
        for r in roots {
            need[r.index()] = true;
        }
        for i in (0..=max).rev() {
            if need[i] {
                for c in self.nodes[i].children() {
                    need[c.index()] = true;
                }
            }
        }
        need
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_and_folds() {
        let mut g = Graph::new(vec!["m".into()]);
        let x = g.new_var("x");
        let y = g.new_var("y");
        let a = g.mul(x, y);
        let b = g.mul(y, x);
        assert_eq!(a, b, "commutative operands are ordered");
        let zero = g.zero();
        let one = g.one();
        assert_eq!(g.mul(a, zero), zero);
        assert_eq!(g.mul(a, one), a);
        assert_eq!(g.sub(a, a), zero);
        let na = g.neg(a);
        assert_eq!(g.neg(na), a);
        let s = g.add(x, na);
        assert_eq!(g.node(s), Node::Sub(x, a));
        let two = g.constant(2.0);
        let three = g.constant(3.0);
        let t = g.mul(three, x);
        let six_x = g.mul(two, t);
        assert_eq!(g.node(six_x), Node::Mul(g.constant(6.0), x));
    }
}
