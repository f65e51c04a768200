//! The instruction interpreter (`bike-aim eval --spec`) against the
//! compiled racebike: the emitted Rust and the lowered instruction list are
//! the same program.

use bike_aim::interpreted::Interpreted;
use proptest::prelude::*;
use runtime::evaluator::{Compiled, Evaluator};

use crate::common::{spec, state};

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn compiled_code_equals_the_interpreted_programs((y, z) in state()) {
        let a = Compiled::default().evaluate(&y, &z);
        let b = Interpreted::new(&spec()).evaluate(&y, &z);
        prop_assert_eq!(a, b);
    }
}

/// Every entry of a generated `FUNCTIONS` table, called through flat
/// slices, equals the interpreted program of that name, on both builds of
/// the generated functions (AVX where the CPU has it, and the baseline one:
/// `isa::force_baseline`): the adaptors pass each argument in its place and
/// read matrices row-major, and the two instruction sets give the same bits.
/// y and z are the caller's states (the racebike's seeded riding states,
/// the Whipple's drawn with a unit quaternion); the other inputs (road
/// normal, deflection, zdot, u, q_ext, AIM forces, patch axes) a fixed
/// normal and deflection and a seeded stream.
macro_rules! table_against_interpreter {
    ($module:ident, $spec:expr, $count:expr, $states:expr) => {{
        use generated::$module::{FUNCTIONS, Model, isa};
        let m = Model::default();
        let interp = Interpreted::new(&$spec);
        assert_eq!(FUNCTIONS.len(), $count);
        let states: Vec<(Vec<f64>, Vec<f64>)> = $states;
        for baseline in [false, true] {
            isa::force_baseline(baseline);
            for (k, (y, z)) in states.iter().enumerate() {
                for f in &FUNCTIONS {
                    assert!(interp.has(f.name), "{}", f.name);
                    let inputs: Vec<Vec<f64>> = f
                        .inputs
                        .iter()
                        .enumerate()
                        .map(|(j, a)| match a.name {
                            "y" => y.clone(),
                            "z" => z.clone(),
                            "n" => vec![0.1, -0.05, 0.99],
                            "s" => vec![0.004 + 0.001 * k as f64],
                            _ => (0..a.len())
                                .map(|i| ((i + 3 * j + k) as f64 * 0.37).sin())
                                .collect(),
                        })
                        .collect();
                    let refs: Vec<&[f64]> = inputs.iter().map(|v| v.as_slice()).collect();
                    let mut outs: Vec<Vec<f64>> =
                        f.outputs.iter().map(|a| vec![f64::NAN; a.len()]).collect();
                    let mut out_refs: Vec<&mut [f64]> =
                        outs.iter_mut().map(|v| v.as_mut_slice()).collect();
                    f.call(&m, &refs, &mut out_refs).unwrap();
                    let want = interp.run(f.name, &refs);
                    let same_bits = outs
                        .iter()
                        .flatten()
                        .zip(want.iter().flatten())
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    let same_shape = outs.iter().map(Vec::len).eq(want.iter().map(Vec::len));
                    assert!(
                        same_bits && same_shape,
                        "{} at state {k}, baseline build only: {baseline}: {outs:?} against {want:?}",
                        f.name
                    );
                }
            }
        }
        isa::force_baseline(false);
    }};
}

#[test]
fn the_function_table_runs_every_generated_function_in_place() {
    let states = reference::testing::seeded_states(8)
        .into_iter()
        .map(|(y, z)| (y.to_vec(), z.to_vec()))
        .collect();
    table_against_interpreter!(racebike, spec(), 77, states);
}

#[test]
fn the_whipple_function_table_runs_every_generated_function_in_place() {
    use generated::whipple::{N_Y, N_Z, QUATERNION_AT};
    let states = (0..8)
        .map(|k| {
            let mut y: Vec<f64> = (0..N_Y)
                .map(|i| ((7 * k + i) as f64 * 0.61).cos())
                .collect();
            let q = QUATERNION_AT.expect("a floating rear frame");
            let n = y[q..q + 4].iter().map(|e| e * e).sum::<f64>().sqrt();
            y[q..q + 4].iter_mut().for_each(|e| *e /= n);
            let z = (0..N_Z)
                .map(|i| 3.0 * ((5 * k + 2 * i) as f64 * 0.29).sin())
                .collect();
            (y, z)
        })
        .collect();
    let spec = model_spec::load(crate::common::root("tests/models/whipple.toml")).unwrap();
    table_against_interpreter!(whipple, spec, 59, states);
}

/// A call with the wrong number or length of arrays is an error that names
/// the function and the argument, not a panic.
#[test]
fn the_function_table_refuses_wrong_arrays() {
    use generated::racebike::{Model, function};
    let m = Model::default();
    let f = function("J_vz_C").unwrap();
    let y = [0.0; 12];
    let mut j = [0.0; 33];
    let e = f.call(&m, &[&y[..11]], &mut [&mut j]).unwrap_err();
    assert_eq!(
        e,
        "`J_vz_C`: input `y` has 11 entries, expected 12 (shape [12])"
    );
    let e = f.call(&m, &[&y, &y], &mut [&mut j]).unwrap_err();
    assert_eq!(e, "`J_vz_C` takes 1 input, got 2");
    let e = f.call(&m, &[&y], &mut [&mut j[..30]]).unwrap_err();
    assert_eq!(
        e,
        "`J_vz_C`: output `J` has 30 entries, expected 33 (shape [3, 11])"
    );
    assert!(function("no_such").is_none());
}
