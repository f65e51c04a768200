//! Lowering: a function definition (named input arrays, output arrays of
//! expressions) becomes a [`Program`], a straight-line list of instructions
//! over slots, as in Symbolica's `evaluate.rs`:
//! inputs `y[3]`, parameters `p.m_C`, once-per-parameter-set constants `k[7]`,
//! temporaries `t12`, outputs `M[0][3]`.
//!
//! Subexpressions that depend on parameters only are not computed by the
//! function: they are *hoisted* into the table `k`, which
//! [`Hoist::program`] turns into one precompute program run once per
//! parameter set. Structural zeros of outputs produce no instruction.

use std::collections::HashMap;
use std::fmt::{self, Write as _};

use crate::expr::{Graph, Id, Node};

/// Shape of an output array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `[f64; n]`
    Vector(usize),
    /// `[[f64; cols]; rows]`
    Matrix(usize, usize),
}

impl Shape {
    /// Number of entries.
    pub fn len(&self) -> usize {
        match *self {
            Shape::Vector(n) => n,
            Shape::Matrix(r, c) => r * c,
        }
    }

    /// True for an empty array.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Formats entry `i` of array `name`.
    pub fn entry(&self, name: &str, i: usize) -> String {
        match *self {
            Shape::Vector(_) => format!("{name}[{i}]"),
            Shape::Matrix(_, c) => format!("{name}[{}][{}]", i / c, i % c),
        }
    }
}

/// An input array of a generated function.
#[derive(Clone, Debug)]
pub struct Input {
    /// Argument name (`y`, `z`, `n`, ...).
    pub name: String,
    /// What it is, with units and thesis reference.
    pub doc: String,
    /// The variables, in array order.
    pub vars: Vec<Id>,
}

/// An output array of a generated function.
#[derive(Clone, Debug)]
pub struct Output {
    /// Argument name.
    pub name: String,
    /// What it is, with units.
    pub doc: String,
    /// Shape.
    pub shape: Shape,
    /// Entries, row-major.
    pub entries: Vec<Id>,
    /// Square and symmetric: only the upper triangle is computed, the lower
    /// one is copied.
    pub symmetric: bool,
}

/// A function to generate.
#[derive(Clone, Debug)]
pub struct FnDef {
    /// Function name (the thesis's where it has one).
    pub name: String,
    /// One-line summary.
    pub summary: String,
    /// Thesis equation or section implemented.
    pub equation: String,
    /// Inputs.
    pub inputs: Vec<Input>,
    /// Outputs.
    pub outputs: Vec<Output>,
    /// Name of the table of function pointers this function belongs to
    /// (e.g. `COG_POSITIONS`, one entry per body), if any.
    pub group: Option<String>,
}

/// A slot an instruction reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// Literal.
    Const(f64),
    /// Entry `idx` of input array `arg`.
    Input(usize, usize),
    /// Model parameter.
    Param(u32),
    /// Entry of the precomputed table `k`.
    Hoisted(usize),
    /// Temporary.
    Temp(usize),
}

/// Operation of an instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// a + b
    Add,
    /// a - b
    Sub,
    /// a * b
    Mul,
    /// a / b
    Div,
    /// -a
    Neg,
    /// sin a
    Sin,
    /// cos a
    Cos,
    /// sqrt a
    Sqrt,
    /// atan2(a, b)
    Atan2,
}

/// A number type the interpreter runs in: `f64`, or a dual number
/// (implemented by the caller) for exact derivatives.
pub trait Real:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
{
    /// A constant.
    fn from_f64(v: f64) -> Self;
    /// sin
    fn sin(self) -> Self;
    /// cos
    fn cos(self) -> Self;
    /// sqrt
    fn sqrt(self) -> Self;
    /// atan2(self, x)
    fn atan2(self, x: Self) -> Self;
}

impl Real for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
}

/// `t{i} = op(args)`, where `i` is the instruction's own index in
/// [`Program::instrs`] (every instruction writes a fresh temporary).
#[derive(Clone, Debug, PartialEq)]
pub struct Instr {
    /// Operation.
    pub op: Op,
    /// Operands (one for unary operations).
    pub args: Vec<Operand>,
}

/// `output[index] = src`.
#[derive(Clone, Debug, PartialEq)]
pub struct Store {
    /// Output array.
    pub output: usize,
    /// Entry, row-major.
    pub index: usize,
    /// Value.
    pub src: Operand,
}

/// Operation counts of a program.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions.
    pub add: usize,
    /// Subtractions.
    pub sub: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
    /// sin, cos and sqrt calls.
    pub calls: usize,
}

impl OpCounts {
    /// All floating-point operations, calls included.
    pub fn total(&self) -> usize {
        self.add + self.sub + self.mul + self.div + self.neg + self.calls
    }
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} operations ({} add, {} sub, {} mul, {} div, {} neg, {} sin/cos/sqrt)",
            self.total(),
            self.add,
            self.sub,
            self.mul,
            self.div,
            self.neg,
            self.calls
        )
    }
}

/// A lowered, straight-line function.
#[derive(Clone, Debug)]
pub struct Program {
    /// The definition it came from (names, docs, shapes).
    pub def: FnDef,
    /// Instructions in execution order.
    pub instrs: Vec<Instr>,
    /// Output stores (structural zeros and the mirrored lower triangle of
    /// symmetric outputs are not stored).
    pub stores: Vec<Store>,
    /// Number of temporaries.
    pub n_temps: usize,
    /// Operation counts.
    pub counts: OpCounts,
}

/// The table of parameter-only subexpressions shared by all programs of a model.
#[derive(Clone, Debug, Default)]
pub struct Hoist {
    /// Hoisted nodes, in table order.
    pub ids: Vec<Id>,
    index: HashMap<Id, usize>,
}

impl Hoist {
    fn slot(&mut self, id: Id) -> usize {
        if let Some(&i) = self.index.get(&id) {
            return i;
        }
        self.ids.push(id);
        self.index.insert(id, self.ids.len() - 1);
        self.ids.len() - 1
    }

    /// The program that computes the table from the parameters.
    pub fn program(&self, g: &Graph) -> Program {
        let def = FnDef {
            name: "derive".into(),
            summary: "Parameter-only subexpressions of all generated functions, computed once per parameter set".into(),
            equation: "-".into(),
            inputs: vec![],
            outputs: vec![Output {
                name: "k".into(),
                doc: "precomputed table".into(),
                shape: Shape::Vector(self.ids.len()),
                entries: self.ids.clone(),
                symmetric: false,
            }],
            group: None,
        };
        lower(g, def, None)
    }
}

/// Lowers a definition. With `hoist`, parameter-only subexpressions are
/// moved to the shared table instead of being computed here.
pub fn lower(g: &Graph, def: FnDef, mut hoist: Option<&mut Hoist>) -> Program {
    let mut var_slot: HashMap<u32, (usize, usize)> = HashMap::new();
    for (a, inp) in def.inputs.iter().enumerate() {
        for (i, &v) in inp.vars.iter().enumerate() {
            let vi = g.var_index(v).expect("inputs are variables");
            var_slot.insert(vi, (a, i));
        }
    }
    // Roots: every stored output entry.
    let mut roots: Vec<(usize, usize, Id)> = Vec::new();
    for (o, out) in def.outputs.iter().enumerate() {
        for (i, &e) in out.entries.iter().enumerate() {
            if out.symmetric
                && let Shape::Matrix(_, c) = out.shape
                && i % c < i / c
            {
                continue;
            }
            if !g.is_zero(e) {
                roots.push((o, i, e));
            }
        }
    }
    // Mark what must be computed here.
    let max = roots.iter().map(|r| r.2.index()).max().map_or(0, |m| m + 1);
    let mut need = vec![false; max];
    for r in &roots {
        need[r.2.index()] = true;
    }
    let is_hoisted = |id: Id, hoist: &Option<&mut Hoist>| {
        hoist.is_some() && g.is_param_only(id) && !g.node(id).is_atom()
    };
    for i in (0..max).rev() {
        let id = g.id_at(i);
        if need[i] && !is_hoisted(id, &hoist) {
            for c in g.node(id).children() {
                need[c.index()] = true;
            }
        }
    }
    let mut slot: Vec<Option<Operand>> = vec![None; max];
    let mut instrs = Vec::new();
    let mut counts = OpCounts::default();
    for i in 0..max {
        if !need[i] {
            continue;
        }
        let id = g.id_at(i);
        let node = g.node(id);
        let operand = match node {
            Node::Const(b) => Operand::Const(f64::from_bits(b)),
            Node::Var(v) => {
                let (a, k) = *var_slot.get(&v).unwrap_or_else(|| {
                    panic!(
                        "function `{}` uses variable `{}` that is not among its inputs",
                        def.name,
                        g.var_name(v)
                    )
                });
                Operand::Input(a, k)
            }
            Node::Param(p) => Operand::Param(p),
            _ if is_hoisted(id, &hoist) => Operand::Hoisted(hoist.as_mut().unwrap().slot(id)),
            _ => {
                let (op, args): (Op, Vec<Id>) = match node {
                    Node::Add(a, b) => (Op::Add, vec![a, b]),
                    Node::Sub(a, b) => (Op::Sub, vec![a, b]),
                    Node::Mul(a, b) => (Op::Mul, vec![a, b]),
                    Node::Div(a, b) => (Op::Div, vec![a, b]),
                    Node::Neg(a) => (Op::Neg, vec![a]),
                    Node::Sin(a) => (Op::Sin, vec![a]),
                    Node::Cos(a) => (Op::Cos, vec![a]),
                    Node::Sqrt(a) => (Op::Sqrt, vec![a]),
                    Node::Atan2(a, b) => (Op::Atan2, vec![a, b]),
                    _ => unreachable!(),
                };
                match op {
                    Op::Add => counts.add += 1,
                    Op::Sub => counts.sub += 1,
                    Op::Mul => counts.mul += 1,
                    Op::Div => counts.div += 1,
                    Op::Neg => counts.neg += 1,
                    Op::Sin | Op::Cos | Op::Sqrt | Op::Atan2 => counts.calls += 1,
                }
                let dst = instrs.len();
                instrs.push(Instr {
                    op,
                    args: args
                        .iter()
                        .map(|a| slot[a.index()].expect("children are lowered first"))
                        .collect(),
                });
                Operand::Temp(dst)
            }
        };
        slot[i] = Some(operand);
    }
    let stores = roots
        .iter()
        .map(|&(o, i, e)| Store {
            output: o,
            index: i,
            src: slot[e.index()].expect("roots are lowered"),
        })
        .collect();
    Program {
        n_temps: instrs.len(),
        def,
        instrs,
        stores,
        counts,
    }
}

impl Program {
    /// How often each temporary is read (by instructions and stores).
    pub fn use_counts(&self) -> Vec<usize> {
        let mut uses = vec![0; self.n_temps];
        let reads = self
            .instrs
            .iter()
            .flat_map(|i| i.args.iter())
            .chain(self.stores.iter().map(|s| &s.src));
        for op in reads {
            if let Operand::Temp(t) = op {
                uses[*t] += 1;
            }
        }
        uses
    }

    /// Runs the program (the interpreter used by `bike-aim eval --spec`).
    ///
    /// `outputs` must have one array per output (resized to the output's
    /// length); entries not stored (structural zeros) are set to 0, the
    /// lower triangle of symmetric outputs is mirrored. `temps` is scratch
    /// for the temporaries: pass the same one on every call and nothing is
    /// allocated after the first.
    pub fn eval(
        &self,
        inputs: &[&[f64]],
        params: &[f64],
        k: &[f64],
        temps: &mut Vec<f64>,
        outputs: &mut [Vec<f64>],
    ) {
        self.eval_in(inputs, params, k, temps, outputs)
    }

    /// [`Program::eval`] in any [`Real`] number type: dual numbers give
    /// the exact derivatives of the generated functions (forward mode).
    /// Parameters and the parameter-only table stay `f64`.
    pub fn eval_in<T: Real>(
        &self,
        inputs: &[&[T]],
        params: &[f64],
        k: &[f64],
        temps: &mut Vec<T>,
        outputs: &mut [Vec<T>],
    ) {
        // The caller's scratch: allocated once, reused on every call.
        temps.resize(self.n_temps, T::from_f64(0.0));
        let t = temps.as_mut_slice();
        let read = |t: &[T], o: &Operand| match *o {
            Operand::Const(c) => T::from_f64(c),
            Operand::Input(a, i) => inputs[a][i],
            Operand::Param(p) => T::from_f64(params[p as usize]),
            Operand::Hoisted(h) => T::from_f64(k[h]),
            Operand::Temp(x) => t[x],
        };
        for (dst, ins) in self.instrs.iter().enumerate() {
            let a = read(t, &ins.args[0]);
            t[dst] = match ins.op {
                Op::Add => a + read(t, &ins.args[1]),
                Op::Sub => a - read(t, &ins.args[1]),
                Op::Mul => a * read(t, &ins.args[1]),
                Op::Div => a / read(t, &ins.args[1]),
                Op::Neg => -a,
                Op::Sin => a.sin(),
                Op::Cos => a.cos(),
                Op::Sqrt => a.sqrt(),
                Op::Atan2 => a.atan2(read(t, &ins.args[1])),
            };
        }
        for (o, out) in outputs.iter_mut().enumerate() {
            out.clear();
            out.resize(self.def.outputs[o].shape.len(), T::from_f64(0.0));
        }
        for s in &self.stores {
            outputs[s.output][s.index] = read(t, &s.src);
        }
        for (o, def) in self.def.outputs.iter().enumerate() {
            if let (true, Shape::Matrix(_, c)) = (def.symmetric, def.shape) {
                for i in 0..c {
                    for j in 0..i {
                        outputs[o][i * c + j] = outputs[o][j * c + i];
                    }
                }
            }
        }
    }

    /// The instruction listing (`t3 = y[7] * k[2]`), the reviewable form
    /// that the snapshot tests keep.
    pub fn listing(&self, g: &Graph) -> String {
        let mut s = String::new();
        let ins: Vec<String> = self
            .def
            .inputs
            .iter()
            .map(|i| format!("{}[{}]", i.name, i.vars.len()))
            .collect();
        let outs: Vec<String> = self
            .def
            .outputs
            .iter()
            .map(|o| match o.shape {
                Shape::Vector(n) => format!("{}[{n}]", o.name),
                Shape::Matrix(r, c) => format!(
                    "{}[{r}x{c}]{}",
                    o.name,
                    if o.symmetric { " sym" } else { "" }
                ),
            })
            .collect();
        writeln!(
            s,
            "fn {}({}) -> {}  // {}",
            self.def.name,
            ins.join(", "),
            outs.join(", "),
            self.counts
        )
        .unwrap();
        let name = |o: &Operand| self.operand_text(g, o);
        for (dst, i) in self.instrs.iter().enumerate() {
            let rhs = match i.op {
                Op::Add => format!("{} + {}", name(&i.args[0]), name(&i.args[1])),
                Op::Sub => format!("{} - {}", name(&i.args[0]), name(&i.args[1])),
                Op::Mul => format!("{} * {}", name(&i.args[0]), name(&i.args[1])),
                Op::Div => format!("{} / {}", name(&i.args[0]), name(&i.args[1])),
                Op::Neg => format!("-{}", name(&i.args[0])),
                Op::Sin => format!("sin({})", name(&i.args[0])),
                Op::Cos => format!("cos({})", name(&i.args[0])),
                Op::Sqrt => format!("sqrt({})", name(&i.args[0])),
                Op::Atan2 => format!("atan2({}, {})", name(&i.args[0]), name(&i.args[1])),
            };
            writeln!(s, "  t{dst} = {rhs}").unwrap();
        }
        for st in &self.stores {
            let out = &self.def.outputs[st.output];
            writeln!(
                s,
                "  {} = {}",
                out.shape.entry(&out.name, st.index),
                name(&st.src)
            )
            .unwrap();
        }
        s
    }

    fn operand_text(&self, g: &Graph, o: &Operand) -> String {
        match *o {
            Operand::Const(c) => format!("{c:?}"),
            Operand::Input(a, i) => format!("{}[{i}]", self.def.inputs[a].name),
            Operand::Param(p) => format!("p.{}", g.param_name(p)),
            Operand::Hoisted(h) => format!("k[{h}]"),
            Operand::Temp(t) => format!("t{t}"),
        }
    }
}
