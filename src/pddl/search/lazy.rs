//! Lazy best-first searches with preferred operators and deferred evaluation: greedy
//! with one heuristic, and greedy or weighted A* alternating between several.

use super::Outcome;
use super::open_list::{Alternation, Ties};
use super::registry::StateId;
use super::space::{H_DEAD, Space};
use crate::pddl::heuristic::Heuristic;
use crate::pddl::task::OpId;

/// Greedy best-first search that defers evaluation: a successor enters the open list
/// as (parent, operator) under its parent's h, and is only built and evaluated when it
/// comes out. Successors by preferred operators are queued first and also go to a
/// preferred open list that alternates with the full one and is boosted on progress,
/// as in Fast Downward's `lazy_greedy`; unlike there, ties come out newest first.
/// States reached before are skipped.
pub(crate) fn lazy_greedy(space: &mut Space, heuristic: &mut dyn Heuristic) -> Outcome {
    let mut current = space.register_initial();
    space.load(current);
    let Some(mut h) = space.evaluate(heuristic, current, false) else {
        return Outcome::Unsolvable;
    };
    let mut best = h;
    let mut is_preferred = vec![false; space.task.operators.len()];
    // Entries wait under their parent's h, so a plateau puts whole families under
    // one key; newest first carries on from the state just evaluated (depth first
    // across the plateau) instead of going back to the oldest entries.
    let mut open: Alternation<(StateId, OpId)> = Alternation::new(Ties::Lifo);
    loop {
        if let Some(limit) = space.limit_reached() {
            return Outcome::LimitReached(limit);
        }
        space.extra_bytes = open.len() * 8;
        space.nodes[current as usize].closed = true;
        space.load_and_expand(current);
        if space.is_goal(false) {
            return space.plan_outcome(current);
        }
        let preferred = heuristic.preferred_operators();
        for &op in preferred {
            is_preferred[op as usize] = true;
        }
        for pass in [true, false] {
            for &op in &space.applicable {
                if is_preferred[op as usize] == pass {
                    open.push(h, (current, op), pass);
                }
            }
        }
        for &op in preferred {
            is_preferred[op as usize] = false;
        }
        // Take entries until one leads to a new state that is not a dead end.
        loop {
            let Some((parent, op)) = open.pop() else {
                return Outcome::Unsolvable;
            };
            let g = space.nodes[parent as usize].g + space.cost(op);
            if g >= space.bound {
                continue;
            }
            space.load(parent);
            space.build_child(op);
            let (child, new) = space.register_child(parent, op, g);
            if !new {
                continue;
            }
            if space.is_goal(true) {
                return space.plan_outcome(child);
            }
            if let Some(value) = space.evaluate(heuristic, child, true) {
                if value < best {
                    best = value;
                    open.boost_preferred();
                }
                h = value;
                current = child;
                break;
            }
        }
    }
}

/// How [`lazy_alternating`] orders its open lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LazyOrder {
    /// By h alone; each state is expanded once.
    Greedy,
    /// By g + weight * h; a state reached again on a cheaper path is expanded again.
    Weighted(u64),
}

/// Lazy best-first search with several heuristics, as LAMA runs it: every heuristic
/// has an open list of all successors and one of the successors by preferred
/// operators (those that any heuristic prefers), the lists take turns, and progress
/// (a new best value of any heuristic) boosts the preferred ones. A successor waits
/// as (parent, operator) under its parent's values and is built and evaluated when it
/// comes out; ties come out newest first, as in [`lazy_greedy`]. Every transition is
/// announced to the heuristics, so path-dependent ones (the landmark count) can follow.
pub(crate) fn lazy_alternating(
    space: &mut Space,
    heuristics: &mut [&mut dyn Heuristic],
    order: LazyOrder,
) -> Outcome {
    let n = heuristics.len();
    let mut current = space.register_initial();
    space.load(current);
    space.notify_initial(heuristics, current);
    let mut h = vec![0u32; n];
    if !space.evaluate_all(heuristics, current, false, &mut h) {
        return Outcome::Unsolvable;
    }
    let mut best = h.clone();
    let mut child_h = vec![0u32; n];
    let mut keys = vec![0u32; n];
    let mut is_preferred = vec![false; space.task.operators.len()];
    let mut preferred: Vec<OpId> = Vec::new();
    let mut open: Alternation<(StateId, OpId)> = Alternation::with_keys(Ties::Lifo, n);
    loop {
        if let Some(limit) = space.limit_reached() {
            return Outcome::LimitReached(limit);
        }
        space.extra_bytes =
            open.len() * 8 + heuristics.iter().map(|h| h.memory_bytes()).sum::<usize>();
        space.nodes[current as usize].closed = true;
        space.load_and_expand(current);
        if space.is_goal(false) {
            return space.plan_outcome(current);
        }
        // The heuristics' last evaluation was of `current`.
        for heuristic in heuristics.iter() {
            for &op in heuristic.preferred_operators() {
                if !is_preferred[op as usize] {
                    is_preferred[op as usize] = true;
                    preferred.push(op);
                }
            }
        }
        let g = space.nodes[current as usize].g;
        for pass in [true, false] {
            for &op in &space.applicable {
                if is_preferred[op as usize] != pass {
                    continue;
                }
                for (key, &value) in keys.iter_mut().zip(&h) {
                    *key = match order {
                        LazyOrder::Greedy => value,
                        LazyOrder::Weighted(w) => (g + space.cost(op))
                            .saturating_add(w.saturating_mul(u64::from(value)))
                            .min(u64::from(u32::MAX))
                            as u32,
                    };
                }
                open.push_keys(&keys, (current, op), pass);
            }
        }
        for &op in &preferred {
            is_preferred[op as usize] = false;
        }
        preferred.clear();
        // Take entries until one leads to a state worth expanding: new and not a dead
        // end, or (weighted) reached more cheaply than before.
        loop {
            let Some((parent, op)) = open.pop() else {
                return Outcome::Unsolvable;
            };
            let g = space.nodes[parent as usize].g + space.cost(op);
            if g >= space.bound {
                continue;
            }
            space.load(parent);
            space.build_child(op);
            let (child, new) = space.register_child(parent, op, g);
            space.notify_transition(heuristics, parent, op, child);
            if !new {
                let node = &mut space.nodes[child as usize];
                if order == LazyOrder::Greedy || node.h == H_DEAD || g >= node.g {
                    continue;
                }
                node.g = g;
                node.parent = parent;
                node.op = op;
                if node.closed {
                    node.closed = false;
                    space.stats.reopened += 1;
                }
            }
            if space.is_goal(true) {
                return space.plan_outcome(child);
            }
            if space.evaluate_all(heuristics, child, true, &mut child_h) {
                let mut progress = false;
                for (b, &v) in best.iter_mut().zip(&child_h) {
                    if v < *b {
                        *b = v;
                        progress = true;
                    }
                }
                if progress {
                    open.boost_preferred();
                }
                std::mem::swap(&mut h, &mut child_h);
                current = child;
                break;
            }
        }
    }
}
