//! Eager greedy best-first search with preferred operators.

use super::Outcome;
use super::open_list::{Alternation, Ties};
use super::registry::StateId;
use super::space::Space;
use crate::pddl::heuristic::Heuristic;
use crate::pddl::task::OpId;

/// Greedy best-first search ordered by h alone, evaluating successors when they are
/// generated. Two open lists take turns (every successor / successors reached by a
/// preferred operator of their parent), and progress (a new best h) boosts the
/// preferred one, as in Fast Downward's `eager_greedy`. Each state is expanded at most
/// once (no reopening: the search is satisficing).
pub fn eager_greedy(space: &mut Space, heuristic: &mut dyn Heuristic) -> Outcome {
    let init = space.register_initial();
    space.load(init);
    let Some(h0) = space.evaluate(heuristic, init, false) else {
        return Outcome::Unsolvable;
    };
    // Preferred operators of each evaluated state, kept so that expansion does not
    // evaluate the state again: node i owns preferred[ranges[i].0..ranges[i].1].
    let mut preferred: Vec<OpId> = Vec::new();
    let mut ranges: Vec<(u32, u32)> = Vec::new();
    let mut is_preferred = vec![false; space.task.operators.len()];
    store_preferred(
        &mut preferred,
        &mut ranges,
        init,
        heuristic.preferred_operators(),
    );
    // First in, first out among equals: newest-first measured worse here, since
    // eager search already evaluates every sibling before choosing.
    let mut open: Alternation<StateId> = Alternation::new(Ties::Fifo);
    open.push(h0, init, false);
    let mut best = h0;
    while let Some(id) = open.pop() {
        if space.nodes[id as usize].closed {
            continue;
        }
        if let Some(limit) = space.limit_reached() {
            return Outcome::LimitReached(limit);
        }
        space.extra_bytes = open.len() * 8 + preferred.capacity() * 4 + ranges.capacity() * 8;
        space.nodes[id as usize].closed = true;
        space.load_and_expand(id);
        if space.is_goal(false) {
            return space.plan_outcome(id);
        }
        let (start, end) = ranges[id as usize];
        for &op in &preferred[start as usize..end as usize] {
            is_preferred[op as usize] = true;
        }
        let g = space.nodes[id as usize].g;
        for i in 0..space.applicable.len() {
            let op = space.applicable[i];
            if g + space.cost(op) >= space.bound {
                continue;
            }
            space.build_child(op);
            let (child, new) = space.register_child(id, op, g + space.cost(op));
            if !new {
                continue;
            }
            let Some(h) = space.evaluate(heuristic, child, true) else {
                ranges.push((0, 0));
                continue;
            };
            store_preferred(
                &mut preferred,
                &mut ranges,
                child,
                heuristic.preferred_operators(),
            );
            if h < best {
                best = h;
                open.boost_preferred();
            }
            open.push(h, child, is_preferred[op as usize]);
        }
        for &op in &preferred[start as usize..end as usize] {
            is_preferred[op as usize] = false;
        }
    }
    Outcome::Unsolvable
}

fn store_preferred(arena: &mut Vec<OpId>, ranges: &mut Vec<(u32, u32)>, id: StateId, ops: &[OpId]) {
    debug_assert_eq!(ranges.len(), id as usize);
    let start = arena.len() as u32;
    arena.extend_from_slice(ops);
    ranges.push((start, arena.len() as u32));
}
