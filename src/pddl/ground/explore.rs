//! Relaxed reachability: a fixpoint that instantiates action schemas by joining their
//! positive preconditions against the atoms reached so far.
//!
//! Atoms are processed one at a time from a queue. When an atom is processed, every
//! schema precondition atom it matches triggers a join of the schema's other positive
//! atoms against the processed atoms, so each binding is found when the last of its
//! atoms arrives and no cartesian product over constrained parameters is formed. The
//! rest of a precondition (disjunctions, quantifiers) is grounded per binding into a
//! disjunctive normal form whose terms wait, with a counter, for their atoms.

use std::collections::{HashMap, HashSet, VecDeque};

use super::GroundError;
use super::normal::{
    Arg, CostTerm, Form, Key, LAtom, ObjId, PredId, Schema, UNBOUND, Universe, literal_vars,
};
use crate::pddl::limits::Budget;

pub(crate) type AtomId = u32;

/// A ground literal over an interned atom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct Lit {
    pub atom: AtomId,
    pub positive: bool,
}

/// A conjunction of literals, sorted and without duplicates.
pub(crate) type Conj = Vec<Lit>;

/// Most terms a grounded disjunctive normal form may have before grounding gives up.
const MAX_TERMS: usize = 20_000;

/// Most action instances grounding builds before it gives up.
pub const MAX_INSTANCES: usize = 2_000_000;

/// A ground effect: add or delete `atom` when `condition` holds.
#[derive(Debug, Clone)]
pub(crate) struct GroundEffect {
    pub condition: Conj,
    pub add: bool,
    pub atom: AtomId,
}

/// A schema with all its join variables bound.
#[derive(Debug)]
pub(crate) struct Instance {
    pub schema: u32,
    pub binding: Box<[ObjId]>,
    pub effects: Vec<GroundEffect>,
    pub cost: u32,
    pub fired: bool,
}

/// One disjunct of an instance's precondition.
#[derive(Debug)]
pub(crate) struct OpTerm {
    pub instance: u32,
    pub precondition: Conj,
    pub missing: u32,
}

#[derive(Debug, Clone, Copy)]
enum Waiter {
    Term(u32),
    Add(AtomId),
}

/// One way to find bindings of a schema: which atom is matched to the trigger and in
/// which order the others are joined.
#[derive(Debug)]
struct Plan {
    schema: usize,
    /// Join atom indices: the trigger first (unless the schema has none), then the rest.
    order: Vec<usize>,
    /// Variables not bound by any join atom, enumerated over their types.
    free: Vec<u32>,
    /// `checks[k]`: schema check indices whose variables are all bound after step `k`
    /// (steps are the join atoms, then the free variables).
    checks: Vec<Vec<usize>>,
}

/// The state of the fixpoint and, once it is reached, its result.
pub(crate) struct Explorer<'a> {
    pub uni: &'a Universe,
    budget: &'a Budget,
    pub schemas: &'a [Schema],
    pub atoms: Vec<Key>,
    atom_index: HashMap<Key, AtomId>,
    pub reached: Vec<bool>,
    queued: Vec<bool>,
    queue: VecDeque<AtomId>,
    by_pred: Vec<Vec<AtomId>>,
    by_arg: HashMap<u64, Vec<AtomId>>,
    triggers: Vec<Vec<Plan>>,
    seen: HashSet<(u32, Box<[ObjId]>)>,
    pub instances: Vec<Instance>,
    pub terms: Vec<OpTerm>,
    waiter_missing: Vec<u32>,
    waiters: Vec<Waiter>,
    waiting: Vec<Vec<u32>>,
}

fn arg_key(pred: PredId, pos: usize, obj: ObjId) -> u64 {
    (u64::from(pred) << 40) | ((pos as u64) << 32) | u64::from(obj)
}

fn lit_vars_of(atom: &LAtom) -> impl Iterator<Item = u32> + '_ {
    atom.args.iter().filter_map(|a| match a {
        Arg::Var(v) => Some(*v),
        Arg::Obj(_) => None,
    })
}

fn make_plan(schema_index: usize, schema: &Schema, trigger: Option<usize>) -> Plan {
    let mut bound: HashSet<u32> = HashSet::new();
    let mut order = Vec::new();
    let mut remaining: Vec<usize> = (0..schema.join.len()).collect();
    if let Some(t) = trigger {
        remaining.retain(|&i| i != t);
        order.push(t);
        bound.extend(lit_vars_of(&schema.join[t]));
    }
    while !remaining.is_empty() {
        // Most bound arguments first; among equals, fewer unbound ones.
        let best = remaining
            .iter()
            .copied()
            .max_by_key(|&i| {
                let atom = &schema.join[i];
                let bound_args = atom
                    .args
                    .iter()
                    .filter(|a| match a {
                        Arg::Obj(_) => true,
                        Arg::Var(v) => bound.contains(v),
                    })
                    .count();
                (bound_args, usize::MAX - (atom.args.len() - bound_args))
            })
            .unwrap_or(remaining[0]);
        remaining.retain(|&i| i != best);
        order.push(best);
        bound.extend(lit_vars_of(&schema.join[best]));
    }
    let free: Vec<u32> = schema
        .num_bound
        .iter()
        .copied()
        .filter(|v| !bound.contains(v))
        .collect();
    let steps = order.len() + free.len();
    let mut checks = vec![Vec::new(); steps.max(1)];
    let mut bound_after: Vec<HashSet<u32>> = Vec::new();
    let mut acc = HashSet::new();
    for &i in &order {
        acc.extend(lit_vars_of(&schema.join[i]));
        bound_after.push(acc.clone());
    }
    for &v in &free {
        acc.insert(v);
        bound_after.push(acc.clone());
    }
    for (c, check) in schema.checks.iter().enumerate() {
        let vars = literal_vars(check);
        let step = bound_after
            .iter()
            .position(|b| vars.iter().all(|v| b.contains(v)))
            .unwrap_or(0);
        checks[step].push(c);
    }
    Plan {
        schema: schema_index,
        order,
        free,
        checks,
    }
}

/// Read-only view used by the join.
struct JoinCtx<'e> {
    uni: &'e Universe,
    schema: &'e Schema,
    plan: &'e Plan,
    atoms: &'e [Key],
    atom_index: &'e HashMap<Key, AtomId>,
    reached: &'e [bool],
    by_pred: &'e [Vec<AtomId>],
    by_arg: &'e HashMap<u64, Vec<AtomId>>,
    budget: &'e Budget,
    /// Most bindings one join may return.
    cap: usize,
}

impl JoinCtx<'_> {
    fn check(&self, f: &Form, binding: &[ObjId]) -> bool {
        let value = |a: &Arg| match a {
            Arg::Obj(o) => *o,
            Arg::Var(v) => binding[*v as usize],
        };
        match f {
            Form::Eq(positive, a, b) => (value(a) == value(b)) == *positive,
            Form::Lit(positive, atom) => {
                let mut key = Vec::with_capacity(atom.args.len() + 1);
                key.push(atom.pred);
                key.extend(atom.args.iter().map(value));
                self.uni.static_init.contains(key.as_slice()) == *positive
            }
            _ => true,
        }
    }

    fn checks_pass(&self, step: usize, binding: &[ObjId]) -> bool {
        self.plan.checks[step]
            .iter()
            .all(|&c| self.check(&self.schema.checks[c], binding))
    }

    /// Binds the variables of `atom` to the arguments of `key`; returns the newly bound
    /// variables, or `None` when they do not match.
    fn unify(
        &self,
        atom: &LAtom,
        key: &[u32],
        binding: &mut [ObjId],
        newly: &mut Vec<u32>,
    ) -> bool {
        for (arg, &obj) in atom.args.iter().zip(&key[1..]) {
            match *arg {
                Arg::Obj(o) if o != obj => return false,
                Arg::Obj(_) => {}
                Arg::Var(v) => {
                    let slot = &mut binding[v as usize];
                    if *slot == UNBOUND {
                        let ts = &self.uni.type_sets[self.schema.var_types[v as usize]];
                        if !ts.contains.get(obj as usize).copied().unwrap_or(false) {
                            return false;
                        }
                        *slot = obj;
                        newly.push(v);
                    } else if *slot != obj {
                        return false;
                    }
                }
            }
        }
        true
    }

    fn join(&self, step: usize, binding: &mut Vec<ObjId>, out: &mut Vec<Box<[ObjId]>>) {
        if out.len() >= self.cap || self.budget.tick().is_some() {
            return;
        }
        if step >= self.plan.order.len() {
            self.enumerate_free(step, 0, binding, out);
            return;
        }
        let atom = &self.schema.join[self.plan.order[step]];
        let mut candidates: &[AtomId] = &[];
        let mut single = [0];
        let mut full = Vec::with_capacity(atom.args.len() + 1);
        full.push(atom.pred);
        let mut best: Option<&[AtomId]> = None;
        for (pos, arg) in atom.args.iter().enumerate() {
            let obj = match *arg {
                Arg::Obj(o) => o,
                Arg::Var(v) => binding[v as usize],
            };
            if obj == UNBOUND {
                full.clear();
                continue;
            }
            if !full.is_empty() {
                full.push(obj);
            }
            let list = self
                .by_arg
                .get(&arg_key(atom.pred, pos, obj))
                .map_or(&[][..], Vec::as_slice);
            if best.is_none_or(|b| list.len() < b.len()) {
                best = Some(list);
            }
        }
        if !full.is_empty() {
            if let Some(&id) = self.atom_index.get(full.as_slice())
                && self.reached[id as usize]
            {
                single[0] = id;
                candidates = &single;
            }
        } else if let Some(list) = best {
            candidates = list;
        } else {
            candidates = &self.by_pred[atom.pred as usize];
        }
        let mut newly = Vec::new();
        for &cand in candidates {
            newly.clear();
            let key = &self.atoms[cand as usize];
            if self.unify(atom, key, binding, &mut newly) && self.checks_pass(step, binding) {
                self.join(step + 1, binding, out);
            }
            for &v in &newly {
                binding[v as usize] = UNBOUND;
            }
        }
    }

    fn enumerate_free(
        &self,
        step: usize,
        k: usize,
        binding: &mut Vec<ObjId>,
        out: &mut Vec<Box<[ObjId]>>,
    ) {
        if out.len() >= self.cap || self.budget.tick().is_some() {
            return;
        }
        if k == self.plan.free.len() {
            out.push(binding.clone().into_boxed_slice());
            return;
        }
        let v = self.plan.free[k] as usize;
        let ts = &self.uni.type_sets[self.schema.var_types[v]];
        for &o in &ts.members {
            binding[v] = o;
            if self.checks_pass(step + k, binding) {
                self.enumerate_free(step, k + 1, binding, out);
            }
        }
        binding[v] = UNBOUND;
    }
}

fn too_complex(schema: &str) -> GroundError {
    GroundError::TooComplex {
        what: format!("the precondition or an effect condition of `{schema}`"),
    }
}

/// Conjoins two sorted conjunctions; `None` when they contradict each other.
fn conjoin(a: &[Lit], b: &[Lit]) -> Option<Conj> {
    let mut out: Conj = a.iter().chain(b).copied().collect();
    out.sort_unstable();
    out.dedup();
    let contradictory = out
        .windows(2)
        .any(|w| w[0].atom == w[1].atom && w[0].positive != w[1].positive);
    (!contradictory).then_some(out)
}

/// Removes duplicate terms and, for small forms, terms implied by smaller ones.
fn tidy(mut terms: Vec<Conj>) -> Vec<Conj> {
    terms.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    terms.dedup();
    if terms.len() <= 64 {
        let mut kept: Vec<Conj> = Vec::new();
        for t in terms {
            let subsumed = kept
                .iter()
                .any(|k| k.iter().all(|l| t.binary_search(l).is_ok()));
            if !subsumed {
                kept.push(t);
            }
        }
        return kept;
    }
    terms
}

impl<'a> Explorer<'a> {
    /// Sets up the exploration from the problem's initial atoms.
    pub fn new(uni: &'a Universe, schemas: &'a [Schema], init: &[Key], budget: &'a Budget) -> Self {
        let mut triggers: Vec<Vec<Plan>> = (0..uni.predicates.len()).map(|_| Vec::new()).collect();
        for (s, schema) in schemas.iter().enumerate() {
            if schema.impossible {
                continue;
            }
            for (i, atom) in schema.join.iter().enumerate() {
                triggers[atom.pred as usize].push(make_plan(s, schema, Some(i)));
            }
        }
        let mut ex = Explorer {
            uni,
            budget,
            schemas,
            atoms: Vec::new(),
            atom_index: HashMap::new(),
            reached: Vec::new(),
            queued: Vec::new(),
            queue: VecDeque::new(),
            by_pred: (0..uni.predicates.len()).map(|_| Vec::new()).collect(),
            by_arg: HashMap::new(),
            triggers,
            seen: HashSet::new(),
            instances: Vec::new(),
            terms: Vec::new(),
            waiter_missing: Vec::new(),
            waiters: Vec::new(),
            waiting: Vec::new(),
        };
        for key in init {
            let id = ex.intern(key);
            ex.enqueue(id);
        }
        ex
    }

    /// The id of an atom, interning it on first use.
    pub(crate) fn intern(&mut self, key: &[u32]) -> AtomId {
        if let Some(&id) = self.atom_index.get(key) {
            return id;
        }
        let id = self.atoms.len() as AtomId;
        let key: Key = key.into();
        self.atoms.push(key.clone());
        self.atom_index.insert(key, id);
        self.reached.push(false);
        self.queued.push(false);
        self.waiting.push(Vec::new());
        id
    }

    /// The id of an atom if it was ever interned.
    pub(crate) fn lookup(&self, key: &[u32]) -> Option<AtomId> {
        self.atom_index.get(key).copied()
    }

    /// True when some reached atom matches `atom` under `binding` (unbound variables
    /// match anything of their type, repeated ones consistently).
    pub(crate) fn has_match(&self, atom: &LAtom, binding: &[ObjId], schema: &Schema) -> bool {
        self.by_pred[atom.pred as usize].iter().any(|&id| {
            let mut local = binding.to_vec();
            let key = &self.atoms[id as usize];
            atom.args
                .iter()
                .zip(&key[1..])
                .all(|(arg, &obj)| match *arg {
                    Arg::Obj(o) => o == obj,
                    Arg::Var(v) => {
                        let slot = &mut local[v as usize];
                        let fits = self.uni.type_sets[schema.var_types[v as usize]]
                            .contains
                            .get(obj as usize)
                            .copied()
                            .unwrap_or(false);
                        if *slot == UNBOUND && fits {
                            *slot = obj;
                            true
                        } else {
                            *slot == obj
                        }
                    }
                })
        })
    }

    /// Binds `atom`'s variables so that it equals the ground `key`; false when it cannot.
    pub(crate) fn has_match_key(
        &self,
        atom: &LAtom,
        key: &[u32],
        binding: &mut [ObjId],
        schema: &Schema,
    ) -> bool {
        atom.args
            .iter()
            .zip(&key[1..])
            .all(|(arg, &obj)| match *arg {
                Arg::Obj(o) => o == obj,
                Arg::Var(v) => {
                    let fits = self.uni.type_sets[schema.var_types[v as usize]]
                        .contains
                        .get(obj as usize)
                        .copied()
                        .unwrap_or(false);
                    let slot = &mut binding[v as usize];
                    if *slot == UNBOUND && fits {
                        *slot = obj;
                        true
                    } else {
                        *slot == obj
                    }
                }
            })
    }

    fn enqueue(&mut self, id: AtomId) {
        if !self.queued[id as usize] {
            self.queued[id as usize] = true;
            self.queue.push_back(id);
        }
    }

    /// Runs the fixpoint to the end.
    pub fn run(&mut self) -> Result<(), GroundError> {
        for s in 0..self.schemas.len() {
            let schema = &self.schemas[s];
            if schema.join.is_empty() && !schema.impossible {
                let plan = make_plan(s, schema, None);
                let bindings = self.bindings(&plan, None);
                for b in bindings {
                    self.instantiate(s, b)?;
                }
            }
        }
        while let Some(id) = self.queue.pop_front() {
            self.process(id)?;
            self.within_budget()?;
        }
        self.within_budget_now()
    }

    /// Like [`Explorer::within_budget`], but reads the clock and memory now.
    pub(crate) fn within_budget_now(&self) -> Result<(), GroundError> {
        match self.budget.check() {
            None => Ok(()),
            Some(_) => self.within_budget(),
        }
    }

    /// Most action instances this grounding may build.
    fn instance_cap(&self) -> usize {
        self.budget
            .max_instances()
            .map_or(MAX_INSTANCES, |n| n.min(MAX_INSTANCES))
    }

    /// An error naming how far grounding got when a limit of the run is reached.
    pub(crate) fn within_budget(&self) -> Result<(), GroundError> {
        match self.budget.tick() {
            None => Ok(()),
            Some(limit) => Err(GroundError::LimitReached {
                limit,
                phase: "grounding",
                seconds: self.budget.elapsed().as_secs_f64(),
                atoms: self.atoms.len(),
                instances: self.seen.len(),
            }),
        }
    }

    fn bindings(&self, plan: &Plan, trigger: Option<AtomId>) -> Vec<Box<[ObjId]>> {
        let schema = &self.schemas[plan.schema];
        let ctx = JoinCtx {
            uni: self.uni,
            schema,
            plan,
            atoms: &self.atoms,
            atom_index: &self.atom_index,
            reached: &self.reached,
            by_pred: &self.by_pred,
            by_arg: &self.by_arg,
            budget: self.budget,
            cap: self.instance_cap(),
        };
        let mut binding = vec![UNBOUND; schema.var_types.len()];
        let mut out = Vec::new();
        match trigger {
            Some(id) => {
                let atom = &schema.join[plan.order[0]];
                let mut newly = Vec::new();
                if ctx.unify(atom, &self.atoms[id as usize], &mut binding, &mut newly)
                    && ctx.checks_pass(0, &binding)
                {
                    ctx.join(1, &mut binding, &mut out);
                }
            }
            None if plan.order.is_empty() && plan.free.is_empty() => {
                if ctx.checks_pass(0, &binding) {
                    out.push(binding.into_boxed_slice());
                }
            }
            None => ctx.join(0, &mut binding, &mut out),
        }
        out
    }

    fn process(&mut self, id: AtomId) -> Result<(), GroundError> {
        self.reached[id as usize] = true;
        let key = self.atoms[id as usize].clone();
        let pred = key[0];
        self.by_pred[pred as usize].push(id);
        for (pos, &obj) in key[1..].iter().enumerate() {
            self.by_arg
                .entry(arg_key(pred, pos, obj))
                .or_default()
                .push(id);
        }
        for w in std::mem::take(&mut self.waiting[id as usize]) {
            let missing = &mut self.waiter_missing[w as usize];
            *missing -= 1;
            if *missing == 0 {
                self.wake(self.waiters[w as usize])?;
            }
        }
        let plans = std::mem::take(&mut self.triggers[pred as usize]);
        let mut result = Ok(());
        for plan in &plans {
            let found = self.bindings(plan, Some(id));
            for b in found {
                if let Err(e) = self.instantiate(plan.schema, b) {
                    result = Err(e);
                    break;
                }
            }
            if result.is_err() {
                break;
            }
        }
        self.triggers[pred as usize] = plans;
        result
    }

    fn wake(&mut self, w: Waiter) -> Result<(), GroundError> {
        match w {
            Waiter::Term(t) => {
                self.terms[t as usize].missing = 0;
                self.fire(t)
            }
            Waiter::Add(atom) => {
                self.enqueue(atom);
                Ok(())
            }
        }
    }

    /// Registers a waiter for the unreached positive literals; `Ok(true)` when none.
    fn wait_for(&mut self, lits: &[Lit], waiter: Waiter) -> u32 {
        let missing: Vec<AtomId> = lits
            .iter()
            .filter(|l| l.positive && !self.reached[l.atom as usize])
            .map(|l| l.atom)
            .collect();
        if missing.is_empty() {
            return 0;
        }
        let w = self.waiters.len() as u32;
        self.waiters.push(waiter);
        self.waiter_missing.push(missing.len() as u32);
        for a in &missing {
            self.waiting[*a as usize].push(w);
        }
        missing.len() as u32
    }

    fn instantiate(&mut self, s: usize, binding: Box<[ObjId]>) -> Result<(), GroundError> {
        self.within_budget()?;
        let cap = self.instance_cap();
        if self.seen.len() >= cap {
            return Err(GroundError::TooLarge { limit: cap });
        }
        let bound: Box<[ObjId]> = self.schemas[s]
            .num_bound
            .iter()
            .map(|&v| binding[v as usize])
            .collect();
        if !self.seen.insert((s as u32, bound)) {
            return Ok(());
        }
        let schemas = self.schemas;
        let schema = &schemas[s];
        let mut binding = binding.into_vec();
        let mut base: Conj = Vec::new();
        for atom in &schema.join {
            if !self.uni.is_static[atom.pred as usize] {
                let key = ground_key(atom, &binding);
                base.push(Lit {
                    atom: self.intern(&key),
                    positive: true,
                });
            }
        }
        for atom in &schema.negative {
            let key = ground_key(atom, &binding);
            base.push(Lit {
                atom: self.intern(&key),
                positive: false,
            });
        }
        base.sort_unstable();
        base.dedup();
        let mut terms = vec![base];
        for f in &schema.residual {
            let dnf = self.dnf(f, &mut binding, schema)?;
            terms = self.product(terms, &dnf, schema)?;
            if terms.is_empty() {
                return Ok(());
            }
        }
        let terms = tidy(terms);
        if terms.is_empty() {
            return Ok(());
        }
        let instance = self.instances.len() as u32;
        self.instances.push(Instance {
            schema: s as u32,
            binding: binding.into_boxed_slice(),
            effects: Vec::new(),
            cost: 0,
            fired: false,
        });
        for precondition in terms {
            let t = self.terms.len() as u32;
            self.terms.push(OpTerm {
                instance,
                precondition: Vec::new(),
                missing: 0,
            });
            let missing = self.wait_for(&precondition, Waiter::Term(t));
            self.terms[t as usize].precondition = precondition;
            self.terms[t as usize].missing = missing;
            if missing == 0 {
                self.fire(t)?;
            }
        }
        Ok(())
    }

    /// A precondition term became reachable: ground the instance's effects once.
    fn fire(&mut self, t: u32) -> Result<(), GroundError> {
        let i = self.terms[t as usize].instance as usize;
        if self.instances[i].fired {
            return Ok(());
        }
        self.instances[i].fired = true;
        let schemas = self.schemas;
        let schema = &schemas[self.instances[i].schema as usize];
        let mut binding = self.instances[i].binding.to_vec();
        let mut effects = Vec::new();
        for rule in &schema.effects {
            self.ground_rule(rule, 0, &mut binding, schema, &mut effects)?;
        }
        let mut cost = 0u32;
        for c in &schema.costs {
            cost = cost.saturating_add(self.cost_value(c, &binding)?);
        }
        for e in &effects {
            if e.add && self.wait_for(&e.condition, Waiter::Add(e.atom)) == 0 {
                self.enqueue(e.atom);
            }
        }
        self.instances[i].effects = effects;
        self.instances[i].cost = cost;
        Ok(())
    }

    fn ground_rule(
        &mut self,
        rule: &super::normal::EffectRule,
        k: usize,
        binding: &mut Vec<ObjId>,
        schema: &Schema,
        out: &mut Vec<GroundEffect>,
    ) -> Result<(), GroundError> {
        if k < rule.vars.len() {
            let v = rule.vars[k] as usize;
            let members = &self.uni.type_sets[schema.var_types[v]].members;
            for &o in members {
                binding[v] = o;
                self.ground_rule(rule, k + 1, binding, schema, out)?;
            }
            binding[v] = UNBOUND;
            return Ok(());
        }
        let key = ground_key(&rule.atom, binding);
        if self.uni.is_static[key[0] as usize] {
            return Ok(());
        }
        let conditions = self.dnf(&rule.condition, binding, schema)?;
        if conditions.is_empty() {
            return Ok(());
        }
        let atom = self.intern(&key);
        for condition in conditions {
            out.push(GroundEffect {
                condition,
                add: rule.add,
                atom,
            });
        }
        Ok(())
    }

    fn cost_value(&self, c: &CostTerm, binding: &[ObjId]) -> Result<u32, GroundError> {
        match c {
            CostTerm::Number(n) => Ok(*n),
            CostTerm::Fluent(name, args, location) => {
                let objs: Vec<ObjId> = args
                    .iter()
                    .map(|a| match a {
                        Arg::Obj(o) => *o,
                        Arg::Var(v) => binding[*v as usize],
                    })
                    .collect();
                let key = (name.clone(), objs);
                self.uni.fluents.get(&key).copied().ok_or_else(|| {
                    let args: Vec<&str> = key
                        .1
                        .iter()
                        .map(|&o| self.uni.objects[o as usize].as_str())
                        .collect();
                    let mut term = format!("({name}");
                    for a in args {
                        term.push(' ');
                        term.push_str(a);
                    }
                    term.push(')');
                    GroundError::UndefinedFluent {
                        location: location.clone(),
                        term,
                    }
                })
            }
        }
    }

    fn product(
        &self,
        acc: Vec<Conj>,
        dnf: &[Conj],
        schema: &Schema,
    ) -> Result<Vec<Conj>, GroundError> {
        let mut out = Vec::new();
        for a in &acc {
            for b in dnf {
                if let Some(c) = conjoin(a, b) {
                    out.push(c);
                }
            }
            if out.len() > MAX_TERMS {
                return Err(too_complex(&schema.name));
            }
        }
        Ok(if dnf.len() > 1 { tidy(out) } else { out })
    }

    /// The ground disjunctive normal form of `f` under `binding`, with static atoms and
    /// equalities evaluated: `[]` is false, `[[]]` is true.
    pub(crate) fn dnf(
        &mut self,
        f: &Form,
        binding: &mut Vec<ObjId>,
        schema: &Schema,
    ) -> Result<Vec<Conj>, GroundError> {
        Ok(match f {
            Form::True => vec![Vec::new()],
            Form::False => Vec::new(),
            Form::Eq(positive, a, b) => {
                let value = |a: &Arg| match a {
                    Arg::Obj(o) => *o,
                    Arg::Var(v) => binding[*v as usize],
                };
                if (value(a) == value(b)) == *positive {
                    vec![Vec::new()]
                } else {
                    Vec::new()
                }
            }
            Form::Lit(positive, atom) => {
                let key = ground_key(atom, binding);
                if self.uni.is_static[atom.pred as usize] {
                    if self.uni.static_init.contains(key.as_slice()) == *positive {
                        vec![Vec::new()]
                    } else {
                        Vec::new()
                    }
                } else {
                    vec![vec![Lit {
                        atom: self.intern(&key),
                        positive: *positive,
                    }]]
                }
            }
            Form::And(parts) => {
                let mut acc = vec![Vec::new()];
                for p in parts {
                    let d = self.dnf(p, binding, schema)?;
                    acc = self.product(acc, &d, schema)?;
                    if acc.is_empty() {
                        break;
                    }
                }
                acc
            }
            Form::Or(parts) => {
                let mut acc = Vec::new();
                for p in parts {
                    let d = self.dnf(p, binding, schema)?;
                    if d.iter().any(Vec::is_empty) {
                        return Ok(vec![Vec::new()]);
                    }
                    acc.extend(d);
                    if acc.len() > MAX_TERMS {
                        return Err(too_complex(&schema.name));
                    }
                }
                tidy(acc)
            }
            Form::Forall(vars, body) => {
                let mut acc = vec![Vec::new()];
                self.quantify(vars, 0, body, binding, schema, &mut |ex, d| {
                    acc = ex.product(std::mem::take(&mut acc), &d, schema)?;
                    Ok(!acc.is_empty())
                })?;
                acc
            }
            Form::Exists(vars, body) => {
                let mut acc: Vec<Conj> = Vec::new();
                let mut is_true = false;
                self.quantify(vars, 0, body, binding, schema, &mut |_, d| {
                    if d.iter().any(Vec::is_empty) {
                        is_true = true;
                        return Ok(false);
                    }
                    acc.extend(d);
                    if acc.len() > MAX_TERMS {
                        return Err(too_complex(&schema.name));
                    }
                    Ok(true)
                })?;
                if is_true { vec![Vec::new()] } else { tidy(acc) }
            }
        })
    }

    /// Calls `each` with the DNF of `body` for every value of `vars`, while it returns
    /// `Ok(true)`.
    fn quantify(
        &mut self,
        vars: &[u32],
        k: usize,
        body: &Form,
        binding: &mut Vec<ObjId>,
        schema: &Schema,
        each: &mut EachCase<'_, 'a>,
    ) -> Result<bool, GroundError> {
        if k == vars.len() {
            let d = self.dnf(body, binding, schema)?;
            return each(self, d);
        }
        let v = vars[k] as usize;
        let uni = self.uni;
        let members = &uni.type_sets[schema.var_types[v]].members;
        let mut go_on = true;
        for &o in members {
            binding[v] = o;
            go_on = self.quantify(vars, k + 1, body, binding, schema, each)?;
            if !go_on {
                break;
            }
        }
        binding[v] = UNBOUND;
        Ok(go_on)
    }
}

/// A callback over the cases of a quantifier; returns whether to go on.
type EachCase<'c, 'a> = dyn FnMut(&mut Explorer<'a>, Vec<Conj>) -> Result<bool, GroundError> + 'c;

/// The key of a lifted atom under a complete binding of its variables.
pub(crate) fn ground_key(atom: &LAtom, binding: &[ObjId]) -> Vec<u32> {
    let mut key = Vec::with_capacity(atom.args.len() + 1);
    key.push(atom.pred);
    key.extend(atom.args.iter().map(|a| match a {
        Arg::Obj(o) => *o,
        Arg::Var(v) => binding[*v as usize],
    }));
    key
}
