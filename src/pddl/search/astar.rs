//! A* with reopening: optimal with any admissible heuristic, consistent or not.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::Outcome;
use super::pruning::StubbornSets;
use super::space::{H_DEAD, Space};
use crate::pddl::heuristic::Heuristic;

/// Runs A* ordered by f = g + h, ties broken towards lower h (deeper nodes); nodes whose
/// f reaches the space's cost bound are pruned, since no plan through them beats it. A state
/// reached again on a cheaper path is reopened, which keeps A* optimal when the
/// heuristic is admissible but not consistent (LM-cut is not).
pub fn astar(
    space: &mut Space,
    heuristic: &mut dyn Heuristic,
    mut pruning: Option<&mut StubbornSets>,
) -> Outcome {
    let init = space.register_initial();
    space.load(init);
    let Some(h0) = space.evaluate(heuristic, init, false) else {
        return Outcome::Unsolvable;
    };
    if u64::from(h0) >= space.bound {
        return Outcome::Unsolvable;
    }
    let mut open = BinaryHeap::new();
    open.push(Reverse((u64::from(h0), h0, init)));
    while let Some(Reverse((f, _, id))) = open.pop() {
        let node = space.nodes[id as usize];
        if node.g + u64::from(node.h) != f {
            continue; // a cheaper path to this state was found after this entry
        }
        if let Some(limit) = space.limit_reached() {
            return Outcome::LimitReached(limit);
        }
        space.extra_bytes = open.capacity() * std::mem::size_of::<Reverse<(u64, u32, u32)>>();
        space.nodes[id as usize].closed = true;
        space.load_and_expand(id);
        if space.is_goal(false) {
            return space.plan_outcome(id);
        }
        if let Some(pruning) = pruning.as_deref_mut() {
            pruning.prune(space.task, &space.parent, &mut space.applicable);
        }
        space.begin_expansion(heuristic);
        for i in 0..space.applicable.len() {
            let op = space.applicable[i];
            space.build_child(op);
            let g = node.g + space.cost(op);
            if g >= space.bound {
                continue;
            }
            let (child, new) = space.register_child(id, op, g);
            if new {
                if let Some(h) = space.evaluate_successor(heuristic, child, op)
                    && g + u64::from(h) < space.bound
                {
                    open.push(Reverse((g + u64::from(h), h, child)));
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
            if g + u64::from(h) >= space.bound {
                continue;
            }
            if existing.closed {
                existing.closed = false;
                space.stats.reopened += 1;
            }
            open.push(Reverse((g + u64::from(h), h, child)));
        }
    }
    Outcome::Unsolvable
}
