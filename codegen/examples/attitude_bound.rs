//! How many operations of the Whipple bicycle's constrained right-hand side
//! (`kane_dynamics`) and of its parts depend on the rear frame's attitude:
//! each function as generated, and again with the root's quaternion fixed
//! at the identity (substituted symbolically before lowering, so the CSE
//! folds what the attitude costs). The second count is what is left when
//! the attitude costs nothing: a floor for any reformulation that only
//! makes the attitude cheaper (another root velocity frame, other root
//! coordinates), behind the README's "Constraints, linearisation and the
//! Whipple benchmark" on the 1 us step.
//! Counts are without the parameter hoist of the generated file (whose
//! `kane_dynamics` has ~80 fewer).
//!
//! Run: `cargo run --release -p codegen --example attitude_bound`

use codegen::expr::{Graph, Id};
use codegen::program::lower;
use rustc_hash::FxHashMap;

fn main() {
    let src = include_str!("../../tests/models/whipple.toml");
    let spec =
        model_spec::parse(src, "tests/models/whipple.toml").expect("the shipped spec parses");
    let mut g = Graph::for_params(&spec.params);
    let builder = codegen::model::ModelBuilder::new(&mut g, &spec);
    let defs = builder.definitions(&mut g);
    let (one, zero) = (g.constant(1.0), g.constant(0.0));
    for name in [
        "kane_dynamics",
        "dynamics",
        "mass_matrix",
        "constraint_jacobian",
        "constraint_bias",
    ] {
        let def = defs
            .iter()
            .find(|d| d.name == name)
            .expect("the Whipple spec has constraints")
            .clone();
        let y = &def
            .inputs
            .iter()
            .find(|i| i.name == "y")
            .expect("every function takes y")
            .vars;
        // y = (x, y, z, e0, e1, e2, e3, ...): the identity attitude.
        let subs: FxHashMap<u32, Id> = (3..7)
            .map(|k| {
                let v = g.var_index(y[k]).expect("y are variables");
                (v, if k == 3 { one } else { zero })
            })
            .collect();
        let mut fixed = def.clone();
        for o in fixed.outputs.iter_mut() {
            o.entries = g.substitute(&o.entries, &subs);
        }
        let (full, level) = (lower(&g, def, None), lower(&g, fixed, None));
        println!("{name}: {}", full.counts);
        println!("  at the identity attitude: {}", level.counts);
    }
}
