//! Finding the operators applicable in a state, and applying them to packed words.

use crate::pddl::task::{FactId, OpId, Operator, Task};

/// Indexes every operator under its most selective precondition fact (the one that the
/// fewest operators require), so a state only looks at operators whose key fact holds.
#[derive(Debug, Clone)]
pub(crate) struct SuccessorGenerator {
    by_fact_start: Vec<u32>,
    by_fact: Vec<OpId>,
    unconditional: Vec<OpId>,
}

impl SuccessorGenerator {
    /// Builds the index for `task`.
    pub fn new(task: &Task) -> Self {
        let num_facts = task.num_facts();
        let mut uses = vec![0u32; num_facts];
        for op in &task.operators {
            for &f in &op.precondition {
                uses[f as usize] += 1;
            }
        }
        let mut key = Vec::with_capacity(task.operators.len());
        let mut unconditional = Vec::new();
        let mut counts = vec![0u32; num_facts + 1];
        for (id, op) in task.operators.iter().enumerate() {
            match op
                .precondition
                .iter()
                .min_by_key(|&&f| (uses[f as usize], f))
            {
                Some(&f) => {
                    key.push(f);
                    counts[f as usize + 1] += 1;
                }
                None => {
                    key.push(FactId::MAX);
                    unconditional.push(id as OpId);
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut by_fact = vec![0; task.operators.len() - unconditional.len()];
        for (id, &f) in key.iter().enumerate() {
            if f != FactId::MAX {
                by_fact[fill[f as usize] as usize] = id as OpId;
                fill[f as usize] += 1;
            }
        }
        SuccessorGenerator {
            by_fact_start: counts,
            by_fact,
            unconditional,
        }
    }

    /// Appends the operators applicable in `state` to `out`.
    pub fn applicable(&self, task: &Task, state: &[u64], out: &mut Vec<OpId>) {
        out.extend_from_slice(&self.unconditional);
        let num_facts = self.by_fact_start.len() - 1;
        for (i, &word) in state.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let f = i * 64 + rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if f >= num_facts {
                    break;
                }
                let ops = &self.by_fact
                    [self.by_fact_start[f] as usize..self.by_fact_start[f + 1] as usize];
                for &o in ops {
                    let op = &task.operators[o as usize];
                    if op.precondition.iter().all(|&p| holds(state, p)) {
                        out.push(o);
                    }
                }
            }
        }
    }
}

/// True when `fact` is set in the packed state.
#[inline]
pub fn holds(state: &[u64], fact: FactId) -> bool {
    let f = fact as usize;
    state[f / 64] & (1 << (f % 64)) != 0
}

/// Writes into `child` the state that applying `op` to `parent` leads to; effect
/// conditions are read on `parent`, and adds win over deletes.
pub fn apply(op: &Operator, parent: &[u64], child: &mut [u64]) {
    child.copy_from_slice(parent);
    for &f in &op.delete {
        clear(child, f);
    }
    for effect in &op.conditional {
        if effect.condition.iter().all(|&c| holds(parent, c)) {
            for &f in &effect.delete {
                clear(child, f);
            }
        }
    }
    for &f in &op.add {
        set(child, f);
    }
    for effect in &op.conditional {
        if effect.condition.iter().all(|&c| holds(parent, c)) {
            for &f in &effect.add {
                set(child, f);
            }
        }
    }
}

#[inline]
fn set(state: &mut [u64], fact: FactId) {
    let f = fact as usize;
    state[f / 64] |= 1 << (f % 64);
}

#[inline]
fn clear(state: &mut [u64], fact: FactId) {
    let f = fact as usize;
    state[f / 64] &= !(1 << (f % 64));
}
