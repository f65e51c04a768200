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
