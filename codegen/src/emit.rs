//! Rust emission. The items around the functions (parameters, model,
//! tables) go `quote!` tokens -> prettyplease text; the functions
//! themselves, most of the file, are written as text directly, laid out as
//! prettyplease lays them out.
//!
//! Pure: [`rust_source`] returns a `String`; writing files is the caller's
//! business. The output is one self-contained, dependency-free Rust file:
//! a `Params` struct with the spec's defaults, a `Model` holding the
//! parameter-only constants, and one straight-line function per program,
//! each compiled for the baseline instruction set and for AVX with a
//! run-time choice between them ([`ISA`]).
//! Temporaries read exactly once are inlined into their reader inside
//! explicit parentheses; every literal is a typed `f64`.

use std::fmt::Write as _;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::Generated;
use crate::expr::Graph;
use crate::program::{Op, Operand, Program, Shape};
use model_spec::expr::ParamExpr;

/// prettyplease's line width: a statement longer than this is broken.
const MARGIN: usize = 89;

/// Largest number of operations folded into one inlined expression.
const INLINE_LIMIT: usize = 4;

fn lit(v: f64) -> TokenStream {
    let l = Literal::f64_suffixed(v.abs());
    if v.is_sign_negative() && v != 0.0 {
        quote!((-#l))
    } else {
        quote!(#l)
    }
}

pub(crate) fn inline_plan(p: &Program) -> Vec<bool> {
    let uses = p.use_counts();
    let mut size = vec![1usize; p.n_temps];
    let mut inline = vec![false; p.n_temps];
    for (dst, ins) in p.instrs.iter().enumerate() {
        let mut s = 1;
        for a in &ins.args {
            if let Operand::Temp(t) = a
                && inline[*t]
            {
                s += size[*t];
            }
        }
        size[dst] = s;
        inline[dst] = uses[dst] == 1 && s <= INLINE_LIMIT;
    }
    inline
}

/// [`array_type_text`] as tokens, for the items that go through prettyplease.
fn array_type(shape: Shape) -> TokenStream {
    array_type_text(shape)
        .parse()
        .expect("an array type is valid Rust")
}

/// The language a [`TextFn`] writes expressions in: the emitted operations
/// are the same, only literals, parameter access and calls are spelt apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Dialect {
    /// `2f64`, `p.m_C`, `x.sin()`.
    Rust,
    /// `2.0`, `p->m_C`, `sin(x)`.
    C,
}

impl Dialect {
    /// A literal that reads back to `v` exactly (negative ones in parentheses).
    pub(crate) fn lit(self, v: f64) -> String {
        let s = match self {
            Dialect::Rust => format!("{}f64", v.abs()),
            Dialect::C => {
                let s = format!("{:?}", v.abs());
                if s.contains(['.', 'e', 'E']) {
                    s
                } else {
                    format!("{s}.0")
                }
            }
        };
        if v.is_sign_negative() && v != 0.0 {
            format!("(-{s})")
        } else {
            s
        }
    }
}

/// A program's expressions as text, following the inlining plan. For Rust,
/// statement for statement what prettyplease would print of the tokens:
/// formatting thousands of straight-line statements through tokens, a parse
/// and the pretty printer was most of the emission's time, and these need
/// no layout beyond one per line.
pub(crate) struct TextFn<'a> {
    g: &'a Graph,
    p: &'a Program,
    pub(crate) inline: Vec<bool>,
    dialect: Dialect,
}

impl<'a> TextFn<'a> {
    pub(crate) fn new(g: &'a Graph, p: &'a Program, dialect: Dialect) -> Self {
        TextFn {
            g,
            p,
            inline: inline_plan(p),
            dialect,
        }
    }

    pub(crate) fn operand(&self, o: &Operand, out: &mut String) {
        match *o {
            Operand::Const(c) => out.push_str(&self.dialect.lit(c)),
            Operand::Input(a, i) => {
                let _ = write!(out, "{}[{i}]", self.p.def.inputs[a].name);
            }
            Operand::Param(p) => {
                let sep = if self.dialect == Dialect::C {
                    "->"
                } else {
                    "."
                };
                let _ = write!(out, "p{sep}{}", self.g.param_name(p));
            }
            Operand::Hoisted(h) => {
                let _ = write!(out, "k[{h}]");
            }
            Operand::Temp(t) if self.inline[t] => {
                out.push('(');
                self.expr(t, out);
                out.push(')');
            }
            Operand::Temp(t) => {
                let _ = write!(out, "t{t}");
            }
        }
    }

    pub(crate) fn expr(&self, t: usize, out: &mut String) {
        let ins = &self.p.instrs[t];
        let binary = |op: &str, out: &mut String| {
            self.operand(&ins.args[0], out);
            out.push_str(op);
            self.operand(&ins.args[1], out);
        };
        let name = match ins.op {
            Op::Sin => "sin",
            Op::Cos => "cos",
            Op::Sqrt => "sqrt",
            Op::Atan2 => "atan2",
            _ => "",
        };
        match (ins.op, self.dialect) {
            (Op::Add, _) => binary(" + ", out),
            (Op::Sub, _) => binary(" - ", out),
            (Op::Mul, _) => binary(" * ", out),
            (Op::Div, _) => binary(" / ", out),
            (Op::Neg, _) => {
                out.push('-');
                self.operand(&ins.args[0], out);
            }
            (Op::Atan2, Dialect::Rust) => {
                self.operand(&ins.args[0], out);
                out.push_str(".atan2(");
                self.operand(&ins.args[1], out);
                out.push(')');
            }
            (_, Dialect::Rust) => {
                self.operand(&ins.args[0], out);
                let _ = write!(out, ".{name}()");
            }
            (_, Dialect::C) => {
                let _ = write!(out, "{name}(");
                for (k, a) in ins.args.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    self.operand(a, out);
                }
                out.push(')');
            }
        }
    }
}

impl TextFn<'_> {
    /// `head` then temporary `t`'s expression and `;`, broken before its
    /// outermost operator when the line would pass prettyplease's margin of
    /// [`MARGIN`] columns, as prettyplease breaks it.
    fn statement(&self, head: &str, t: usize, indent: &str, out: &mut String) {
        let mut e = String::new();
        self.expr(t, &mut e);
        let ins = &self.p.instrs[t];
        let op = match ins.op {
            Op::Add => Some("+"),
            Op::Sub => Some("-"),
            Op::Mul => Some("*"),
            Op::Div => Some("/"),
            _ => None,
        };
        match op {
            Some(op) if head.len() + e.len() + 1 > MARGIN => {
                let (mut a, mut b) = (String::new(), String::new());
                self.operand(&ins.args[0], &mut a);
                self.operand(&ins.args[1], &mut b);
                let _ = write!(out, "{head}{a}\n{indent}    {op} {b};\n");
            }
            _ => {
                let _ = writeln!(out, "{head}{e};");
            }
        }
    }
}

pub(crate) fn index_text(shape: Shape, i: usize) -> String {
    match shape {
        Shape::Vector(_) => format!("[{i}]"),
        Shape::Matrix(_, c) => format!("[{}][{}]", i / c, i % c),
    }
}

/// [`body`] as text, each statement on its own line indented by `indent`.
fn body_text(g: &Graph, p: &Program, indent: &str) -> String {
    let em = TextFn::new(g, p, Dialect::Rust);
    let mut out = String::new();
    for dst in 0..p.instrs.len() {
        if em.inline[dst] {
            continue;
        }
        em.statement(
            &format!("{indent}let t{dst}: f64 = "),
            dst,
            indent,
            &mut out,
        );
    }
    for (o, def) in p.def.outputs.iter().enumerate() {
        let name = &def.name;
        let stored: Vec<_> = p.stores.iter().filter(|s| s.output == o).collect();
        let mirrored = match (def.symmetric, def.shape) {
            (true, Shape::Matrix(_, c)) => {
                stored.iter().filter(|s| s.index / c != s.index % c).count()
            }
            _ => 0,
        };
        if stored.len() + mirrored < def.shape.len() {
            let zero = match def.shape {
                Shape::Vector(n) => format!("[0.0f64; {n}]"),
                Shape::Matrix(r, c) => format!("[[0.0f64; {c}]; {r}]"),
            };
            let _ = writeln!(out, "{indent}*{name} = {zero};");
        }
        for s in &stored {
            let head = format!("{indent}{name}{} = ", index_text(def.shape, s.index));
            match s.src {
                Operand::Temp(t) if em.inline[t] => em.statement(&head, t, indent, &mut out),
                ref x => {
                    out.push_str(&head);
                    em.operand(x, &mut out);
                    out.push_str(";\n");
                }
            }
        }
        if let (true, Shape::Matrix(_, c)) = (def.symmetric, def.shape) {
            for s in &stored {
                let (i, j) = (s.index / c, s.index % c);
                if i != j {
                    let _ = writeln!(
                        out,
                        "{indent}{name}{} = {name}{};",
                        index_text(def.shape, j * c + i),
                        index_text(def.shape, s.index)
                    );
                }
            }
        }
    }
    out
}

/// The placeholder statement a function's body stands in for while the
/// rest of the file goes through prettyplease.
fn placeholder(name: &str) -> String {
    format!("__body_of_{name}__!();")
}

pub(crate) fn uses(p: &Program, f: impl Fn(&Operand) -> bool) -> bool {
    p.instrs
        .iter()
        .flat_map(|i| i.args.iter())
        .chain(p.stores.iter().map(|s| &s.src))
        .any(f)
}

/// `[f64; n]` or `[[f64; c]; r]`, as text.
fn array_type_text(shape: Shape) -> String {
    match shape {
        Shape::Vector(n) => format!("[f64; {n}]"),
        Shape::Matrix(r, c) => format!("[[f64; {c}]; {r}]"),
    }
}

/// A function's doc comment: summary, thesis reference, inputs, outputs and
/// cost, one `///` line each.
fn function_doc(p: &Program, indent: &str, out: &mut String) {
    let mut line = |text: &str| {
        for l in text.split('\n') {
            out.push_str(indent);
            out.push_str("///");
            out.push_str(l);
            out.push('\n');
        }
    };
    line(&format!(" {}", p.def.summary));
    line("");
    line(&format!(" Thesis: {}.", p.def.equation));
    line("");
    line(" Inputs:");
    for i in &p.def.inputs {
        line(&format!(" - `{}` [{}]: {}", i.name, i.vars.len(), i.doc));
    }
    line(" Outputs:");
    for o in &p.def.outputs {
        let dims = match o.shape {
            Shape::Vector(n) => format!("{n}"),
            Shape::Matrix(r, c) => format!("{r}x{c}"),
        };
        let sym = if o.symmetric {
            " (symmetric: upper triangle computed, lower copied)"
        } else {
            ""
        };
        line(&format!(" - `{}` [{dims}]: {}{sym}", o.name, o.doc));
    }
    line("");
    line(&format!(" Cost: {}.", p.counts));
}

/// A whole function as text inside `model_fn! { ... }` (the macro of
/// [`ISA`] that compiles it for the baseline instruction set and for AVX),
/// laid out as prettyplease lays out a function one level in: the doc
/// comment, the signature on one line where it fits prettyplease's margin
/// and one parameter a line where it does not, the body's statements
/// ([`body_text`]). Written directly: through tokens, syn and prettyplease
/// the signatures and docs took about a third of the Whipple file's time.
fn function_text(g: &Graph, p: &Program) -> String {
    const IN: &str = "    ";
    let mut out = String::from("model_fn! {\n");
    function_doc(p, IN, &mut out);
    out.push_str(IN);
    out.push_str("#[allow(non_snake_case, unused_variables, clippy::all)]\n");
    let params: Vec<String> = std::iter::once("m: &Model".to_string())
        .chain(
            p.def
                .inputs
                .iter()
                .map(|i| format!("{}: &[f64; {}]", i.name, i.vars.len())),
        )
        .chain(
            p.def
                .outputs
                .iter()
                .map(|o| format!("{}: &mut {}", o.name, array_type_text(o.shape))),
        )
        .collect();
    let name = &p.def.name;
    let one_line = format!("pub fn {name}({}) {{", params.join(", "));
    // prettyplease's test is made on the function at the top level.
    if one_line.len() <= MARGIN {
        let _ = writeln!(out, "{IN}{one_line}");
    } else {
        let _ = writeln!(out, "{IN}pub fn {name}(");
        for a in &params {
            let _ = writeln!(out, "{IN}    {a},");
        }
        let _ = writeln!(out, "{IN}) {{");
    }
    let body_in = "        ";
    let (params_used, hoisted_used) = (
        uses(p, |o| matches!(o, Operand::Param(_))),
        uses(p, |o| matches!(o, Operand::Hoisted(_))),
    );
    if params_used {
        let _ = writeln!(out, "{body_in}let p = &m.params;");
    }
    if hoisted_used {
        let _ = writeln!(out, "{body_in}let k = &m.k;");
    }
    if !params_used && !hoisted_used {
        let _ = writeln!(out, "{body_in}let _ = m;");
    }
    out.push_str(&body_text(g, p, body_in));
    let _ = writeln!(out, "{IN}}}\n}}\n");
    out
}

/// The file's instruction-set dispatch, written before everything else: a
/// model function is compiled twice over one body, for the baseline
/// instruction set and, on x86-64, with AVX enabled, and each call takes
/// the AVX build where the CPU has it. AVX's three-operand encoding runs
/// the same IEEE operations in the same order (the same bits: no fused
/// multiply-add, no reassociation) with fewer register copies: on these
/// long straight-line bodies half of the baseline encoding's instructions
/// are copies and spills, and the AVX build takes 15-25 % less time.
const ISA: &str = r#"/// The instruction set the model functions run on: every function is
/// compiled for the baseline instruction set and, on x86-64, with AVX (the
/// same operations in the same order, so the same results bit for bit,
/// with fewer register copies); each call takes the AVX build where the CPU
/// has it.
pub mod isa {
    use std::sync::atomic::{AtomicU8, Ordering};

    /// 0: not yet detected; 1: AVX; 2: baseline.
    static CHOICE: AtomicU8 = AtomicU8::new(0);

    /// Whether the model functions take their AVX build.
    #[inline]
    pub fn avx() -> bool {
        match CHOICE.load(Ordering::Relaxed) {
            0 => detect(),
            c => c == 1,
        }
    }

    #[cold]
    fn detect() -> bool {
        #[cfg(target_arch = "x86_64")]
        let yes = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let yes = false;
        CHOICE.store(if yes { 1 } else { 2 }, Ordering::Relaxed);
        yes
    }

    /// `true`: the model functions run their baseline build only; `false`
    /// (the default): their AVX build where the CPU has it. The results
    /// are the same either way; this is for checking that, and for timing.
    pub fn force_baseline(yes: bool) {
        CHOICE.store(if yes { 2 } else { 0 }, Ordering::Relaxed);
    }
}

/// Defines a model function over one body twice: `body`, inlined into the
/// baseline build and, on x86-64, into `avx`, compiled with AVX enabled;
/// the function calls `avx` where [`isa::avx`] says the CPU has it.
macro_rules! model_fn {
    ($(#[$attr:meta])* pub fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$attr])*
        pub fn $name($($arg: $ty),*) {
            #[inline(always)]
            #[allow(non_snake_case, unused_variables, clippy::all)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx")]
                #[allow(non_snake_case)]
                unsafe fn avx($($arg: $ty),*) {
                    body($($arg),*)
                }
                if isa::avx() {
                    // SAFETY: `isa::avx` found AVX on this CPU.
                    return unsafe { avx($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}

"#;

/// Puts each function's text body where prettyplease printed its
/// placeholder.
fn fill_bodies(g: &Graph, programs: &[&Program], formatted: String) -> String {
    let mut by_hole: std::collections::HashMap<String, &Program> = programs
        .iter()
        .map(|p| (placeholder(&p.def.name), *p))
        .collect();
    let mut out = String::with_capacity(formatted.len() * 4);
    for line in formatted.split_inclusive('\n') {
        let t = line.trim();
        match by_hole.remove(t) {
            Some(p) => {
                let indent = &line[..line.len() - line.trim_start().len()];
                out.push_str(&body_text(g, p, indent));
            }
            None => out.push_str(line),
        }
    }
    out
}

/// Tables of function pointers, one per group (e.g. all CoG positions in body order).
fn groups(model: &Generated) -> TokenStream {
    let mut names: Vec<&str> = Vec::new();
    for p in &model.programs {
        if let Some(gname) = &p.def.group
            && !names.contains(&gname.as_str())
        {
            names.push(gname);
        }
    }
    let tables = names.into_iter().map(|gname| {
        let members: Vec<&Program> = model
            .programs
            .iter()
            .filter(|p| p.def.group.as_deref() == Some(gname))
            .collect();
        let first = members[0];
        let args = first.def.inputs.iter().map(|i| {
            let len = Literal::usize_unsuffixed(i.vars.len());
            quote!(&[f64; #len])
        });
        let outs = first.def.outputs.iter().map(|o| {
            let t = array_type(o.shape);
            quote!(&mut #t)
        });
        let n = Literal::usize_unsuffixed(members.len());
        let fns = members.iter().map(|p| format_ident!("{}", p.def.name));
        let ident = format_ident!("{}", gname);
        let doc = format!(
            " The functions {}, in order.",
            members
                .iter()
                .map(|p| format!("[`{}`]", p.def.name))
                .collect::<Vec<_>>()
                .join(", ")
        );
        quote! {
            #[doc = #doc]
            pub const #ident: [fn(&Model, #(#args,)* #(#outs,)*); #n] = [#(#fns),*];
        }
    });
    quote!(#(#tables)*)
}

/// `FUNCTIONS`: every generated function as a [`Function`] value (name,
/// documentation, argument shapes) callable through flat slices, so that a
/// binding (the Python package, a scripting layer) reaches each one by name
/// without a line written per function. Each entry's private `raw`
/// adaptor reinterprets the checked slices as the function's arrays.
///
/// The types and `Function::call` go through prettyplease with the rest;
/// the per-function constants, entries and adaptors, a few thousand lines
/// of one pattern, are printed as text in its layout (as the function
/// bodies are), which keeps the emission time of small models low.
fn function_table(model: &Generated) -> String {
    use std::fmt::Write as _;
    // `{:?}` of a str is a valid Rust string literal.
    let arg = |out: &mut String, indent: &str, name: &str, doc: &str, shape: &[usize]| {
        let shape: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
        let _ = write!(
            out,
            "Arg {{\n{indent}    name: {name:?},\n{indent}    doc: {doc:?},\n{indent}    shape: &[{}],\n{indent}}}",
            shape.join(", ")
        );
    };
    // The inputs the functions share (y, z, n, ...) are written once, as
    // constants `INPUT_Y`, ...: one per distinct name, doc and length (a
    // second variant of a name would be `INPUT_Y_2`).
    let mut consts: Vec<(&str, &str, usize, String)> = Vec::new();
    for a in model.programs.iter().flat_map(|p| &p.def.inputs) {
        let same_name = consts.iter().filter(|c| c.0 == a.name).count();
        if !consts
            .iter()
            .any(|c| (c.0, c.1, c.2) == (a.name.as_str(), a.doc.as_str(), a.vars.len()))
        {
            let mut ident = format!("INPUT_{}", a.name.to_uppercase());
            if same_name > 0 {
                ident.push_str(&format!("_{}", same_name + 1));
            }
            consts.push((&a.name, &a.doc, a.vars.len(), ident));
        }
    }
    let const_of = |a: &crate::program::Input| {
        &consts
            .iter()
            .find(|c| (c.0, c.1, c.2) == (a.name.as_str(), a.doc.as_str(), a.vars.len()))
            .expect("every input has its constant")
            .3
    };
    let mut text = String::new();
    for (name, doc, len, ident) in &consts {
        let _ = write!(text, "/// The input `{name}`.\npub const {ident}: Arg = ");
        arg(&mut text, "", name, doc, &[*len]);
        text.push_str(";\n");
    }
    let shape_of = |s: Shape| match s {
        Shape::Vector(n) => vec![n],
        Shape::Matrix(r, c) => vec![r, c],
    };
    let _ = writeln!(
        text,
        "/// Every generated function, in the order of this file.\npub const FUNCTIONS: [Function; {}] = [",
        model.programs.len()
    );
    let mut adaptors = String::new();
    for p in &model.programs {
        let d = &p.def;
        let inputs: Vec<&str> = d.inputs.iter().map(|a| const_of(a).as_str()).collect();
        let _ = write!(
            text,
            "    Function {{\n        name: {:?},\n        summary: {:?},\n        equation: {:?},\n        inputs: &[{}",
            d.name,
            d.summary,
            d.equation,
            inputs.join(", ")
        );
        text.push_str("],\n        outputs: &[\n");
        for o in &d.outputs {
            text.push_str("            ");
            arg(
                &mut text,
                "            ",
                &o.name,
                &o.doc,
                &shape_of(o.shape),
            );
            text.push_str(",\n");
        }
        let _ = writeln!(text, "        ],\n        raw: raw_{},\n    }},", d.name);
        // The adaptor: the checked slices as the function's arrays.
        let names: Vec<String> = (0..d.outputs.len()).map(|k| format!("o{k}")).collect();
        let _ = write!(
            adaptors,
            "#[allow(non_snake_case)]\nfn raw_{}(m: &Model, i: &[&[f64]], o: &mut [&mut [f64]]) {{\n    let [{}] = o else {{ unreachable!(\"{{}}\", CHECKED) }};\n    {}(\n        m,\n",
            d.name,
            names.join(", "),
            d.name
        );
        for k in 0..d.inputs.len() {
            let _ = writeln!(adaptors, "        i[{k}].try_into().expect(CHECKED),");
        }
        for (o, n) in d.outputs.iter().zip(&names) {
            let _ = match o.shape {
                Shape::Vector(_) => {
                    writeln!(adaptors, "        (&mut **{n}).try_into().expect(CHECKED),")
                }
                Shape::Matrix(_, c) => writeln!(
                    adaptors,
                    "        {n}.as_chunks_mut::<{c}>().0.try_into().expect(CHECKED),"
                ),
            };
        }
        adaptors.push_str("    );\n}\n");
    }
    text.push_str("];\n");
    text.push_str(&adaptors);
    text
}

/// The types of the table (`Arg`, `Function` and its checked `call`,
/// `function` by name), the same for every model.
fn function_types() -> TokenStream {
    quote! {
        /// An input or output array of a generated function.
        #[derive(Clone, Copy, Debug)]
        pub struct Arg {
            /// Its name in the function's signature.
            pub name: &'static str,
            /// What it holds, with units.
            pub doc: &'static str,
            /// Its shape: `[n]` for a vector, `[rows, cols]` for a matrix
            /// (row-major when flat).
            pub shape: &'static [usize],
        }

        impl Arg {
            /// Number of entries.
            pub fn len(&self) -> usize {
                self.shape.iter().product()
            }

            /// True for an empty array.
            pub fn is_empty(&self) -> bool {
                self.len() == 0
            }
        }

        /// A generated function, callable through flat slices: entries of
        /// [`FUNCTIONS`].
        #[derive(Clone, Copy)]
        pub struct Function {
            /// The function's name (the thesis's where it has one).
            pub name: &'static str,
            /// One-line summary.
            pub summary: &'static str,
            /// Thesis equation or section implemented.
            pub equation: &'static str,
            /// Inputs, in argument order.
            pub inputs: &'static [Arg],
            /// Outputs, in argument order.
            pub outputs: &'static [Arg],
            raw: fn(&Model, &[&[f64]], &mut [&mut [f64]]),
        }

        impl core::fmt::Debug for Function {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.debug_struct("Function").field("name", &self.name).finish_non_exhaustive()
            }
        }

        impl Function {
            /// Runs the function on flat inputs into flat outputs (matrices
            /// row-major), after checking their number and lengths against
            /// [`Function::inputs`] and [`Function::outputs`].
            pub fn call(
                &self,
                m: &Model,
                inputs: &[&[f64]],
                outputs: &mut [&mut [f64]],
            ) -> Result<(), String> {
                let check = |what: &str, args: &[Arg], lens: &mut dyn Iterator<Item = usize>, count: usize| {
                    if count != args.len() {
                        let s = if args.len() == 1 { "" } else { "s" };
                        return Err(format!("`{}` takes {} {what}{s}, got {count}", self.name, args.len()));
                    }
                    for (a, len) in args.iter().zip(lens) {
                        if len != a.len() {
                            return Err(format!(
                                "`{}`: {what} `{}` has {len} entries, expected {} (shape {:?})",
                                self.name, a.name, a.len(), a.shape
                            ));
                        }
                    }
                    Ok(())
                };
                check("input", self.inputs, &mut inputs.iter().map(|s| s.len()), inputs.len())?;
                check("output", self.outputs, &mut outputs.iter().map(|s| s.len()), outputs.len())?;
                (self.raw)(m, inputs, outputs);
                Ok(())
            }
        }

        /// The function of that name in [`FUNCTIONS`].
        pub fn function(name: &str) -> Option<&'static Function> {
            FUNCTIONS.iter().find(|f| f.name == name)
        }

        const CHECKED: &str = "lengths checked by Function::call";
    }
}

/// The items before the functions: sizes, names, `Params`, `Model` and
/// the structural tables.
fn head_items(model: &Generated) -> TokenStream {
    let (ny, nz) = (
        Literal::usize_unsuffixed(model.y_names.len()),
        Literal::usize_unsuffixed(model.z_names.len()),
    );
    let (yn, zn) = (&model.y_names, &model.z_names);
    let nb = Literal::usize_unsuffixed(model.body_ids.len());
    let bodies = &model.body_ids;
    let point_names: Vec<&str> = model.point_names.iter().map(|s| s.as_str()).collect();
    let npn = Literal::usize_unsuffixed(point_names.len());
    let tables = tables(model);
    let params = params_items(model);
    let model_struct = model_items(model);
    quote! {
        /// Number of generalized coordinates (length of y).
        pub const N_Y: usize = #ny;
        /// Number of generalized velocities (length of z).
        pub const N_Z: usize = #nz;
        /// Names of the generalized coordinates y, in order.
        pub const Y_NAMES: [&str; #ny] = [#(#yn),*];
        /// Names of the generalized velocities z, in order.
        pub const Z_NAMES: [&str; #nz] = [#(#zn),*];
        /// Body identifiers, in spec order.
        pub const BODIES: [&str; #nb] = [#(#bodies),*];

        #params

        #model_struct

        /// Named points, in the order of `POINT_POSITIONS` and `POINT_VELOCITIES`.
        pub const POINT_NAMES: [&str; #npn] = [#(#point_names),*];

        #tables
    }
}

/// The whole generated file.
pub fn rust_source(model: &Generated) -> String {
    let g = &model.graph;
    // The file is written in two halves in parallel: the head's items (through
    // tokens and prettyplease) and the first functions, the other functions
    // and the tables (proc-macro2 tokens are not Send, so each half builds,
    // parses and prints its own items).
    let programs: Vec<&Program> = model.programs.iter().collect();
    // A half's cost in operation-equivalents: its bodies' statements, ~20
    // per function for its docs and signature, ~HEAD for the items before
    // the functions (through syn and prettyplease), which go with the first
    // half, and ~TAIL for the function tables after them, which go with the
    // second (measured on the Whipple and racebike files).
    const HEAD: usize = 6000;
    const TAIL: usize = 1500;
    let weight = |p: &Program| p.counts.total() + p.stores.len() + 20;
    let total: usize = HEAD + TAIL + programs.iter().map(|p| weight(p)).sum::<usize>();
    let mut acc = HEAD;
    let split = programs
        .iter()
        .position(|p| {
            acc += weight(p);
            acc * 2 >= total
        })
        .map_or(programs.len(), |i| i + 1);
    let (first, second) = programs.split_at(split);
    let table_text = function_table(model);
    let ((head, part1), part2) = rayon::join(
        || {
            let head = fill_bodies(g, &[&model.derive], format_items(vec![head_items(model)]));
            let f: String = first.iter().map(|p| function_text(g, p)).collect();
            (head, f)
        },
        || {
            let mut f: String = second.iter().map(|p| function_text(g, p)).collect();
            f.push_str(&format_items(vec![groups(model), function_types()]));
            f
        },
    );
    let mut out = model.header();
    out.push_str(ISA);
    out.push_str(&head);
    out.push_str(&part1);
    out.push_str(&part2);
    out.push_str(&table_text);
    out
}

/// `p.name` for a base parameter, `p.name()` for a derived one.
fn access(model: &Generated, recv: &TokenStream, name: &str) -> TokenStream {
    let n = format_ident!("{}", name);
    if model.derived.iter().any(|d| d.name == name) {
        quote!(#recv.#n())
    } else {
        quote!(#recv.#n)
    }
}

/// A derived parameter's definition as a Rust expression on `self`, with
/// parentheses only where precedence needs them. Returns the tokens and
/// their precedence (1 sums, 2 products, 3 negation, 4 atoms).
fn derived_expr(model: &Generated, e: &ParamExpr) -> (TokenStream, u8) {
    use model_spec::expr::{BinOp, Func};
    let recv = quote!(self);
    let wrap = |e: &ParamExpr, min: u8| {
        let (t, p) = derived_expr(model, e);
        if p < min { quote!((#t)) } else { t }
    };
    match e {
        ParamExpr::Num(v) if *v == std::f64::consts::PI => (quote!(core::f64::consts::PI), 4),
        ParamExpr::Num(v) => {
            let l = Literal::f64_suffixed(v.abs());
            if *v < 0.0 {
                (quote!(-#l), 3)
            } else {
                (quote!(#l), 4)
            }
        }
        ParamExpr::Param(i) => (access(model, &recv, &model.all_param_names[*i]), 4),
        ParamExpr::Neg(a) => {
            let a = wrap(a, 3);
            (quote!(-#a), 3)
        }
        ParamExpr::Bin(op, a, b) => {
            let p = if matches!(op, BinOp::Add | BinOp::Sub) {
                1
            } else {
                2
            };
            let l = wrap(a, p);
            // The right side of - and / binds tighter.
            let r = wrap(
                b,
                if matches!(op, BinOp::Sub | BinOp::Div) {
                    p + 1
                } else {
                    p
                },
            );
            let t = match op {
                BinOp::Add => quote!(#l + #r),
                BinOp::Sub => quote!(#l - #r),
                BinOp::Mul => quote!(#l * #r),
                BinOp::Div => quote!(#l / #r),
            };
            (t, p)
        }
        ParamExpr::Powi(a, n) => {
            let a = wrap(a, 4);
            let n = Literal::i32_suffixed(*n);
            (quote!(#a.powi(#n)), 4)
        }
        ParamExpr::Call(f, args) => {
            let a = wrap(&args[0], 4);
            let t = match f {
                Func::Sin => quote!(#a.sin()),
                Func::Cos => quote!(#a.cos()),
                Func::Tan => quote!(#a.tan()),
                Func::Asin => quote!(#a.asin()),
                Func::Acos => quote!(#a.acos()),
                Func::Atan => quote!(#a.atan()),
                Func::Atan2 => {
                    let (b, _) = derived_expr(model, &args[1]);
                    quote!(#a.atan2(#b))
                }
                Func::Sqrt => quote!(#a.sqrt()),
            };
            (t, 4)
        }
    }
}

/// The derived parameters as methods of `Params`, and their list.
fn derived_items(model: &Generated) -> TokenStream {
    let methods = model.derived.iter().map(|d| {
        let n = format_ident!("{}", d.name);
        let doc = format!(
            " `{}` in the spec ({} in SI), derived: recomputed from the base parameters; {} at the spec's values.",
            d.written,
            d.si_unit,
            d.value
        );
        let (body, _) = derived_expr(model, &d.expr);
        quote! {
            #[doc = #doc]
            pub fn #n(&self) -> f64 {
                #body
            }
        }
    });
    let names: Vec<&str> = model.derived.iter().map(|d| d.name.as_str()).collect();
    let calls = model.derived.iter().map(|d| {
        let n = format_ident!("{}", d.name);
        quote!(self.#n())
    });
    let nd = Literal::usize_unsuffixed(names.len());
    quote! {
        #[allow(non_snake_case, clippy::all)]
        impl Params {
            #(#methods)*

            /// Derived parameter names, in spec order.
            pub const DERIVED_NAMES: [&'static str; #nd] = [#(#names),*];

            /// The derived parameters' values, in the order of `DERIVED_NAMES`.
            pub fn derived(&self) -> [f64; #nd] {
                [#(#calls),*]
            }
        }
    }
}

/// The `Params` struct with its defaults and array conversions.
fn params_items(model: &Generated) -> TokenStream {
    let names: Vec<_> = model
        .params
        .iter()
        .map(|p| format_ident!("{}", p.name))
        .collect();
    let values: Vec<_> = model.params.iter().map(|p| lit(p.value)).collect();
    let docs: Vec<String> = model
        .params
        .iter()
        .map(|p| format!(" `{}` in the spec ({} in SI).", p.written, p.si_unit))
        .collect();
    let name_strs: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    let np = Literal::usize_unsuffixed(model.params.len());
    let idx = (0..model.params.len()).map(Literal::usize_unsuffixed);
    let derived = derived_items(model);
    quote! {
        /// Model parameters in SI units; `Default` holds the spec's values.
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case)]
        pub struct Params {
            #(#[doc = #docs] pub #names: f64,)*
        }

        impl Default for Params {
            fn default() -> Self {
                Params { #(#names: #values,)* }
            }
        }

        impl Params {
            /// Parameter names, in field order.
            pub const NAMES: [&'static str; #np] = [#(#name_strs),*];

            /// The parameters as an array, in field order.
            pub fn to_array(&self) -> [f64; #np] {
                [#(self.#names),*]
            }

            /// Parameters from an array in field order.
            pub fn from_array(a: &[f64; #np]) -> Self {
                Params { #(#names: a[#idx],)* }
            }
        }

        #derived
    }
}

/// `ParamError`, `Model` (parameters plus their precomputed terms, with the
/// checks of the derivation's assumptions) and its `derive` function.
fn model_items(model: &Generated) -> TokenStream {
    let nk = Literal::usize_unsuffixed(model.derive.def.outputs[0].shape.len());
    let derive_hole = format_ident!("__body_of_{}__", model.derive.def.name);
    let derive_p = if uses(&model.derive, |o| matches!(o, Operand::Param(_))) {
        quote!(p)
    } else {
        quote!(_p)
    };
    let p = quote!(p);
    let checks = model.checks.iter().map(|c| {
        let (a, b, msg) = (access(model, &p, &c.a), access(model, &p, &c.b), &c.message);
        quote! {
            if #a != #b { return Err(ParamError { message: #msg }); }
        }
    });
    let positive = model.positive.iter().map(|(n, msg)| {
        let n = access(model, &p, n);
        quote! {
            if !(#n > 0.0f64) { return Err(ParamError { message: #msg }); }
        }
    });
    let derived_finite = if model.derived.is_empty() {
        quote!()
    } else {
        quote! {
            if !p.derived().iter().all(|v| v.is_finite()) {
                return Err(ParamError { message: "every derived parameter must be finite (a definition is out of its domain)" });
            }
        }
    };
    let finite = quote! {
        if !p.to_array().iter().all(|v| v.is_finite()) {
            return Err(ParamError { message: "every parameter must be finite" });
        }
    };
    quote! {
        /// Parameters rejected by [`Model::new`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct ParamError {
            /// Which assumption of the generated code the parameters break.
            pub message: &'static str,
        }

        impl core::fmt::Display for ParamError {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(self.message)
            }
        }

        impl std::error::Error for ParamError {}

        /// Parameters plus everything that depends on them alone, computed once
        /// (Pinocchio's `Model`); every generated function takes it first.
        #[derive(Clone, Debug, PartialEq)]
        pub struct Model {
            params: Params,
            k: [f64; #nk],
        }

        impl Model {
            /// Checks the parameters against the assumptions the generated code
            /// was derived under and precomputes the parameter-only terms.
            pub fn new(params: Params) -> Result<Model, ParamError> {
                let p = &params;
                #finite
                #derived_finite
                #(#positive)*
                #(#checks)*
                Ok(Model { k: derive(&params), params })
            }

            /// The parameters this model was built with.
            pub fn params(&self) -> &Params {
                &self.params
            }
        }

        impl Default for Model {
            fn default() -> Self {
                Model::new(Params::default()).expect("the spec's own parameters satisfy its assumptions")
            }
        }

        #[allow(non_snake_case, clippy::all)]
        fn derive(#derive_p: &Params) -> [f64; #nk] {
            let k = &mut [0.0f64; #nk];
            #derive_hole!();
            *k
        }
    }
}

/// The structural tables: quaternion index, tyre contacts, M's diagonal
/// block, and the static pose and body masses from the parameters.
fn tables(model: &Generated) -> TokenStream {
    let t = &model.tables;
    let quaternion = match t.quaternion_at {
        Some(i) => {
            let i = Literal::usize_unsuffixed(i);
            quote!(Some(#i))
        }
        None => quote!(None),
    };
    let p = quote!(p);
    let value = |v: &crate::Value| match v {
        crate::Value::Const(c) => lit(*c),
        crate::Value::Param(n) => access(model, &p, n),
    };
    let uses_params = |vs: &[crate::Value]| {
        if vs.iter().any(|v| matches!(v, crate::Value::Param(_))) {
            quote!(let p = &self.params;)
        } else {
            quote!()
        }
    };
    let (pose, pose_p) = (
        t.static_pose.iter().map(value).collect::<Vec<_>>(),
        uses_params(&t.static_pose),
    );
    let (masses, masses_p) = (
        t.body_masses.iter().map(value).collect::<Vec<_>>(),
        uses_params(&t.body_masses),
    );
    let ny = Literal::usize_unsuffixed(t.static_pose.len());
    let nb = Literal::usize_unsuffixed(t.body_masses.len());
    let tyres = &t.tyre_names;
    let nt = Literal::usize_unsuffixed(tyres.len());
    let diag = t.m_diagonal.iter().map(|&i| Literal::usize_unsuffixed(i));
    let rest = t.m_rest.iter().map(|&i| Literal::usize_unsuffixed(i));
    let (nd, nr) = (
        Literal::usize_unsuffixed(t.m_diagonal.len()),
        Literal::usize_unsuffixed(t.m_rest.len()),
    );
    let rows = &t.constraint_rows;
    let nc = Literal::usize_unsuffixed(rows.len());
    let nh = Literal::usize_unsuffixed(t.n_holonomic);
    let nu = Literal::usize_unsuffixed(t.kane_independent.len());
    let kane = t
        .kane_independent
        .iter()
        .map(|&i| Literal::usize_unsuffixed(i));
    quote! {
        /// Index in y of the root's unit quaternion (e0, e1, e2, e3), if the root floats.
        pub const QUATERNION_AT: Option<usize> = #quaternion;
        /// Tyre contact points, in spec order.
        pub const TYRE_NAMES: [&str; #nt] = [#(#tyres),*];
        /// Velocities whose block of M is structurally diagonal (uncoupled
        /// among themselves), ascending: a mass solve eliminates them first.
        pub const M_DIAGONAL: [usize; #nd] = [#(#diag),*];
        /// The other velocities, ascending.
        pub const M_REST: [usize; #nr] = [#(#rest),*];
        /// Rows of the velocity constraints B z = 0 (`constraint_jacobian`),
        /// holonomic first; empty for a model without constraints.
        pub const CONSTRAINT_ROWS: [&str; #nc] = [#(#rows),*];
        /// How many leading rows of `CONSTRAINT_ROWS` are holonomic
        /// (`constraint_residual` has one entry per holonomic row).
        pub const N_HOLONOMIC: usize = #nh;
        /// Kane's independent speeds, indices into z (`u` of `kane_speeds`
        /// and `kane_dynamics`); empty for a model without constraints.
        pub const KANE_INDEPENDENT: [usize; #nu] = [#(#kane),*];

        impl Model {
            /// The spec's static pose (each joint at its `static` value, the
            /// root at the origin with the identity attitude).
            pub fn static_pose(&self) -> [f64; #ny] {
                #pose_p
                [#(#pose),*]
            }

            /// Body masses in the order of [`BODIES`], kg.
            pub fn body_masses(&self) -> [f64; #nb] {
                #masses_p
                [#(#masses),*]
            }
        }
    }
}

/// Parses token streams of items and prints them with prettyplease.
fn format_items(items: Vec<TokenStream>) -> String {
    let tokens = quote!(#(#items)*);
    let parsed: syn::File = syn::parse2(tokens).expect("generated tokens form valid Rust items");
    prettyplease::unparse(&parsed)
}
