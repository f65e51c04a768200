//! `bike-aim eval`: reads a JSON array of states `[{"y": [..], "z": [..]}, ...]`
//! and evaluates each with an [`Evaluator`]; input problems name the state
//! and the field. With `--functions`, every generated function of the model
//! is run as well ([`functions`]): orientations, Jacobians, tyre contacts,
//! constraint functions, ..., each on the inputs it takes (a state may
//! give `n`, `s`, `zdot`, `q_aim`, `A_Ip` beside `y` and `z`; `n` defaults
//! to the flat road's normal (0, 0, 1) and `s` to 0).

use serde::Deserialize;
use serde_json::{Map, Value, json};
use thiserror::Error;

use runtime::evaluator::{Evaluation, Evaluator};

use crate::interpreted::Interpreted;

/// One input state.
#[derive(Debug, Deserialize)]
pub struct State {
    /// Generalized coordinates.
    pub y: Vec<f64>,
    /// Generalized velocities.
    pub z: Vec<f64>,
    /// Other inputs of the generated functions, by argument name.
    #[serde(flatten)]
    pub other: std::collections::BTreeMap<String, Vec<f64>>,
}

/// Why the states cannot be evaluated.
#[derive(Debug, Error)]
pub enum EvalError {
    /// Not a JSON array of `{"y": [...], "z": [...]}` objects.
    #[error("input is not a JSON array of {{\"y\": [...], \"z\": [...]}} states: {0}")]
    Json(#[from] serde_json::Error),
    /// Wrong number of entries.
    #[error("state {state}: `{field}` has {found} entries, the model needs {expected}")]
    Length {
        /// Index of the state in the array.
        state: usize,
        /// `y` or `z`.
        field: &'static str,
        /// Needed length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A field no generated function takes.
    #[error("state {state}: unknown field `{field}` (known: y, z{known})")]
    Unknown {
        /// Index of the state.
        state: usize,
        /// The field.
        field: String,
        /// The other inputs, `, n, s, ...`.
        known: String,
    },
    /// An input of the wrong length.
    #[error(
        "state {state}: `{field}` has {found} entries, the functions that take it need {expected}"
    )]
    InputLength {
        /// Index of the state.
        state: usize,
        /// The input.
        field: String,
        /// Needed.
        expected: usize,
        /// Given.
        found: usize,
    },
    /// The quaternion is not of unit length.
    #[error("state {state}: quaternion y[{at}..{}] has norm {norm}, it must be a unit quaternion (|p| = 1 within 1e-6)", at + 4)]
    Quaternion {
        /// Index of the state.
        state: usize,
        /// First quaternion index in y.
        at: usize,
        /// Its norm.
        norm: f64,
    },
}

/// Parses and checks the states against the evaluator's dimensions; `other`
/// lists the further inputs (name, length) the states may give.
pub fn parse_states(
    text: &str,
    ev: &dyn Evaluator,
    other: &[(String, usize)],
) -> Result<Vec<State>, EvalError> {
    let states: Vec<State> = serde_json::from_str(text)?;
    for (i, s) in states.iter().enumerate() {
        for (field, v) in &s.other {
            match other.iter().find(|(n, _)| n == field) {
                None => {
                    return Err(EvalError::Unknown {
                        state: i,
                        field: field.clone(),
                        known: other.iter().map(|(n, _)| format!(", {n}")).collect(),
                    });
                }
                Some((_, n)) if *n != v.len() => {
                    return Err(EvalError::InputLength {
                        state: i,
                        field: field.clone(),
                        expected: *n,
                        found: v.len(),
                    });
                }
                Some(_) => {}
            }
        }
        for (field, v, n) in [("y", &s.y, ev.n_y()), ("z", &s.z, ev.n_z())] {
            if v.len() != n {
                return Err(EvalError::Length {
                    state: i,
                    field,
                    expected: n,
                    found: v.len(),
                });
            }
        }
        if let Some(at) = ev.quaternion_at() {
            let norm = s.y[at..at + 4].iter().map(|e| e * e).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(EvalError::Quaternion { state: i, at, norm });
            }
        }
    }
    Ok(states)
}

/// Evaluates every state; returns the JSON array to print.
pub fn run(text: &str, ev: &dyn Evaluator) -> Result<Value, EvalError> {
    let states = parse_states(text, ev, &[])?;
    Ok(Value::Array(
        states
            .iter()
            .map(|s| to_json(&ev.evaluate(&s.y, &s.z)))
            .collect(),
    ))
}

/// The JSON object `bike-aim eval` prints for state `e`.
pub fn to_json(e: &Evaluation) -> Value {
    let by_body = |v: &[[f64; 3]]| -> Value {
        let mut m = Map::new();
        for (id, x) in e.bodies.iter().zip(v) {
            m.insert(id.clone(), json!(x));
        }
        Value::Object(m)
    };
    let mut o = Map::new();
    o.insert("y".into(), json!(e.y));
    o.insert("z".into(), json!(e.z));
    o.insert("M".into(), json!(e.m));
    o.insert("q_app".into(), json!(e.q_app));
    o.insert("q_gyro".into(), json!(e.q_gyro));
    o.insert("q_grav".into(), json!(e.q_grav));
    o.insert("r_cog".into(), by_body(&e.r_cog));
    o.insert("v_cog".into(), by_body(&e.v_cog));
    o.insert("omega".into(), by_body(&e.omega));
    let mut pts = Map::new();
    for (name, r, v) in &e.points {
        if name == "H1" || name == "V1" {
            o.insert(format!("r_{name}"), json!(r));
            o.insert(format!("v_{name}"), json!(v));
        }
        pts.insert(name.clone(), json!({ "r": r, "v": v }));
    }
    o.insert("points".into(), Value::Object(pts));
    o.insert("T".into(), json!(e.kinetic_energy));
    o.insert("ydot".into(), json!(e.ydot));
    Value::Object(o)
}

/// The inputs besides y and z that the model's generated functions take,
/// with their lengths (`n` 3, `s` 1, `zdot`, ...).
pub fn other_inputs(ev: &Interpreted) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for p in &ev.model.programs {
        for i in &p.def.inputs {
            if i.name != "y" && i.name != "z" && !out.iter().any(|(n, _)| *n == i.name) {
                out.push((i.name.clone(), i.vars.len()));
            }
        }
    }
    out
}

/// Every generated function of `ev` at `state`: `{name: {output: value}}`
/// (matrices as rows), and the functions left out for a missing input.
pub fn functions(ev: &Interpreted, state: &State) -> (Value, Value) {
    // The ground's normal, no crown offset, Kane's independent speeds
    // those of z, no extra forces.
    let default = |name: &str| -> Option<Vec<f64>> {
        match name {
            "n" => Some(vec![0.0, 0.0, 1.0]),
            "s" => Some(vec![0.0]),
            "u" => Some(
                ev.model
                    .tables
                    .kane_independent
                    .iter()
                    .map(|&i| state.z[i])
                    .collect(),
            ),
            "q_ext" => Some(vec![0.0; state.z.len()]),
            _ => None,
        }
    };
    let mut done = Map::new();
    let mut skipped = Map::new();
    for p in &ev.model.programs {
        let mut args: Vec<Vec<f64>> = Vec::new();
        let mut missing = Vec::new();
        for i in &p.def.inputs {
            let v = match i.name.as_str() {
                "y" => Some(state.y.clone()),
                "z" => Some(state.z.clone()),
                n => state.other.get(n).cloned().or_else(|| default(n)),
            };
            match v {
                Some(v) => args.push(v),
                None => missing.push(i.name.clone()),
            }
        }
        if !missing.is_empty() {
            skipped.insert(p.def.name.clone(), json!(missing));
            continue;
        }
        let refs: Vec<&[f64]> = args.iter().map(|a| a.as_slice()).collect();
        let out = ev.run(&p.def.name, &refs);
        let mut o = Map::new();
        for (def, vals) in p.def.outputs.iter().zip(out) {
            let v = match def.shape {
                codegen::program::Shape::Matrix(_, c) => json!(vals.chunks(c).collect::<Vec<_>>()),
                codegen::program::Shape::Vector(_) => json!(vals),
            };
            o.insert(def.name.clone(), v);
        }
        done.insert(p.def.name.clone(), Value::Object(o));
    }
    (Value::Object(done), Value::Object(skipped))
}

/// `run` with every generated function of the interpreted model added to
/// each state's object (`functions`, and `skipped` for a missing input).
pub fn run_functions(text: &str, ev: &Interpreted) -> Result<Value, EvalError> {
    let other = other_inputs(ev);
    let states = parse_states(text, ev, &other)?;
    Ok(Value::Array(
        states
            .iter()
            .map(|s| {
                let mut o = to_json(&ev.evaluate(&s.y, &s.z));
                let (f, skipped) = functions(ev, s);
                let m = o.as_object_mut().expect("an object");
                m.insert("functions".into(), f);
                m.insert("skipped".into(), skipped);
                o
            })
            .collect(),
    ))
}
