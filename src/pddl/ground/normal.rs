//! Normalisation of the lifted task before grounding: objects, predicates and type sets
//! are numbered, formulas are put in negation normal form over numbered variables, and
//! each action becomes a [`Schema`] whose top-level positive atoms drive the join.

use std::collections::{HashMap, HashSet};

use super::GroundError;
use crate::pddl::check::TypeTable;
use crate::pddl::syntax::{
    Action, Atom, Condition, CostValue, DerivedRule, Domain, Effect, Name, Problem, SourceFile,
    Span, Term, TypedName,
};

pub(crate) type ObjId = u32;
pub(crate) type PredId = u32;
/// Marks a variable that is not bound yet.
pub(crate) const UNBOUND: ObjId = u32::MAX;

/// A ground atom as a key: the predicate id followed by the object ids.
pub type Key = Box<[u32]>;

/// An argument of a lifted atom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Arg {
    Var(u32),
    Obj(ObjId),
}

/// A lifted atom over numbered variables.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct LAtom {
    pub pred: PredId,
    pub args: Vec<Arg>,
}

/// A formula in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Form {
    True,
    False,
    /// A literal: `(p ...)` when the flag is true, `(not (p ...))` otherwise.
    Lit(bool, LAtom),
    /// `(= a b)` when the flag is true, `(not (= a b))` otherwise.
    Eq(bool, Arg, Arg),
    And(Vec<Form>),
    Or(Vec<Form>),
    Forall(Vec<u32>, Box<Form>),
    Exists(Vec<u32>, Box<Form>),
}

/// Objects, predicates and types of one domain/problem pair, numbered.
#[derive(Debug)]
pub(crate) struct Universe {
    pub objects: Vec<String>,
    pub object_index: HashMap<String, ObjId>,
    pub predicates: Vec<String>,
    pub predicate_index: HashMap<String, PredId>,
    /// True for predicates that no action adds or deletes.
    pub is_static: Vec<bool>,
    /// Members (sorted) and membership flags of each distinct parameter type.
    pub type_sets: Vec<TypeSet>,
    type_set_index: HashMap<Vec<String>, usize>,
    types: TypeTable,
    object_types: Vec<Vec<String>>,
    /// Initial atoms of static predicates.
    pub static_init: HashSet<Key>,
    /// Values of numeric fluents given in `:init`, keyed by name and objects.
    pub fluents: HashMap<(String, Vec<ObjId>), u32>,
}

/// The objects of a type or `(either ...)`.
#[derive(Debug)]
pub(crate) struct TypeSet {
    pub members: Vec<ObjId>,
    pub contains: Vec<bool>,
}

fn location(src: &SourceFile, span: Span) -> String {
    let (line, column) = src.line_column(span.start);
    format!("{}:{line}:{column}", src.name())
}

fn effect_predicates(e: &Effect, out: &mut HashSet<String>) {
    match e {
        Effect::And(es, _) => es.iter().for_each(|e| effect_predicates(e, out)),
        Effect::Add(a) | Effect::Delete(a, _) => {
            out.insert(a.predicate.text.clone());
        }
        Effect::Forall(_, body, _) | Effect::When(_, body, _) => effect_predicates(body, out),
        Effect::IncreaseCost(..) => {}
    }
}

impl Universe {
    /// Numbers the objects (constants first), predicates and fluent values.
    pub fn new(domain: &Domain, problem: &Problem) -> Result<Universe, GroundError> {
        let (types, _) = TypeTable::new(domain);
        let mut objects = Vec::new();
        let mut object_index = HashMap::new();
        let mut object_types = Vec::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            if !object_index.contains_key(&o.name.text) {
                object_index.insert(o.name.text.clone(), objects.len() as ObjId);
                objects.push(o.name.text.clone());
                object_types.push(o.types.iter().map(|t| t.text.clone()).collect());
            }
        }
        let mut changed = HashSet::new();
        for a in &domain.actions {
            if let Some(e) = &a.effect {
                effect_predicates(e, &mut changed);
            }
        }
        for rule in &domain.derived {
            changed.insert(rule.head.name.text.clone());
        }
        let predicates: Vec<String> = domain
            .predicates
            .iter()
            .map(|p| p.name.text.clone())
            .collect();
        let predicate_index = predicates
            .iter()
            .enumerate()
            .map(|(i, p)| (p.clone(), i as PredId))
            .collect();
        let is_static = predicates.iter().map(|p| !changed.contains(p)).collect();
        let mut uni = Universe {
            objects,
            object_index,
            predicates,
            predicate_index,
            is_static,
            type_sets: Vec::new(),
            type_set_index: HashMap::new(),
            types,
            object_types,
            static_init: HashSet::new(),
            fluents: HashMap::new(),
        };
        for atom in &problem.init {
            let key = uni.ground_key(atom, &problem.source)?;
            if uni.is_static[key[0] as usize] {
                uni.static_init.insert(key);
            }
        }
        for v in &problem.fluent_values {
            let args = v
                .function
                .args
                .iter()
                .map(|t| uni.object(t.name(), &problem.source))
                .collect::<Result<Vec<_>, _>>()?;
            uni.fluents
                .insert((v.function.name.text.clone(), args), v.value);
        }
        Ok(uni)
    }

    /// The id of a named object.
    pub fn object(&self, name: &Name, src: &SourceFile) -> Result<ObjId, GroundError> {
        self.object_index
            .get(&name.text)
            .copied()
            .ok_or_else(|| GroundError::Unknown {
                location: location(src, name.span),
                what: format!("object `{}`", name.text),
            })
    }

    /// The id of a named predicate.
    pub fn predicate(&self, name: &Name, src: &SourceFile) -> Result<PredId, GroundError> {
        self.predicate_index
            .get(&name.text)
            .copied()
            .ok_or_else(|| GroundError::Unknown {
                location: location(src, name.span),
                what: format!("predicate `{}`", name.text),
            })
    }

    /// The key of a ground atom of the problem file.
    pub(crate) fn ground_key(&self, atom: &Atom, src: &SourceFile) -> Result<Key, GroundError> {
        let mut key = Vec::with_capacity(atom.args.len() + 1);
        key.push(self.predicate(&atom.predicate, src)?);
        for t in &atom.args {
            key.push(self.object(t.name(), src)?);
        }
        Ok(key.into_boxed_slice())
    }

    /// The id of the type set for `types`, built on first use.
    pub(crate) fn type_set(&mut self, types: &[Name]) -> usize {
        let mut names: Vec<String> = types.iter().map(|t| t.text.clone()).collect();
        names.sort();
        names.dedup();
        if let Some(&id) = self.type_set_index.get(&names) {
            return id;
        }
        let contains: Vec<bool> = self
            .object_types
            .iter()
            .map(|ots| {
                ots.iter()
                    .any(|ot| names.iter().any(|t| self.types.is_subtype(ot, t)))
            })
            .collect();
        let members = (0..contains.len() as ObjId)
            .filter(|&o| contains[o as usize])
            .collect();
        let id = self.type_sets.len();
        self.type_sets.push(TypeSet { members, contains });
        self.type_set_index.insert(names, id);
        id
    }

    /// The printed form of a key, e.g. `(at ball1 rooma)`.
    pub(crate) fn key_text(&self, key: &[u32]) -> (String, Vec<String>) {
        let pred = self.predicates[key[0] as usize].clone();
        let args = key[1..]
            .iter()
            .map(|&o| self.objects[o as usize].clone())
            .collect();
        (pred, args)
    }
}

/// One effect of a schema: an add or delete under a condition, for all values of its
/// `forall` variables.
#[derive(Debug, Clone)]
pub(crate) struct EffectRule {
    pub vars: Vec<u32>,
    pub condition: Form,
    pub add: bool,
    pub atom: LAtom,
}

/// An `(increase (total-cost) ...)` amount over schema variables.
#[derive(Debug, Clone)]
pub(crate) enum CostTerm {
    Number(u32),
    Fluent(String, Vec<Arg>, String),
}

/// An action ready for grounding.
#[derive(Debug, Clone)]
pub(crate) struct Schema {
    pub name: String,
    pub num_params: usize,
    /// Type set of every variable (parameters first, then quantified ones).
    pub var_types: Vec<usize>,
    pub var_names: Vec<String>,
    /// Variables bound by the join: the parameters and top-level existentials.
    pub num_bound: Vec<u32>,
    /// Positive atoms of the top-level conjunction.
    pub join: Vec<LAtom>,
    /// Equalities and static negative literals of the top-level conjunction.
    pub checks: Vec<Form>,
    /// Negative fluent literals of the top-level conjunction.
    pub negative: Vec<LAtom>,
    /// The rest of the precondition, evaluated per ground instance.
    pub residual: Vec<Form>,
    /// True when the precondition simplified to false.
    pub impossible: bool,
    pub effects: Vec<EffectRule>,
    pub costs: Vec<CostTerm>,
    /// The stratum of a `:derived` rule; `None` for actions.
    pub derives: Option<u32>,
}

/// Builds formulas over numbered variables; shared by schemas and the goal.
pub(crate) struct FormBuilder<'u> {
    pub uni: &'u mut Universe,
    pub src: &'u SourceFile,
    pub var_types: Vec<usize>,
    pub var_names: Vec<String>,
    scope: Vec<(String, u32)>,
}

impl<'u> FormBuilder<'u> {
    pub fn new(uni: &'u mut Universe, src: &'u SourceFile) -> Self {
        FormBuilder {
            uni,
            src,
            var_types: Vec::new(),
            var_names: Vec::new(),
            scope: Vec::new(),
        }
    }

    /// Declares variables in the current scope and returns their numbers.
    pub(crate) fn push_vars(&mut self, vars: &[TypedName]) -> Vec<u32> {
        vars.iter()
            .map(|v| {
                let id = self.var_types.len() as u32;
                let ts = self.uni.type_set(&v.types);
                self.var_types.push(ts);
                self.var_names.push(v.name.text.clone());
                self.scope.push((v.name.text.clone(), id));
                id
            })
            .collect()
    }

    fn pop_vars(&mut self, n: usize) {
        self.scope.truncate(self.scope.len().saturating_sub(n));
    }

    fn arg(&self, t: &Term) -> Result<Arg, GroundError> {
        match t {
            Term::Variable(v) => self
                .scope
                .iter()
                .rev()
                .find(|(n, _)| *n == v.text)
                .map(|&(_, id)| Arg::Var(id))
                .ok_or_else(|| GroundError::Unknown {
                    location: location(self.src, v.span),
                    what: format!("variable `{}`", v.text),
                }),
            Term::Constant(c) => Ok(Arg::Obj(self.uni.object(c, self.src)?)),
        }
    }

    pub fn atom(&self, a: &Atom) -> Result<LAtom, GroundError> {
        Ok(LAtom {
            pred: self.uni.predicate(&a.predicate, self.src)?,
            args: a
                .args
                .iter()
                .map(|t| self.arg(t))
                .collect::<Result<_, _>>()?,
        })
    }

    /// The formula in negation normal form; `positive` false negates it.
    pub fn condition(&mut self, c: &Condition, positive: bool) -> Result<Form, GroundError> {
        Ok(match c {
            Condition::Atom(a) => Form::Lit(positive, self.atom(a)?),
            Condition::Equal(a, b, _) => Form::Eq(positive, self.arg(a)?, self.arg(b)?),
            Condition::Not(inner, _) => self.condition(inner, !positive)?,
            Condition::And(cs, _) | Condition::Or(cs, _) => {
                let parts = cs
                    .iter()
                    .map(|c| self.condition(c, positive))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(c, Condition::And(..)) == positive {
                    Form::And(parts)
                } else {
                    Form::Or(parts)
                }
            }
            Condition::Imply(a, b, _) => {
                let a = self.condition(a, !positive)?;
                let b = self.condition(b, positive)?;
                if positive {
                    Form::Or(vec![a, b])
                } else {
                    Form::And(vec![a, b])
                }
            }
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let ids = self.push_vars(vars);
                let body = self.condition(body, positive);
                self.pop_vars(ids.len());
                let body = Box::new(body?);
                if matches!(c, Condition::Exists(..)) == positive {
                    Form::Exists(ids, body)
                } else {
                    Form::Forall(ids, body)
                }
            }
        })
    }

    fn effect(
        &mut self,
        e: &Effect,
        forall: &mut Vec<u32>,
        conditions: &mut Vec<Form>,
        rules: &mut Vec<EffectRule>,
        costs: &mut Vec<CostTerm>,
    ) -> Result<(), GroundError> {
        match e {
            Effect::And(es, _) => {
                for e in es {
                    self.effect(e, forall, conditions, rules, costs)?;
                }
            }
            Effect::Add(a) | Effect::Delete(a, _) => rules.push(EffectRule {
                vars: forall.clone(),
                condition: simplify(Form::And(conditions.clone())),
                add: matches!(e, Effect::Add(_)),
                atom: self.atom(a)?,
            }),
            Effect::Forall(vars, body, _) => {
                let ids = self.push_vars(vars);
                let depth = forall.len();
                forall.extend(&ids);
                let result = self.effect(body, forall, conditions, rules, costs);
                forall.truncate(depth);
                self.pop_vars(ids.len());
                result?;
            }
            Effect::When(c, body, _) => {
                let c = self.condition(c, true)?;
                conditions.push(c);
                let result = self.effect(body, forall, conditions, rules, costs);
                conditions.pop();
                result?;
            }
            Effect::IncreaseCost(value, span) => {
                if !forall.is_empty() || !conditions.is_empty() {
                    return Err(GroundError::Unsupported {
                        location: location(self.src, *span),
                        what: "a cost increase inside `when` or `forall`".into(),
                    });
                }
                costs.push(match value {
                    CostValue::Number(n, _) => CostTerm::Number(*n),
                    CostValue::Fluent(f) => CostTerm::Fluent(
                        f.name.text.clone(),
                        f.args
                            .iter()
                            .map(|t| self.arg(t))
                            .collect::<Result<_, _>>()?,
                        location(self.src, f.span),
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Flattens nested conjunctions and disjunctions and removes `true`/`false` parts.
pub(crate) fn simplify(f: Form) -> Form {
    match f {
        Form::And(parts) => {
            let mut out = Vec::new();
            for p in parts {
                match simplify(p) {
                    Form::True => {}
                    Form::False => return Form::False,
                    Form::And(inner) => out.extend(inner),
                    other => out.push(other),
                }
            }
            match out.len() {
                0 => Form::True,
                1 => out.pop().unwrap_or(Form::True),
                _ => Form::And(out),
            }
        }
        Form::Or(parts) => {
            let mut out = Vec::new();
            for p in parts {
                match simplify(p) {
                    Form::False => {}
                    Form::True => return Form::True,
                    Form::Or(inner) => out.extend(inner),
                    other => out.push(other),
                }
            }
            match out.len() {
                0 => Form::False,
                1 => out.pop().unwrap_or(Form::False),
                _ => Form::Or(out),
            }
        }
        Form::Eq(positive, a, b) if a == b => {
            if positive {
                Form::True
            } else {
                Form::False
            }
        }
        Form::Forall(vars, body) => match simplify(*body) {
            Form::True => Form::True,
            body => Form::Forall(vars, Box::new(body)),
        },
        Form::Exists(vars, body) => match simplify(*body) {
            Form::False => Form::False,
            body => Form::Exists(vars, Box::new(body)),
        },
        other => other,
    }
}

/// Splits a top-level conjunction, lifting existentials to join variables.
fn top_level(f: Form, bound: &mut Vec<u32>, out: &mut Vec<Form>) {
    match f {
        Form::And(parts) => parts.into_iter().for_each(|p| top_level(p, bound, out)),
        Form::Exists(vars, body) => {
            bound.extend(vars);
            top_level(*body, bound, out);
        }
        other => out.push(other),
    }
}

fn form_vars(f: &Form, out: &mut Vec<u32>) {
    let mut arg = |a: &Arg| {
        if let Arg::Var(v) = a
            && !out.contains(v)
        {
            out.push(*v);
        }
    };
    match f {
        Form::Lit(_, a) => a.args.iter().for_each(arg),
        Form::Eq(_, a, b) => {
            arg(a);
            arg(b);
        }
        _ => {}
    }
}

/// The variables of a literal or equality.
pub(crate) fn literal_vars(f: &Form) -> Vec<u32> {
    let mut out = Vec::new();
    form_vars(f, &mut out);
    out
}

/// Most schemas one action is split into by its top-level disjunctions.
const MAX_SPLIT: usize = 64;

impl Schema {
    /// Normalises one action of the domain. A precondition `A and (B or C)` becomes one
    /// schema per disjunct (`A and B`, `A and C`, up to [`MAX_SPLIT`] of them), so that
    /// the atoms inside a disjunct join with the others instead of being tested on every
    /// binding of `A` alone: that product can be far larger than the reachable actions.
    pub fn new(
        uni: &mut Universe,
        domain: &Domain,
        action: &Action,
    ) -> Result<Vec<Schema>, GroundError> {
        let mut b = FormBuilder::new(uni, &domain.source);
        let params = b.push_vars(&action.params);
        let pre = match &action.precondition {
            Some(c) => simplify(b.condition(c, true)?),
            None => Form::True,
        };
        let mut rules = Vec::new();
        let mut costs = Vec::new();
        if let Some(e) = &action.effect {
            b.effect(e, &mut Vec::new(), &mut Vec::new(), &mut rules, &mut costs)?;
        }
        Ok(split_schemas(
            b,
            &action.name.text,
            params,
            pre,
            rules,
            costs,
        ))
    }
}

impl Schema {
    /// Normalises one `:derived` rule of stratum `stratum`: its head's parameters are
    /// the schema's, its body the precondition, and adding the head its one effect.
    pub(crate) fn for_rule(
        uni: &mut Universe,
        domain: &Domain,
        rule: &DerivedRule,
        stratum: u32,
    ) -> Result<Vec<Schema>, GroundError> {
        let mut b = FormBuilder::new(uni, &domain.source);
        let params = b.push_vars(&rule.head.params);
        let pre = simplify(b.condition(&rule.condition, true)?);
        let head = LAtom {
            pred: b.uni.predicate(&rule.head.name, b.src)?,
            args: params.iter().map(|&v| Arg::Var(v)).collect(),
        };
        let effect = EffectRule {
            vars: Vec::new(),
            condition: Form::True,
            add: true,
            atom: head,
        };
        let name = rule.head.name.text.clone();
        let mut schemas = split_schemas(b, &name, params, pre, vec![effect], Vec::new());
        for s in &mut schemas {
            s.derives = Some(stratum);
        }
        Ok(schemas)
    }
}

/// The schemas of one action or rule: its precondition split on joinable top-level
/// disjunctions (see [`Schema::new`]), each with the same effects.
fn split_schemas(
    b: FormBuilder,
    name: &str,
    params: Vec<u32>,
    pre: Form,
    rules: Vec<EffectRule>,
    costs: Vec<CostTerm>,
) -> Vec<Schema> {
    {
        let mut bound = params.clone();
        let mut parts = Vec::new();
        top_level(pre, &mut bound, &mut parts);
        // Only a disjunction each of whose options has a positive atom to join on is
        // worth splitting; others would only duplicate the action.
        let joinable = |f: &Form| match f {
            Form::Or(options) => options.iter().all(|o| {
                let mut inner = Vec::new();
                top_level(o.clone(), &mut Vec::new(), &mut inner);
                inner.iter().any(|p| matches!(p, Form::Lit(true, _)))
            }),
            _ => false,
        };
        let (disjunctions, rest): (Vec<Form>, Vec<Form>) = parts.into_iter().partition(joinable);
        let splits = disjunctions.iter().try_fold(1usize, |n, d| match d {
            Form::Or(options) => n.checked_mul(options.len()).filter(|&n| n <= MAX_SPLIT),
            _ => Some(n),
        });
        let mut variants: Vec<(Vec<u32>, Vec<Form>)> = vec![(bound, rest)];
        match splits {
            Some(_) => {
                for d in disjunctions {
                    let Form::Or(options) = d else { continue };
                    let mut next = Vec::with_capacity(variants.len() * options.len());
                    for (bound, parts) in &variants {
                        for option in &options {
                            let mut bound = bound.clone();
                            let mut parts = parts.clone();
                            top_level(option.clone(), &mut bound, &mut parts);
                            next.push((bound, parts));
                        }
                    }
                    variants = next;
                }
            }
            None => variants[0].1.extend(disjunctions),
        }
        let template = Schema {
            name: name.to_string(),
            num_params: params.len(),
            var_types: b.var_types,
            var_names: b.var_names,
            num_bound: Vec::new(),
            join: Vec::new(),
            checks: Vec::new(),
            negative: Vec::new(),
            residual: Vec::new(),
            impossible: false,
            effects: rules,
            costs,
            derives: None,
        };
        let is_static = &b.uni.is_static;
        let mut schemas = Vec::with_capacity(variants.len());
        for (bound, parts) in variants {
            let mut schema = template.clone();
            schema.num_bound = bound;
            for part in parts {
                match part {
                    Form::True => {}
                    Form::False => schema.impossible = true,
                    Form::Lit(true, atom) => schema.join.push(atom),
                    Form::Lit(false, atom) if is_static[atom.pred as usize] => {
                        schema.checks.push(Form::Lit(false, atom));
                    }
                    Form::Lit(false, atom) => schema.negative.push(atom),
                    eq @ Form::Eq(..) => schema.checks.push(eq),
                    other => schema.residual.push(other),
                }
            }
            schemas.push(schema);
        }
        schemas
    }
}

impl Schema {
    /// A schema without precondition or effects that only provides variable types to
    /// formula grounding (used for the goal).
    pub(crate) fn formula_only(
        name: &str,
        var_types: Vec<usize>,
        var_names: Vec<String>,
    ) -> Schema {
        Schema {
            name: name.to_string(),
            num_params: 0,
            var_types,
            var_names,
            num_bound: Vec::new(),
            join: Vec::new(),
            checks: Vec::new(),
            negative: Vec::new(),
            residual: Vec::new(),
            impossible: true,
            effects: Vec::new(),
            costs: Vec::new(),
            derives: None,
        }
    }
}
