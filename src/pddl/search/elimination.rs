//! Greedy action elimination for plans found by greedy search: an action goes when the
//! plan without it, and without the later actions that then no longer apply, still
//! reaches the goal. Greedy best-first search follows its heuristic's plateaus and
//! often carries detours (a block picked up and put back, a truck driven there and back)
//! that a replay exposes at once. The plan stays valid at every step and never costs
//! more, since action costs are not negative.

use crate::pddl::task::{Axioms, OpId, State, Task};

/// `plan` (valid from `initial`) with redundant actions removed, pass after pass until
/// a pass removes nothing or `stop` says to (a time limit, a cancelled search): the
/// plan as shortened so far is valid at any point. Each pass tries every action once,
/// so it costs one replay of the rest of the plan per action.
pub(crate) fn eliminate_redundant_actions(
    task: &Task,
    initial: &State,
    plan: Vec<OpId>,
    stop: impl Fn() -> bool,
) -> Vec<OpId> {
    eliminate_redundant_actions_with_axioms(task, &Axioms::default(), initial, plan, stop)
}

/// [`eliminate_redundant_actions`] for a task with derived facts: every replayed state
/// gets them from `axioms`.
pub(crate) fn eliminate_redundant_actions_with_axioms(
    task: &Task,
    axioms: &Axioms,
    initial: &State,
    mut plan: Vec<OpId>,
    stop: impl Fn() -> bool,
) -> Vec<OpId> {
    let mut initial = initial.clone();
    axioms.evaluate(&mut initial);
    let initial = &initial;
    loop {
        let mut removed_any = false;
        let mut state = initial.clone();
        let mut i = 0;
        while i < plan.len() {
            if stop() {
                return plan;
            }
            match replay_without(task, axioms, &state, &plan[i + 1..]) {
                Some(kept) => {
                    plan.truncate(i);
                    plan.extend(kept);
                    removed_any = true;
                }
                None => {
                    state = task.operators[plan[i] as usize].apply(&state);
                    axioms.evaluate(&mut state);
                    i += 1;
                }
            }
        }
        if !removed_any {
            return plan;
        }
    }
}

/// Replays `rest` from `state`, skipping the actions that do not apply; the actions
/// kept when the goal holds at the end.
fn replay_without(task: &Task, axioms: &Axioms, state: &State, rest: &[OpId]) -> Option<Vec<OpId>> {
    let mut state = state.clone();
    let mut kept = Vec::with_capacity(rest.len());
    for &op in rest {
        let operator = &task.operators[op as usize];
        if operator.is_applicable(&state) {
            state = operator.apply(&state);
            axioms.evaluate(&mut state);
            kept.push(op);
        }
    }
    task.is_goal(&state).then_some(kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::task::{Fact, FactKind, Operator};

    /// A robot between rooms 0, 1 and 2 (facts at-0, at-1, at-2) that must end in room
    /// 2 holding the key (fact 3), which lies in room 1.
    fn rooms() -> Task {
        let facts = (0..4)
            .map(|i| Fact {
                kind: FactKind::Atom,
                predicate: format!("f{i}"),
                args: vec![],
            })
            .collect();
        let mut initial = State::empty(4);
        initial.insert(0);
        Task {
            facts,
            operators: vec![
                Operator::unit("go-0-1", &[0], &[1], &[0]),
                Operator::unit("go-1-0", &[1], &[0], &[1]),
                Operator::unit("go-1-2", &[1], &[2], &[1]),
                Operator::unit("take-key", &[1], &[3], &[]),
            ],
            initial,
            goal: vec![2, 3],
            has_cost_metric: false,
        }
    }

    #[test]
    fn a_detour_goes_and_the_plan_still_reaches_the_goal() {
        let task = rooms();
        // There and back again before taking the key.
        let plan = vec![0, 1, 0, 3, 2];
        let short = eliminate_redundant_actions(&task, &task.initial, plan, || false);
        assert_eq!(short, vec![0, 3, 2]);
        let mut state = task.initial.clone();
        for &o in &short {
            assert!(task.operators[o as usize].is_applicable(&state));
            state = task.operators[o as usize].apply(&state);
        }
        assert!(task.is_goal(&state));
    }

    #[test]
    fn a_plan_without_redundancy_is_kept_as_it_is() {
        let task = rooms();
        assert_eq!(
            eliminate_redundant_actions(&task, &task.initial, vec![0, 3, 2], || false),
            vec![0, 3, 2]
        );
        // Told to stop at once (time is up), it leaves the plan untouched.
        assert_eq!(
            eliminate_redundant_actions(&task, &task.initial, vec![0, 1, 0, 3, 2], || true),
            vec![0, 1, 0, 3, 2]
        );
    }
}
