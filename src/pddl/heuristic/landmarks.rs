//! Fact landmarks of the delete relaxation with their orderings, and the
//! landmark-count heuristic of LAMA (Richter and Westphal) over them.
//!
//! A fact landmark is a fact that every plan makes true at some point. The ones found
//! here are the landmarks of the delete relaxation, computed as the `h^m` landmarks
//! for m = 1 of Keyder, Richter and Helmert (the same sets as Zhu and Givan's
//! propagation): the label of a fact is the set of facts that every relaxed path to it
//! reaches, the intersection over its achievers of the union of their preconditions'
//! labels, and the landmarks of the task are the labels of its goal facts. Landmark B
//! is ordered greedy-necessarily after A when A is a precondition of every operator
//! that can add B before B first holds (B's "first achievers": those whose
//! preconditions' labels do not contain B).
//!
//! The heuristic keeps, for each state a search reaches, which landmarks its path has
//! reached ("past") and which it still needs ("future": not reached yet, a goal that
//! no longer holds, or a reached landmark that no longer holds but must hold again
//! because a landmark greedy-necessarily ordered after it is not reached yet). For a
//! state reached by several paths, past is the intersection and future the union over
//! them. The estimate counts the future landmarks, or, with action costs, sums the
//! cost of the cheapest operator that can add each.

use std::collections::VecDeque;
use std::sync::Arc;

use super::relaxed::RelaxedTask;
use super::{CostModel, Estimate, Heuristic};
use crate::pddl::task::{Axioms, FactId, OpId, Task};

/// Marks "no landmark" in [`LandmarkGraph::id_of`] and "unconditional effect" in an
/// achiever.
const NONE: u32 = u32::MAX;

/// Pops of the label propagation between two calls of its stop test.
const STOP_CHECK_EVERY: u32 = 1024;

/// The fact landmarks of a task, their greedy-necessary orderings and what achieves
/// them; built once per task and shared by the heuristics that count them.
#[derive(Debug, Clone)]
pub struct LandmarkGraph {
    /// The fact of each landmark, by landmark id.
    facts: Vec<FactId>,
    /// Landmark id of each task fact, or [`NONE`].
    id_of: Vec<u32>,
    /// True for landmarks that are goal facts.
    goal: Vec<bool>,
    /// For each landmark A, the landmarks greedy-necessarily ordered after it.
    gn_children: Vec<Vec<u32>>,
    /// Cheapest actual cost of a first achiever; `None` when nothing adds it first.
    first_cost: Vec<Option<u64>>,
    /// Cheapest actual cost of any operator that can ever add it; `None` when none can.
    again_cost: Vec<Option<u64>>,
    /// True for derived facts: axioms add them, at no cost of their own.
    derived: Vec<bool>,
    /// Operators that add each landmark, with the index of the conditional effect that
    /// does ([`NONE`] for an unconditional add).
    achievers: Vec<Vec<(OpId, u32)>>,
}

impl LandmarkGraph {
    /// The landmarks of `task` from its initial state.
    pub fn new(task: &Task, axioms: &Axioms) -> LandmarkGraph {
        Self::within(task, axioms, &|| false).unwrap_or_else(|| Self::of_goals(task))
    }

    /// [`LandmarkGraph::new`], giving up (`None`) as soon as `stop` says so; it is
    /// asked every so often while the labels propagate, which dominates the time.
    pub fn within(task: &Task, axioms: &Axioms, stop: &dyn Fn() -> bool) -> Option<LandmarkGraph> {
        let rt = RelaxedTask::with_axioms(task, axioms, CostModel::Actual);
        let mut initial = task.initial.clone();
        axioms.evaluate(&mut initial);
        let labels = Labels::propagate(&rt, |f| initial.contains(f), stop)?;
        let Some(goal_label) = labels.of(rt.goal_fact) else {
            // The goal is unreachable even relaxed: the goal facts are landmarks (of
            // no plan), and the searches find the dead end by themselves.
            return Some(Self::of_goals(task));
        };
        let is_goal = |f: FactId| task.goal.binary_search(&f).is_ok();
        let candidates: Vec<FactId> = goal_label
            .iter()
            .copied()
            .filter(|&f| f != rt.goal_fact && f != rt.true_fact)
            .collect();
        let mut graph = LandmarkGraph::empty(task.num_facts());
        // Greedy-necessary parents of each candidate that does not hold initially.
        let mut parents: Vec<Vec<FactId>> = Vec::with_capacity(candidates.len());
        for &fact in &candidates {
            let mut first_cost: Option<u64> = None;
            let mut again_cost: Option<u64> = None;
            let mut common: Option<Vec<FactId>> = None;
            for &u in rt.achievers(fact) {
                if !labels.reachable(u) {
                    continue;
                }
                let cost = rt.cost[u as usize];
                again_cost = Some(again_cost.map_or(cost, |c| c.min(cost)));
                let first = rt.pre(u).iter().all(|&p| {
                    labels
                        .of(p)
                        .is_some_and(|l| l.binary_search(&fact).is_err())
                });
                if !first {
                    continue;
                }
                first_cost = Some(first_cost.map_or(cost, |c| c.min(cost)));
                common = Some(match common {
                    None => rt.pre(u).to_vec(),
                    Some(c) => intersect(&c, rt.pre(u)),
                });
            }
            let holds_initially = initial.contains(fact);
            let mut gn_parents = if holds_initially {
                Vec::new()
            } else {
                common.unwrap_or_default()
            };
            gn_parents.retain(|&p| p != fact && p != rt.true_fact);
            graph.push(
                fact,
                is_goal(fact),
                axioms.is_derived(fact),
                first_cost,
                again_cost,
            );
            parents.push(gn_parents);
        }
        for (b, gn_parents) in parents.iter().enumerate() {
            for &a in gn_parents {
                let a = graph.id_of[a as usize];
                if a != NONE {
                    graph.gn_children[a as usize].push(b as u32);
                }
            }
        }
        graph.drop_inert(|f| initial.contains(f));
        graph.collect_achievers(task);
        Some(graph)
    }

    /// A graph whose landmarks are the goal facts, without orderings.
    fn of_goals(task: &Task) -> LandmarkGraph {
        let mut graph = LandmarkGraph::empty(task.num_facts());
        for &g in &task.goal {
            graph.push(g, true, false, Some(1), Some(1));
        }
        graph.collect_achievers(task);
        graph
    }

    fn empty(num_facts: usize) -> LandmarkGraph {
        LandmarkGraph {
            facts: Vec::new(),
            id_of: vec![NONE; num_facts],
            goal: Vec::new(),
            gn_children: Vec::new(),
            first_cost: Vec::new(),
            again_cost: Vec::new(),
            derived: Vec::new(),
            achievers: Vec::new(),
        }
    }

    fn push(
        &mut self,
        fact: FactId,
        goal: bool,
        derived: bool,
        first_cost: Option<u64>,
        again_cost: Option<u64>,
    ) {
        self.id_of[fact as usize] = self.facts.len() as u32;
        self.facts.push(fact);
        self.goal.push(goal);
        self.derived.push(derived);
        self.first_cost.push(first_cost);
        self.again_cost.push(again_cost);
        self.gn_children.push(Vec::new());
        self.achievers.push(Vec::new());
    }

    /// Removes the landmarks that can never count: they hold initially, so every path
    /// has reached them, and neither a goal nor an ordering can require them again.
    fn drop_inert(&mut self, holds_initially: impl Fn(FactId) -> bool) {
        let keep: Vec<bool> = (0..self.facts.len())
            .map(|i| {
                !holds_initially(self.facts[i]) || self.goal[i] || !self.gn_children[i].is_empty()
            })
            .collect();
        let mut new_id = vec![NONE; self.facts.len()];
        let mut next = 0u32;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                new_id[i] = next;
                next += 1;
            }
        }
        let old = std::mem::replace(self, LandmarkGraph::empty(self.id_of.len()));
        for i in (0..keep.len()).filter(|&i| keep[i]) {
            self.push(
                old.facts[i],
                old.goal[i],
                old.derived[i],
                old.first_cost[i],
                old.again_cost[i],
            );
            let id = self.facts.len() - 1;
            self.gn_children[id] = old.gn_children[i]
                .iter()
                .map(|&c| new_id[c as usize])
                .filter(|&c| c != NONE)
                .collect();
        }
    }

    fn collect_achievers(&mut self, task: &Task) {
        for (op_id, op) in task.operators.iter().enumerate() {
            for &f in &op.add {
                if let Some(&id) = self.id_of.get(f as usize).filter(|&&id| id != NONE) {
                    self.achievers[id as usize].push((op_id as OpId, NONE));
                }
            }
            for (e, effect) in op.conditional.iter().enumerate() {
                for &f in &effect.add {
                    if let Some(&id) = self.id_of.get(f as usize).filter(|&&id| id != NONE) {
                        self.achievers[id as usize].push((op_id as OpId, e as u32));
                    }
                }
            }
        }
    }

    /// Number of landmarks.
    pub fn len(&self) -> usize {
        self.facts.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.facts.is_empty()
    }

    /// The landmark facts.
    pub fn facts(&self) -> &[FactId] {
        &self.facts
    }

    /// The greedy-necessary orderings as (earlier fact, later fact) pairs.
    pub fn greedy_necessary_orderings(&self) -> impl Iterator<Item = (FactId, FactId)> + '_ {
        self.gn_children
            .iter()
            .enumerate()
            .flat_map(move |(a, children)| {
                children
                    .iter()
                    .map(move |&b| (self.facts[a], self.facts[b as usize]))
            })
    }
}

/// The labels of the `h^1` landmark propagation.
struct Labels {
    /// Per fact of the relaxed task: the facts every relaxed path to it reaches
    /// (sorted, the fact itself included), or `None` when it is unreachable.
    label: Vec<Option<Vec<FactId>>>,
    /// Per relaxed operator: preconditions not reached.
    unreached: Vec<u32>,
}

impl Labels {
    /// Propagates labels to a fixpoint from the facts for which `initial` holds;
    /// `None` when `stop` asks to give up first.
    fn propagate(
        rt: &RelaxedTask,
        initial: impl Fn(FactId) -> bool,
        stop: &dyn Fn() -> bool,
    ) -> Option<Labels> {
        let mut labels = Labels {
            label: vec![None; rt.num_facts],
            unreached: rt.pre_counts(),
        };
        let mut queued = vec![false; rt.num_ops()];
        let mut queue = VecDeque::new();
        labels.set(rt, rt.true_fact, Vec::new(), &mut queued, &mut queue);
        for f in 0..rt.num_task_facts as FactId {
            if initial(f) {
                labels.set(rt, f, vec![f], &mut queued, &mut queue);
            }
        }
        let mut union = Vec::new();
        let mut countdown = STOP_CHECK_EVERY;
        while let Some(u) = queue.pop_front() {
            queued[u as usize] = false;
            countdown -= 1;
            if countdown == 0 {
                if stop() {
                    return None;
                }
                countdown = STOP_CHECK_EVERY;
            }
            union.clear();
            for &p in rt.pre(u) {
                union.extend_from_slice(labels.of(p).unwrap_or_default());
            }
            union.sort_unstable();
            union.dedup();
            for &q in rt.eff(u) {
                let candidate = with_fact(&union, q);
                let next = match labels.of(q) {
                    None => candidate,
                    Some(old) => {
                        let narrowed = intersect(old, &candidate);
                        if narrowed.len() == old.len() {
                            continue;
                        }
                        narrowed
                    }
                };
                labels.set(rt, q, next, &mut queued, &mut queue);
            }
        }
        Some(labels)
    }

    /// Sets the label of `fact` and queues the reachable operators that read it.
    fn set(
        &mut self,
        rt: &RelaxedTask,
        fact: FactId,
        label: Vec<FactId>,
        queued: &mut [bool],
        queue: &mut VecDeque<u32>,
    ) {
        let first = self.label[fact as usize].is_none();
        self.label[fact as usize] = Some(label);
        for &u in rt.pre_of(fact) {
            if first {
                self.unreached[u as usize] -= 1;
            }
            if self.unreached[u as usize] == 0 && !queued[u as usize] {
                queued[u as usize] = true;
                queue.push_back(u);
            }
        }
    }

    fn of(&self, fact: FactId) -> Option<&[FactId]> {
        self.label[fact as usize].as_deref()
    }

    fn reachable(&self, u: u32) -> bool {
        self.unreached[u as usize] == 0
    }
}

/// The sorted `set` with `fact` added.
fn with_fact(set: &[FactId], fact: FactId) -> Vec<FactId> {
    let mut out = Vec::with_capacity(set.len() + 1);
    let at = set.partition_point(|&f| f < fact);
    out.extend_from_slice(&set[..at]);
    if set.get(at) != Some(&fact) {
        out.push(fact);
    }
    out.extend_from_slice(&set[at..]);
    out
}

/// The intersection of two sorted sets.
fn intersect(a: &[FactId], b: &[FactId]) -> Vec<FactId> {
    let mut out = Vec::with_capacity(a.len().min(b.len()));
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out
}

/// The landmark-count heuristic: the future landmarks of the path that reached the
/// state, each counted once (unit costs) or at the cost of its cheapest achiever.
/// Its preferred operators, when asked for, are the applicable operators that add a
/// future landmark that does not hold. It depends on the path, so a search must
/// announce its initial state and every transition (see
/// [`Heuristic::notify_transition`]); a state never announced is estimated from its
/// facts alone, as if it were initial.
pub struct LandmarkCount<'t> {
    task: &'t Task,
    graph: Arc<LandmarkGraph>,
    /// What a future landmark adds to the estimate, when it is not reached yet and
    /// when it is reached but needed again; `None` makes the state a dead end.
    first_cost: Vec<Option<u64>>,
    again_cost: Vec<Option<u64>>,
    /// Words of one landmark bitset.
    words: usize,
    goal_mask: Vec<u64>,
    /// The past bits then the future bits of each announced state, by state id.
    status: Vec<u64>,
    /// The state of the last announcement, which `evaluate` estimates.
    current: Option<u32>,
    holds_child: Vec<u64>,
    holds_parent: Vec<u64>,
    past: Vec<u64>,
    future: Vec<u64>,
    prefer: bool,
    preferred: Vec<OpId>,
    marked: Vec<bool>,
}

impl<'t> LandmarkCount<'t> {
    /// The heuristic over `graph`'s landmarks with `costs`; with `prefer`, it also names
    /// preferred operators.
    pub fn new(
        task: &'t Task,
        graph: Arc<LandmarkGraph>,
        costs: CostModel,
        prefer: bool,
    ) -> LandmarkCount<'t> {
        let min_op_cost = task.operators.iter().map(|o| u64::from(o.cost)).min();
        let n = graph.len();
        let cost_of = |cost: Option<u64>, derived: bool| match (costs, derived) {
            // Axioms derive facts for free, but only once an operator has changed
            // what they are derived from.
            (CostModel::Unit, true) => Some(1),
            (CostModel::Actual, true) => Some(min_op_cost.unwrap_or(0)),
            (CostModel::Unit, false) => cost.map(|_| 1),
            (CostModel::Actual, false) => cost,
        };
        let first_cost = (0..n)
            .map(|i| cost_of(graph.first_cost[i], graph.derived[i]))
            .collect();
        let again_cost = (0..n)
            .map(|i| cost_of(graph.again_cost[i], graph.derived[i]))
            .collect();
        let words = n.div_ceil(64);
        let mut goal_mask = vec![0u64; words];
        for (i, &g) in graph.goal.iter().enumerate() {
            if g {
                goal_mask[i / 64] |= 1 << (i % 64);
            }
        }
        LandmarkCount {
            task,
            first_cost,
            again_cost,
            words,
            goal_mask,
            status: Vec::new(),
            current: None,
            holds_child: vec![0; words],
            holds_parent: vec![0; words],
            past: vec![0; words],
            future: vec![0; words],
            prefer,
            preferred: Vec::new(),
            marked: vec![false; task.operators.len()],
            graph,
        }
    }

    /// Sets in `out` the bits of the landmarks that hold in `state`.
    fn holding(graph: &LandmarkGraph, state: &[u64], out: &mut [u64]) {
        out.fill(0);
        for (i, &f) in graph.facts.iter().enumerate() {
            if fact_in(state, f) {
                out[i / 64] |= 1 << (i % 64);
            }
        }
    }

    /// Past and future of a state known only by its facts.
    fn status_from_facts(&mut self, state: &[u64]) {
        Self::holding(&self.graph, state, &mut self.holds_child);
        let n = self.graph.len();
        for w in 0..self.words {
            self.past[w] = self.holds_child[w];
            self.future[w] = !self.holds_child[w] & valid_bits(n, w);
        }
    }

    /// Stores `self.past` and `self.future` as (part of) the status of state `id`.
    fn store(&mut self, id: u32, merge: bool) {
        let stride = 2 * self.words;
        let start = id as usize * stride;
        if self.status.len() < start + stride {
            // States never announced start from the neutral status: all past (the
            // intersection's identity), nothing future (the union's).
            let n = self.graph.len();
            let mut fresh = Vec::with_capacity(stride);
            fresh.extend((0..self.words).map(|w| valid_bits(n, w)));
            fresh.extend(std::iter::repeat_n(0, self.words));
            while self.status.len() < start + stride {
                self.status.extend_from_slice(&fresh);
            }
        }
        let (past, future) = self.status[start..start + stride].split_at_mut(self.words);
        for w in 0..self.words {
            if merge {
                past[w] &= self.past[w];
                future[w] |= self.future[w];
            } else {
                past[w] = self.past[w];
                future[w] = self.future[w];
            }
        }
    }

    fn is_announced(&self, id: u32) -> bool {
        self.status.len() >= (id as usize + 1) * 2 * self.words
    }

    /// True when operator `op` (or its conditional effect `effect`) applies in `state`.
    fn applies(&self, op: OpId, effect: u32, state: &[u64]) -> bool {
        let op = &self.task.operators[op as usize];
        op.precondition.iter().all(|&f| fact_in(state, f))
            && (effect == NONE
                || op.conditional[effect as usize]
                    .condition
                    .iter()
                    .all(|&f| fact_in(state, f)))
    }
}

impl Heuristic for LandmarkCount<'_> {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        let stride = 2 * self.words;
        match self.current {
            Some(id) if self.is_announced(id) => {
                let start = id as usize * stride;
                let (past, future) = self.status[start..start + stride].split_at(self.words);
                self.past.copy_from_slice(past);
                self.future.copy_from_slice(future);
            }
            _ => self.status_from_facts(state),
        }
        let mut total = 0u64;
        for w in 0..self.words {
            let mut bits = self.future[w];
            while bits != 0 {
                let i = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let reached = self.past[w] & (1 << (i % 64)) != 0;
                let cost = if reached {
                    self.again_cost[i]
                } else {
                    self.first_cost[i]
                };
                match cost {
                    Some(c) => total = total.saturating_add(c),
                    None => {
                        self.preferred.clear();
                        return Estimate::DeadEnd;
                    }
                }
            }
        }
        self.preferred.clear();
        if self.prefer {
            Self::holding(&self.graph, state, &mut self.holds_child);
            let graph = Arc::clone(&self.graph);
            for w in 0..self.words {
                let mut bits = self.future[w] & !self.holds_child[w];
                while bits != 0 {
                    let i = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    for &(op, effect) in &graph.achievers[i] {
                        if !self.marked[op as usize] && self.applies(op, effect, state) {
                            self.marked[op as usize] = true;
                            self.preferred.push(op);
                        }
                    }
                }
            }
            for &op in &self.preferred {
                self.marked[op as usize] = false;
            }
        }
        Estimate::Value(total)
    }

    fn preferred_operators(&self) -> &[OpId] {
        &self.preferred
    }

    fn notify_initial_state(&mut self, id: u32, state: &[u64]) {
        self.status_from_facts(state);
        self.store(id, false);
        self.current = Some(id);
    }

    fn notify_transition(
        &mut self,
        parent: u32,
        parent_state: &[u64],
        _op: OpId,
        child: u32,
        child_state: &[u64],
    ) {
        if !self.is_announced(parent) {
            self.status_from_facts(parent_state);
            self.store(parent, false);
        }
        let graph = &self.graph;
        Self::holding(graph, child_state, &mut self.holds_child);
        Self::holding(graph, parent_state, &mut self.holds_parent);
        let stride = 2 * self.words;
        let start = parent as usize * stride;
        let (parent_past, parent_future) = self.status[start..start + stride].split_at(self.words);
        for w in 0..self.words {
            let now = self.holds_child[w];
            self.past[w] = parent_past[w] | now;
            // A future landmark stays future unless this transition added it; goals
            // that do not hold are always future.
            self.future[w] =
                (parent_future[w] & (!now | self.holds_parent[w])) | (self.goal_mask[w] & !now);
        }
        for (a, children) in graph.gn_children.iter().enumerate() {
            if children.is_empty() || self.holds_child[a / 64] & (1 << (a % 64)) != 0 {
                continue;
            }
            let needed_again = children
                .iter()
                .any(|&b| self.past[b as usize / 64] & (1 << (b % 64)) == 0);
            if needed_again {
                self.future[a / 64] |= 1 << (a % 64);
            }
        }
        let merge = self.is_announced(child);
        self.store(child, merge);
        self.current = Some(child);
    }

    fn memory_bytes(&self) -> usize {
        self.status.capacity() * 8
    }
}

/// The bits of word `w` that stand for one of `n` landmarks.
fn valid_bits(n: usize, w: usize) -> u64 {
    let used = n.saturating_sub(w * 64).min(64);
    if used == 64 {
        u64::MAX
    } else {
        (1u64 << used) - 1
    }
}

fn fact_in(state: &[u64], fact: FactId) -> bool {
    let f = fact as usize;
    state.get(f / 64).is_some_and(|w| w & (1 << (f % 64)) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::task::{Axiom, Fact, FactKind, Operator, State};

    fn task(num_facts: usize, operators: Vec<Operator>, init: &[FactId], goal: &[FactId]) -> Task {
        Task {
            facts: (0..num_facts)
                .map(|i| Fact {
                    predicate: format!("f{i}"),
                    args: vec![],
                    kind: FactKind::Atom,
                })
                .collect(),
            operators,
            initial: State::from_facts(num_facts, init.iter().copied()),
            goal: goal.to_vec(),
            has_cost_metric: false,
        }
    }

    // A robot in room a must reach room c through b; the door from b to c opens only
    // with the key, which lies in a.
    const AT_A: FactId = 0;
    const AT_B: FactId = 1;
    const AT_C: FactId = 2;
    const HAS_KEY: FactId = 3;
    const OPEN: FactId = 4;

    fn key_and_door() -> Task {
        let ops = vec![
            Operator::unit("move-a-b", &[AT_A], &[AT_B], &[AT_A]),
            Operator::unit("move-b-a", &[AT_B], &[AT_A], &[AT_B]),
            Operator::unit("move-b-c", &[AT_B, OPEN], &[AT_C], &[AT_B]),
            Operator::unit("pick-key", &[AT_A], &[HAS_KEY], &[]),
            Operator::unit("open-door", &[AT_B, HAS_KEY], &[OPEN], &[]),
        ];
        task(5, ops, &[AT_A], &[AT_C])
    }

    fn value(h: &mut LandmarkCount, state: &[u64]) -> Option<u64> {
        match h.evaluate(state) {
            Estimate::Value(v) => Some(v),
            Estimate::DeadEnd => None,
        }
    }

    #[test]
    fn landmarks_include_the_goal_and_every_fact_a_plan_must_pass() {
        let t = key_and_door();
        let graph = LandmarkGraph::new(&t, &Axioms::default());
        let mut facts = graph.facts().to_vec();
        facts.sort_unstable();
        // AT_A holds initially and stays because the key needs it again.
        assert_eq!(facts, vec![AT_A, AT_B, AT_C, HAS_KEY, OPEN]);
        let orderings: Vec<(FactId, FactId)> = graph.greedy_necessary_orderings().collect();
        for expected in [
            (AT_A, HAS_KEY),
            (HAS_KEY, OPEN),
            (AT_B, OPEN),
            (OPEN, AT_C),
            (AT_B, AT_C),
        ] {
            assert!(
                orderings.contains(&expected),
                "{expected:?} in {orderings:?}"
            );
        }
        assert!(
            !orderings.contains(&(HAS_KEY, AT_B)),
            "the robot may reach b without the key"
        );
    }

    #[test]
    fn count_follows_the_path_and_counts_landmarks_needed_again() {
        let t = key_and_door();
        let graph = Arc::new(LandmarkGraph::new(&t, &Axioms::default()));
        let mut h = LandmarkCount::new(&t, graph, CostModel::Unit, true);
        let init = t.initial.words().to_vec();
        h.notify_initial_state(0, &init);
        assert_eq!(value(&mut h, &init), Some(4), "b, key, door, c");
        let mut names: Vec<&str> = h
            .preferred_operators()
            .iter()
            .map(|&o| t.operators[o as usize].name.as_str())
            .collect();
        names.sort_unstable();
        assert_eq!(names, ["move-a-b", "pick-key"]);
        // Picking the key first reaches one landmark.
        let keyed = t.operators[3].apply(&t.initial);
        h.notify_transition(0, &init, 3, 1, keyed.words());
        assert_eq!(value(&mut h, keyed.words()), Some(3));
        // Leaving a without the key reaches b, but a is needed again for the key.
        let moved = t.operators[0].apply(&t.initial);
        h.notify_transition(0, &init, 0, 2, moved.words());
        assert_eq!(
            value(&mut h, moved.words()),
            Some(4),
            "key, door, c, and a again"
        );
        // With the key, leaving a needs nothing again.
        let both = t.operators[0].apply(&keyed);
        h.notify_transition(1, keyed.words(), 0, 3, both.words());
        assert_eq!(value(&mut h, both.words()), Some(2));
    }

    #[test]
    fn a_landmark_needed_again_that_nothing_adds_is_a_dead_end() {
        // The goal g holds initially; `spoil` deletes it and nothing adds it back.
        let (g, other) = (0, 1);
        let ops = vec![Operator::unit("spoil", &[g], &[other], &[g])];
        let t = task(2, ops, &[g], &[g]);
        let graph = Arc::new(LandmarkGraph::new(&t, &Axioms::default()));
        let mut h = LandmarkCount::new(&t, graph, CostModel::Unit, false);
        let init = t.initial.words().to_vec();
        h.notify_initial_state(0, &init);
        assert_eq!(value(&mut h, &init), Some(0));
        let spoiled = t.operators[0].apply(&t.initial);
        h.notify_transition(0, &init, 0, 1, spoiled.words());
        assert_eq!(value(&mut h, spoiled.words()), None);
    }

    #[test]
    fn landmarks_reach_through_axioms() {
        // The goal is derived: `lit` holds while the lamp is on, and the lamp goes on
        // only once it is plugged in.
        let (plugged, on, lit) = (0, 1, 2);
        let ops = vec![
            Operator::unit("plug", &[], &[plugged], &[]),
            Operator::unit("switch-on", &[plugged], &[on], &[]),
        ];
        let t = task(3, ops, &[], &[lit]);
        let axioms = Axioms::new(
            3,
            &[(lit, 0, None)],
            vec![Axiom {
                body: vec![on],
                head: lit,
            }],
        );
        let graph = Arc::new(LandmarkGraph::new(&t, &axioms));
        let mut facts = graph.facts().to_vec();
        facts.sort_unstable();
        assert_eq!(facts, vec![plugged, on, lit]);
        let mut h = LandmarkCount::new(&t, graph, CostModel::Unit, true);
        let init = t.initial.words().to_vec();
        h.notify_initial_state(0, &init);
        assert_eq!(value(&mut h, &init), Some(3));
        assert_eq!(
            h.preferred_operators(),
            &[0],
            "plug adds the first landmark"
        );
    }

    #[test]
    fn an_unreachable_goal_leaves_the_goals_as_landmarks() {
        let t = task(2, vec![], &[0], &[1]);
        let graph = LandmarkGraph::new(&t, &Axioms::default());
        assert_eq!(graph.facts(), &[1]);
    }
}
