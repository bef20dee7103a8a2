//! The whole-recipe plan made stage by stage with lookahead, then improved window by window.

use std::collections::HashMap;
use std::time::Duration;

use crate::pddl::search::Algorithm;
use crate::pddl::task::{FactId, OpId, State, Task};

use super::{Grounded, PlanConfig, needed_facts, search_narrowed_within, states_along};

/// How many functions ahead each stage of [`stagewise`] plans.
pub(super) const STAGE_LOOKAHEAD: usize = 3;

/// A plan of the whole-recipe task made stage by stage, with lookahead: from the state
/// the previous stage left, the shortest way past functions k..k+[`STAGE_LOOKAHEAD`]
/// (past the last one: to the task's goal), of which the actions up to the one
/// realising function k are kept. Looking ahead places the fill-ins of a function
/// where the next ones need them (fetch the egg bowl on the way), at the price of
/// optimal searches of a few functions each. `None` when a stage has no plan from
/// there, since an earlier stage's choice can rule out a later function.
pub(super) fn stagewise(
    grounded: &Grounded,
    functions: usize,
    config: &PlanConfig,
) -> Option<Vec<OpId>> {
    use crate::pddl::task::FactKind;
    let task = &grounded.task.task;
    let counter = |k: usize| {
        let name = format!("step-{k}");
        task.facts
            .iter()
            .position(|f| f.kind == FactKind::Atom && f.predicate == name && f.args.is_empty())
            .map(|f| f as FactId)
    };
    let realising = |op: OpId| {
        let name = &task.operators[op as usize].name;
        name.starts_with("step-") || name.starts_with("skip-")
    };
    let mut state = grounded.initial.clone();
    let mut plan = Vec::new();
    let mut k = 0;
    while k < functions.max(1) {
        let target = k + STAGE_LOOKAHEAD;
        let goal = if target >= functions {
            task.goal.clone()
        } else {
            vec![counter(target)?]
        };
        let ops = search_narrowed_within(
            task,
            &state,
            &goal,
            Algorithm::AstarLmcut,
            config.time_limit,
            None,
            true,
        )
        .ok()?;
        // Keep the plan up to the action realising function k (all of it at the end).
        let keep = if target >= functions {
            ops.len()
        } else {
            ops.iter()
                .position(|&op| realising(op))
                .map_or(ops.len(), |i| i + 1)
        };
        for &op in &ops[..keep] {
            state = task.operators[op as usize].apply(&state);
        }
        plan.extend_from_slice(&ops[..keep]);
        if target >= functions {
            break;
        }
        k += 1;
    }
    task.is_goal(&state).then_some(plan)
}

/// The windows searched during one whole-recipe planning: the plans of different
/// searches, and the passes over one plan, meet the same windows again.
#[derive(Default)]
pub(super) struct WindowMemo {
    /// Per window (start state, goal facts), what its search found.
    searched: HashMap<(State, Vec<FactId>), Searched>,
}

/// What one window search found: the bound it searched below, and the optimal plan if
/// one costs less.
pub(super) type Searched = (u64, Option<Vec<OpId>>);

impl WindowMemo {
    /// An optimal plan from `start` to `goal` that costs less than `bound`, if any.
    fn shortest(
        &mut self,
        task: &Task,
        start: &State,
        goal: Vec<FactId>,
        bound: u64,
        time_limit: Option<Duration>,
    ) -> Option<Vec<OpId>> {
        let key = (start.clone(), goal);
        if let Some((searched, found)) = self.searched.get(&key) {
            match found {
                Some(ops) if task.plan_cost(ops) < bound => return Some(ops.clone()),
                Some(_) => return None,
                None if bound <= *searched => return None,
                None => {}
            }
        }
        let found = search_narrowed_within(
            task,
            start,
            &key.1,
            Algorithm::AstarLmcut,
            time_limit,
            Some(bound),
            true,
        )
        .ok();
        self.searched.insert(key, (bound, found.clone()));
        found
    }
}

/// Plan improvement by optimal re-planning of windows: for each stretch of the plan
/// that spans two consecutive functions, A* finds the shortest replacement that reaches
/// what the rest of the plan needs; repeated until no window gets shorter.
pub(super) fn improve_by_windows(
    grounded: &Grounded,
    mut plan: Vec<OpId>,
    time_limit: Option<Duration>,
    memo: &mut WindowMemo,
) -> Vec<OpId> {
    let task = &grounded.task.task;
    let realising = |op: OpId| {
        let name = &task.operators[op as usize].name;
        name.starts_with("step-") || name.starts_with("skip-")
    };
    // Two passes over the windows; after an improvement the pass goes on with the
    // next window of the changed plan.
    for _ in 0..2 {
        let mut improved = false;
        let mut w = 0;
        loop {
            let Some(states) = states_along(task, &grounded.initial, &plan) else {
                return plan;
            };
            // Window boundaries: the start, after each realising action, the end.
            let mut bounds = vec![0];
            bounds.extend(
                plan.iter()
                    .enumerate()
                    .filter(|&(_, &op)| realising(op))
                    .map(|(i, _)| i + 1),
            );
            bounds.push(plan.len());
            bounds.dedup();
            if w + 1 >= bounds.len() {
                break;
            }
            let from = bounds[w];
            let to = bounds[(w + 2).min(bounds.len() - 1)];
            w += 1;
            if to <= from + 1 {
                continue;
            }
            let goal = needed_facts(task, &states[to], &plan[to..]);
            let bound = task.plan_cost(&plan[from..to]);
            if let Some(ops) = memo.shortest(task, &states[from], goal, bound, time_limit) {
                let mut candidate = plan[..from].to_vec();
                candidate.extend_from_slice(&ops);
                candidate.extend_from_slice(&plan[to..]);
                if states_along(task, &grounded.initial, &candidate)
                    .is_some_and(|s| s.last().is_some_and(|last| task.is_goal(last)))
                {
                    plan = candidate;
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
    plan
}
