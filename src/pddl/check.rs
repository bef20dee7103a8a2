//! The checker: names, arities and types of a parsed domain and problem.
//!
//! It reports every unknown predicate, type, object, constant, function and variable,
//! every wrong number of arguments and every type mismatch, each with `file:line:column`
//! like the parser. The grounder and the validator rely on a checked task.

use std::collections::{HashMap, HashSet};

use super::syntax::{
    Action, Atom, Condition, CostValue, DerivedRule, Diagnostic, Diagnostics, Domain, Effect,
    FunctionTerm, Name, Problem, Signature, SourceFile, Term, TypedName,
};

/// The type hierarchy of a domain, with the implicit root `object`.
#[derive(Debug, Clone)]
pub struct TypeTable {
    /// Each declared type (and `object`) with all its ancestors, itself included.
    ancestors: HashMap<String, HashSet<String>>,
    /// Types in declaration order, `object` first.
    order: Vec<String>,
}

impl TypeTable {
    /// Builds the table; problems (unknown parents, cycles) are returned as diagnostics.
    pub fn new(domain: &Domain) -> (TypeTable, Vec<Diagnostic>) {
        let src = &domain.source;
        let mut diags = Vec::new();
        let mut parents: HashMap<String, Vec<String>> = HashMap::new();
        let mut order = vec!["object".to_string()];
        parents.insert("object".into(), Vec::new());
        for t in &domain.types {
            if t.name.text == "object" {
                continue;
            }
            if !parents.contains_key(&t.name.text) {
                order.push(t.name.text.clone());
            }
            parents
                .entry(t.name.text.clone())
                .or_default()
                .extend(t.types.iter().map(|p| p.text.clone()));
        }
        // A parent type that is not declared itself is taken as a subtype of `object`,
        // as IPC domains rely on.
        for t in &domain.types {
            for p in &t.types {
                if !parents.contains_key(&p.text) {
                    parents.insert(p.text.clone(), Vec::new());
                    order.push(p.text.clone());
                }
            }
        }
        let mut ancestors = HashMap::new();
        for t in &order {
            let mut seen: HashSet<String> = HashSet::new();
            let mut todo = vec![t.clone()];
            while let Some(x) = todo.pop() {
                if seen.insert(x.clone()) {
                    todo.extend(parents.get(&x).into_iter().flatten().cloned());
                }
            }
            seen.insert("object".into());
            ancestors.insert(t.clone(), seen);
        }
        for t in &domain.types {
            let is_cyclic = t.types.iter().any(|p| {
                p.text != "object"
                    && ancestors
                        .get(&p.text)
                        .is_some_and(|a| a.contains(&t.name.text))
            });
            if is_cyclic {
                diags.push(src.error(
                    t.name.span,
                    format!("type `{}` is its own ancestor", t.name.text),
                ));
            }
        }
        (TypeTable { ancestors, order }, diags)
    }

    /// True for declared types and `object`.
    pub fn contains(&self, name: &str) -> bool {
        self.ancestors.contains_key(name)
    }

    /// True when every object of type `sub` is also of type `sup`.
    pub(crate) fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        sup == "object" || self.ancestors.get(sub).is_some_and(|a| a.contains(sup))
    }

    /// True when an object typed `sub` (one of several for `either`) is of one of `sup`.
    pub(crate) fn fits(&self, sub: &[Name], sup: &[Name]) -> bool {
        sub.iter()
            .all(|s| sup.iter().any(|p| self.is_subtype(&s.text, &p.text)))
    }

    /// True when some object could have one of the types of `a` and one of `b`.
    pub(crate) fn overlaps(&self, a: &[Name], b: &[Name]) -> bool {
        a.iter().any(|x| {
            b.iter()
                .any(|y| self.is_subtype(&x.text, &y.text) || self.is_subtype(&y.text, &x.text))
        })
    }

    /// Types in declaration order, `object` first.
    pub fn names(&self) -> &[String] {
        &self.order
    }
}

/// Checks a domain and, when given, a problem for it. Returns every error found.
pub fn check(domain: &Domain, problem: Option<&Problem>) -> Result<(), Diagnostics> {
    let (types, mut diags) = TypeTable::new(domain);
    let mut checker = Checker {
        types,
        src: &domain.source,
        predicates: HashMap::new(),
        functions: HashMap::new(),
        constants: HashMap::new(),
        in_problem: false,
        diags: Vec::new(),
    };
    checker.domain(domain);
    diags.append(&mut checker.diags);
    if let Some(problem) = problem {
        checker.src = &problem.source;
        checker.in_problem = true;
        checker.problem(domain, problem);
        diags.append(&mut checker.diags);
    }
    if diags.is_empty() {
        Ok(())
    } else {
        Err(Diagnostics(diags))
    }
}

struct Checker<'a> {
    types: TypeTable,
    src: &'a SourceFile,
    predicates: HashMap<&'a str, &'a Signature>,
    functions: HashMap<&'a str, &'a Signature>,
    /// Constants, and in the problem also objects, with their types.
    constants: HashMap<&'a str, &'a [Name]>,
    in_problem: bool,
    diags: Vec<Diagnostic>,
}

/// Variables in scope with their types, innermost last.
type Scope<'a> = Vec<(&'a str, &'a [Name])>;

fn describe_types(types: &[Name]) -> String {
    match types {
        [t] => format!("`{t}`"),
        _ => {
            let names: Vec<&str> = types.iter().map(Name::as_str).collect();
            format!("`(either {})`", names.join(" "))
        }
    }
}

impl<'a> Checker<'a> {
    fn error(&mut self, name: &Name, message: String) {
        self.diags.push(self.src.error(name.span, message));
    }

    fn check_types(&mut self, types: &[Name]) {
        for t in types {
            if !self.types.contains(&t.text) {
                self.error(t, format!("unknown type `{}`", t.text));
            }
        }
    }

    fn declare<T>(&mut self, seen: &mut HashMap<&'a str, T>, name: &'a Name, value: T, kind: &str) {
        if seen.contains_key(name.text.as_str()) {
            self.error(name, format!("duplicate {kind} `{}`", name.text));
        } else {
            seen.insert(&name.text, value);
        }
    }

    fn domain(&mut self, domain: &'a Domain) {
        // A type may be listed in several `- parent` groups: it then has every one of
        // those parents (IPC domains rely on this, as Fast Downward's translator allows),
        // so a repeated type is no error; `TypeTable` merges the groups.
        let mut constants = HashMap::new();
        for c in &domain.constants {
            self.check_types(&c.types);
            self.declare(&mut constants, &c.name, c.types.as_slice(), "constant");
        }
        self.constants = constants;
        let mut predicates = HashMap::new();
        // Parameter names of declarations do not matter (IPC files repeat them).
        for p in &domain.predicates {
            for param in &p.params {
                self.check_types(&param.types);
            }
            self.declare(&mut predicates, &p.name, p, "predicate");
        }
        self.predicates = predicates;
        let mut functions = HashMap::new();
        for f in &domain.functions {
            for param in &f.params {
                self.check_types(&param.types);
            }
            self.declare(&mut functions, &f.name, f, "function");
        }
        self.functions = functions;
        let mut actions = HashMap::new();
        for a in &domain.actions {
            self.declare(&mut actions, &a.name, (), "action");
            self.action(a);
        }
        for rule in &domain.derived {
            self.derived_rule(rule);
        }
        for a in &domain.actions {
            if let Some(e) = &a.effect {
                self.no_derived_effect(domain, e);
            }
        }
    }

    fn derived_rule(&mut self, rule: &'a DerivedRule) {
        let head = &rule.head;
        match self.predicates.get(head.name.text.as_str()).copied() {
            None => self.error(
                &head.name,
                format!(
                    "derived predicate `{}` is not declared in `:predicates`",
                    head.name.text
                ),
            ),
            Some(sig) if sig.params.len() != head.params.len() => self.error(
                &head.name,
                format!(
                    "wrong number of parameters for derived predicate `{}`: declared with {}, found {}",
                    head.name.text,
                    sig.params.len(),
                    head.params.len()
                ),
            ),
            Some(_) => {}
        }
        self.params(&head.params);
        let mut scope: Scope = head
            .params
            .iter()
            .map(|p| (p.name.text.as_str(), p.types.as_slice()))
            .collect();
        self.condition(&rule.condition, &mut scope);
    }

    fn no_derived_effect(&mut self, domain: &Domain, e: &Effect) {
        match e {
            Effect::And(es, _) => es.iter().for_each(|e| self.no_derived_effect(domain, e)),
            Effect::Add(a) | Effect::Delete(a, _) if domain.is_derived(&a.predicate.text) => self
                .error(
                    &a.predicate,
                    format!(
                        "`{}` is a derived predicate: actions cannot change it",
                        a.predicate.text
                    ),
                ),
            Effect::Forall(_, body, _) | Effect::When(_, body, _) => {
                self.no_derived_effect(domain, body)
            }
            _ => {}
        }
    }

    fn params(&mut self, params: &'a [TypedName]) {
        let mut seen = HashMap::new();
        for p in params {
            self.check_types(&p.types);
            self.declare(&mut seen, &p.name, (), "parameter");
        }
    }

    fn action(&mut self, action: &'a Action) {
        self.params(&action.params);
        let mut scope: Scope = action
            .params
            .iter()
            .map(|p| (p.name.text.as_str(), p.types.as_slice()))
            .collect();
        if let Some(pre) = &action.precondition {
            self.condition(pre, &mut scope);
        }
        if let Some(eff) = &action.effect {
            self.effect(eff, &mut scope);
        }
    }

    fn push_vars(&mut self, vars: &'a [TypedName], scope: &mut Scope<'a>) {
        self.params(vars);
        scope.extend(
            vars.iter()
                .map(|v| (v.name.text.as_str(), v.types.as_slice())),
        );
    }

    fn condition(&mut self, c: &'a Condition, scope: &mut Scope<'a>) {
        match c {
            Condition::Atom(a) => self.atom(a, scope),
            Condition::Equal(a, b, _) => {
                self.term_types(a, scope);
                self.term_types(b, scope);
            }
            Condition::Not(c, _) => self.condition(c, scope),
            Condition::And(cs, _) | Condition::Or(cs, _) => {
                for c in cs {
                    self.condition(c, scope);
                }
            }
            Condition::Imply(a, b, _) => {
                self.condition(a, scope);
                self.condition(b, scope);
            }
            Condition::Exists(vars, body, _) | Condition::Forall(vars, body, _) => {
                let depth = scope.len();
                self.push_vars(vars, scope);
                self.condition(body, scope);
                scope.truncate(depth);
            }
        }
    }

    fn effect(&mut self, e: &'a Effect, scope: &mut Scope<'a>) {
        match e {
            Effect::And(es, _) => {
                for e in es {
                    self.effect(e, scope);
                }
            }
            Effect::Add(a) | Effect::Delete(a, _) => self.atom(a, scope),
            Effect::Forall(vars, body, _) => {
                let depth = scope.len();
                self.push_vars(vars, scope);
                self.effect(body, scope);
                scope.truncate(depth);
            }
            Effect::When(c, body, _) => {
                self.condition(c, scope);
                self.effect(body, scope);
            }
            Effect::IncreaseCost(CostValue::Fluent(f), _) => self.function_term(f, scope),
            Effect::IncreaseCost(CostValue::Number(..), _) => {}
        }
    }

    /// The types of a term, or `None` (after reporting) when it is unknown.
    fn term_types(&mut self, t: &Term, scope: &Scope<'a>) -> Option<&'a [Name]> {
        match t {
            Term::Variable(v) => {
                let found = scope
                    .iter()
                    .rev()
                    .find(|(n, _)| *n == v.text)
                    .map(|(_, t)| *t);
                if found.is_none() {
                    self.error(v, format!("unknown variable `{}`", v.text));
                }
                found
            }
            Term::Constant(c) => {
                let found = self.constants.get(c.text.as_str()).copied();
                if found.is_none() {
                    let kind = if self.in_problem {
                        "object"
                    } else {
                        "constant"
                    };
                    self.error(c, format!("unknown {kind} `{}`", c.text));
                }
                found
            }
        }
    }

    fn arguments(
        &mut self,
        what: &Name,
        params: &'a [TypedName],
        args: &[Term],
        scope: &Scope<'a>,
        span_name: &Name,
    ) {
        if params.len() != args.len() {
            self.error(
                span_name,
                format!(
                    "wrong number of arguments for `{}`: expected {}, found {}",
                    what.text,
                    params.len(),
                    args.len()
                ),
            );
        }
        for (i, (param, arg)) in params.iter().zip(args).enumerate() {
            let Some(types) = self.term_types(arg, scope) else {
                continue;
            };
            let ok = match arg {
                Term::Variable(_) => self.types.overlaps(types, &param.types),
                Term::Constant(_) => self.types.fits(types, &param.types),
            };
            if !ok {
                self.error(
                    arg.name(),
                    format!(
                        "type mismatch: argument {} of `{}` must be of type {}, found `{}` of type {}",
                        i + 1,
                        what.text,
                        describe_types(&param.types),
                        arg,
                        describe_types(types)
                    ),
                );
            }
        }
        for arg in args.iter().skip(params.len()) {
            self.term_types(arg, scope);
        }
    }

    fn atom(&mut self, a: &Atom, scope: &Scope<'a>) {
        match self.predicates.get(a.predicate.text.as_str()).copied() {
            Some(sig) => self.arguments(&a.predicate, &sig.params, &a.args, scope, &a.predicate),
            None => {
                self.error(
                    &a.predicate,
                    format!("unknown predicate `{}`", a.predicate.text),
                );
                for arg in &a.args {
                    self.term_types(arg, scope);
                }
            }
        }
    }

    fn function_term(&mut self, f: &FunctionTerm, scope: &Scope<'a>) {
        match self.functions.get(f.name.text.as_str()).copied() {
            Some(sig) => self.arguments(&f.name, &sig.params, &f.args, scope, &f.name),
            None => self.error(&f.name, format!("unknown function `{}`", f.name.text)),
        }
    }

    fn problem(&mut self, domain: &'a Domain, problem: &'a Problem) {
        if problem.domain_name.text != domain.name.text {
            self.error(
                &problem.domain_name,
                format!(
                    "expected domain `{}`, found `{}`",
                    domain.name.text, problem.domain_name.text
                ),
            );
        }
        let mut objects: HashMap<&str, ()> = HashMap::new();
        for o in &problem.objects {
            self.check_types(&o.types);
            self.declare(&mut objects, &o.name, (), "object");
            match self.constants.get(o.name.text.as_str()) {
                Some(types) if !self.types.fits(&o.types, types) => self.error(
                    &o.name,
                    format!(
                        "object `{}` is also a domain constant of another type",
                        o.name.text
                    ),
                ),
                Some(_) => {}
                None => {
                    self.constants.insert(&o.name.text, &o.types);
                }
            }
        }
        let scope: Scope = Vec::new();
        for atom in &problem.init {
            self.atom(atom, &scope);
            if domain.is_derived(&atom.predicate.text) {
                self.error(
                    &atom.predicate,
                    format!(
                        "`{}` is a derived predicate: the initial state cannot state it",
                        atom.predicate.text
                    ),
                );
            }
        }
        let stated_true: HashSet<String> = problem.init.iter().map(|a| a.to_string()).collect();
        for atom in &problem.negative_init {
            self.atom(atom, &scope);
            if stated_true.contains(&atom.to_string()) {
                self.error(
                    &atom.predicate,
                    format!("the initial state states {atom} both true and false"),
                );
            }
        }
        for v in &problem.fluent_values {
            self.function_term(&v.function, &scope);
        }
        let mut scope = scope;
        self.condition(&problem.goal, &mut scope);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::syntax::{parse_domain, parse_problem};

    const DOMAIN: &str = "(define (domain g)
  (:requirements :typing)
  (:types room ball - thing gripper)
  (:constants left - gripper)
  (:predicates (at ?b - thing ?r - room) (free ?g - gripper))
  (:action pick :parameters (?b - ball ?r - room)
    :precondition (and (at ?b ?r) (free left))
    :effect (not (free left))))";

    fn errors(domain: &str, problem: Option<&str>) -> Vec<String> {
        let d = parse_domain(domain, "d.pddl").unwrap();
        let p = problem.map(|p| parse_problem(p, "p.pddl").unwrap());
        match check(&d, p.as_ref()) {
            Ok(()) => Vec::new(),
            Err(diags) => diags.headlines(),
        }
    }

    #[test]
    fn a_well_formed_domain_and_problem_pass() {
        let problem = "(define (problem p) (:domain g) (:objects r1 - room b1 - ball)
            (:init (at b1 r1) (free left)) (:goal (forall (?b - ball) (at ?b r1))))";
        assert_eq!(errors(DOMAIN, Some(problem)), Vec::<String>::new());
    }

    #[test]
    fn type_table_knows_subtypes() {
        let d = parse_domain(DOMAIN, "d.pddl").unwrap();
        let (types, diags) = TypeTable::new(&d);
        assert!(diags.is_empty());
        assert!(types.is_subtype("ball", "thing"));
        assert!(types.is_subtype("ball", "object"));
        assert!(!types.is_subtype("thing", "ball"));
        assert!(!types.is_subtype("gripper", "thing"));
        assert_eq!(
            types.names(),
            ["object", "room", "ball", "gripper", "thing"]
        );
    }

    #[test]
    fn unknown_names_arity_and_types_are_reported_with_locations() {
        let bad = DOMAIN
            .replace("(free left))\n", "(free ?g) (at ?r ?b) (hold ?b))\n")
            .replace("(not (free left))", "(not (free left right))");
        assert_eq!(
            errors(&bad, None),
            vec![
                "d.pddl:7:41: error: unknown variable `?g`",
                "d.pddl:7:52: error: type mismatch: argument 2 of `at` must be of type `room`, found `?b` of type `ball`",
                "d.pddl:7:57: error: unknown predicate `hold`",
                "d.pddl:8:19: error: wrong number of arguments for `free`: expected 1, found 2",
                "d.pddl:8:29: error: unknown constant `right`",
            ]
        );
    }

    #[test]
    fn problem_errors_point_into_the_problem_file() {
        let problem = "(define (problem p) (:domain h) (:objects r1 - room b1 - ball)
(:init (at b1 b1) (free b2)) (:goal (at b1 r1)))";
        assert_eq!(
            errors(DOMAIN, Some(problem)),
            vec![
                "p.pddl:1:30: error: expected domain `g`, found `h`",
                "p.pddl:2:15: error: type mismatch: argument 2 of `at` must be of type `room`, found `b1` of type `ball`",
                "p.pddl:2:25: error: unknown object `b2`",
            ]
        );
    }

    #[test]
    fn a_type_listed_under_two_parents_has_both() {
        let d = "(define (domain d) (:types place zone - object zone box - surface)
            (:predicates (on ?x - surface) (in ?x - place))
            (:action a :parameters (?z - zone) :precondition (on ?z) :effect (not (on ?z))))";
        assert_eq!(errors(d, None), Vec::<String>::new());
        let parsed = parse_domain(d, "d.pddl").unwrap();
        let (types, diags) = TypeTable::new(&parsed);
        assert!(diags.is_empty());
        assert!(types.is_subtype("zone", "surface"));
        assert!(types.is_subtype("zone", "object"));
        assert!(types.is_subtype("box", "surface"));
        assert!(!types.is_subtype("box", "place"));
        assert!(!types.is_subtype("zone", "place"));
        assert!(!types.is_subtype("surface", "zone"));
    }

    #[test]
    fn negative_initial_atoms_are_checked_and_may_not_contradict() {
        let problem = "(define (problem p) (:domain g) (:objects r1 - room b1 - ball)
(:init (at b1 r1) (not (free left)) (not (at b1 r1)) (not (lost b1))) (:goal (at b1 r1)))";
        assert_eq!(
            errors(DOMAIN, Some(problem)),
            vec![
                "p.pddl:2:43: error: the initial state states (at b1 r1) both true and false",
                "p.pddl:2:60: error: unknown predicate `lost`",
            ]
        );
    }

    #[test]
    fn derived_predicates_are_checked_like_conditions() {
        let d = "(define (domain d) (:requirements :derived-predicates)
  (:predicates (edge ?x ?y) (path ?x ?y) (lit ?x))
  (:derived (path ?x ?y) (or (edge ?x ?y) (exists (?z) (and (edge ?x ?z) (path ?z ?y)))))
  (:derived (dark ?x) (not (lit ?x)))
  (:derived (lit ?x ?y) (edge ?x ?q))
  (:action a :parameters (?x) :precondition (path ?x ?x) :effect (and (lit ?x) (path ?x ?x))))";
        assert_eq!(
            errors(d, None),
            vec![
                "d.pddl:4:14: error: derived predicate `dark` is not declared in `:predicates`",
                "d.pddl:5:14: error: wrong number of parameters for derived predicate `lit`: declared with 1, found 2",
                "d.pddl:5:34: error: unknown variable `?q`",
                // `lit` is the head of the (faulty) third rule, so it counts as derived too.
                "d.pddl:6:72: error: `lit` is a derived predicate: actions cannot change it",
                "d.pddl:6:81: error: `path` is a derived predicate: actions cannot change it",
            ]
        );
        let parsed = parse_domain(d, "d.pddl").unwrap();
        assert_eq!(parsed.derived.len(), 3);
        assert!(parsed.is_derived("path"));
        assert!(!parsed.is_derived("edge"));
    }

    #[test]
    fn unknown_types_and_duplicates_are_reported() {
        let d = "(define (domain d) (:types a - b) (:predicates (p ?x - c) (p ?y)))";
        assert_eq!(
            errors(d, None),
            vec![
                "d.pddl:1:56: error: unknown type `c`",
                "d.pddl:1:60: error: duplicate predicate `p`",
            ]
        );
    }
}
