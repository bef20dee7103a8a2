use super::narrow::{narrowed_for_search, project_to_relevant, renumber_facts};
use super::*;
use crate::pddl::task::Task;
use crate::pddl::task::{Fact, FactKind, Operator};

/// Facts: 0 start, 1 goal, 2 a precondition of `finish`, 3 a fact nothing needs.
fn task() -> Task {
    Task {
        facts: (0..4)
            .map(|i| Fact {
                predicate: format!("f{i}"),
                args: vec![],
                kind: FactKind::Atom,
            })
            .collect(),
        operators: vec![
            Operator::unit("note", &[0], &[3], &[]),
            Operator::unit("prepare", &[0], &[2, 3], &[]),
            Operator::unit("prepare-again", &[0], &[2], &[]),
            Operator::unit("half", &[0], &[2], &[0]),
            Operator::unit("finish", &[2], &[1], &[3]),
        ],
        initial: State::from_facts(4, [0]),
        goal: vec![1],
        has_cost_metric: false,
    }
}

#[test]
fn projection_drops_what_nothing_observes_and_keeps_the_optimal_plan() {
    let full = task();
    let (mut narrow, mut original) = narrowed_for_search(&full, &full.initial, &full.goal);
    project_to_relevant(&mut narrow, &mut original);
    // `note` only adds an unobserved fact; `prepare-again` equals `prepare` once
    // fact 3 is dropped; `half` deletes more and stays; `finish` stays.
    assert_eq!(original, vec![1, 3, 4]);
    assert!(narrow.operators.iter().all(|o| !o.add.contains(&3)));
    assert!(narrow.operators.iter().all(|o| !o.delete.contains(&3)));
    let ops = search_narrowed_within(
        &full,
        &full.initial,
        &full.goal,
        Algorithm::AstarLmcut,
        None,
        None,
        false,
    )
    .expect("a plan");
    let names: Vec<&str> = ops
        .iter()
        .map(|&o| full.operators[o as usize].name.as_str())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert_eq!(names[1], "finish");
}

#[test]
fn renumbering_drops_unused_facts_orders_by_achievers_and_keeps_the_plans() {
    let full = task();
    let (mut narrow, mut original) = narrowed_for_search(&full, &full.initial, &full.goal);
    project_to_relevant(&mut narrow, &mut original);
    renumber_facts(&mut narrow);
    // Fact 3 is no longer read or changed and goes; fact 2 has two achievers, the
    // goal fact 1 one and the start fact 0 none: 2, 1, 0 become 0, 1, 2.
    assert_eq!(narrow.num_facts(), 3);
    assert_eq!(narrow.goal, vec![1]);
    assert!(narrow.initial.contains(2));
    assert!(!narrow.initial.contains(0) && !narrow.initial.contains(1));
    let names: Vec<&str> = original
        .iter()
        .map(|&o| full.operators[o as usize].name.as_str())
        .collect();
    assert_eq!(names, ["prepare", "half", "finish"]);
    assert_eq!(narrow.operators[0].precondition, vec![2]);
    assert_eq!(narrow.operators[0].add, vec![0]);
    assert_eq!(narrow.operators[1].delete, vec![2]);
    assert_eq!(narrow.operators[2].precondition, vec![0]);
    assert_eq!(narrow.operators[2].add, vec![1]);
    for renumber in [false, true] {
        let ops = search_narrowed_within(
            &full,
            &full.initial,
            &full.goal,
            Algorithm::AstarLmcut,
            None,
            None,
            renumber,
        )
        .expect("a plan");
        let last = states_along(&full, &full.initial, &ops).expect("applicable");
        assert!(full.is_goal(last.last().expect("a state")), "{ops:?}");
        assert_eq!(ops.len(), 2);
    }
}
