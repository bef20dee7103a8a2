//! LM-cut (Helmert and Domshlak 2009), extended to conditional effects.
//!
//! Each round computes `h_max` with a precondition choice function (the precondition
//! with the largest `h_max` value of every relaxed operator), finds the goal zone (facts
//! from which the goal is reached backwards through zero-cost relaxed operators along
//! chosen preconditions), and takes as a cut the relaxed operators whose chosen
//! precondition is reachable from the state without entering the goal zone and that add
//! a goal-zone fact. The cut is a disjunctive action landmark; its cheapest operator's
//! cost is added to the estimate and subtracted from the cut's operators, and the next
//! round sees the reduced costs. `h_max` is updated incrementally after each cut, since
//! costs only go down.
//!
//! Conditional effects. An operator with conditional effects is split into one relaxed
//! operator per effect group, all sharing the *original* operator's remaining cost: the
//! cost lives in `remaining[origin]`, a cut lowers it once per original operator however
//! many of its groups the cut holds, and every group of it sees the lowered cost. This is
//! admissible: any relaxed plan of the task, read group by group, is a relaxed plan of
//! the split task, so each cut contains a group of some original operator that the plan
//! applies; the cut's value never exceeds the cost still left on any of its original
//! operators, and the values taken from one operator sum to at most its cost. The
//! estimate is thus an operator cost partitioning over landmarks of the original task,
//! bounded by the cost of every plan. Charging each group the full cost independently
//! would not be: one application of an operator can fire several needed groups at once.

use std::collections::HashMap;

use super::relaxed::{MonotoneQueue, NO_OPERATOR, RelaxedTask, for_each_fact};
use super::{CostModel, Estimate, Heuristic};
use crate::pddl::task::{Axioms, FactId, OpId, Task};

const UNREACHED: u64 = u64::MAX;
const NONE: FactId = FactId::MAX;

/// Where a fact stands in the current round.
const ZONE_UNKNOWN: u8 = 0;
const ZONE_BEFORE: u8 = 1;
const ZONE_GOAL: u8 = 2;

/// Per-evaluation record of one relaxed operator.
#[derive(Debug, Clone, Copy)]
struct OpState {
    /// Preconditions not reached yet in the first exploration.
    unsatisfied: u32,
    /// Precondition choice function: the precondition with the largest `h_max`
    /// ([`NONE`] while the operator is unreached).
    chosen: FactId,
    /// `h_max` of the chosen precondition.
    chosen_cost: u64,
    /// Neighbours in the list of operators that chose the same precondition, so that
    /// the cut and the incremental update visit only those ([`NIL`] ends a list).
    prev: u32,
    next: u32,
}

const NIL: u32 = u32::MAX;

/// Disjunctive action landmarks with their costs, a cost partitioning: landmark `k` is
/// the set of original operators in `ops` that ends at `start[k]` (and begins where
/// landmark `k - 1` ends) and holds `cost[k]`.
#[derive(Debug, Clone, Default)]
struct Landmarks {
    ops: Vec<u32>,
    start: Vec<u32>,
    cost: Vec<u64>,
}

impl Landmarks {
    fn clear(&mut self) {
        self.ops.clear();
        self.start.clear();
        self.cost.clear();
    }

    fn len(&self) -> usize {
        self.cost.len()
    }

    fn get(&self, k: usize) -> &[u32] {
        let first = if k == 0 {
            0
        } else {
            self.start[k - 1] as usize
        };
        &self.ops[first..self.start[k] as usize]
    }

    fn push(&mut self, ops: &[u32], cost: u64) {
        self.ops.extend_from_slice(ops);
        self.start.push(self.ops.len() as u32);
        self.cost.push(cost);
    }

    fn bytes(&self) -> usize {
        (self.ops.len() + self.start.len()) * 4 + self.cost.len() * 8
    }
}

/// The landmarks of the state being expanded, kept for its successors. A landmark of a
/// state that does not contain the operator leading to a successor is a landmark of the
/// successor too (every plan from there, prefixed with that operator, is a plan from
/// the parent and so uses one of the landmark's operators, and not as its first step).
/// A successor therefore starts from the parent's cost partitioning minus the landmarks
/// its operator hits, and only searches for the cuts that are missing: most rounds of
/// LM-cut are saved, and the estimate stays admissible (Pommerening and Helmert 2013).
#[derive(Debug, Clone, Default)]
struct ParentLandmarks {
    state: Vec<u64>,
    /// True once the fields below describe `state` (computed at its first successor, so
    /// that an expansion whose successors are all known costs nothing).
    ready: bool,
    dead_end: bool,
    landmarks: Landmarks,
    /// (original operator, landmark) for every operator of every landmark, sorted, to
    /// find the landmarks a successor's operator hits.
    by_op: Vec<(u32, u32)>,
    /// Whether each landmark is hit by the successor being evaluated.
    hit: Vec<bool>,
    /// Cost left on each original operator once every landmark took its share.
    remaining: Vec<u64>,
    total: u64,
}

/// Memory for the landmarks of evaluated states that wait to be expanded. With them
/// an expansion need not compute its state's landmarks again (on the kitchen's tasks
/// that was half of LM-cut's time); past the budget, states go without.
const STORE_BUDGET_BYTES: usize = 64 << 20;

/// The LM-cut heuristic: admissible, and exact far more often than `h_max`.
#[derive(Debug, Clone)]
pub struct LmCutHeuristic {
    relaxed: RelaxedTask,
    /// Relaxed operators of each original operator (they are built consecutively).
    groups_start: Vec<u32>,
    original_cost: Vec<u64>,
    /// Cost left on each original operator; the goal operator's slot (last) stays 0.
    remaining: Vec<u64>,
    /// `origin` of each relaxed operator, with the goal operator mapped to the last slot
    /// of `remaining`.
    cost_slot: Vec<u32>,
    fresh: Vec<OpState>,
    ops: Vec<OpState>,
    hmax: Vec<u64>,
    /// First operator that chose each fact as its precondition.
    chooser: Vec<u32>,
    zone: Vec<u8>,
    in_cut: Vec<bool>,
    reduced: Vec<u32>,
    cut: Vec<u32>,
    stack: Vec<FactId>,
    state_facts: Vec<FactId>,
    queue: MonotoneQueue,
    parent: ParentLandmarks,
    /// The cuts of the last computation that recorded them.
    found: Landmarks,
    /// Landmarks of evaluated states, by state, until they are expanded.
    stored: HashMap<Box<[u64]>, Landmarks>,
    stored_bytes: usize,
}

impl LmCutHeuristic {
    /// Builds LM-cut for `task` with its actual operator costs.
    pub fn new(task: &Task) -> Self {
        Self::with_axioms(task, &Axioms::default())
    }

    /// Builds LM-cut for `task` with its `axioms` as relaxed operators of cost 0 (they
    /// share the goal operator's cost slot, which no cut ever lowers: a zero-cost
    /// operator adding a fact of the goal zone pulls its precondition into the zone).
    pub(crate) fn with_axioms(task: &Task, axioms: &Axioms) -> Self {
        let relaxed = RelaxedTask::with_axioms(task, axioms, CostModel::Actual);
        let num_ops = task.operators.len();
        let mut groups_start = vec![0u32; num_ops + 1];
        for &o in &relaxed.origin {
            if o != NO_OPERATOR {
                groups_start[o as usize + 1] += 1;
            }
        }
        for i in 1..groups_start.len() {
            groups_start[i] += groups_start[i - 1];
        }
        let mut original_cost: Vec<u64> =
            task.operators.iter().map(|o| u64::from(o.cost)).collect();
        original_cost.push(0);
        let cost_slot = relaxed
            .origin
            .iter()
            .map(|&o| if o == NO_OPERATOR { num_ops as u32 } else { o })
            .collect();
        let fresh: Vec<OpState> = relaxed
            .pre_counts()
            .into_iter()
            .map(|unsatisfied| OpState {
                unsatisfied,
                chosen: NONE,
                chosen_cost: 0,
                prev: NIL,
                next: NIL,
            })
            .collect();
        LmCutHeuristic {
            groups_start,
            remaining: original_cost.clone(),
            original_cost,
            cost_slot,
            ops: fresh.clone(),
            fresh,
            hmax: vec![UNREACHED; relaxed.num_facts],
            chooser: vec![NIL; relaxed.num_facts],
            zone: vec![ZONE_UNKNOWN; relaxed.num_facts],
            in_cut: vec![false; num_ops + 1],
            reduced: Vec::new(),
            cut: Vec::new(),
            stack: Vec::new(),
            state_facts: Vec::new(),
            queue: MonotoneQueue::default(),
            parent: ParentLandmarks::default(),
            found: Landmarks::default(),
            stored: HashMap::new(),
            stored_bytes: 0,
            relaxed,
        }
    }

    /// Full `h_max` exploration from the state, recording chosen preconditions.
    fn first_exploration(&mut self) {
        let rt = &self.relaxed;
        let (ops, hmax, queue) = (&mut self.ops, &mut self.hmax, &mut self.queue);
        let (remaining, cost_slot) = (&self.remaining, &self.cost_slot);
        let chooser = &mut self.chooser;
        ops.copy_from_slice(&self.fresh);
        hmax.fill(UNREACHED);
        chooser.fill(NIL);
        queue.clear();
        for &f in &self.state_facts {
            hmax[f as usize] = 0;
            queue.push(0, f);
        }
        while let Some((cost, fact)) = queue.pop() {
            if cost > hmax[fact as usize] {
                continue;
            }
            for &u in rt.pre_of(fact) {
                let op = &mut ops[u as usize];
                op.unsatisfied -= 1;
                if op.unsatisfied == 0 {
                    // Facts come out in cost order, so the precondition reached last
                    // has the largest h_max value; it is the choice (see `raise_choice`
                    // for why ties go to it).
                    op.chosen_cost = cost;
                    link(ops, chooser, u, fact);
                    let reached = cost.saturating_add(remaining[cost_slot[u as usize] as usize]);
                    relax_effects(rt.eff(u), reached, hmax, queue);
                }
            }
        }
    }

    /// Re-establishes `h_max` after the costs of the operators in `reduced` went down.
    fn incremental_exploration(&mut self) {
        let rt = &self.relaxed;
        let (ops, hmax, queue) = (&mut self.ops, &mut self.hmax, &mut self.queue);
        let (remaining, cost_slot) = (&self.remaining, &self.cost_slot);
        let chooser = &mut self.chooser;
        queue.clear();
        for &o in &self.reduced {
            let o = o as usize;
            for u in self.groups_start[o]..self.groups_start[o + 1] {
                let op = ops[u as usize];
                if op.chosen != NONE {
                    let reached = op.chosen_cost + remaining[o];
                    relax_effects(rt.eff(u), reached, hmax, queue);
                }
            }
        }
        while let Some((cost, fact)) = queue.pop() {
            if cost > hmax[fact as usize] {
                continue;
            }
            let mut u = chooser[fact as usize];
            while u != NIL {
                let current = u;
                u = ops[current as usize].next;
                let old = ops[current as usize].chosen_cost;
                if old <= cost {
                    continue;
                }
                let (best, best_cost) = raise_choice(rt.pre(current), hmax, fact, cost);
                if best != fact {
                    unlink(ops, chooser, current);
                    link(ops, chooser, current, best);
                }
                ops[current as usize].chosen_cost = best_cost;
                if best_cost < old {
                    let reached = best_cost + remaining[cost_slot[current as usize] as usize];
                    relax_effects(rt.eff(current), reached, hmax, queue);
                }
            }
        }
    }

    fn mark_goal_zone(&mut self) {
        let rt = &self.relaxed;
        let (ops, chooser, zone, stack) = (
            &mut self.ops,
            &mut self.chooser,
            &mut self.zone,
            &mut self.stack,
        );
        let (remaining, cost_slot, hmax) = (&self.remaining, &self.cost_slot, &self.hmax);
        let free = |a: u32| remaining[cost_slot[a as usize] as usize] == 0;
        zone.fill(ZONE_UNKNOWN);
        stack.clear();
        zone[rt.goal_fact as usize] = ZONE_GOAL;
        stack.push(rt.goal_fact);
        while let Some(fact) = stack.pop() {
            for &u in rt.achievers(fact) {
                if ops[u as usize].chosen == NONE || !free(u) {
                    continue;
                }
                // Among the preconditions tied at the largest h_max, prefer one on the
                // border (no zero-cost achiever, so a cut can be placed right before
                // it), else one already in the goal zone, which keeps the zone small.
                // Without this, zero-cost operators keep pulling facts that earlier
                // cuts already paid for into the zone, and later cuts then share
                // operators and lose value (visit-all is the extreme case).
                let level = ops[u as usize].chosen_cost;
                let pick = rt.pre(u).iter().copied().find(|&p| {
                    hmax[p as usize] == level
                        && (zone[p as usize] == ZONE_GOAL
                            || !rt.achievers(p).iter().any(|&a| free(a)))
                });
                if let Some(p) = pick
                    && p != ops[u as usize].chosen
                {
                    unlink(ops, chooser, u);
                    link(ops, chooser, u, p);
                }
                let chosen = ops[u as usize].chosen;
                if zone[chosen as usize] == ZONE_UNKNOWN {
                    zone[chosen as usize] = ZONE_GOAL;
                    stack.push(chosen);
                }
            }
        }
    }

    fn find_cut(&mut self) {
        let rt = &self.relaxed;
        let zone = &mut self.zone;
        self.cut.clear();
        self.stack.clear();
        for &f in &self.state_facts {
            if zone[f as usize] == ZONE_UNKNOWN {
                zone[f as usize] = ZONE_BEFORE;
                self.stack.push(f);
            }
        }
        while let Some(fact) = self.stack.pop() {
            let mut next = self.chooser[fact as usize];
            while next != NIL {
                let u = next;
                next = self.ops[u as usize].next;
                let effects = rt.eff(u);
                if effects.iter().any(|&e| zone[e as usize] == ZONE_GOAL) {
                    self.cut.push(u);
                    continue;
                }
                for &e in effects {
                    if zone[e as usize] == ZONE_UNKNOWN {
                        zone[e as usize] = ZONE_BEFORE;
                        self.stack.push(e);
                    }
                }
            }
        }
    }
}

/// The precondition choice after the chosen precondition `current` got cheaper (now
/// `current_cost`): the first precondition of `pre` whose `h_max` is higher, else still
/// `current`, with its value. LM-cut's estimate depends on which of several equally
/// expensive preconditions a cut goes through. Keeping the precondition reached last
/// in the first exploration, and moving away from it only to a strictly more expensive
/// one, as Fast Downward does, gave higher estimates than a fixed order of facts: on
/// satellite p09 the initial estimate rose from 21 to 25 (optimum 27) and A* expanded
/// 7,900 states instead of over 56,000, and fewer states on most other domains.
fn raise_choice(pre: &[FactId], hmax: &[u64], current: FactId, current_cost: u64) -> (FactId, u64) {
    let mut best = (current, current_cost);
    for &p in pre {
        let c = hmax[p as usize];
        if c > best.1 {
            best = (p, c);
        }
    }
    best
}

/// Puts operator `u` at the head of the list of operators that chose `fact`.
fn link(ops: &mut [OpState], chooser: &mut [u32], u: u32, fact: FactId) {
    let head = chooser[fact as usize];
    let op = &mut ops[u as usize];
    op.chosen = fact;
    op.prev = NIL;
    op.next = head;
    if head != NIL {
        ops[head as usize].prev = u;
    }
    chooser[fact as usize] = u;
}

/// Takes operator `u` out of the list of its chosen precondition.
fn unlink(ops: &mut [OpState], chooser: &mut [u32], u: u32) {
    let OpState {
        prev, next, chosen, ..
    } = ops[u as usize];
    if prev == NIL {
        chooser[chosen as usize] = next;
    } else {
        ops[prev as usize].next = next;
    }
    if next != NIL {
        ops[next as usize].prev = prev;
    }
}

fn relax_effects(effects: &[FactId], reached: u64, hmax: &mut [u64], queue: &mut MonotoneQueue) {
    for &e in effects {
        if reached < hmax[e as usize] {
            hmax[e as usize] = reached;
            queue.push(reached, e);
        }
    }
}

impl LmCutHeuristic {
    /// LM-cut of `state` on the costs now in `remaining`, which the cuts use up. With
    /// `record`, the cuts are kept in `self.found`.
    fn cut_landmarks(&mut self, state: &[u64], record: bool) -> Estimate {
        let goal = self.relaxed.goal_fact as usize;
        self.state_facts.clear();
        let facts = &mut self.state_facts;
        for_each_fact(state, self.relaxed.num_task_facts, |f| facts.push(f));
        facts.push(self.relaxed.true_fact);
        self.first_exploration();
        if self.hmax[goal] == UNREACHED {
            return Estimate::DeadEnd;
        }
        let hmax = self.hmax[goal];
        let mut total = 0u64;
        self.found.clear();
        while self.hmax[goal] != 0 {
            self.mark_goal_zone();
            self.find_cut();
            let slots = &self.cost_slot;
            let Some(cut_cost) = self
                .cut
                .iter()
                .map(|&u| self.remaining[slots[u as usize] as usize])
                .min()
            else {
                // Cannot happen for a reachable goal of positive h_max; stop safely
                // with what has been proven so far.
                break;
            };
            if cut_cost == 0 {
                break;
            }
            total = total.saturating_add(cut_cost);
            self.reduced.clear();
            for &u in &self.cut {
                let o = slots[u as usize] as usize;
                if !self.in_cut[o] {
                    self.in_cut[o] = true;
                    self.remaining[o] -= cut_cost;
                    self.reduced.push(o as u32);
                }
            }
            for &o in &self.reduced {
                self.in_cut[o as usize] = false;
            }
            if record {
                self.found.push(&self.reduced, cut_cost);
            }
            self.incremental_exploration();
        }
        // With conditional effects, cuts can share one operator's cost between effect
        // groups that h_max charges separately along a chain, so LM-cut alone may fall
        // below h_max; both are admissible, so their maximum is.
        Estimate::Value(total.max(hmax))
    }

    /// Finds (or takes from the store) and indexes the landmarks of the state being
    /// expanded.
    fn prepare_parent(&mut self) {
        let state = std::mem::take(&mut self.parent.state);
        let mut landmarks = std::mem::take(&mut self.parent.landmarks);
        let stored = self.stored.remove(state.as_slice());
        let dead_end = match stored {
            Some(kept) => {
                self.stored_bytes -= kept.bytes();
                landmarks = kept;
                false
            }
            None => {
                self.remaining.copy_from_slice(&self.original_cost);
                let estimate = self.cut_landmarks(&state, true);
                std::mem::swap(&mut landmarks, &mut self.found);
                estimate == Estimate::DeadEnd
            }
        };
        let parent = &mut self.parent;
        parent.remaining.clone_from(&self.original_cost);
        parent.by_op.clear();
        for k in 0..landmarks.len() {
            for &o in landmarks.get(k) {
                parent.by_op.push((o, k as u32));
                parent.remaining[o as usize] -= landmarks.cost[k];
            }
        }
        parent.by_op.sort_unstable();
        parent.hit.clear();
        parent.hit.resize(landmarks.len(), false);
        parent.total = landmarks.cost.iter().sum();
        parent.landmarks = landmarks;
        parent.state = state;
        parent.ready = true;
        parent.dead_end = dead_end;
    }

    /// Keeps the landmarks just found for the successor `state` (the parent's that its
    /// operator did not hit, and the new cuts) until it is expanded.
    fn store_successor(&mut self, state: &[u64]) {
        let parent = &self.parent;
        let mut kept = Landmarks::default();
        for k in 0..parent.landmarks.len() {
            if !parent.hit[k] {
                kept.push(parent.landmarks.get(k), parent.landmarks.cost[k]);
            }
        }
        for k in 0..self.found.len() {
            kept.push(self.found.get(k), self.found.cost[k]);
        }
        let bytes = kept.bytes() + state.len() * 8;
        self.stored_bytes += bytes;
        if let Some(old) = self.stored.insert(state.into(), kept) {
            self.stored_bytes -= old.bytes() + state.len() * 8;
        }
    }
}

impl Heuristic for LmCutHeuristic {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        self.remaining.copy_from_slice(&self.original_cost);
        self.cut_landmarks(state, false)
    }

    fn begin_expansion(&mut self, state: &[u64]) {
        self.parent.state.clear();
        self.parent.state.extend_from_slice(state);
        self.parent.ready = false;
    }

    fn evaluate_successor(&mut self, state: &[u64], op: OpId) -> Estimate {
        if !self.parent.ready {
            self.prepare_parent();
        }
        if self.parent.dead_end {
            return self.evaluate(state);
        }
        let parent = &mut self.parent;
        self.remaining.copy_from_slice(&parent.remaining);
        let mut kept = parent.total;
        parent.hit.fill(false);
        let first = parent.by_op.partition_point(|&(o, _)| o < op);
        for &(o, k) in &parent.by_op[first..] {
            if o != op {
                break;
            }
            let k = k as usize;
            parent.hit[k] = true;
            let cost = parent.landmarks.cost[k];
            kept -= cost;
            for &x in parent.landmarks.get(k) {
                self.remaining[x as usize] += cost;
            }
        }
        let store = self.stored_bytes < STORE_BUDGET_BYTES;
        match self.cut_landmarks(state, store) {
            Estimate::Value(rest) => {
                if store {
                    self.store_successor(state);
                }
                Estimate::Value(kept.saturating_add(rest))
            }
            Estimate::DeadEnd => Estimate::DeadEnd,
        }
    }
}
