//! The DAG's invariant under any sequence of builder calls: every node's
//! children have smaller ids than the node (so one linear sweep is a
//! topological order), and hash-consing stores each node once.

use codegen::expr::Graph;
use proptest::prelude::*;

/// One builder call on operands picked (modulo the current count) from the
/// ids made so far.
#[derive(Clone, Debug)]
enum Call {
    Const(i8),
    Param(u8),
    Var,
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Neg(usize),
    Sin(usize),
    Cos(usize),
    Sqrt(usize),
}

fn call() -> impl Strategy<Value = Call> {
    let i = 0..1000usize;
    prop_oneof![
        any::<i8>().prop_map(Call::Const),
        (0..3u8).prop_map(Call::Param),
        Just(Call::Var),
        (i.clone(), i.clone()).prop_map(|(a, b)| Call::Add(a, b)),
        (i.clone(), i.clone()).prop_map(|(a, b)| Call::Sub(a, b)),
        (i.clone(), i.clone()).prop_map(|(a, b)| Call::Mul(a, b)),
        (i.clone(), i.clone()).prop_map(|(a, b)| Call::Div(a, b)),
        i.clone().prop_map(Call::Neg),
        i.clone().prop_map(Call::Sin),
        i.clone().prop_map(Call::Cos),
        i.prop_map(Call::Sqrt),
    ]
}

proptest! {
    #[test]
    fn children_precede_their_node_and_nodes_are_unique(calls in prop::collection::vec(call(), 1..200)) {
        let mut g = Graph::new(vec!["a".into(), "b".into(), "c".into()]);
        let mut ids = vec![g.new_var("x0")];
        let mut vars = 1;
        for c in calls {
            let pick = |k: usize| ids[k % ids.len()];
            let id = match c {
                Call::Const(v) => g.constant(v as f64 / 4.0),
                Call::Param(p) => g.param(p as usize),
                Call::Var => {
                    vars += 1;
                    g.new_var(format!("x{vars}"))
                }
                Call::Add(a, b) => g.add(pick(a), pick(b)),
                Call::Sub(a, b) => g.sub(pick(a), pick(b)),
                Call::Mul(a, b) => g.mul(pick(a), pick(b)),
                Call::Div(a, b) => g.div(pick(a), pick(b)),
                Call::Neg(a) => g.neg(pick(a)),
                Call::Sin(a) => g.sin(pick(a)),
                Call::Cos(a) => g.cos(pick(a)),
                Call::Sqrt(a) => g.sqrt(pick(a)),
            };
            ids.push(id);
        }
        let mut seen = std::collections::HashSet::new();
        for i in 0..g.len() {
            let node = g.node(g.id_at(i));
            for c in node.children() {
                prop_assert!(c.index() < i, "node {i} has child {}", c.index());
            }
            prop_assert!(seen.insert(node), "node {i} stored twice");
        }
    }

    #[test]
    fn an_id_exists_only_for_a_node(extra in 0..50usize) {
        let mut g = Graph::new(vec![]);
        g.new_var("x");
        let past = g.len() + extra;
        prop_assert!(std::panic::catch_unwind(|| g.id_at(past)).is_err());
    }
}
