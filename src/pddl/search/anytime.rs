//! Anytime satisficing search in the manner of LAMA: find a first plan fast, then
//! spend the rest of the time limit on cheaper ones.
//!
//! The first plan comes from lazy greedy best-first search (unit costs, preferred
//! operators), which finds plans quickly. Then weighted A* over the operators' actual
//! costs runs again and again with falling weights (5, 3, 2, 1, then 1 for as long as
//! time remains), each run bounded by the cost of the best plan so far: only paths
//! cheaper than that are kept, so each plan found is cheaper than the last one. A
//! bounded run that empties its open list proves that no cheaper plan exists (only
//! paths at or above the bound were cut), which ends the search early with an optimal
//! plan.
//!
//! Two variants: [`anytime`] guides both phases by `h_FF` alone (eager weighted A*),
//! [`anytime_landmarks`] by `h_FF` and the landmark count together, with lazy
//! weighted A*, as LAMA does.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use super::lazy::{self, LazyOrder};
use super::space::{H_DEAD, Space};
use super::{Limit, Outcome, SearchConfig, SearchStats, eliminate_redundant_actions_with_axioms};
use crate::pddl::heuristic::{CostModel, FfHeuristic, Heuristic, LandmarkCount, LandmarkGraph};
use crate::pddl::task::{Axioms, OpId, Task};

/// Weights of the restarts after the first plan; the last one repeats.
const WEIGHTS: [u64; 4] = [5, 3, 2, 1];

/// Runs the anytime search with `h_FF`; returns the best plan found within the limits
/// (or why there is none) and the statistics summed over all runs. `on_plan` sees
/// every plan that is cheaper than the ones before.
pub fn anytime(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
    on_plan: &mut dyn FnMut(&[OpId], u64),
) -> (Outcome, SearchStats) {
    let mut unit = FfHeuristic::with_axioms(task, axioms, CostModel::Unit);
    let mut actual = FfHeuristic::with_axioms(task, axioms, CostModel::Actual);
    run_anytime(
        task,
        axioms,
        config,
        Instant::now(),
        &mut |space| lazy::lazy_greedy(space, &mut unit),
        &mut |space, weight| weighted_astar(space, &mut actual, weight),
        on_plan,
    )
}

/// Runs the anytime search of LAMA: `h_FF` and the landmark count side by side, each
/// with its own open lists and both naming preferred operators, in lazy greedy search
/// (unit costs) for the first plan and in lazy weighted A* (actual costs) for the
/// cheaper ones. `on_plan` sees every plan that is cheaper than the ones before.
pub(crate) fn anytime_landmarks(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
    on_plan: &mut dyn FnMut(&[OpId], u64),
) -> (Outcome, SearchStats) {
    let started = Instant::now();
    let deadline = config.time_limit.map(|limit| started + limit);
    let cancelled = || {
        config
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    };
    let stop = || cancelled() || deadline.is_some_and(|d| Instant::now() >= d);
    let Some(graph) = LandmarkGraph::within(task, axioms, &stop) else {
        let limit = if cancelled() {
            Limit::Cancelled
        } else {
            Limit::Time
        };
        return (Outcome::LimitReached(limit), SearchStats::default());
    };
    let graph = Arc::new(graph);
    let mut ff_unit = FfHeuristic::with_axioms(task, axioms, CostModel::Unit);
    let mut ff_actual = FfHeuristic::with_axioms(task, axioms, CostModel::Actual);
    run_anytime(
        task,
        axioms,
        config,
        started,
        &mut |space| {
            let mut lm = LandmarkCount::new(task, Arc::clone(&graph), CostModel::Unit, true);
            lazy::lazy_alternating(space, &mut [&mut ff_unit, &mut lm], LazyOrder::Greedy)
        },
        &mut |space, weight| {
            let mut lm = LandmarkCount::new(task, Arc::clone(&graph), CostModel::Actual, true);
            lazy::lazy_alternating(
                space,
                &mut [&mut ff_actual, &mut lm],
                LazyOrder::Weighted(weight),
            )
        },
        on_plan,
    )
}

/// One search for a first plan, then restarts with falling weights, each bounded by
/// the best cost so far, until the time runs out or a bounded run proves the best
/// plan optimal. Every search space starts with what is left of the time limit.
fn run_anytime(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
    started: Instant,
    first: &mut dyn FnMut(&mut Space) -> Outcome,
    restart: &mut dyn FnMut(&mut Space, u64) -> Outcome,
    on_plan: &mut dyn FnMut(&[OpId], u64),
) -> (Outcome, SearchStats) {
    let remaining = || {
        let mut c = config.clone();
        c.time_limit = config
            .time_limit
            .map(|t| t.saturating_sub(started.elapsed()));
        c
    };
    let mut stats = SearchStats::default();
    let outcome = {
        let c = remaining();
        let mut space = Space::new(task, axioms, &c);
        let outcome = first(&mut space);
        add_stats(&mut stats, space.finish());
        outcome
    };
    let (mut best_ops, mut best_cost) = match outcome {
        Outcome::Plan { ops, .. } => improve(task, axioms, config, started, ops),
        other => return (other, stats),
    };
    on_plan(&best_ops, best_cost);
    for round in 0.. {
        if best_cost == 0 {
            break;
        }
        let weight = WEIGHTS[round.min(WEIGHTS.len() - 1)];
        let mut c = remaining();
        if c.time_limit.is_some_and(|t| t.is_zero()) {
            break;
        }
        c.cost_bound = Some(best_cost);
        let mut space = Space::new(task, axioms, &c);
        let outcome = restart(&mut space, weight);
        add_stats(&mut stats, space.finish());
        match outcome {
            Outcome::Plan { ops, .. } => {
                let (ops, cost) = improve(task, axioms, config, started, ops);
                if cost < best_cost {
                    best_ops = ops;
                    best_cost = cost;
                    on_plan(&best_ops, best_cost);
                }
            }
            // Nothing cheaper exists: the plan in hand is optimal.
            Outcome::Unsolvable => break,
            Outcome::LimitReached(_) => break,
        }
    }
    (
        Outcome::Plan {
            ops: best_ops,
            cost: best_cost,
        },
        stats,
    )
}

/// Removes redundant actions from a plan within the time left; returns it and its cost.
fn improve(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
    started: Instant,
    ops: Vec<OpId>,
) -> (Vec<OpId>, u64) {
    let deadline = config.time_limit.map(|limit| started + limit);
    let stop = || {
        deadline.is_some_and(|d| Instant::now() >= d)
            || config
                .cancel
                .as_ref()
                .is_some_and(|c| c.load(Ordering::Relaxed))
    };
    let ops = eliminate_redundant_actions_with_axioms(task, axioms, &task.initial, ops, stop);
    let cost = task.plan_cost(&ops);
    (ops, cost)
}

fn add_stats(total: &mut SearchStats, run: SearchStats) {
    total.expanded += run.expanded;
    total.generated += run.generated;
    total.evaluated += run.evaluated;
    total.reopened += run.reopened;
    total.dead_ends += run.dead_ends;
    total.states += run.states;
    total.search_time += run.search_time;
    total.peak_memory_bytes = total.peak_memory_bytes.max(run.peak_memory_bytes);
}

/// Weighted A*: ordered by g + weight * h, ties towards lower h; paths whose g reaches
/// the space's bound are cut (h is not admissible, so g alone decides). States reached
/// again more cheaply are updated and reopened.
fn weighted_astar(space: &mut Space, heuristic: &mut dyn Heuristic, weight: u64) -> Outcome {
    let init = space.register_initial();
    space.load(init);
    let Some(h0) = space.evaluate(heuristic, init, false) else {
        return Outcome::Unsolvable;
    };
    let key = |g: u64, h: u32| g + weight * u64::from(h);
    let mut open = BinaryHeap::new();
    open.push(Reverse((key(0, h0), h0, 0u64, init)));
    while let Some(Reverse((_, _, g, id))) = open.pop() {
        let node = space.nodes[id as usize];
        if node.g != g || node.closed {
            continue; // superseded by a cheaper path, or already expanded at this g
        }
        if let Some(limit) = space.limit_reached() {
            return Outcome::LimitReached(limit);
        }
        space.extra_bytes = open.capacity() * std::mem::size_of::<Reverse<(u64, u32, u64, u32)>>();
        space.nodes[id as usize].closed = true;
        space.load_and_expand(id);
        if space.is_goal(false) {
            return space.plan_outcome(id);
        }
        space.begin_expansion(heuristic);
        for i in 0..space.applicable.len() {
            let op = space.applicable[i];
            let g = node.g + space.cost(op);
            if g >= space.bound {
                continue;
            }
            space.build_child(op);
            let (child, new) = space.register_child(id, op, g);
            if new {
                if let Some(h) = space.evaluate_successor(heuristic, child, op) {
                    open.push(Reverse((key(g, h), h, g, child)));
                }
                continue;
            }
            let existing = &mut space.nodes[child as usize];
            if existing.h == H_DEAD || g >= existing.g {
                continue;
            }
            existing.g = g;
            existing.parent = id;
            existing.op = op;
            let h = existing.h;
            if existing.closed {
                existing.closed = false;
                space.stats.reopened += 1;
            }
            open.push(Reverse((key(g, h), h, g, child)));
        }
    }
    Outcome::Unsolvable
}
