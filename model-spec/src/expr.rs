//! Parameter expressions: a parameter defined from others, so that derived
//! geometry stays derived (`x_F = "w + c*cos(lambda)"`).
//!
//! The language is the arithmetic a spec needs and no more: numbers
//! (dimensionless; a quantity with a unit is a parameter of its own), named
//! parameters, `pi`, `+ - * /`, `^` with an integer exponent, parentheses
//! and the functions `sin cos tan asin acos atan atan2 sqrt`. Units are
//! checked: sums add like dimensions, trigonometric functions take an angle
//! (or a dimensionless number) and the inverse ones return an angle, `sqrt`
//! needs even exponents.
//!
//! Parsing ([`parse`]) is separate from resolution ([`Parsed::resolve`]) so
//! that a parameter may use one defined further down the file; the
//! validator orders the definitions, rejects cycles and evaluates each
//! value in SI ([`ParamExpr::eval`]). Code generation expands the resolved
//! tree into the symbolic graph in terms of the base parameters, so a
//! derived value is recomputed whenever a base parameter changes.

use std::fmt;
use std::ops::Range;

use crate::units::Dim;

/// A function of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// sin x
    Sin,
    /// cos x
    Cos,
    /// tan x
    Tan,
    /// asin x, rad
    Asin,
    /// acos x, rad
    Acos,
    /// atan x, rad
    Atan,
    /// atan2(y, x), rad
    Atan2,
    /// sqrt x
    Sqrt,
}

impl Func {
    fn of(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "asin" => Func::Asin,
            "acos" => Func::Acos,
            "atan" => Func::Atan,
            "atan2" => Func::Atan2,
            "sqrt" => Func::Sqrt,
            _ => return None,
        })
    }

    /// The name as written.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Asin => "asin",
            Func::Acos => "acos",
            Func::Atan => "atan",
            Func::Atan2 => "atan2",
            Func::Sqrt => "sqrt",
        }
    }

    fn arity(self) -> usize {
        if self == Func::Atan2 { 2 } else { 1 }
    }
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// a + b
    Add,
    /// a - b
    Sub,
    /// a * b
    Mul,
    /// a / b
    Div,
}

/// An expression whose names are resolved to parameter indices.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamExpr {
    /// A dimensionless number (`pi` included).
    Num(f64),
    /// The parameter with this index in the spec's list.
    Param(usize),
    /// -a
    Neg(Box<ParamExpr>),
    /// a op b
    Bin(BinOp, Box<ParamExpr>, Box<ParamExpr>),
    /// a^n, n an integer
    Powi(Box<ParamExpr>, i32),
    /// f(args)
    Call(Func, Vec<ParamExpr>),
}

impl ParamExpr {
    /// The value, given the SI values of the parameters.
    pub fn eval(&self, value: &dyn Fn(usize) -> f64) -> f64 {
        match self {
            ParamExpr::Num(x) => *x,
            ParamExpr::Param(i) => value(*i),
            ParamExpr::Neg(a) => -a.eval(value),
            ParamExpr::Bin(op, a, b) => {
                let (a, b) = (a.eval(value), b.eval(value));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                }
            }
            ParamExpr::Powi(a, n) => a.eval(value).powi(*n),
            ParamExpr::Call(f, args) => {
                let x = args[0].eval(value);
                match f {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Tan => x.tan(),
                    Func::Asin => x.asin(),
                    Func::Acos => x.acos(),
                    Func::Atan => x.atan(),
                    Func::Atan2 => x.atan2(args[1].eval(value)),
                    Func::Sqrt => x.sqrt(),
                }
            }
        }
    }

    /// Every parameter the expression reads, in order of appearance.
    pub fn params(&self, out: &mut Vec<usize>) {
        match self {
            ParamExpr::Num(_) => {}
            ParamExpr::Param(i) => out.push(*i),
            ParamExpr::Neg(a) | ParamExpr::Powi(a, _) => a.params(out),
            ParamExpr::Bin(_, a, b) => {
                a.params(out);
                b.params(out);
            }
            ParamExpr::Call(_, args) => args.iter().for_each(|a| a.params(out)),
        }
    }
}

/// Why an expression was rejected; `at` is a byte range within its text.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// What is wrong.
    pub message: String,
    /// Where, relative to the start of the expression text.
    pub at: Range<usize>,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

fn err<T>(message: impl Into<String>, at: Range<usize>) -> Result<T, ExprError> {
    Err(ExprError {
        message: message.into(),
        at,
    })
}

/// An expression as parsed: names not yet resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum Parsed {
    /// A number.
    Num(f64),
    /// A name and where it stands.
    Name(String, Range<usize>),
    /// -a
    Neg(Box<Parsed>),
    /// a op b, with the operator's position.
    Bin(BinOp, Box<Parsed>, Box<Parsed>, Range<usize>),
    /// a^n
    Powi(Box<Parsed>, i32),
    /// f(args), with the function name's position.
    Call(Func, Vec<Parsed>, Range<usize>),
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
}

fn tokens(text: &str) -> Result<Vec<(Tok, Range<usize>)>, ExprError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            // An exponent: 1e-3, 2.5E4.
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s = &text[start..i];
            match s.parse::<f64>() {
                Ok(v) => out.push((Tok::Num(v), start..i)),
                Err(_) => return err(format!("`{s}` is not a number"), start..i),
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Ident(text[start..i].to_string()), start..i));
        } else if "+-*/^(),".contains(c) {
            out.push((Tok::Op(c), i..i + 1));
            i += 1;
        } else {
            let len = text[i..].chars().next().map_or(1, char::len_utf8);
            return err(
                format!(
                    "unexpected character `{}` in an expression",
                    &text[i..i + len]
                ),
                i..i + len,
            );
        }
    }
    Ok(out)
}

struct Parser {
    toks: Vec<(Tok, Range<usize>)>,
    pos: usize,
    end: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn here(&self) -> Range<usize> {
        self.toks
            .get(self.pos)
            .map_or(self.end..self.end, |t| t.1.clone())
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Op(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// One level of left-associative binary operators over `next`.
    fn binary(
        &mut self,
        ops: [(char, BinOp); 2],
        next: fn(&mut Parser) -> Result<Parsed, ExprError>,
    ) -> Result<Parsed, ExprError> {
        let mut a = next(self)?;
        loop {
            let at = self.here();
            let Some(&(_, op)) = ops.iter().find(|(c, _)| self.eat(*c)) else {
                return Ok(a);
            };
            let b = next(self)?;
            a = Parsed::Bin(op, Box::new(a), Box::new(b), at);
        }
    }

    fn sum(&mut self) -> Result<Parsed, ExprError> {
        self.binary([('+', BinOp::Add), ('-', BinOp::Sub)], Parser::product)
    }

    fn product(&mut self) -> Result<Parsed, ExprError> {
        self.binary([('*', BinOp::Mul), ('/', BinOp::Div)], Parser::unary)
    }

    fn unary(&mut self) -> Result<Parsed, ExprError> {
        if self.eat('-') {
            return Ok(Parsed::Neg(Box::new(self.unary()?)));
        }
        if self.eat('+') {
            return self.unary();
        }
        self.power()
    }

    fn power(&mut self) -> Result<Parsed, ExprError> {
        let base = self.atom()?;
        if !self.eat('^') {
            return Ok(base);
        }
        let at = self.here();
        let neg = self.eat('-');
        match self.peek().cloned() {
            Some(Tok::Num(n)) if n.fract() == 0.0 && n.abs() <= 64.0 => {
                self.pos += 1;
                let n = n as i32;
                Ok(Parsed::Powi(Box::new(base), if neg { -n } else { n }))
            }
            _ => err(
                "the exponent after `^` must be a whole number, e.g. x^2 or x^-1 (use sqrt for roots)",
                at,
            ),
        }
    }

    fn atom(&mut self) -> Result<Parsed, ExprError> {
        let at = self.here();
        match self.peek().cloned() {
            Some(Tok::Num(v)) => {
                self.pos += 1;
                if let Some(Tok::Ident(u)) = self.peek() {
                    return err(
                        format!(
                            "a number inside an expression has no unit (`{u}` after it): define the quantity as a parameter of its own"
                        ),
                        self.here(),
                    );
                }
                Ok(Parsed::Num(v))
            }
            Some(Tok::Ident(name)) => {
                self.pos += 1;
                if self.eat('(') {
                    let Some(f) = Func::of(&name) else {
                        return err(
                            format!(
                                "unknown function `{name}` (known: sin cos tan asin acos atan atan2 sqrt)"
                            ),
                            at,
                        );
                    };
                    let mut args = vec![self.sum()?];
                    while self.eat(',') {
                        args.push(self.sum()?);
                    }
                    if !self.eat(')') {
                        return err("expected `)` or `,`", self.here());
                    }
                    if args.len() != f.arity() {
                        return err(
                            format!(
                                "`{name}` takes {} argument{}, found {}",
                                f.arity(),
                                if f.arity() == 1 { "" } else { "s" },
                                args.len()
                            ),
                            at,
                        );
                    }
                    return Ok(Parsed::Call(f, args, at));
                }
                if name == "pi" {
                    return Ok(Parsed::Num(std::f64::consts::PI));
                }
                Ok(Parsed::Name(name, at))
            }
            Some(Tok::Op('(')) => {
                self.pos += 1;
                let e = self.sum()?;
                if !self.eat(')') {
                    return err("expected `)`", self.here());
                }
                Ok(e)
            }
            Some(Tok::Op(c)) => err(format!("expected a number, a name or `(`, found `{c}`"), at),
            None => err("the expression ends too early", at),
        }
    }
}

/// Parses an expression; names stay unresolved.
pub fn parse(text: &str) -> Result<Parsed, ExprError> {
    let mut p = Parser {
        toks: tokens(text)?,
        pos: 0,
        end: text.len(),
    };
    let e = p.sum()?;
    if p.pos < p.toks.len() {
        return err(
            "expected an operator or the end of the expression",
            p.here(),
        );
    }
    Ok(e)
}

impl Parsed {
    /// Every name used, with its position.
    pub fn names(&self, out: &mut Vec<(String, Range<usize>)>) {
        match self {
            Parsed::Num(_) => {}
            Parsed::Name(n, at) => out.push((n.clone(), at.clone())),
            Parsed::Neg(a) | Parsed::Powi(a, _) => a.names(out),
            Parsed::Bin(_, a, b, _) => {
                a.names(out);
                b.names(out);
            }
            Parsed::Call(_, args, _) => args.iter().for_each(|a| a.names(out)),
        }
    }

    /// Resolves names through `lookup` (index and dimension of a parameter)
    /// and checks the units; returns the tree and its dimension.
    pub fn resolve(
        &self,
        lookup: &dyn Fn(&str) -> Option<(usize, Dim)>,
    ) -> Result<(ParamExpr, Dim), ExprError> {
        Ok(match self {
            Parsed::Num(v) => (ParamExpr::Num(*v), Dim::ONE),
            Parsed::Name(n, at) => match lookup(n) {
                Some((i, d)) => (ParamExpr::Param(i), d),
                None => return err(format!("unknown parameter `{n}`"), at.clone()),
            },
            Parsed::Neg(a) => {
                let (a, d) = a.resolve(lookup)?;
                (ParamExpr::Neg(Box::new(a)), d)
            }
            Parsed::Powi(a, n) => {
                let (a, d) = a.resolve(lookup)?;
                (ParamExpr::Powi(Box::new(a), *n), d.pow(*n as i8))
            }
            Parsed::Bin(op, a, b, at) => {
                let (a, da) = a.resolve(lookup)?;
                let (b, db) = b.resolve(lookup)?;
                let d = match op {
                    BinOp::Add | BinOp::Sub if !same_but_angle(da, db) => {
                        return err(
                            format!(
                                "`{}` of quantities in {da} and {db}: both sides need the same unit",
                                if *op == BinOp::Add { "+" } else { "-" }
                            ),
                            at.clone(),
                        );
                    }
                    // An angle plus a number (`pi/2 - lambda`) is an angle.
                    BinOp::Add | BinOp::Sub if da.rad == 0 => db,
                    BinOp::Add | BinOp::Sub => da,
                    BinOp::Mul => da.times(db),
                    BinOp::Div => da.times(db.pow(-1)),
                };
                (ParamExpr::Bin(*op, Box::new(a), Box::new(b)), d)
            }
            Parsed::Call(f, args, at) => {
                let mut r = Vec::new();
                let mut dims = Vec::new();
                for a in args {
                    let (e, d) = a.resolve(lookup)?;
                    r.push(e);
                    dims.push(d);
                }
                let d0 = dims[0];
                let angle_or_one = |d: Dim| d == Dim::ANGLE || d == Dim::ONE;
                let d = match f {
                    Func::Sin | Func::Cos | Func::Tan if !angle_or_one(d0) => {
                        return err(
                            format!("`{}` takes an angle, found a quantity in {d0}", f.name()),
                            at.clone(),
                        );
                    }
                    Func::Sin | Func::Cos | Func::Tan => Dim::ONE,
                    Func::Asin | Func::Acos | Func::Atan if d0 != Dim::ONE => {
                        return err(
                            format!(
                                "`{}` takes a dimensionless number, found a quantity in {d0}",
                                f.name()
                            ),
                            at.clone(),
                        );
                    }
                    Func::Asin | Func::Acos | Func::Atan => Dim::ANGLE,
                    Func::Atan2 if !same_but_angle(dims[1], d0) => {
                        return err(
                            format!(
                                "`atan2` of quantities in {d0} and {}: both need the same unit",
                                dims[1]
                            ),
                            at.clone(),
                        );
                    }
                    Func::Atan2 => Dim::ANGLE,
                    Func::Sqrt => match d0.sqrt() {
                        Some(d) => d,
                        None => {
                            return err(
                                format!("`sqrt` of a quantity in {d0} has no unit"),
                                at.clone(),
                            );
                        }
                    },
                };
                (ParamExpr::Call(*f, r), d)
            }
        })
    }
}

/// Equal dimensions, or equal but for the radian (which SI counts as
/// dimensionless: `pi/2 - lambda` is an angle).
fn same_but_angle(a: Dim, b: Dim) -> bool {
    a == b || (a.rad == 0 || b.rad == 0) && Dim { rad: 0, ..a } == Dim { rad: 0, ..b }
}

/// Writes the expression back as text with the parameters' names (for
/// generated documentation).
pub fn display(e: &ParamExpr, name: &dyn Fn(usize) -> String) -> String {
    fn prec(e: &ParamExpr) -> u8 {
        match e {
            ParamExpr::Bin(BinOp::Add | BinOp::Sub, ..) => 1,
            ParamExpr::Bin(..) => 2,
            ParamExpr::Neg(_) => 3,
            _ => 4,
        }
    }
    fn go(e: &ParamExpr, name: &dyn Fn(usize) -> String, out: &mut String) {
        let wrap = |x: &ParamExpr, min: u8, out: &mut String| {
            if prec(x) < min {
                out.push('(');
                go(x, name, out);
                out.push(')');
            } else {
                go(x, name, out);
            }
        };
        match e {
            ParamExpr::Num(v) if *v == std::f64::consts::PI => out.push_str("pi"),
            ParamExpr::Num(v) => out.push_str(&format!("{v}")),
            ParamExpr::Param(i) => out.push_str(&name(*i)),
            ParamExpr::Neg(a) => {
                out.push('-');
                wrap(a, 3, out);
            }
            ParamExpr::Bin(op, a, b) => {
                let (sym, p) = match op {
                    BinOp::Add => (" + ", 1),
                    BinOp::Sub => (" - ", 1),
                    BinOp::Mul => ("*", 2),
                    BinOp::Div => ("/", 2),
                };
                wrap(a, p, out);
                out.push_str(sym);
                // The right operand of - and / binds tighter.
                wrap(
                    b,
                    if matches!(op, BinOp::Sub | BinOp::Div) {
                        p + 1
                    } else {
                        p
                    },
                    out,
                );
            }
            ParamExpr::Powi(a, n) => {
                wrap(a, 4, out);
                out.push_str(&format!("^{n}"));
            }
            ParamExpr::Call(f, args) => {
                out.push_str(f.name());
                out.push('(');
                for (k, a) in args.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    go(a, name, out);
                }
                out.push(')');
            }
        }
    }
    let mut s = String::new();
    go(e, name, &mut s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lookup(n: &str) -> Option<(usize, Dim)> {
        match n {
            "w" => Some((0, Dim::LENGTH)),
            "c" => Some((1, Dim::LENGTH)),
            "lambda" => Some((2, Dim::ANGLE)),
            "m" => Some((3, Dim::MASS)),
            _ => None,
        }
    }

    fn value(i: usize) -> f64 {
        [1.02, 0.08, std::f64::consts::PI / 10.0, 85.0][i]
    }

    fn eval(text: &str) -> Result<(f64, Dim), ExprError> {
        let (e, d) = parse(text)?.resolve(&lookup)?;
        Ok((e.eval(&value), d))
    }

    #[test]
    fn evaluates_with_precedence_and_units() {
        let (v, d) = eval("w + c*cos(lambda) - 2*c").unwrap();
        assert_eq!(
            v,
            1.02 + 0.08 * (std::f64::consts::PI / 10.0).cos() - 2.0 * 0.08
        );
        assert_eq!(d, Dim::LENGTH);
        assert_eq!(eval("-w^2").unwrap().0, -(1.02f64 * 1.02));
        assert_eq!(eval("w^2").unwrap().1, Dim::of("m^2"));
        assert_eq!(eval("2^-1").unwrap().0, 0.5);
        assert_eq!(eval("w/c/2").unwrap().0, 1.02 / 0.08 / 2.0);
        assert_eq!(eval("w - c - c").unwrap().0, 1.02 - 0.08 - 0.08);
        assert_eq!(
            eval("pi/2 - lambda").unwrap().1,
            Dim::ANGLE,
            "pi is dimensionless"
        );
        let (v, d) = eval("atan2(c, w)").unwrap();
        assert_eq!((v, d), (0.08f64.atan2(1.02), Dim::ANGLE));
        assert_eq!(eval("sqrt(w*c)").unwrap().1, Dim::LENGTH);
        assert_eq!(eval("1.5e-1").unwrap().0, 0.15);
    }

    #[test]
    fn unit_errors_point_at_the_operator_or_function() {
        let e = eval("w + m").unwrap_err();
        assert_eq!(e.at, 2..3);
        assert!(e.message.contains("kg") && e.message.contains("m"), "{e}");
        let e = eval("2*sin(w)").unwrap_err();
        assert_eq!(e.at, 2..5);
        assert!(e.message.contains("angle"), "{e}");
        assert!(eval("asin(lambda)").is_err());
        assert!(eval("sqrt(w)").unwrap_err().message.contains("sqrt"));
        assert!(eval("atan2(w, m)").is_err());
    }

    #[test]
    fn syntax_errors_name_the_place() {
        assert_eq!(eval("w +").unwrap_err().at, 3..3);
        assert_eq!(eval("w $ c").unwrap_err().at, 2..3);
        assert_eq!(eval("cosh(w)").unwrap_err().at, 0..4);
        assert_eq!(eval("w c").unwrap_err().at, 2..3);
        assert_eq!(eval("0.1 m").unwrap_err().at, 4..5);
        assert_eq!(eval("w^c").unwrap_err().at, 2..3);
        assert!(
            eval("atan2(w)")
                .unwrap_err()
                .message
                .contains("2 arguments")
        );
        assert_eq!(eval("(w + c").unwrap_err().at, 6..6);
        let e = eval("w + x_F").unwrap_err();
        assert_eq!(
            (e.at, e.message.as_str()),
            (4..7, "unknown parameter `x_F`")
        );
    }

    #[test]
    fn display_writes_what_parses_back_to_the_same_tree() {
        for text in [
            "w + c*cos(lambda)",
            "-(w - c)",
            "w - (c - w)",
            "w/(c*c)",
            "(w + c)^2",
            "atan2(c, w) - pi/2",
        ] {
            let (e, _) = parse(text).unwrap().resolve(&lookup).unwrap();
            let names = ["w", "c", "lambda", "m"];
            let shown = display(&e, &|i| names[i].to_string());
            let (back, _) = parse(&shown).unwrap().resolve(&lookup).unwrap();
            assert_eq!(back, e, "{text} -> {shown}");
        }
    }
}
