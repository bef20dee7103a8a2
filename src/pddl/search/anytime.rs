//! Anytime satisficing search in the manner of LAMA: find a first plan fast, then
//! spend the rest of the time limit on cheaper ones.
//!
//! The first plan comes from lazy greedy best-first search with `h_FF` (unit costs,
//! preferred operators first), which finds plans quickly. Then weighted A* with `h_FF`
//! over the operators' actual costs runs again and again with falling weights
//! (5, 3, 2, 1, then 1 for as long as time remains), each run bounded by the cost of the
//! best plan so far: only paths cheaper than that are kept, so each plan found is
//! cheaper than the last one. A bounded run that empties its open list proves that no
//! cheaper plan exists (only paths at or above the bound were cut), which ends the
//! search early with an optimal plan.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use super::space::{H_DEAD, Space};
use super::{Outcome, SearchConfig, SearchStats, eliminate_redundant_actions_with_axioms, lazy};
use crate::pddl::heuristic::{CostModel, FfHeuristic, Heuristic};
use crate::pddl::task::{Axioms, OpId, Task};

/// Weights of the restarts after the first plan; the last one repeats.
const WEIGHTS: [u64; 4] = [5, 3, 2, 1];

/// Runs the anytime search; returns the best plan found within the limits (or why
/// there is none) and the statistics summed over all runs.
pub fn anytime(task: &Task, axioms: &Axioms, config: &SearchConfig) -> (Outcome, SearchStats) {
    let started = Instant::now();
    let remaining = |config: &SearchConfig| {
        let mut c = config.clone();
        c.time_limit = config
            .time_limit
            .map(|t| t.saturating_sub(started.elapsed()));
        c
    };
    let mut stats = SearchStats::default();
    let first = {
        let mut space = Space::new(task, axioms, config);
        let mut h = FfHeuristic::with_axioms(task, axioms, CostModel::Unit);
        let outcome = lazy::lazy_greedy(&mut space, &mut h);
        add_stats(&mut stats, space.finish());
        outcome
    };
    let (mut best_ops, mut best_cost) = match first {
        Outcome::Plan { ops, .. } => improve(task, axioms, config, started, ops),
        other => return (other, stats),
    };
    let mut h = FfHeuristic::with_axioms(task, axioms, CostModel::Actual);
    for round in 0.. {
        if best_cost == 0 {
            break;
        }
        let weight = WEIGHTS[round.min(WEIGHTS.len() - 1)];
        let mut c = remaining(config);
        if c.time_limit.is_some_and(|t| t.is_zero()) {
            break;
        }
        c.cost_bound = Some(best_cost);
        let mut space = Space::new(task, axioms, &c);
        let outcome = weighted_astar(&mut space, &mut h, weight);
        add_stats(&mut stats, space.finish());
        match outcome {
            Outcome::Plan { ops, .. } => {
                let (ops, cost) = improve(task, axioms, config, started, ops);
                if cost < best_cost {
                    best_ops = ops;
                    best_cost = cost;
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
                .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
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
