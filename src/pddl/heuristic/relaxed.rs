//! The delete relaxation of a task in the flat form the explorations need.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::pddl::task::{Axioms, FactId, OpId, Task};

/// Marks a relaxed operator without an original operator: the goal one and those that
/// stand for the task's axioms.
pub(crate) const NO_OPERATOR: OpId = OpId::MAX;

/// Which costs a heuristic counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostModel {
    /// The operators' own costs (for optimal search).
    Actual,
    /// Every operator costs 1, as greedy search uses to find short plans quickly.
    Unit,
}

/// The delete relaxation: relaxed operators with precondition and add lists, two extra
/// facts (one always true, one standing for "the goal holds"), and per-fact indices of
/// the operators a fact is a precondition of and the operators that add it.
///
/// Relaxed operator `u` comes from original operator `origin[u]`: one for its
/// unconditional adds and one per conditional effect, whose precondition is the
/// operator's precondition joined with the effect condition. The last relaxed operator
/// is the goal operator, with the goal as precondition and the goal fact as its effect.
/// Before it come the task's axioms (see [`RelaxedTask::with_axioms`]).
#[derive(Debug, Clone)]
pub struct RelaxedTask {
    /// Facts of the task plus the always-true fact and the goal fact.
    pub num_facts: usize,
    /// Number of facts of the original task (state bits).
    pub num_task_facts: usize,
    /// Holds in every state; the precondition of operators that have none.
    pub true_fact: FactId,
    /// Reached exactly when every goal fact is.
    pub goal_fact: FactId,
    /// Index of the goal operator.
    pub goal_op: u32,
    /// Original operator of each relaxed operator ([`NO_OPERATOR`] for the goal one).
    pub origin: Vec<OpId>,
    /// Cost of each relaxed operator under the chosen cost model.
    pub cost: Vec<u64>,
    pre_start: Vec<u32>,
    pre: Vec<FactId>,
    eff_start: Vec<u32>,
    eff: Vec<FactId>,
    pre_of_start: Vec<u32>,
    pre_of: Vec<u32>,
    achievers_start: Vec<u32>,
    achievers: Vec<u32>,
}

impl RelaxedTask {
    /// Builds the relaxation of `task`, counting costs as `costs` says.
    pub fn new(task: &Task, costs: CostModel) -> Self {
        Self::with_axioms(task, &Axioms::default(), costs)
    }

    /// Builds the relaxation of `task` with its `axioms`, as Fast Downward relaxes
    /// them: each rule is a relaxed operator of cost 0 from its body to its head, and
    /// conditions on the complement of a derived fact are dropped everywhere (a
    /// negated derived fact can become true by deleting what it is derived from, which
    /// the delete relaxation cannot express). Dropping conditions only relaxes further,
    /// so admissible estimates stay admissible.
    pub(crate) fn with_axioms(task: &Task, axioms: &Axioms, costs: CostModel) -> Self {
        let num_task_facts = task.num_facts();
        let true_fact = num_task_facts as FactId;
        let goal_fact = true_fact + 1;
        let mut origin = Vec::new();
        let mut cost = Vec::new();
        let mut pre_start = vec![0u32];
        let mut pre = Vec::new();
        let mut eff_start = vec![0u32];
        let mut eff = Vec::new();
        let mut dropped = vec![false; num_task_facts];
        for c in axioms.derived_complements() {
            dropped[c as usize] = true;
        }
        let mut push = |op: OpId, op_cost: u64, condition: &[FactId], adds: &[FactId]| {
            let first = pre.len();
            pre.extend(condition.iter().filter(|&&f| !dropped[f as usize]));
            pre[first..].sort_unstable();
            let mut write = first;
            for read in first..pre.len() {
                if write == first || pre[read] != pre[write - 1] {
                    pre[write] = pre[read];
                    write += 1;
                }
            }
            pre.truncate(write);
            if pre.len() == first {
                pre.push(true_fact);
            }
            pre_start.push(pre.len() as u32);
            let first = eff.len();
            eff.extend_from_slice(adds);
            eff[first..].sort_unstable();
            let mut write = first;
            for read in first..eff.len() {
                if write == first || eff[read] != eff[write - 1] {
                    eff[write] = eff[read];
                    write += 1;
                }
            }
            eff.truncate(write);
            eff_start.push(eff.len() as u32);
            origin.push(op);
            cost.push(op_cost);
        };
        let mut condition = Vec::new();
        for (id, op) in task.operators.iter().enumerate() {
            let op_cost = match costs {
                CostModel::Actual => u64::from(op.cost),
                CostModel::Unit => 1,
            };
            if !op.add.is_empty() {
                push(id as OpId, op_cost, &op.precondition, &op.add);
            }
            for effect in &op.conditional {
                if effect.add.is_empty() {
                    continue;
                }
                condition.clear();
                condition.extend_from_slice(&op.precondition);
                condition.extend_from_slice(&effect.condition);
                push(id as OpId, op_cost, &condition, &effect.add);
            }
        }
        for rule in axioms.rules() {
            push(NO_OPERATOR, 0, &rule.body, &[rule.head]);
        }
        push(NO_OPERATOR, 0, &task.goal, &[goal_fact]);
        let goal_op = origin.len() as u32 - 1;
        let num_facts = num_task_facts + 2;
        let (pre_of_start, pre_of) = invert(num_facts, &pre_start, &pre);
        let (achievers_start, achievers) = invert(num_facts, &eff_start, &eff);
        RelaxedTask {
            num_facts,
            num_task_facts,
            true_fact,
            goal_fact,
            goal_op,
            origin,
            cost,
            pre_start,
            pre,
            eff_start,
            eff,
            pre_of_start,
            pre_of,
            achievers_start,
            achievers,
        }
    }

    /// Number of relaxed operators, the goal operator included.
    pub(crate) fn num_ops(&self) -> usize {
        self.origin.len()
    }

    /// Precondition facts of relaxed operator `u` (never empty).
    pub(crate) fn pre(&self, u: u32) -> &[FactId] {
        let u = u as usize;
        &self.pre[self.pre_start[u] as usize..self.pre_start[u + 1] as usize]
    }

    /// Added facts of relaxed operator `u`.
    pub(crate) fn eff(&self, u: u32) -> &[FactId] {
        let u = u as usize;
        &self.eff[self.eff_start[u] as usize..self.eff_start[u + 1] as usize]
    }

    /// Relaxed operators that have `fact` in their precondition.
    pub(crate) fn pre_of(&self, fact: FactId) -> &[u32] {
        let f = fact as usize;
        &self.pre_of[self.pre_of_start[f] as usize..self.pre_of_start[f + 1] as usize]
    }

    /// Relaxed operators that add `fact`.
    pub fn achievers(&self, fact: FactId) -> &[u32] {
        let f = fact as usize;
        &self.achievers[self.achievers_start[f] as usize..self.achievers_start[f + 1] as usize]
    }

    /// Precondition sizes of all relaxed operators, to reset counters with one copy.
    pub(crate) fn pre_counts(&self) -> Vec<u32> {
        self.pre_start.windows(2).map(|w| w[1] - w[0]).collect()
    }
}

/// Turns "operator -> facts" lists into "fact -> operators" lists (compressed rows).
fn invert(num_facts: usize, start: &[u32], facts: &[FactId]) -> (Vec<u32>, Vec<u32>) {
    let mut counts = vec![0u32; num_facts + 1];
    for &f in facts {
        counts[f as usize + 1] += 1;
    }
    for i in 1..counts.len() {
        counts[i] += counts[i - 1];
    }
    let mut fill = counts.clone();
    let mut ops = vec![0u32; facts.len()];
    for u in 0..start.len() - 1 {
        for &f in &facts[start[u] as usize..start[u + 1] as usize] {
            ops[fill[f as usize] as usize] = u as u32;
            fill[f as usize] += 1;
        }
    }
    (counts, ops)
}

/// Calls `visit` for every fact set in packed state words, up to `limit` facts.
pub(crate) fn for_each_fact(words: &[u64], limit: usize, mut visit: impl FnMut(FactId)) {
    for (i, &word) in words.iter().enumerate() {
        let mut rest = word;
        while rest != 0 {
            let f = i * 64 + rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if f < limit {
                visit(f as FactId);
            }
        }
    }
}

/// Keys below this go to buckets; larger ones (rare: big action costs) to a heap.
const BUCKETS: usize = 1024;

/// A priority queue for Dijkstra-style explorations whose popped keys never decrease:
/// small keys live in buckets (constant time), large ones in a binary heap.
#[derive(Debug, Clone)]
pub(crate) struct MonotoneQueue {
    buckets: Vec<Vec<FactId>>,
    current: usize,
    in_buckets: usize,
    heap: BinaryHeap<Reverse<(u64, FactId)>>,
}

impl Default for MonotoneQueue {
    fn default() -> Self {
        MonotoneQueue {
            buckets: vec![Vec::new(); BUCKETS],
            current: 0,
            in_buckets: 0,
            heap: BinaryHeap::new(),
        }
    }
}

impl MonotoneQueue {
    /// Adds `fact` with `key`, which must not be below the last popped key.
    pub fn push(&mut self, key: u64, fact: FactId) {
        if key < BUCKETS as u64 {
            let k = (key as usize).max(self.current);
            self.buckets[k].push(fact);
            self.in_buckets += 1;
        } else {
            self.heap.push(Reverse((key, fact)));
        }
    }

    /// Removes an entry with the smallest key.
    pub fn pop(&mut self) -> Option<(u64, FactId)> {
        if self.in_buckets > 0 {
            while self.buckets[self.current].is_empty() {
                self.current += 1;
            }
            self.in_buckets -= 1;
            let fact = self.buckets[self.current].pop()?;
            return Some((self.current as u64, fact));
        }
        self.heap.pop().map(|Reverse(entry)| entry)
    }

    /// Empties the queue for the next exploration.
    pub fn clear(&mut self) {
        if self.in_buckets > 0 {
            for bucket in &mut self.buckets[self.current..] {
                bucket.clear();
            }
            self.in_buckets = 0;
        }
        self.current = 0;
        self.heap.clear();
    }
}
