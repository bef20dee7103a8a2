//! Grounding: a checked domain and problem -> a [`Task`] over reachable facts only.
//!
//! Formulas are put in negation normal form; top-level existentials become join
//! variables and the positive atoms of each precondition drive a relaxed-reachability
//! fixpoint (see `explore`), so only actions whose preconditions can all become true are
//! instantiated. Disjunctions and quantifiers are grounded per instance over the finite
//! typed object sets into disjunctive normal form, one operator per disjunct. Static
//! predicates are evaluated away. Negative conditions become complement facts that
//! every effect keeps in step; a goal that is not a conjunction of literals becomes an
//! auxiliary zero-cost operator that adds an auxiliary goal fact. `:derived` rules are
//! stratified (see [`super::derived`]) and ground like actions whose one effect adds
//! their head, so reachability treats them as rules deriving it; they end up as the
//! task's [`Axioms`], not as operators.

mod explore;
mod normal;

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt;

use explore::{AtomId, Conj, Explorer, Lit};
use normal::{FormBuilder, Key, Schema, UNBOUND, Universe, simplify};

use super::check::check;
use super::derived::{NotStratifiable, stratify};
use super::limits::{Budget, Exceeded};
use super::syntax::{Diagnostics, Domain, Problem};
use super::task::{
    Axiom, Axioms, ConditionalEffect, Fact, FactId, FactKind, Operator, State, Task,
};

/// Why a task could not be grounded.
#[derive(Debug, thiserror::Error)]
pub enum GroundError {
    /// The domain or problem does not pass the checker.
    #[error("{0}")]
    Invalid(Diagnostics),
    #[error("{location}: error: unknown {what}")]
    Unknown { location: String, what: String },
    /// A negated derived predicate depends on the rule that negates it.
    #[error("{0}")]
    NotStratifiable(#[from] NotStratifiable),
    #[error("{location}: error: {what} is not supported")]
    Unsupported { location: String, what: String },
    #[error("{location}: error: the action cost {term} has no value in the problem's `:init`")]
    UndefinedFluent { location: String, term: String },
    #[error("grounding gave up: {what} has more than 20000 cases after normalisation")]
    TooComplex { what: String },
    #[error("grounding gave up: more than {limit} action instances are reachable")]
    TooLarge { limit: usize },
    /// A limit of the run was reached before grounding finished.
    #[error(
        "{limit} during {phase} after {seconds:.2} s: the task had grown to {atoms} atoms and {instances} action instances"
    )]
    LimitReached {
        limit: Exceeded,
        phase: &'static str,
        seconds: f64,
        atoms: usize,
        instances: usize,
    },
}

/// A ground atom by name, e.g. `(at ball1 rooma)`; names are lower case.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroundAtom {
    pub predicate: String,
    pub args: Vec<String>,
}

impl GroundAtom {
    /// An atom from a predicate and object names (lower-cased).
    pub fn new(predicate: &str, args: &[&str]) -> Self {
        GroundAtom {
            predicate: predicate.to_lowercase(),
            args: args.iter().map(|a| a.to_lowercase()).collect(),
        }
    }

    /// Reads `(pred obj ...)`; `None` when the text is not of that form.
    pub fn parse(text: &str) -> Option<Self> {
        let inner = text.trim().strip_prefix('(')?.strip_suffix(')')?;
        let mut words = inner.split_whitespace();
        let predicate = words.next()?;
        let args: Vec<&str> = words.collect();
        let valid = |w: &str| !w.is_empty() && !w.contains(['(', ')', '?', ';']);
        (valid(predicate) && args.iter().all(|a| valid(a)))
            .then(|| GroundAtom::new(predicate, &args))
    }
}

impl fmt::Display for GroundAtom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// Why a list of atoms cannot be turned into a state of a grounded task.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateError {
    #[error(
        "{0} is not a fact of the grounded task: it cannot become true from the problem's initial state"
    )]
    UnknownAtom(String),
    #[error("{0} is static (no action changes it) and does not hold in the problem")]
    StaticFalse(String),
}

/// A grounded task with the mapping between its facts and the problem's atoms.
#[derive(Debug, Clone)]
pub struct GroundedTask {
    pub task: Task,
    /// The ground `:derived` rules; empty when the domain has none. Search and state
    /// construction evaluate them on every state of `task`.
    pub axioms: Axioms,
    /// Objects of the problem (domain constants included).
    pub num_objects: usize,
    facts: HashMap<GroundAtom, FactId>,
    complements: HashMap<FactId, FactId>,
    static_atoms: HashSet<GroundAtom>,
    reachable: Vec<GroundAtom>,
}

impl GroundedTask {
    /// The fact id of an atom that actions can change, if it is reachable.
    pub(crate) fn fact_of(&self, atom: &GroundAtom) -> Option<FactId> {
        self.facts.get(atom).copied()
    }

    /// True for atoms of static predicates that hold in the problem.
    pub(crate) fn is_static_true(&self, atom: &GroundAtom) -> bool {
        self.static_atoms.contains(atom)
    }

    /// Every atom relaxed reachability found reachable (static ones included), sorted.
    pub fn reachable_atoms(&self) -> &[GroundAtom] {
        &self.reachable
    }

    /// The task state in which exactly `atoms` hold (static atoms may be listed or not).
    pub fn state_from_atoms<'a>(
        &self,
        atoms: impl IntoIterator<Item = &'a GroundAtom>,
    ) -> Result<State, StateError> {
        let mut state = State::empty(self.task.num_facts());
        let mut true_facts = HashSet::new();
        for atom in atoms {
            if let Some(&f) = self.facts.get(atom) {
                state.insert(f);
                true_facts.insert(f);
            } else if self.static_atoms.contains(atom) {
            } else if self.reachable.binary_search(atom).is_ok() {
                return Err(StateError::StaticFalse(atom.to_string()));
            } else {
                return Err(StateError::UnknownAtom(atom.to_string()));
            }
        }
        for (&atom, &complement) in &self.complements {
            if !true_facts.contains(&atom) {
                state.insert(complement);
            }
        }
        // Derived atoms follow from the others, whether listed or not.
        self.axioms.evaluate(&mut state);
        Ok(state)
    }

    /// The atoms that hold in a state of the task, static ones left out.
    pub fn atoms_of_state(&self, state: &State) -> Vec<GroundAtom> {
        self.task
            .atoms_of(state)
            .map(|f| GroundAtom {
                predicate: f.predicate.clone(),
                args: f.args.clone(),
            })
            .collect()
    }
}

/// What grounding needs from the lifted task, numbered.
struct Prepared {
    uni: Universe,
    schemas: Vec<Schema>,
    goal: normal::Form,
    goal_schema: Schema,
    init: Vec<Key>,
}

fn prepare(domain: &Domain, problem: &Problem) -> Result<Prepared, GroundError> {
    check(domain, Some(problem)).map_err(GroundError::Invalid)?;
    let strata = stratify(domain)?;
    let mut uni = Universe::new(domain, problem)?;
    let mut schemas: Vec<Schema> = domain
        .actions
        .iter()
        .map(|a| Schema::new(&mut uni, domain, a))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    // Rules ground like actions whose one effect adds their head, so relaxed
    // reachability derives heads exactly as it adds action effects.
    for (stratum, rules) in strata.rules.iter().enumerate() {
        for &r in rules {
            schemas.extend(Schema::for_rule(
                &mut uni,
                domain,
                &domain.derived[r],
                stratum as u32,
            )?);
        }
    }
    let mut builder = FormBuilder::new(&mut uni, &problem.source);
    let goal = simplify(builder.condition(&problem.goal, true)?);
    let goal_schema = Schema::formula_only("the goal", builder.var_types, builder.var_names);
    let init = problem
        .init
        .iter()
        .map(|a| uni.ground_key(a, &problem.source))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Prepared {
        uni,
        schemas,
        goal,
        goal_schema,
        init,
    })
}

/// Grounds a domain and problem (checking them first) into a search task.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<GroundedTask, GroundError> {
    ground_within(domain, problem, &Budget::unlimited())
}

/// Like [`ground`], but stops with [`GroundError::LimitReached`] once `budget` runs out.
pub fn ground_within(
    domain: &Domain,
    problem: &Problem,
    budget: &Budget,
) -> Result<GroundedTask, GroundError> {
    let prepared = prepare(domain, problem)?;
    let mut ex = Explorer::new(&prepared.uni, &prepared.schemas, &prepared.init, budget);
    ex.run()?;
    let mut binding = vec![UNBOUND; prepared.goal_schema.var_types.len()];
    let goal = ex.dnf(&prepared.goal, &mut binding, &prepared.goal_schema)?;
    let init: HashSet<AtomId> = prepared.init.iter().filter_map(|k| ex.lookup(k)).collect();
    ex.within_budget_now()?;
    let build = Build::new(&ex, problem.metric.is_some(), init)?;
    ex.within_budget_now()?;
    build.finish(goal)
}

/// A goal atom that relaxed reachability cannot reach, with the actions that could add it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unreachable {
    pub goal: GroundAtom,
    /// One entry per action effect that adds an atom of this predicate and matches it.
    pub achievers: Vec<Achiever>,
}

/// An action that could add an unreachable goal atom, and what keeps it from doing so.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Achiever {
    /// The action with the parameters the goal atom fixes, e.g. `(drop b1 ?r ?g)`.
    pub action: String,
    /// Its positive preconditions (and effect conditions) that no reachable atom
    /// matches, printed like the action. Empty when each holds somewhere but never
    /// together.
    pub blocked: Vec<String>,
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} is unreachable", self.goal)?;
        if self.achievers.is_empty() {
            return write!(f, ": no action adds it");
        }
        for a in &self.achievers {
            write!(f, "; {}", a.action)?;
            if a.blocked.is_empty() {
                write!(f, " never has all its preconditions at once")?;
            } else {
                write!(f, " needs {}", a.blocked.join(", "))?;
            }
        }
        Ok(())
    }
}

/// The positive goal atoms that relaxed reachability from the problem's initial state
/// cannot reach, each with the actions that could add it and their preconditions that
/// never become true. Empty when every goal atom is reachable.
pub fn explain_unreachable(
    domain: &Domain,
    problem: &Problem,
) -> Result<Vec<Unreachable>, GroundError> {
    let prepared = prepare(domain, problem)?;
    let uni = &prepared.uni;
    let unlimited = Budget::unlimited();
    let mut ex = Explorer::new(uni, &prepared.schemas, &prepared.init, &unlimited);
    ex.run()?;
    let mut binding = vec![UNBOUND; prepared.goal_schema.var_types.len()];
    let goal = ex.dnf(&prepared.goal, &mut binding, &prepared.goal_schema)?;
    let mut missing: Vec<AtomId> = goal
        .iter()
        .flatten()
        .filter(|l| l.positive && !ex.reached[l.atom as usize])
        .map(|l| l.atom)
        .collect();
    missing.sort_by(|&a, &b| ex.atoms[a as usize].cmp(&ex.atoms[b as usize]));
    missing.dedup();
    let mut out = Vec::new();
    for atom in missing {
        let key = ex.atoms[atom as usize].clone();
        let (predicate, args) = uni.key_text(&key);
        let mut achievers = Vec::new();
        for schema in &prepared.schemas {
            for rule in schema
                .effects
                .iter()
                .filter(|r| r.add && r.atom.pred == key[0])
            {
                let mut binding = vec![UNBOUND; schema.var_types.len()];
                if !ex.has_match_key(&rule.atom, &key, &mut binding, schema) {
                    continue;
                }
                let mut conditions: Vec<&normal::LAtom> = schema.join.iter().collect();
                if let normal::Form::Lit(true, a) = &rule.condition {
                    conditions.push(a);
                } else if let normal::Form::And(parts) = &rule.condition {
                    conditions.extend(parts.iter().filter_map(|p| match p {
                        normal::Form::Lit(true, a) => Some(a),
                        _ => None,
                    }));
                }
                let blocked = conditions
                    .into_iter()
                    .filter(|a| !ex.has_match(a, &binding, schema))
                    .map(|a| {
                        print_lifted(
                            uni,
                            schema,
                            &uni.predicates[a.pred as usize],
                            &a.args,
                            &binding,
                        )
                    })
                    .collect();
                let params: Vec<normal::Arg> = (0..schema.num_params as u32)
                    .map(normal::Arg::Var)
                    .collect();
                achievers.push(Achiever {
                    action: print_lifted(uni, schema, &schema.name, &params, &binding),
                    blocked,
                });
            }
        }
        out.push(Unreachable {
            goal: GroundAtom { predicate, args },
            achievers,
        });
    }
    Ok(out)
}

fn print_lifted(
    uni: &Universe,
    schema: &Schema,
    head: &str,
    args: &[normal::Arg],
    binding: &[u32],
) -> String {
    let mut text = format!("({head}");
    for a in args {
        text.push(' ');
        match *a {
            normal::Arg::Obj(o) => text.push_str(&uni.objects[o as usize]),
            normal::Arg::Var(v) if binding[v as usize] != UNBOUND => {
                text.push_str(&uni.objects[binding[v as usize] as usize]);
            }
            normal::Arg::Var(v) => text.push_str(&schema.var_names[v as usize]),
        }
    }
    text.push(')');
    text
}

/// An operator before fact numbering: the instance and one precondition disjunct.
struct Draft<'e> {
    name: &'e str,
    args: Vec<String>,
    precondition: Conj,
    effects: Vec<(Conj, bool, AtomId)>,
    cost: u32,
}

/// A ground rule before fact numbering: one body disjunct, the head and its stratum.
struct RuleDraft {
    body: Conj,
    head: AtomId,
    stratum: u32,
}

struct Build<'e> {
    ex: &'e Explorer<'e>,
    has_metric: bool,
    init: HashSet<AtomId>,
    drafts: Vec<Draft<'e>>,
    rules: Vec<RuleDraft>,
}

impl<'e> Build<'e> {
    fn new(
        ex: &'e Explorer<'e>,
        has_metric: bool,
        init: HashSet<AtomId>,
    ) -> Result<Self, GroundError> {
        let mut order: Vec<usize> = (0..ex.instances.len())
            .filter(|&i| ex.instances[i].fired)
            .collect();
        order.sort_by(|&a, &b| {
            let (x, y) = (&ex.instances[a], &ex.instances[b]);
            (x.schema, &x.binding).cmp(&(y.schema, &y.binding))
        });
        let mut terms_of: Vec<Vec<u32>> = vec![Vec::new(); ex.instances.len()];
        for (t, term) in ex.terms.iter().enumerate() {
            if term.missing == 0 {
                terms_of[term.instance as usize].push(t as u32);
            }
        }
        let reached = |a: AtomId| ex.reached[a as usize];
        let mut drafts = Vec::new();
        let mut rules = Vec::new();
        for i in order {
            ex.within_budget()?;
            let inst = &ex.instances[i];
            let schema = &ex.schemas[inst.schema as usize];
            let args: Vec<String> = inst.binding[..schema.num_params]
                .iter()
                .map(|&o| ex.uni.objects[o as usize].clone())
                .collect();
            let mut effects = Vec::new();
            for e in &inst.effects {
                if e.condition.iter().any(|l| l.positive && !reached(l.atom)) {
                    continue;
                }
                if !e.add && !reached(e.atom) {
                    continue;
                }
                let condition: Conj = e
                    .condition
                    .iter()
                    .copied()
                    .filter(|l| l.positive || reached(l.atom))
                    .collect();
                effects.push((condition, e.add, e.atom));
            }
            for &t in &terms_of[i] {
                let precondition: Conj = ex.terms[t as usize]
                    .precondition
                    .iter()
                    .copied()
                    .filter(|l| l.positive || reached(l.atom))
                    .collect();
                if let Some(stratum) = schema.derives {
                    rules.extend(inst.effects.iter().map(|e| RuleDraft {
                        body: precondition.clone(),
                        head: e.atom,
                        stratum,
                    }));
                    continue;
                }
                drafts.push(Draft {
                    name: &schema.name,
                    args: args.clone(),
                    precondition,
                    effects: effects.clone(),
                    cost: inst.cost,
                });
            }
        }
        Ok(Build {
            ex,
            has_metric,
            init,
            drafts,
            rules,
        })
    }

    fn finish(self, goal: Vec<Conj>) -> Result<GroundedTask, GroundError> {
        let ex = self.ex;
        let reached = |a: AtomId| ex.reached[a as usize];
        let is_static = |a: AtomId| ex.uni.is_static[ex.atoms[a as usize][0] as usize];
        // The goal: one reachable disjunct is used as it is, several get an operator each.
        let goal_terms: Vec<Conj> = goal
            .iter()
            .filter(|t| t.iter().all(|l| !l.positive || reached(l.atom)))
            .map(|t| {
                t.iter()
                    .copied()
                    .filter(|l| l.positive || reached(l.atom))
                    .collect()
            })
            .collect();
        let direct_goal: Option<Conj> = match goal_terms.len() {
            1 => goal_terms.first().cloned(),
            0 => goal.first().cloned(),
            _ => None,
        };
        let mut atom_facts: Vec<AtomId> = (0..ex.atoms.len() as AtomId)
            .filter(|&a| reached(a) && !is_static(a))
            .collect();
        if let Some(g) = &direct_goal {
            atom_facts.extend(
                g.iter()
                    .filter(|l| l.positive && !reached(l.atom))
                    .map(|l| l.atom),
            );
        }
        atom_facts.sort_by(|&a, &b| ex.atoms[a as usize].cmp(&ex.atoms[b as usize]));
        atom_facts.dedup();
        let fact_of: HashMap<AtomId, FactId> = atom_facts
            .iter()
            .enumerate()
            .map(|(i, &a)| (a, i as FactId))
            .collect();

        // Atoms whose complement is needed: negated in a condition, or in an add
        // condition of an atom whose complement is maintained under conflicting effects.
        let mut negated: HashSet<AtomId> = HashSet::new();
        let goal_lits = direct_goal.iter().chain(if direct_goal.is_none() {
            &goal_terms[..]
        } else {
            &[]
        });
        for lits in self
            .drafts
            .iter()
            .flat_map(|d| std::iter::once(&d.precondition).chain(d.effects.iter().map(|e| &e.0)))
            .chain(self.rules.iter().map(|r| &r.body))
            .chain(goal_lits)
        {
            negated.extend(lits.iter().filter(|l| !l.positive).map(|l| l.atom));
        }
        loop {
            let mut more = Vec::new();
            for d in &self.drafts {
                for (adds, dels) in touched(d, &negated).values() {
                    if !dels.is_empty() && !adds.iter().any(|c| c.is_empty()) {
                        for c in adds {
                            more.extend(
                                c.iter()
                                    .filter(|l| l.positive && !negated.contains(&l.atom))
                                    .map(|l| l.atom),
                            );
                        }
                    }
                }
            }
            if more.is_empty() {
                break;
            }
            negated.extend(more);
        }
        let mut complemented: Vec<AtomId> = negated
            .into_iter()
            .filter(|a| fact_of.contains_key(a))
            .collect();
        complemented.sort_by(|&a, &b| ex.atoms[a as usize].cmp(&ex.atoms[b as usize]));

        let mut facts: Vec<Fact> = atom_facts
            .iter()
            .map(|&a| {
                let (predicate, args) = ex.uni.key_text(&ex.atoms[a as usize]);
                Fact {
                    predicate,
                    args,
                    kind: FactKind::Atom,
                }
            })
            .collect();
        let mut complement_of: HashMap<AtomId, FactId> = HashMap::new();
        for &a in &complemented {
            let (predicate, args) = ex.uni.key_text(&ex.atoms[a as usize]);
            complement_of.insert(a, facts.len() as FactId);
            facts.push(Fact {
                predicate,
                args,
                kind: FactKind::Complement(fact_of[&a]),
            });
        }
        let mut opposite: Vec<Option<FactId>> = vec![None; facts.len()];
        for (&a, &c) in &complement_of {
            opposite[fact_of[&a] as usize] = Some(c);
            opposite[c as usize] = Some(fact_of[&a]);
        }
        let lit_fact = |l: &Lit| -> Option<FactId> {
            if l.positive {
                fact_of.get(&l.atom).copied()
            } else {
                complement_of.get(&l.atom).copied()
            }
        };
        let lits_facts = |c: &[Lit]| -> Vec<FactId> {
            let mut v: Vec<FactId> = c.iter().filter_map(lit_fact).collect();
            v.sort_unstable();
            v.dedup();
            v
        };

        let mut operators = Vec::new();
        let complemented_set: HashSet<AtomId> = complement_of.keys().copied().collect();
        for d in &self.drafts {
            ex.within_budget()?;
            let pre = lits_facts(&d.precondition);
            let mut groups: BTreeMap<Vec<FactId>, (Vec<FactId>, Vec<FactId>)> = BTreeMap::new();
            for (cond, add, atom) in &d.effects {
                let Some(&f) = fact_of.get(atom) else {
                    continue;
                };
                let g = groups.entry(lits_facts(cond)).or_default();
                if *add { g.0.push(f) } else { g.1.push(f) }
            }
            for (atom, (adds, dels)) in touched(d, &complemented_set) {
                let comp = complement_of[&atom];
                if adds.iter().any(|c| c.is_empty()) {
                    groups.entry(Vec::new()).or_default().1.push(comp);
                    continue;
                }
                for c in &adds {
                    groups.entry(lits_facts(c)).or_default().1.push(comp);
                }
                // The complement becomes true where a delete fires and no add does.
                let mut not_added: Vec<Vec<FactId>> = vec![Vec::new()];
                for c in &adds {
                    let mut next = Vec::new();
                    for partial in &not_added {
                        for l in c {
                            let negation = lit_fact(&Lit {
                                atom: l.atom,
                                positive: !l.positive,
                            });
                            if let Some(n) = negation {
                                let mut p = partial.clone();
                                p.push(n);
                                next.push(p);
                            }
                        }
                    }
                    not_added = next;
                }
                for del in &dels {
                    for n in &not_added {
                        let mut cond = lits_facts(del);
                        cond.extend(n);
                        cond.sort_unstable();
                        cond.dedup();
                        groups.entry(cond).or_default().0.push(comp);
                    }
                }
            }
            if let Some(op) = self.operator(d, pre, groups, &opposite) {
                operators.push(op);
            }
        }

        let mut goal_facts: Vec<FactId> = Vec::new();
        match &direct_goal {
            Some(g) => goal_facts = lits_facts(g),
            None => {
                let aux = facts.len() as FactId;
                let reachable_goal = !goal_terms.is_empty();
                facts.push(Fact {
                    predicate: if reachable_goal {
                        "goal-reached".into()
                    } else {
                        "goal-impossible".into()
                    },
                    args: Vec::new(),
                    kind: FactKind::Auxiliary,
                });
                goal_facts.push(aux);
                for term in &goal_terms {
                    operators.push(Operator {
                        name: "reach-goal".into(),
                        args: Vec::new(),
                        precondition: lits_facts(term),
                        add: vec![aux],
                        delete: Vec::new(),
                        conditional: Vec::new(),
                        cost: 0,
                        auxiliary: true,
                    });
                }
            }
        }
        let mut initial = State::empty(facts.len());
        for (&a, &f) in &fact_of {
            if self.init.contains(&a) {
                initial.insert(f);
            }
        }
        for (&a, &c) in &complement_of {
            if !self.init.contains(&a) {
                initial.insert(c);
            }
        }
        let axioms = self.axioms(&fact_of, &complement_of, &lits_facts, facts.len());
        axioms.evaluate(&mut initial);
        let mut reachable: Vec<GroundAtom> = (0..ex.atoms.len() as AtomId)
            .filter(|&a| reached(a))
            .map(|a| {
                let (predicate, args) = ex.uni.key_text(&ex.atoms[a as usize]);
                GroundAtom { predicate, args }
            })
            .collect();
        reachable.sort();
        let static_atoms = ex
            .uni
            .static_init
            .iter()
            .map(|k| {
                let (predicate, args) = ex.uni.key_text(k);
                GroundAtom { predicate, args }
            })
            .collect();
        let facts_by_atom = atom_facts
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let (predicate, args) = ex.uni.key_text(&ex.atoms[a as usize]);
                (GroundAtom { predicate, args }, i as FactId)
            })
            .collect();
        let complements = complement_of
            .iter()
            .map(|(a, &c)| (fact_of[a], c))
            .collect();
        Ok(GroundedTask {
            axioms,
            task: Task {
                facts,
                operators,
                initial,
                goal: goal_facts,
                has_cost_metric: self.has_metric,
            },
            num_objects: ex.uni.objects.len(),
            facts: facts_by_atom,
            complements,
            static_atoms,
            reachable,
        })
    }

    /// The ground rules over the task's facts: every reached derived atom with its
    /// stratum and complement, and one rule per body disjunct.
    fn axioms(
        &self,
        fact_of: &HashMap<AtomId, FactId>,
        complement_of: &HashMap<AtomId, FactId>,
        lits_facts: &dyn Fn(&[Lit]) -> Vec<FactId>,
        num_facts: usize,
    ) -> Axioms {
        let mut stratum_of: BTreeMap<AtomId, u32> = BTreeMap::new();
        for r in &self.rules {
            stratum_of.insert(r.head, r.stratum);
        }
        let derived: Vec<(FactId, u32, Option<FactId>)> = stratum_of
            .iter()
            .filter_map(|(a, &s)| Some((*fact_of.get(a)?, s, complement_of.get(a).copied())))
            .collect();
        let rules = self
            .rules
            .iter()
            .filter_map(|r| {
                Some(Axiom {
                    body: lits_facts(&r.body),
                    head: *fact_of.get(&r.head)?,
                })
            })
            .collect();
        Axioms::new(num_facts, &derived, rules)
    }

    /// The operator of a draft, or `None` when none of its effects changes anything.
    fn operator(
        &self,
        d: &Draft,
        pre: Vec<FactId>,
        groups: BTreeMap<Vec<FactId>, (Vec<FactId>, Vec<FactId>)>,
        opposite: &[Option<FactId>],
    ) -> Option<Operator> {
        let pre_set: HashSet<FactId> = pre.iter().copied().collect();
        let contradicts_pre =
            |f: &FactId| opposite[*f as usize].is_some_and(|o| pre_set.contains(&o));
        // Conditions already implied by the precondition are dropped; impossible ones
        // remove their effect.
        let mut merged: BTreeMap<Vec<FactId>, (Vec<FactId>, Vec<FactId>)> = BTreeMap::new();
        for (cond, (add, del)) in groups {
            if cond.iter().any(contradicts_pre)
                || cond
                    .iter()
                    .any(|f| opposite[*f as usize].is_some_and(|o| cond.binary_search(&o).is_ok()))
            {
                continue;
            }
            let cond: Vec<FactId> = cond.into_iter().filter(|f| !pre_set.contains(f)).collect();
            let g = merged.entry(cond).or_default();
            g.0.extend(add);
            g.1.extend(del);
        }
        // Adds win over deletes: a delete of something the same effect (or the
        // unconditional part) adds does nothing.
        let always_added: Vec<FactId> = merged
            .get(&Vec::new())
            .map(|g| g.0.clone())
            .unwrap_or_default();
        for g in merged.values_mut() {
            g.0.sort_unstable();
            g.0.dedup();
            let own = g.0.clone();
            g.1.retain(|f| !own.contains(f) && !always_added.contains(f));
            g.1.sort_unstable();
            g.1.dedup();
        }
        let deleted: HashSet<FactId> = merged.values().flat_map(|g| g.1.iter().copied()).collect();
        let mut add = Vec::new();
        let mut delete = Vec::new();
        let mut conditional = Vec::new();
        for (cond, (mut a, r)) in merged {
            // Adding what already holds changes nothing unless something deletes it.
            a.retain(|f| {
                deleted.contains(f) || !(pre_set.contains(f) || cond.binary_search(f).is_ok())
            });
            if cond.is_empty() {
                add = a;
                delete = r;
            } else if !a.is_empty() || !r.is_empty() {
                conditional.push(ConditionalEffect {
                    condition: cond,
                    add: a,
                    delete: r,
                });
            }
        }
        if add.is_empty() && delete.is_empty() && conditional.is_empty() {
            return None;
        }
        Some(Operator {
            name: d.name.to_string(),
            args: d.args.clone(),
            precondition: pre,
            add,
            delete,
            conditional,
            cost: if self.has_metric { d.cost } else { 1 },
            auxiliary: false,
        })
    }
}

/// For each atom of `atoms` that a draft changes: the conditions of its adds and of its
/// deletes.
fn touched(d: &Draft, atoms: &HashSet<AtomId>) -> BTreeMap<AtomId, (Vec<Conj>, Vec<Conj>)> {
    let mut out: BTreeMap<AtomId, (Vec<Conj>, Vec<Conj>)> = BTreeMap::new();
    for (cond, add, atom) in &d.effects {
        if atoms.contains(atom) {
            let e = out.entry(*atom).or_default();
            if *add {
                e.0.push(cond.clone())
            } else {
                e.1.push(cond.clone())
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
