//! C99 emission (issue 15): the same function set as the Rust file, as a
//! header and a source for Simulink S-functions, MATLAB `loadlibrary` and
//! any C tool. Plain text, written directly (no C parser involved):
//!
//! - `<model>_params`, a struct of the base parameters (SI), with
//!   `<model>_params_default` and one function per derived parameter;
//! - `<model>_model`, the parameters plus their precomputed table, filled
//!   by `<model>_model_init`, which checks the generated code's assumptions
//!   and returns 0 or an error code (`<model>_error_message`);
//! - one function per program, `<model>_<name>(const <model>_model *m,
//!   const double y[N], ..., double out[R][C])`, documented with its
//!   inputs, outputs, units, thesis equation and operation count; every
//!   output entry is written (structural zeros and the mirrored lower
//!   triangle included);
//! - the structural tables as macros and constant arrays.
//!
//! No allocation, no dependency beyond `<math.h>` (sin, cos, sqrt, atan2,
//! isfinite). Expressions follow the Rust emission's inlining plan
//! operation for operation, so a C99 compiler without floating-point
//! contraction (`-std=c99`, GCC's default there) computes the same bits.

use std::fmt::Write as _;

use model_spec::expr::{BinOp, Func, ParamExpr};

use crate::emit::{Dialect, TextFn, index_text, uses};
use crate::expr::Graph;
use crate::program::{Operand, Program, Shape};
use crate::{Generated, Value};

/// The two files of the C export.
#[derive(Clone, Debug, PartialEq)]
pub struct CFiles {
    /// `<model>.h`.
    pub header: String,
    /// `<model>.c`.
    pub source: String,
}

/// The statements of a program: temporaries, then every output entry.
fn body(g: &Graph, p: &Program, out: &mut String) {
    let em = TextFn::new(g, p, Dialect::C);
    let expr = |t: usize| {
        let mut e = String::new();
        em.expr(t, &mut e);
        e
    };
    let operand = |o: &Operand| {
        let mut e = String::new();
        em.operand(o, &mut e);
        e
    };
    for dst in 0..p.instrs.len() {
        if !em.inline[dst] {
            writeln!(out, "    const double t{dst} = {};", expr(dst)).unwrap();
        }
    }
    for (o, def) in p.def.outputs.iter().enumerate() {
        let mut written = vec![false; def.shape.len()];
        for s in p.stores.iter().filter(|s| s.output == o) {
            let v = match s.src {
                Operand::Temp(t) if em.inline[t] => expr(t),
                ref x => operand(x),
            };
            writeln!(
                out,
                "    {}{} = {v};",
                def.name,
                index_text(def.shape, s.index)
            )
            .unwrap();
            written[s.index] = true;
        }
        if let (true, Shape::Matrix(_, c)) = (def.symmetric, def.shape) {
            for s in p.stores.iter().filter(|s| s.output == o) {
                let (i, j) = (s.index / c, s.index % c);
                if i != j {
                    let to = j * c + i;
                    writeln!(
                        out,
                        "    {n}{} = {n}{};",
                        index_text(def.shape, to),
                        index_text(def.shape, s.index),
                        n = def.name
                    )
                    .unwrap();
                    written[to] = true;
                }
            }
        }
        // Structural zeros are written too: the caller's array may hold anything.
        for (i, w) in written.iter().enumerate() {
            if !w {
                writeln!(out, "    {}{} = 0.0;", def.name, index_text(def.shape, i)).unwrap();
            }
        }
    }
}

fn array_param(name: &str, shape: Shape, constant: bool) -> String {
    let c = if constant { "const " } else { "" };
    match shape {
        Shape::Vector(n) => format!("{c}double {name}[{n}]"),
        Shape::Matrix(r, cols) => format!("{c}double {name}[{r}][{cols}]"),
    }
}

fn signature(model: &Generated, p: &Program) -> String {
    let m = &model.model_name;
    let mut args = vec![format!("const {m}_model *m")];
    for i in &p.def.inputs {
        args.push(array_param(&i.name, Shape::Vector(i.vars.len()), true));
    }
    for o in &p.def.outputs {
        args.push(array_param(&o.name, o.shape, false));
    }
    format!("void {m}_{}({})", p.def.name, args.join(", "))
}

fn doc(p: &Program) -> String {
    let mut s = String::from("/**\n");
    writeln!(s, " * {}", p.def.summary).unwrap();
    writeln!(s, " *\n * Thesis: {}.\n *\n * Inputs:", p.def.equation).unwrap();
    for i in &p.def.inputs {
        writeln!(s, " * - `{}` [{}]: {}", i.name, i.vars.len(), i.doc).unwrap();
    }
    writeln!(s, " * Outputs (every entry written):").unwrap();
    for o in &p.def.outputs {
        let dims = match o.shape {
            Shape::Vector(n) => format!("{n}"),
            Shape::Matrix(r, c) => format!("{r}x{c}"),
        };
        let sym = if o.symmetric { " (symmetric)" } else { "" };
        writeln!(s, " * - `{}` [{dims}]: {}{sym}", o.name, o.doc).unwrap();
    }
    writeln!(s, " *\n * Cost: {}.\n */", p.counts).unwrap();
    s
}

/// A derived parameter's definition in C on `p` (a `const <model>_params *`).
fn derived_c(model: &Generated, e: &ParamExpr) -> String {
    let m = &model.model_name;
    match e {
        ParamExpr::Num(v) => Dialect::C.lit(*v),
        ParamExpr::Param(i) => {
            let n = &model.all_param_names[*i];
            if model.derived.iter().any(|d| &d.name == n) {
                format!("{m}_params_{n}(p)")
            } else {
                format!("p->{n}")
            }
        }
        ParamExpr::Neg(a) => format!("(-{})", derived_c(model, a)),
        ParamExpr::Bin(op, a, b) => {
            let o = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
                BinOp::Div => "/",
            };
            format!("({} {o} {})", derived_c(model, a), derived_c(model, b))
        }
        ParamExpr::Powi(a, n) => {
            let x = derived_c(model, a);
            let prod = vec![x; n.unsigned_abs().max(1) as usize].join(" * ");
            match n.signum() {
                0 => "1.0".into(),
                1 => format!("({prod})"),
                _ => format!("(1.0 / ({prod}))"),
            }
        }
        ParamExpr::Call(f, args) => {
            let a = derived_c(model, &args[0]);
            match f {
                Func::Atan2 => format!("atan2({a}, {})", derived_c(model, &args[1])),
                f => format!("{}({a})", f.name()),
            }
        }
    }
}

fn c_strings(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The C header and source of `model`.
pub fn c_files(model: &Generated) -> CFiles {
    let m = &model.model_name;
    let up = m.to_uppercase();
    let nk = model.derive.def.outputs[0].shape.len().max(1);
    let mut h = String::new();
    let banner = format!(
        "/* Generated by bike-aim codegen --lang c from `{}` (model `{m}`). Do not edit.\n * Regenerate: bike-aim codegen --lang c --spec {} --out DIR\n * {}\n * Straight-line C99: no branches, loops or allocation in the model functions;\n * depends on nothing but <math.h> (sin, cos, sqrt, atan2, isfinite). */",
        model.source, model.source, model.description
    );
    writeln!(h, "{banner}\n").unwrap();
    writeln!(h, "#ifndef {up}_H\n#define {up}_H\n").unwrap();
    writeln!(h, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n").unwrap();
    let ny = model.y_names.len();
    let nz = model.z_names.len();
    writeln!(
        h,
        "/** Number of generalized coordinates (length of y). */\n#define {up}_N_Y {ny}"
    )
    .unwrap();
    writeln!(
        h,
        "/** Number of generalized velocities (length of z). */\n#define {up}_N_Z {nz}"
    )
    .unwrap();
    writeln!(
        h,
        "/** Number of base parameters (fields of {m}_params). */\n#define {up}_N_PARAMS {}",
        model.params.len()
    )
    .unwrap();
    writeln!(
        h,
        "/** Length of the parameter-only table in {m}_model. */\n#define {up}_N_K {nk}"
    )
    .unwrap();
    let q = model.tables.quaternion_at.map_or(-1, |i| i as i64);
    writeln!(h, "/** Index in y of the root quaternion (e0, e1, e2, e3), -1 if the root does not float. */\n#define {up}_QUATERNION_AT {q}").unwrap();
    let nc = model.tables.constraint_rows.len();
    writeln!(h, "/** Velocity-constraint rows (0 without constraints) and how many are holonomic. */\n#define {up}_N_CONSTRAINTS {nc}\n#define {up}_N_HOLONOMIC {}\n", model.tables.n_holonomic).unwrap();
    let kane = &model.tables.kane_independent;
    if !kane.is_empty() {
        let list = kane
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        writeln!(h, "/** Kane's independent speeds (u of kane_speeds and kane_dynamics), indices into z. */\n#define {up}_N_U {}\n#define {up}_KANE_INDEPENDENT {{{list}}}\n", kane.len()).unwrap();
    }
    writeln!(
        h,
        "/** Names of y, z, the base parameters and the bodies, in order. */"
    )
    .unwrap();
    writeln!(
        h,
        "extern const char *const {m}_y_names[{ny}];\nextern const char *const {m}_z_names[{nz}];"
    )
    .unwrap();
    writeln!(
        h,
        "extern const char *const {m}_param_names[{}];",
        model.params.len().max(1)
    )
    .unwrap();
    writeln!(
        h,
        "extern const char *const {m}_bodies[{}];\n",
        model.body_ids.len()
    )
    .unwrap();
    writeln!(
        h,
        "/** Model parameters in SI units (the base ones; derived ones are functions below). */"
    )
    .unwrap();
    writeln!(h, "typedef struct {m}_params {{").unwrap();
    for p in &model.params {
        writeln!(
            h,
            "    /** `{}` in the spec ({} in SI). */\n    double {};",
            p.written, p.si_unit, p.name
        )
        .unwrap();
    }
    if model.params.is_empty() {
        writeln!(h, "    double unused;").unwrap();
    }
    writeln!(h, "}} {m}_params;\n").unwrap();
    writeln!(
        h,
        "/** Parameters plus everything that depends on them alone; fill with {m}_model_init. */"
    )
    .unwrap();
    writeln!(h, "typedef struct {m}_model {{\n    {m}_params params;\n    double k[{up}_N_K];\n}} {m}_model;\n").unwrap();
    writeln!(
        h,
        "/** The spec's parameter values. */\nvoid {m}_params_default({m}_params *p);"
    )
    .unwrap();
    for d in &model.derived {
        writeln!(h, "/** `{}` in the spec ({} in SI), derived from the base parameters; {} at the spec's values. */\ndouble {m}_params_{}(const {m}_params *p);", d.written, d.si_unit, d.value, d.name).unwrap();
    }
    writeln!(h, "/**\n * Checks `p` against the assumptions the code was derived under and\n * precomputes the parameter-only terms. Returns 0, or an error code for\n * {m}_error_message (m is then left unusable).\n */\nint {m}_model_init({m}_model *m, const {m}_params *p);").unwrap();
    writeln!(h, "/** What an error code of {m}_model_init means. */\nconst char *{m}_error_message(int code);").unwrap();
    writeln!(h, "/** The spec's static pose: each joint at its `static` value, a floating root at the origin, level. */\nvoid {m}_static_pose(const {m}_model *m, double y[{up}_N_Y]);\n").unwrap();
    for p in &model.programs {
        writeln!(h, "{}{};\n", doc(p), signature(model, p)).unwrap();
    }
    writeln!(h, "#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {up}_H */").unwrap();

    let mut c = String::new();
    writeln!(c, "{banner}\n").unwrap();
    writeln!(c, "#include <math.h>\n\n#include \"{m}.h\"\n").unwrap();
    let names = |v: &[String]| c_strings(&v.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    writeln!(
        c,
        "const char *const {m}_y_names[{ny}] = {{{}}};",
        names(&model.y_names)
    )
    .unwrap();
    writeln!(
        c,
        "const char *const {m}_z_names[{nz}] = {{{}}};",
        names(&model.z_names)
    )
    .unwrap();
    let pn: Vec<String> = model.params.iter().map(|p| p.name.clone()).collect();
    let pn = if pn.is_empty() {
        vec!["".to_string()]
    } else {
        pn
    };
    writeln!(
        c,
        "const char *const {m}_param_names[{}] = {{{}}};",
        pn.len(),
        names(&pn)
    )
    .unwrap();
    writeln!(
        c,
        "const char *const {m}_bodies[{}] = {{{}}};\n",
        model.body_ids.len(),
        names(&model.body_ids)
    )
    .unwrap();
    writeln!(c, "void {m}_params_default({m}_params *p) {{").unwrap();
    for p in &model.params {
        writeln!(c, "    p->{} = {};", p.name, Dialect::C.lit(p.value)).unwrap();
    }
    writeln!(c, "}}\n").unwrap();
    for d in &model.derived {
        writeln!(
            c,
            "double {m}_params_{}(const {m}_params *p) {{\n    return {};\n}}\n",
            d.name,
            derived_c(model, &d.expr)
        )
        .unwrap();
    }
    // The checks, in the Rust Model::new's order.
    let access = |n: &str| {
        if model.derived.iter().any(|d| d.name == n) {
            format!("{m}_params_{n}(p)")
        } else {
            format!("p->{n}")
        }
    };
    let mut messages = vec!["every parameter must be finite".to_string()];
    writeln!(
        c,
        "static void {m}_derive(const {m}_params *p, double k[{up}_N_K]) {{"
    )
    .unwrap();
    if !uses(&model.derive, |o| matches!(o, Operand::Param(_))) {
        writeln!(c, "    (void)p;").unwrap();
    }
    if model.derive.def.outputs[0].shape.is_empty() {
        writeln!(c, "    k[0] = 0.0;").unwrap();
    }
    body(&model.graph, &model.derive, &mut c);
    writeln!(c, "}}\n").unwrap();
    writeln!(
        c,
        "int {m}_model_init({m}_model *m, const {m}_params *p) {{"
    )
    .unwrap();
    for p in &model.params {
        writeln!(c, "    if (!isfinite(p->{})) return 1;", p.name).unwrap();
    }
    if !model.derived.is_empty() {
        messages.push(
            "every derived parameter must be finite (a definition is out of its domain)".into(),
        );
        let code = messages.len();
        for d in &model.derived {
            writeln!(
                c,
                "    if (!isfinite({m}_params_{}(p))) return {code};",
                d.name
            )
            .unwrap();
        }
    }
    for (n, msg) in &model.positive {
        messages.push(msg.clone());
        writeln!(
            c,
            "    if (!({} > 0.0)) return {};",
            access(n),
            messages.len()
        )
        .unwrap();
    }
    for chk in &model.checks {
        messages.push(chk.message.clone());
        writeln!(
            c,
            "    if ({} != {}) return {};",
            access(&chk.a),
            access(&chk.b),
            messages.len()
        )
        .unwrap();
    }
    writeln!(
        c,
        "    m->params = *p;\n    {m}_derive(p, m->k);\n    return 0;\n}}\n"
    )
    .unwrap();
    writeln!(c, "const char *{m}_error_message(int code) {{\n    switch (code) {{\n    case 0: return \"no error\";").unwrap();
    for (i, msg) in messages.iter().enumerate() {
        writeln!(
            c,
            "    case {}: return \"{}\";",
            i + 1,
            msg.replace('"', "'")
        )
        .unwrap();
    }
    writeln!(
        c,
        "    default: return \"unknown error code\";\n    }}\n}}\n"
    )
    .unwrap();
    for p in &model.programs {
        writeln!(c, "{}{} {{", doc(p), signature(model, p)).unwrap();
        if uses(p, |o| matches!(o, Operand::Param(_))) {
            writeln!(c, "    const {m}_params *p = &m->params;").unwrap();
        }
        if uses(p, |o| matches!(o, Operand::Hoisted(_))) {
            writeln!(c, "    const double *k = m->k;").unwrap();
        }
        if !uses(p, |o| matches!(o, Operand::Param(_) | Operand::Hoisted(_))) {
            writeln!(c, "    (void)m;").unwrap();
        }
        for i in &p.def.inputs {
            if !uses(
                p,
                |o| matches!(o, Operand::Input(a, _) if p.def.inputs[*a].name == i.name),
            ) {
                writeln!(c, "    (void){};", i.name).unwrap();
            }
        }
        body(&model.graph, p, &mut c);
        writeln!(c, "}}\n").unwrap();
    }
    // The static pose, as the Rust Model's.
    let value = |v: &Value| match v {
        Value::Const(x) => Dialect::C.lit(*x),
        Value::Param(n) => access(n),
    };
    writeln!(c, "void {m}_static_pose(const {m}_model *m, double y[{up}_N_Y]) {{\n    const {m}_params *p = &m->params;\n    (void)p;").unwrap();
    for (i, v) in model.tables.static_pose.iter().enumerate() {
        writeln!(c, "    y[{i}] = {};", value(v)).unwrap();
    }
    writeln!(c, "}}").unwrap();
    CFiles {
        header: h,
        source: c,
    }
}
