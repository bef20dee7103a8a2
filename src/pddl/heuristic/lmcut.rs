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

use super::relaxed::{MonotoneQueue, NO_OPERATOR, RelaxedTask, for_each_fact};
use super::{CostModel, Estimate, Heuristic};
use crate::pddl::task::{FactId, Task};

const UNREACHED: u64 = u64::MAX;
const NONE: FactId = FactId::MAX;

/// Where a fact stands in the current round.
const ZONE_UNKNOWN: u8 = 0;
const ZONE_BEFORE: u8 = 1;
const ZONE_GOAL: u8 = 2;

/// The LM-cut heuristic: admissible, and exact far more often than `h_max`.
#[derive(Debug, Clone)]
pub struct LmCutHeuristic {
    relaxed: RelaxedTask,
    /// Relaxed operators of each original operator (they are built consecutively).
    groups_start: Vec<u32>,
    original_cost: Vec<u64>,
    remaining: Vec<u64>,
    pre_counts: Vec<u32>,
    unsatisfied: Vec<u32>,
    /// Precondition choice function and the `h_max` value of the chosen precondition.
    chosen: Vec<FactId>,
    chosen_cost: Vec<u64>,
    hmax: Vec<u64>,
    zone: Vec<u8>,
    in_cut: Vec<bool>,
    reduced: Vec<u32>,
    cut: Vec<u32>,
    stack: Vec<FactId>,
    state_facts: Vec<FactId>,
    queue: MonotoneQueue,
}

impl LmCutHeuristic {
    /// Builds LM-cut for `task` with its actual operator costs.
    pub fn new(task: &Task) -> Self {
        let relaxed = RelaxedTask::new(task, CostModel::Actual);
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
        let original_cost: Vec<u64> = task.operators.iter().map(|o| u64::from(o.cost)).collect();
        let pre_counts = relaxed.pre_counts();
        let num_relaxed = relaxed.num_ops();
        LmCutHeuristic {
            groups_start,
            remaining: original_cost.clone(),
            original_cost,
            unsatisfied: pre_counts.clone(),
            pre_counts,
            chosen: vec![NONE; num_relaxed],
            chosen_cost: vec![0; num_relaxed],
            hmax: vec![UNREACHED; relaxed.num_facts],
            zone: vec![ZONE_UNKNOWN; relaxed.num_facts],
            in_cut: vec![false; num_ops],
            reduced: Vec::new(),
            cut: Vec::new(),
            stack: Vec::new(),
            state_facts: Vec::new(),
            queue: MonotoneQueue::default(),
            relaxed,
        }
    }

    fn op_cost(&self, u: u32) -> u64 {
        match self.relaxed.origin[u as usize] {
            NO_OPERATOR => 0,
            o => self.remaining[o as usize],
        }
    }

    fn reached(&self, u: u32) -> bool {
        self.unsatisfied[u as usize] == 0
    }

    /// Full `h_max` exploration from the state, recording chosen preconditions.
    fn first_exploration(&mut self) {
        self.unsatisfied.copy_from_slice(&self.pre_counts);
        self.hmax.fill(UNREACHED);
        self.queue.clear();
        for i in 0..self.state_facts.len() {
            let f = self.state_facts[i];
            self.hmax[f as usize] = 0;
            self.queue.push(0, f);
        }
        while let Some((cost, fact)) = self.queue.pop() {
            if cost > self.hmax[fact as usize] {
                continue;
            }
            for i in 0..self.relaxed.pre_of(fact).len() {
                let u = self.relaxed.pre_of(fact)[i];
                let ui = u as usize;
                self.unsatisfied[ui] -= 1;
                if self.unsatisfied[ui] == 0 {
                    // Facts come out in cost order, so the last precondition to be
                    // reached has the largest h_max value.
                    self.chosen[ui] = fact;
                    self.chosen_cost[ui] = cost;
                    let reached = cost.saturating_add(self.op_cost(u));
                    self.relax_effects(u, reached);
                }
            }
        }
    }

    fn relax_effects(&mut self, u: u32, reached: u64) {
        for i in 0..self.relaxed.eff(u).len() {
            let e = self.relaxed.eff(u)[i];
            if reached < self.hmax[e as usize] {
                self.hmax[e as usize] = reached;
                self.queue.push(reached, e);
            }
        }
    }

    /// Re-establishes `h_max` after the costs of the operators in `reduced` went down.
    fn incremental_exploration(&mut self) {
        self.queue.clear();
        for i in 0..self.reduced.len() {
            let o = self.reduced[i] as usize;
            for u in self.groups_start[o]..self.groups_start[o + 1] {
                if self.reached(u) {
                    let reached = self.chosen_cost[u as usize] + self.op_cost(u);
                    self.relax_effects(u, reached);
                }
            }
        }
        while let Some((cost, fact)) = self.queue.pop() {
            if cost > self.hmax[fact as usize] {
                continue;
            }
            for i in 0..self.relaxed.pre_of(fact).len() {
                let u = self.relaxed.pre_of(fact)[i];
                let ui = u as usize;
                if self.chosen[ui] != fact || self.chosen_cost[ui] <= cost {
                    continue;
                }
                let old = self.chosen_cost[ui];
                let (mut best, mut best_cost) = (fact, cost);
                for &p in self.relaxed.pre(u) {
                    if self.hmax[p as usize] > best_cost {
                        best = p;
                        best_cost = self.hmax[p as usize];
                    }
                }
                self.chosen[ui] = best;
                self.chosen_cost[ui] = best_cost;
                if best_cost < old {
                    let reached = best_cost + self.op_cost(u);
                    self.relax_effects(u, reached);
                }
            }
        }
    }

    fn mark_goal_zone(&mut self) {
        self.zone.fill(ZONE_UNKNOWN);
        self.stack.clear();
        self.zone[self.relaxed.goal_fact as usize] = ZONE_GOAL;
        self.stack.push(self.relaxed.goal_fact);
        while let Some(fact) = self.stack.pop() {
            for i in 0..self.relaxed.achievers(fact).len() {
                let u = self.relaxed.achievers(fact)[i];
                if self.reached(u) && self.op_cost(u) == 0 {
                    let p = self.chosen[u as usize];
                    if self.zone[p as usize] == ZONE_UNKNOWN {
                        self.zone[p as usize] = ZONE_GOAL;
                        self.stack.push(p);
                    }
                }
            }
        }
    }

    fn find_cut(&mut self) {
        self.cut.clear();
        self.stack.clear();
        for i in 0..self.state_facts.len() {
            let f = self.state_facts[i];
            if self.zone[f as usize] == ZONE_UNKNOWN {
                self.zone[f as usize] = ZONE_BEFORE;
                self.stack.push(f);
            }
        }
        while let Some(fact) = self.stack.pop() {
            for i in 0..self.relaxed.pre_of(fact).len() {
                let u = self.relaxed.pre_of(fact)[i];
                if self.chosen[u as usize] != fact || !self.reached(u) {
                    continue;
                }
                let effects = self.relaxed.eff(u);
                if effects.iter().any(|&e| self.zone[e as usize] == ZONE_GOAL) {
                    self.cut.push(u);
                    continue;
                }
                for &e in effects {
                    if self.zone[e as usize] == ZONE_UNKNOWN {
                        self.zone[e as usize] = ZONE_BEFORE;
                        self.stack.push(e);
                    }
                }
            }
        }
    }
}

impl Heuristic for LmCutHeuristic {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        let goal = self.relaxed.goal_fact as usize;
        self.remaining.copy_from_slice(&self.original_cost);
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
        while self.hmax[goal] != 0 {
            self.mark_goal_zone();
            self.find_cut();
            let Some(cut_cost) = self.cut.iter().map(|&u| self.op_cost(u)).min() else {
                // Cannot happen for a reachable goal of positive h_max; stop safely
                // with what has been proven so far.
                break;
            };
            total = total.saturating_add(cut_cost);
            self.reduced.clear();
            for i in 0..self.cut.len() {
                let o = self.relaxed.origin[self.cut[i] as usize];
                if o != NO_OPERATOR && !self.in_cut[o as usize] {
                    self.in_cut[o as usize] = true;
                    self.remaining[o as usize] -= cut_cost;
                    self.reduced.push(o);
                }
            }
            for &o in &self.reduced {
                self.in_cut[o as usize] = false;
            }
            if cut_cost == 0 {
                break;
            }
            self.incremental_exploration();
        }
        // With conditional effects, cuts can share one operator's cost between effect
        // groups that h_max charges separately along a chain, so LM-cut alone may fall
        // below h_max; both are admissible, so their maximum is.
        Estimate::Value(total.max(hmax))
    }
}
