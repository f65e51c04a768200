//! Spec diagnostics: one variant per failure kind, each with a label on the
//! offending text; [`SpecError`] carries all problems of one file at once and
//! renders them with file, line and column (miette).

use miette::{Diagnostic, NamedSource, SourceSpan};
use thiserror::Error;

/// One problem found in a spec.
#[derive(Debug, Error, Diagnostic, Clone, PartialEq)]
pub enum Problem {
    /// The file is not valid TOML or does not have the expected shape.
    #[error("syntax error: {message}")]
    #[diagnostic(code(spec::syntax))]
    Syntax {
        /// Parser message.
        message: String,
        /// Where.
        #[label("here")]
        at: SourceSpan,
    },
    /// A name that refers to nothing defined in the spec.
    #[error("unknown {kind} `{name}`")]
    #[diagnostic(code(spec::unknown), help("{help}"))]
    Unknown {
        /// What kind of thing was referred to (body, point, parameter, ...).
        kind: &'static str,
        /// The name.
        name: String,
        /// Where it is used.
        #[label("not defined in this spec")]
        at: SourceSpan,
        /// What exists instead.
        help: String,
    },
    /// Two things of one kind with the same name.
    #[error("duplicate {kind} `{name}`")]
    #[diagnostic(code(spec::duplicate))]
    Duplicate {
        /// Kind of thing.
        kind: &'static str,
        /// The name.
        name: String,
        /// Second definition.
        #[label("defined again here")]
        at: SourceSpan,
        /// First definition.
        #[label("first defined here")]
        first: SourceSpan,
    },
    /// More than one body hangs off the world.
    #[error("more than one root: bodies `{first_body}` and `{body}` are both attached to `world`")]
    #[diagnostic(
        code(spec::roots),
        help("a model has exactly one root joint whose parent is `world`")
    )]
    MultipleRoots {
        /// The first root body.
        first_body: String,
        /// The other root body.
        body: String,
        /// The second root joint.
        #[label("second root joint")]
        at: SourceSpan,
        /// The first root joint.
        #[label("first root joint")]
        first: SourceSpan,
    },
    /// No joint attaches anything to the world.
    #[error("no root: no joint has parent `world`")]
    #[diagnostic(code(spec::roots))]
    NoRoot {
        /// The joints table.
        #[label("none of these joints is attached to `world`")]
        at: SourceSpan,
    },
    /// A body that no joint moves.
    #[error("body `{body}` is not the child of any joint")]
    #[diagnostic(code(spec::tree), help("add a [[joint]] with child = \"{body}\""))]
    Unattached {
        /// Body id.
        body: String,
        /// The body.
        #[label("no joint attaches this body")]
        at: SourceSpan,
    },
    /// A body with two parent joints, or a chain of parents that closes on itself.
    #[error("kinematic loop: {detail}")]
    #[diagnostic(
        code(spec::kinematic_loop),
        help("the joints must form a tree: each body has exactly one parent joint")
    )]
    Loop {
        /// What closes the loop.
        detail: String,
        /// The joint closing the loop.
        #[label("this joint closes the loop")]
        at: SourceSpan,
    },
    /// Mass not strictly positive.
    #[error("mass of body `{body}` must be positive, got {value} kg")]
    #[diagnostic(code(spec::mass))]
    NonPositiveMass {
        /// Body id.
        body: String,
        /// Value in kg.
        value: f64,
        /// The mass entry.
        #[label("mass of `{body}`")]
        at: SourceSpan,
    },
    /// Inertia tensor not symmetric.
    #[error(
        "inertia tensor of body `{body}` is not symmetric: entry ({i},{j}) differs from ({j},{i})"
    )]
    #[diagnostic(code(spec::inertia))]
    InertiaNotSymmetric {
        /// Body id.
        body: String,
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// The tensor.
        #[label("not symmetric")]
        at: SourceSpan,
    },
    /// Inertia tensor not positive definite.
    #[error(
        "inertia tensor of body `{body}` is not positive definite (principal moments {moments})"
    )]
    #[diagnostic(code(spec::inertia))]
    InertiaNotPositiveDefinite {
        /// Body id.
        body: String,
        /// Principal moments, formatted.
        moments: String,
        /// The tensor.
        #[label("not positive definite")]
        at: SourceSpan,
    },
    /// Principal moments violate A + B >= C.
    #[error(
        "inertia tensor of body `{body}` violates the triangle inequality: principal moments {moments}"
    )]
    #[diagnostic(
        code(spec::inertia),
        help(
            "no rigid body has one principal moment larger than the sum of the other two; to keep such data on purpose, set waive_triangle_inequality = \"<reason>\" on the body"
        )
    )]
    InertiaTriangle {
        /// Body id.
        body: String,
        /// Principal moments, formatted.
        moments: String,
        /// The tensor.
        #[label("not physically realisable")]
        at: SourceSpan,
    },
    /// Joint axis of zero length.
    #[error("joint `{joint}` has a zero-length axis")]
    #[diagnostic(code(spec::axis))]
    ZeroAxis {
        /// Joint name.
        joint: String,
        /// The axis.
        #[label("zero-length axis")]
        at: SourceSpan,
    },
    /// A quantity that cannot be read, or with an unknown unit.
    #[error("bad quantity `{text}`: {reason}")]
    #[diagnostic(code(spec::unit))]
    BadQuantity {
        /// What was written.
        text: String,
        /// Why it is rejected.
        reason: String,
        /// Where.
        #[label("cannot read this quantity")]
        at: SourceSpan,
    },
    /// A parameter expression that cannot be read, or whose units disagree.
    #[error("parameter `{name}`: {message}")]
    #[diagnostic(code(spec::expression), help("{help}"))]
    BadExpression {
        /// The parameter being defined.
        name: String,
        /// What is wrong.
        message: String,
        /// Where in the expression.
        #[label("here")]
        at: SourceSpan,
        /// What the language offers.
        help: String,
    },
    /// Parameters defined through each other.
    #[error("parameter `{name}` is defined through itself: {cycle}")]
    #[diagnostic(
        code(spec::cycle),
        help("a derived parameter may use base parameters and other derived ones, but not itself")
    )]
    ParamCycle {
        /// The first parameter of the cycle.
        name: String,
        /// The cycle, `a -> b -> a`.
        cycle: String,
        /// Its definition.
        #[label("defined through itself")]
        at: SourceSpan,
    },
    /// A parameter used where another dimension is needed.
    #[error("inconsistent unit: `{name}` is in {found} but {role} needs {expected}")]
    #[diagnostic(code(spec::unit))]
    InconsistentUnit {
        /// Parameter name.
        name: String,
        /// Its dimension.
        found: String,
        /// The dimension needed.
        expected: String,
        /// Where it is used.
        role: String,
        /// The use.
        #[label("used here as {role}")]
        at: SourceSpan,
        /// The definition.
        #[label("defined here in {found}")]
        def: SourceSpan,
    },
    /// Anything else of the wrong shape (vector length, unknown joint type, ...).
    #[error("{message}")]
    #[diagnostic(code(spec::invalid))]
    Invalid {
        /// What is wrong.
        message: String,
        /// Where.
        #[label("{label}")]
        at: SourceSpan,
        /// Label text.
        label: String,
    },
}

/// Every problem of one spec file, reported together.
#[derive(Debug, Error, Diagnostic)]
#[error("{path}: {} problem{} in the model spec", problems.len(), if problems.len() == 1 { "" } else { "s" })]
#[diagnostic(code(spec::invalid_spec))]
pub struct SpecError {
    /// Path of the spec as given.
    pub path: String,
    /// The source, for rendering.
    #[source_code]
    pub src: NamedSource<String>,
    /// All problems, in file order.
    #[related]
    pub problems: Vec<Problem>,
}

/// Reading the spec file failed before parsing.
#[derive(Debug, Error, Diagnostic)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read spec `{path}`: {source}")]
    #[diagnostic(code(spec::io))]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The spec has problems.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Spec(#[from] Box<SpecError>),
}

impl SpecError {
    /// The problems of the file `path` whose text is `src`.
    pub fn new(path: &str, src: &str, problems: Vec<Problem>) -> Box<SpecError> {
        Box::new(SpecError {
            path: path.to_string(),
            src: NamedSource::new(path, src.to_string()),
            problems,
        })
    }

    /// Renders all problems as plain text (no colour), with file:line:column
    /// and source excerpts. Used by the CLI when stderr is not a terminal
    /// and by the snapshot tests.
    pub fn render_plain(&self) -> String {
        let mut out = String::new();
        let handler =
            miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
                .with_width(100);
        handler
            .render_report(&mut out, self)
            .expect("writing to a String cannot fail");
        out
    }
}

impl Problem {
    /// The syntax problem of a TOML parse error.
    pub fn syntax(e: &toml::de::Error) -> Problem {
        let span = e.span().unwrap_or(0..0);
        Problem::Syntax {
            message: e.message().trim().to_string(),
            at: (span.start, span.end.saturating_sub(span.start)).into(),
        }
    }

    /// Byte offset of the primary label, for ordering problems by position.
    pub fn offset(&self) -> usize {
        self.labels()
            .and_then(|mut l| l.next())
            .map(|l| l.offset())
            .unwrap_or(0)
    }
}

/// A spec warning with its source, for rendering like the errors.
#[derive(Debug, Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code(spec::warning), severity(Warning), help("{help}"))]
pub struct WarningReport {
    /// What is suspicious.
    pub message: String,
    /// What to do.
    pub help: String,
    /// The spec text.
    #[source_code]
    pub src: NamedSource<String>,
    /// Where.
    #[label("here")]
    pub at: SourceSpan,
}

impl WarningReport {
    /// The report of `w` in the file `path` whose text is `src`.
    pub fn new(w: &crate::spec::Warning, path: &str, src: &str) -> WarningReport {
        WarningReport {
            message: w.message.clone(),
            help: w.help.clone(),
            src: NamedSource::new(path, src.to_string()),
            at: (w.span.start, w.span.len()).into(),
        }
    }

    /// One line, `path:line:column: message`, for build scripts.
    pub fn one_line(w: &crate::spec::Warning, path: &str, src: &str) -> String {
        let before = &src[..w.span.start.min(src.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        format!("{path}:{line}:{col}: {}", w.message)
    }

    /// Rendered as plain text with the source excerpt.
    pub fn render_plain(&self) -> String {
        let mut out = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100)
            .render_report(&mut out, self)
            .expect("writing to a String cannot fail");
        out
    }
}
