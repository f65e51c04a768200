//! `bike-aim eval`: reads a JSON array of states `[{"y": [..], "z": [..]}, ...]`
//! and evaluates each with an [`Evaluator`]; input problems name the state
//! and the field.

use serde::Deserialize;
use serde_json::{Map, Value, json};
use thiserror::Error;

use runtime::evaluator::{Evaluation, Evaluator};

/// One input state.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// Generalized coordinates.
    pub y: Vec<f64>,
    /// Generalized velocities.
    pub z: Vec<f64>,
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

/// Parses and checks the states against the evaluator's dimensions.
pub fn parse_states(text: &str, ev: &dyn Evaluator) -> Result<Vec<State>, EvalError> {
    let states: Vec<State> = serde_json::from_str(text)?;
    for (i, s) in states.iter().enumerate() {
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
    let states = parse_states(text, ev)?;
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
