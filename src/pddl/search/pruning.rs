//! Partial-order reduction by strong stubborn sets (Alkhazraji, Wehrle, Mattmüller and
//! Helmert 2012), for A*.
//!
//! Many plans differ only in the order of actions that do not affect each other (the
//! robot takes the bowl in one hand and the egg in the other, in either order), and A*
//! evaluates every intermediate state of every order. A strong stubborn set is a set of
//! operators, computed per state, such that expanding only its applicable members keeps
//! at least one optimal plan from every state: it starts from the achievers of a goal
//! fact that does not hold (one of them starts every plan's contribution to it), adds
//! for every inapplicable member the achievers of one of its unmet preconditions (it
//! cannot run before one of them), and for every applicable member every operator that
//! interferes with it (disables it, is disabled by it, or has a conflicting effect), so
//! that the operators left out commute with those kept.
//!
//! Interference is read from per-fact indices rather than precomputed per pair of
//! operators, which would be quadratic on large tasks. Tasks with conditional effects
//! are not pruned (which operators interfere then depends on the state). When the
//! pruning removes little, after a while it switches itself off, since it costs time
//! at every expansion.

use super::successors::holds;
use crate::pddl::task::{FactId, OpId, Task};

/// Expansions after which the pruning checks that it is worth its cost.
const TRIAL_EXPANSIONS: u64 = 1000;
/// The share of applicable operators it must remove by then to stay on.
const MIN_PRUNED_SHARE: f64 = 0.2;

/// A list per fact, stored flat.
#[derive(Debug, Clone, Default)]
struct PerFact {
    start: Vec<u32>,
    ops: Vec<OpId>,
}

impl PerFact {
    fn build(num_facts: usize, task: &Task, facts_of: impl Fn(OpId) -> Vec<FactId>) -> Self {
        let mut count = vec![0u32; num_facts + 1];
        let lists: Vec<Vec<FactId>> = (0..task.operators.len() as OpId).map(facts_of).collect();
        for list in &lists {
            for &f in list {
                count[f as usize + 1] += 1;
            }
        }
        for i in 1..count.len() {
            count[i] += count[i - 1];
        }
        let mut fill = count.clone();
        let mut ops = vec![0; count[num_facts] as usize];
        for (o, list) in lists.iter().enumerate() {
            for &f in list {
                ops[fill[f as usize] as usize] = o as OpId;
                fill[f as usize] += 1;
            }
        }
        PerFact { start: count, ops }
    }

    fn of(&self, fact: FactId) -> &[OpId] {
        &self.ops[self.start[fact as usize] as usize..self.start[fact as usize + 1] as usize]
    }
}

/// The operators of the stubborn set being computed.
#[derive(Debug, Clone)]
struct Members {
    /// `mark[o] == round` when `o` is in the set.
    mark: Vec<u32>,
    round: u32,
    /// Members whose own requirements are still to be added.
    queue: Vec<OpId>,
}

impl Members {
    fn clear(&mut self) {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.mark.fill(0);
            self.round = 1;
        }
        self.queue.clear();
    }

    fn add(&mut self, ops: &[OpId]) {
        for &o in ops {
            if self.mark[o as usize] != self.round {
                self.mark[o as usize] = self.round;
                self.queue.push(o);
            }
        }
    }

    fn contains(&self, o: OpId) -> bool {
        self.mark[o as usize] == self.round
    }
}

/// Strong stubborn sets for one task, with the buffers of their computation.
#[derive(Debug, Clone)]
pub struct StubbornSets {
    enabled: bool,
    achievers: PerFact,
    /// Operators whose precondition holds the fact.
    readers: PerFact,
    /// Operators that delete the fact (and do not add it back).
    deleters: PerFact,
    /// Each operator's deletes that it does not also add (adds win).
    deletes: Vec<Vec<FactId>>,
    members: Members,
    expansions: u64,
    applicable_seen: u64,
    pruned: u64,
}

impl StubbornSets {
    /// Stubborn sets for `task`; they prune nothing when it has conditional effects.
    pub fn new(task: &Task) -> Self {
        let num_facts = task.num_facts();
        let deletes: Vec<Vec<FactId>> = task
            .operators
            .iter()
            .map(|o| {
                o.delete
                    .iter()
                    .copied()
                    .filter(|f| !o.add.contains(f))
                    .collect()
            })
            .collect();
        let op = |o: OpId| &task.operators[o as usize];
        StubbornSets {
            enabled: task.operators.iter().all(|o| o.conditional.is_empty()),
            achievers: PerFact::build(num_facts, task, |o| op(o).add.clone()),
            readers: PerFact::build(num_facts, task, |o| op(o).precondition.clone()),
            deleters: PerFact::build(num_facts, task, |o| deletes[o as usize].clone()),
            deletes,
            members: Members {
                mark: vec![0; task.operators.len()],
                round: 0,
                queue: Vec::new(),
            },
            expansions: 0,
            applicable_seen: 0,
            pruned: 0,
        }
    }

    /// Keeps in `applicable` (the operators applicable in `state`) only those of a
    /// strong stubborn set of `state`.
    pub(crate) fn prune(&mut self, task: &Task, state: &[u64], applicable: &mut Vec<OpId>) {
        if !self.enabled || applicable.len() < 2 {
            return;
        }
        let Some(&unmet_goal) = task.goal.iter().find(|&&g| !holds(state, g)) else {
            return;
        };
        let members = &mut self.members;
        members.clear();
        members.add(self.achievers.of(unmet_goal));
        while let Some(o) = members.queue.pop() {
            let operator = &task.operators[o as usize];
            match operator.precondition.iter().find(|&&p| !holds(state, p)) {
                // It cannot run before some achiever of this precondition has.
                Some(&unmet) => members.add(self.achievers.of(unmet)),
                None => {
                    // Everything that could change whether it runs, or what it leaves.
                    for &f in &self.deletes[o as usize] {
                        members.add(self.readers.of(f));
                        members.add(self.achievers.of(f));
                    }
                    for &f in &operator.precondition {
                        members.add(self.deleters.of(f));
                    }
                    for &f in &operator.add {
                        members.add(self.deleters.of(f));
                    }
                }
            }
        }
        let before = applicable.len();
        applicable.retain(|&o| members.contains(o));
        self.expansions += 1;
        self.applicable_seen += before as u64;
        self.pruned += (before - applicable.len()) as u64;
        if self.expansions == TRIAL_EXPANSIONS
            && (self.pruned as f64) < MIN_PRUNED_SHARE * self.applicable_seen as f64
        {
            self.enabled = false;
        }
    }
}
