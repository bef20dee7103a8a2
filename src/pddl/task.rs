//! The grounded planning task that search and heuristics work on.
//!
//! A [`Task`] is STRIPS with conditional effects and action costs over a compact fact
//! index. Every condition in it is positive: the grounder compiles a negative condition
//! `(not p)` into a complement fact that every effect on `p` keeps in step, and a goal
//! that is not a conjunction of literals into an auxiliary operator. Heuristics thus see
//! only positive preconditions, which keeps them simple and well informed. Derived
//! predicates live beside the task as [`Axioms`], which compute a state's derived facts
//! (and their complements) from its other facts.

use std::fmt;

/// Index of a ground fact in [`Task::facts`].
pub(crate) type FactId = u32;
/// Index of a ground operator in [`Task::operators`].
pub type OpId = u32;

/// What a fact of the task stands for.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum FactKind {
    /// A ground atom of the problem, e.g. `(at ball1 rooma)`.
    Atom,
    /// The negation of the atom with the given id, kept in step by the grounder so that
    /// negative conditions become positive ones.
    Complement(FactId),
    /// A fact made up by the grounder (e.g. "the goal formula holds").
    Auxiliary,
}

/// A ground fact: its printable name and what it stands for.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Fact {
    /// Predicate name, lower case.
    pub predicate: String,
    /// Object names, lower case.
    pub args: Vec<String>,
    pub kind: FactKind,
}

impl fmt::Display for Fact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let negated = matches!(self.kind, FactKind::Complement(_));
        if negated {
            write!(f, "(not ")?;
        }
        write!(f, "({}", self.predicate)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        write!(f, ")")?;
        if negated {
            write!(f, ")")?;
        }
        Ok(())
    }
}

/// An effect that fires when all of its condition facts hold in the state the operator
/// is applied to.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ConditionalEffect {
    pub condition: Vec<FactId>,
    pub add: Vec<FactId>,
    pub delete: Vec<FactId>,
}

/// A ground operator. Applying it evaluates every effect condition against the state
/// before the operator, then removes the deleted facts and adds the added ones (adds
/// win, as PDDL prescribes).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Operator {
    /// Action name, lower case.
    pub name: String,
    /// Object names bound to the action's parameters, lower case.
    pub args: Vec<String>,
    /// Facts that must hold; sorted, without duplicates.
    pub precondition: Vec<FactId>,
    /// Unconditional effects.
    pub add: Vec<FactId>,
    pub delete: Vec<FactId>,
    pub conditional: Vec<ConditionalEffect>,
    /// Non-negative cost; 1 for every operator when the problem has no cost metric.
    pub cost: u32,
    /// True for operators the grounder made up (e.g. to reach a complex goal); they are
    /// left out of printed plans.
    pub auxiliary: bool,
}

#[cfg(test)]
impl Operator {
    /// A unit-cost operator without arguments or conditional effects, for tests.
    pub(crate) fn unit(name: &str, pre: &[FactId], add: &[FactId], del: &[FactId]) -> Operator {
        Operator {
            name: name.to_string(),
            args: vec![],
            precondition: pre.to_vec(),
            add: add.to_vec(),
            delete: del.to_vec(),
            conditional: vec![],
            cost: 1,
            auxiliary: false,
        }
    }
}

impl Operator {
    /// The plan line in IPC format: `(name arg ...)`.
    pub fn ipc_line(&self) -> String {
        let mut line = format!("({}", self.name);
        for arg in &self.args {
            line.push(' ');
            line.push_str(arg);
        }
        line.push(')');
        line
    }

    /// True when every precondition fact holds in `state`.
    pub fn is_applicable(&self, state: &State) -> bool {
        self.precondition.iter().all(|&f| state.contains(f))
    }

    /// The state that applying this operator to `state` leads to.
    pub fn apply(&self, state: &State) -> State {
        let mut next = state.clone();
        for &f in &self.delete {
            next.remove(f);
        }
        let fired: Vec<&ConditionalEffect> = self
            .conditional
            .iter()
            .filter(|e| e.condition.iter().all(|&f| state.contains(f)))
            .collect();
        for effect in &fired {
            for &f in &effect.delete {
                next.remove(f);
            }
        }
        for &f in &self.add {
            next.insert(f);
        }
        for effect in &fired {
            for &f in &effect.add {
                next.insert(f);
            }
        }
        next
    }
}

/// A grounded task ready for search.
#[derive(Debug, Clone)]
pub struct Task {
    pub facts: Vec<Fact>,
    pub operators: Vec<Operator>,
    pub initial: State,
    /// Facts that must all hold at the end; sorted, without duplicates.
    pub goal: Vec<FactId>,
    /// True when the problem minimises `(total-cost)`; plan costs are then "general".
    pub has_cost_metric: bool,
}

impl Task {
    pub fn num_facts(&self) -> usize {
        self.facts.len()
    }

    pub fn is_goal(&self, state: &State) -> bool {
        self.goal.iter().all(|&f| state.contains(f))
    }

    /// Sum of the costs of the given operators.
    pub fn plan_cost(&self, plan: &[OpId]) -> u64 {
        plan.iter()
            .map(|&op| u64::from(self.operators[op as usize].cost))
            .sum()
    }

    /// The task from `initial` to `goal` with only the operators that can matter: those
    /// reachable in the delete relaxation from `initial` that add a fact the goal or
    /// another kept operator needs. No plan is lost (an unreachable operator never
    /// applies, and one adding nothing needed can be dropped from any plan), and only the
    /// kept operators are copied. Returns the task and the original id of each operator.
    pub fn narrowed(&self, initial: &State, goal: &[FactId]) -> (Task, Vec<OpId>) {
        let reachable = self.reachable_operators(initial);
        let kept = self.relevant_operators(goal, &reachable);
        let original: Vec<OpId> = (0..self.operators.len() as OpId)
            .filter(|&o| kept[o as usize])
            .collect();
        let task = Task {
            facts: self.facts.clone(),
            operators: original
                .iter()
                .map(|&o| self.operators[o as usize].clone())
                .collect(),
            initial: initial.clone(),
            goal: goal.to_vec(),
            has_cost_metric: self.has_cost_metric,
        };
        (task, original)
    }

    /// Which operators become applicable in the delete relaxation from `initial`.
    pub fn reachable_operators(&self, initial: &State) -> Vec<bool> {
        let n = self.num_facts();
        let mut reached: Vec<bool> = (0..n as FactId).map(|f| initial.contains(f)).collect();
        let mut reachable = vec![false; self.operators.len()];
        let mut changed = true;
        while changed {
            changed = false;
            for (i, o) in self.operators.iter().enumerate() {
                if !reachable[i] && o.precondition.iter().all(|&f| reached[f as usize]) {
                    reachable[i] = true;
                    changed = true;
                }
                if !reachable[i] {
                    continue;
                }
                let mut reach = |adds: &[FactId], reached: &mut [bool]| {
                    for &f in adds {
                        if !reached[f as usize] {
                            reached[f as usize] = true;
                            changed = true;
                        }
                    }
                };
                reach(&o.add, &mut reached);
                for c in &o.conditional {
                    if c.condition.iter().all(|&f| reached[f as usize]) {
                        reach(&c.add, &mut reached);
                    }
                }
            }
        }
        reachable
    }

    /// Which of the operators marked in `among` are relevant to `goal`: they add a goal
    /// fact or a precondition (or effect condition) of another relevant one.
    pub fn relevant_operators(&self, goal: &[FactId], among: &[bool]) -> Vec<bool> {
        let mut relevant = vec![false; self.num_facts()];
        for &g in goal {
            relevant[g as usize] = true;
        }
        let mut kept = vec![false; self.operators.len()];
        let mut changed = true;
        while changed {
            changed = false;
            for (i, o) in self.operators.iter().enumerate() {
                if kept[i] || !among[i] {
                    continue;
                }
                let adds = o.add.iter().any(|&f| relevant[f as usize])
                    || o.conditional
                        .iter()
                        .any(|c| c.add.iter().any(|&f| relevant[f as usize]));
                if adds {
                    kept[i] = true;
                    changed = true;
                    for &f in o
                        .precondition
                        .iter()
                        .chain(o.conditional.iter().flat_map(|c| c.condition.iter()))
                    {
                        relevant[f as usize] = true;
                    }
                }
            }
        }
        kept
    }

    /// The true atoms of a state, as printable facts (complements and auxiliary facts
    /// left out), in fact order.
    pub fn atoms_of<'a>(&'a self, state: &'a State) -> impl Iterator<Item = &'a Fact> + 'a {
        state
            .iter()
            .map(|f| &self.facts[f as usize])
            .filter(|fact| fact.kind == FactKind::Atom)
    }
}

/// A rule of [`Axioms`]: `head` holds whenever every fact of `body` does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Axiom {
    /// Sorted, without duplicates; may be empty.
    pub body: Vec<FactId>,
    pub head: FactId,
}

/// The ground `:derived` rules of a task. A state's derived facts are not set by
/// operators but computed from its other facts: stratum by stratum, each to a
/// fixpoint, the complement of a derived fact being set once its stratum is final
/// (closed world: a derived fact no rule derives is false). Search stores states with
/// their derived facts computed, so every test of a condition on a state sees them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Axioms {
    /// Rules ordered by stratum; those of stratum `s` are `stratum_start[s]..[s + 1]`.
    rules: Vec<Axiom>,
    stratum_start: Vec<u32>,
    /// Derived facts of each stratum with their complement fact, if the task has one.
    derived: Vec<Vec<(FactId, Option<FactId>)>>,
    /// Bits of every derived fact and complement of one, cleared before evaluation.
    derived_mask: Vec<u64>,
    /// For each fact, the rules of its own stratum whose body contains it.
    watch_start: Vec<u32>,
    watch: Vec<u32>,
}

/// Reusable buffers of [`Axioms::evaluate_words`].
#[derive(Debug, Clone, Default)]
pub struct AxiomBuffers {
    unsatisfied: Vec<u32>,
    queue: Vec<FactId>,
}

impl Axioms {
    /// The rules of a task over `num_facts` facts. `derived` lists every derived fact
    /// with its stratum and complement fact; a rule belongs to its head's stratum.
    /// Facts of a body must be derived in a lower or the same stratum, complements of
    /// derived facts in a lower one (the grounder stratifies before it builds this).
    pub fn new(
        num_facts: usize,
        derived: &[(FactId, u32, Option<FactId>)],
        rules: Vec<Axiom>,
    ) -> Axioms {
        let num_strata = derived.iter().map(|d| d.1 as usize + 1).max().unwrap_or(0);
        let mut stratum_of = vec![u32::MAX; num_facts];
        let mut by_stratum = vec![Vec::new(); num_strata];
        let mut derived_mask = vec![0u64; num_facts.div_ceil(64)];
        for &(fact, stratum, complement) in derived {
            stratum_of[fact as usize] = stratum;
            by_stratum[stratum as usize].push((fact, complement));
            for f in std::iter::once(fact).chain(complement) {
                derived_mask[f as usize / 64] |= 1 << (f % 64);
            }
        }
        let mut rules: Vec<Axiom> = rules
            .into_iter()
            .filter(|r| stratum_of[r.head as usize] != u32::MAX)
            .collect();
        rules.sort_by_key(|r| (stratum_of[r.head as usize], r.head));
        let mut stratum_start = vec![0u32; num_strata + 1];
        for r in &rules {
            stratum_start[stratum_of[r.head as usize] as usize + 1] += 1;
        }
        for s in 1..stratum_start.len() {
            stratum_start[s] += stratum_start[s - 1];
        }
        let mut watch_start = vec![0u32; num_facts + 1];
        let same_stratum =
            |r: &Axiom, f: FactId| stratum_of[f as usize] == stratum_of[r.head as usize];
        for r in &rules {
            for &f in r.body.iter().filter(|&&f| same_stratum(r, f)) {
                watch_start[f as usize + 1] += 1;
            }
        }
        for f in 1..watch_start.len() {
            watch_start[f] += watch_start[f - 1];
        }
        let mut fill = watch_start.clone();
        let mut watch = vec![0u32; watch_start[num_facts] as usize];
        for (i, r) in rules.iter().enumerate() {
            for &f in r.body.iter().filter(|&&f| same_stratum(r, f)) {
                watch[fill[f as usize] as usize] = i as u32;
                fill[f as usize] += 1;
            }
        }
        Axioms {
            rules,
            stratum_start,
            derived: by_stratum,
            derived_mask,
            watch_start,
            watch,
        }
    }

    /// True when the task has no derived facts.
    pub fn is_empty(&self) -> bool {
        self.derived.is_empty()
    }

    /// The rules, lowest stratum first.
    pub fn rules(&self) -> &[Axiom] {
        &self.rules
    }

    /// Number of strata.
    pub fn num_strata(&self) -> usize {
        self.derived.len()
    }

    /// Number of derived facts.
    pub fn num_derived(&self) -> usize {
        self.derived.iter().map(Vec::len).sum()
    }

    /// True for a derived fact or the complement of one.
    pub fn is_derived(&self, fact: FactId) -> bool {
        let f = fact as usize;
        self.derived_mask
            .get(f / 64)
            .is_some_and(|w| w & (1 << (f % 64)) != 0)
    }

    /// The complements of derived facts that the task has.
    pub fn derived_complements(&self) -> impl Iterator<Item = FactId> + '_ {
        self.derived.iter().flatten().filter_map(|&(_, c)| c)
    }

    /// Recomputes the derived facts (and their complements) of `state` from its other
    /// facts.
    pub fn evaluate(&self, state: &mut State) {
        self.evaluate_words(&mut state.words, &mut AxiomBuffers::default());
    }

    /// [`Axioms::evaluate`] on packed words, with buffers kept between calls. Each
    /// stratum counts, per rule, the body facts that do not hold, and then propagates
    /// every newly derived fact to the rules of the stratum that wait for it.
    pub fn evaluate_words(&self, words: &mut [u64], buffers: &mut AxiomBuffers) {
        if self.is_empty() {
            return;
        }
        for (w, m) in words.iter_mut().zip(&self.derived_mask) {
            *w &= !m;
        }
        let holds = |words: &[u64], f: FactId| words[f as usize / 64] & (1 << (f % 64)) != 0;
        buffers.unsatisfied.resize(self.rules.len(), 0);
        for (s, derived) in self.derived.iter().enumerate() {
            let queue = &mut buffers.queue;
            queue.clear();
            let range = self.stratum_start[s] as usize..self.stratum_start[s + 1] as usize;
            // Counted before anything of the stratum is derived, so that each watched
            // fact is taken off a counter exactly once, when it is derived.
            for r in range.clone() {
                let missing = self.rules[r].body.iter().filter(|&&f| !holds(words, f));
                buffers.unsatisfied[r] = missing.count() as u32;
            }
            for r in range {
                let head = self.rules[r].head;
                if buffers.unsatisfied[r] == 0 && !holds(words, head) {
                    words[head as usize / 64] |= 1 << (head % 64);
                    queue.push(head);
                }
            }
            while let Some(f) = queue.pop() {
                let watchers = self.watch_start[f as usize] as usize
                    ..self.watch_start[f as usize + 1] as usize;
                for &r in &self.watch[watchers] {
                    let left = &mut buffers.unsatisfied[r as usize];
                    *left -= 1;
                    let head = self.rules[r as usize].head;
                    if *left == 0 && !holds(words, head) {
                        words[head as usize / 64] |= 1 << (head % 64);
                        queue.push(head);
                    }
                }
            }
            for &(fact, complement) in derived {
                if let Some(c) = complement
                    && !holds(words, fact)
                {
                    words[c as usize / 64] |= 1 << (c % 64);
                }
            }
        }
    }
}

/// A set of facts as a fixed-size bitset.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct State {
    words: Box<[u64]>,
}

impl State {
    /// The empty state over `num_facts` facts.
    pub fn empty(num_facts: usize) -> Self {
        State {
            words: vec![0; num_facts.div_ceil(64)].into_boxed_slice(),
        }
    }

    /// The state in which exactly the given facts hold.
    pub fn from_facts(num_facts: usize, facts: impl IntoIterator<Item = FactId>) -> Self {
        let mut state = State::empty(num_facts);
        for f in facts {
            state.insert(f);
        }
        state
    }

    pub fn contains(&self, fact: FactId) -> bool {
        let f = fact as usize;
        self.words
            .get(f / 64)
            .is_some_and(|word| word & (1 << (f % 64)) != 0)
    }

    /// Sets the fact; ids beyond the state's size are a caller bug and panic.
    pub fn insert(&mut self, fact: FactId) {
        let f = fact as usize;
        self.words[f / 64] |= 1 << (f % 64);
    }

    pub fn remove(&mut self, fact: FactId) {
        let f = fact as usize;
        if let Some(word) = self.words.get_mut(f / 64) {
            *word &= !(1 << (f % 64));
        }
    }

    /// The packed words, for compact storage in search.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    /// Rebuilds a state from words produced by [`State::words`].
    pub fn from_words(words: &[u64]) -> Self {
        State {
            words: words.into(),
        }
    }

    /// The facts that hold, in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = FactId> + '_ {
        self.words.iter().enumerate().flat_map(|(i, &word)| {
            let mut rest = word;
            std::iter::from_fn(move || {
                if rest == 0 {
                    return None;
                }
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                Some((i * 64) as FactId + bit)
            })
        })
    }

    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn op(pre: &[FactId], add: &[FactId], del: &[FactId]) -> Operator {
        Operator {
            args: vec!["x".into()],
            ..Operator::unit("a", pre, add, del)
        }
    }

    #[test]
    fn state_bitset_round_trips_facts_across_words() {
        let state = State::from_facts(130, [0, 63, 64, 129]);
        assert_eq!(state.iter().collect::<Vec<_>>(), vec![0, 63, 64, 129]);
        assert_eq!(state.len(), 4);
        assert!(state.contains(64) && !state.contains(65));
        assert!(!state.contains(1000), "out of range facts are simply false");
        assert_eq!(State::from_words(state.words()), state);
    }

    #[test]
    fn narrowing_keeps_the_reachable_operators_that_lead_to_the_goal() {
        // 0 -> 1 -> 2 is the way to the goal 2; op 2 needs the unreachable fact 4; op 3
        // adds only fact 3, which nothing needs; op 4 adds 2 under a condition on fact 1.
        let mut conditional = op(&[0], &[], &[]);
        conditional.conditional.push(ConditionalEffect {
            condition: vec![1],
            add: vec![2],
            delete: vec![],
        });
        let task = Task {
            facts: (0..5)
                .map(|i| Fact {
                    predicate: format!("f{i}"),
                    args: vec![],
                    kind: FactKind::Atom,
                })
                .collect(),
            operators: vec![
                op(&[0], &[1], &[]),
                op(&[1], &[2], &[]),
                op(&[4], &[2], &[]),
                op(&[0], &[3], &[]),
                conditional,
            ],
            initial: State::from_facts(5, [0]),
            goal: vec![3],
            has_cost_metric: false,
        };
        let start = State::from_facts(5, [0]);
        let (narrow, original) = task.narrowed(&start, &[2]);
        assert_eq!(original, vec![0, 1, 4]);
        assert_eq!(narrow.operators.len(), 3);
        assert_eq!(narrow.goal, vec![2]);
        assert_eq!(narrow.initial, start);
        assert_eq!(narrow.facts, task.facts);
        // From a state where fact 4 holds, the operator needing it comes back.
        let (_, original) = task.narrowed(&State::from_facts(5, [0, 4]), &[2]);
        assert_eq!(original, vec![0, 1, 2, 4]);
    }

    #[test]
    fn add_wins_over_delete_and_conditions_read_the_old_state() {
        let mut o = op(&[0], &[1], &[1, 0]);
        o.conditional.push(ConditionalEffect {
            condition: vec![0],
            add: vec![2],
            delete: vec![],
        });
        o.conditional.push(ConditionalEffect {
            condition: vec![1],
            add: vec![3],
            delete: vec![],
        });
        let s = State::from_facts(4, [0]);
        assert!(o.is_applicable(&s));
        let next = o.apply(&s);
        // fact 1 is both deleted and added: added; fact 0 deleted; the effect
        // conditioned on 0 fires (old state), the one on 1 does not.
        assert_eq!(next.iter().collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(o.ipc_line(), "(a x)");
    }
}

#[cfg(test)]
mod axiom_tests {
    use super::*;

    #[test]
    fn strata_are_evaluated_in_order_and_complements_set_once_final() {
        // Facts: 0 basic a, 1 basic b, 2 derived p (stratum 0) with complement 3,
        // 4 derived q (stratum 1). Rules: p <- a; p <- p... (harmless cycle); q <- not p, b.
        let axioms = Axioms::new(
            5,
            &[(2, 0, Some(3)), (4, 1, None)],
            vec![
                Axiom {
                    body: vec![0],
                    head: 2,
                },
                Axiom {
                    body: vec![2],
                    head: 2,
                },
                Axiom {
                    body: vec![1, 3],
                    head: 4,
                },
            ],
        );
        assert_eq!((axioms.num_strata(), axioms.num_derived()), (2, 2));
        let mut with_a = State::from_facts(5, [0, 1, 3, 4]);
        axioms.evaluate(&mut with_a);
        assert_eq!(with_a.iter().collect::<Vec<_>>(), vec![0, 1, 2]);
        let mut without_a = State::from_facts(5, [1, 2]);
        axioms.evaluate(&mut without_a);
        assert_eq!(without_a.iter().collect::<Vec<_>>(), vec![1, 3, 4]);
    }

    #[test]
    fn a_chain_of_rules_in_one_stratum_reaches_its_fixpoint() {
        // reach(i) <- reach(i - 1) for i = 1..=70 over facts 1..=70, reach(0) <- fact 0;
        // rules are given backwards so a single pass in order would stop early.
        let derived: Vec<(FactId, u32, Option<FactId>)> = (1..=71).map(|f| (f, 0, None)).collect();
        let mut rules: Vec<Axiom> = (2..=71)
            .rev()
            .map(|f| Axiom {
                body: vec![f - 1],
                head: f,
            })
            .collect();
        rules.push(Axiom {
            body: vec![0],
            head: 1,
        });
        let axioms = Axioms::new(72, &derived, rules);
        let mut state = State::from_facts(72, [0]);
        axioms.evaluate(&mut state);
        assert_eq!(state.len(), 72);
        let mut state = State::from_facts(72, [5, 71]);
        axioms.evaluate(&mut state);
        assert!(state.is_empty(), "derived facts without support are false");
    }
}
