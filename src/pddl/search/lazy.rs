//! Lazy greedy best-first search with preferred operators and deferred evaluation.

use super::Outcome;
use super::open_list::{Alternation, Ties};
use super::registry::StateId;
use super::space::Space;
use crate::pddl::heuristic::Heuristic;
use crate::pddl::task::OpId;

/// Greedy best-first search that defers evaluation: a successor enters the open list
/// as (parent, operator) under its parent's h, and is only built and evaluated when it
/// comes out. Successors by preferred operators are queued first and also go to a
/// preferred open list that alternates with the full one and is boosted on progress,
/// as in Fast Downward's `lazy_greedy`; unlike there, ties come out newest first.
/// States reached before are skipped.
pub fn lazy_greedy(space: &mut Space, heuristic: &mut dyn Heuristic) -> Outcome {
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
