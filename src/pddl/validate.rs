//! The plan validator. It works on the lifted domain, independently of the grounder:
//! each step's action must exist, take objects of the right types and have its
//! precondition hold; effects are applied with PDDL semantics (conditions read the old
//! state, adds win over deletes); at the end the goal must hold. Derived predicates
//! are evaluated from the lifted rules on every state, stratum by stratum.

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::rc::Rc;

use super::check::{TypeTable, check};
use super::derived::stratify;
use super::ground::GroundAtom;
use super::plan::PlanStep;
use super::syntax::{
    Action, Atom, Condition, CostValue, DerivedRule, Domain, Effect, Name, Problem, Term, TypedName,
};

/// A plan that reaches the goal, with its cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ValidPlan {
    /// Sum of action costs under the metric, or the number of steps without one.
    pub cost: u64,
    /// True when the problem minimises `(total-cost)`.
    pub general_cost: bool,
}

/// What is wrong with a plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reason {
    /// The domain or problem does not pass the checker (rendered diagnostics).
    InvalidTask(String),
    UnknownAction,
    WrongArity {
        expected: usize,
        found: usize,
    },
    UnknownObject(String),
    WrongType {
        object: String,
        expected: String,
    },
    /// The first precondition literal (or sub-formula) that does not hold.
    Unmet(String),
    /// A cost fluent without a value in `:init`.
    UndefinedFluent(String),
    /// The first goal literal (or sub-formula) that does not hold after the last step.
    GoalUnmet(String),
}

/// The first failing step (or the goal), the action as written and the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ValidationFailure {
    /// 0-based index of the failing step; `None` when the steps apply but the goal fails.
    pub step: Option<usize>,
    /// The step as `(action arg ...)`, empty for a goal failure.
    pub action: String,
    pub reason: Reason,
}

impl fmt::Display for ValidationFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(step) = self.step {
            write!(f, "step {} {}: ", step + 1, self.action)?;
        }
        match &self.reason {
            Reason::InvalidTask(d) => write!(f, "the domain or problem is invalid:\n{d}"),
            Reason::UnknownAction => write!(f, "unknown action"),
            Reason::WrongArity { expected, found } => {
                write!(
                    f,
                    "wrong number of arguments: expected {expected}, found {found}"
                )
            }
            Reason::UnknownObject(o) => write!(f, "unknown object `{o}`"),
            Reason::WrongType { object, expected } => {
                write!(f, "object `{object}` is not of type {expected}")
            }
            Reason::Unmet(p) => write!(f, "precondition {p} does not hold"),
            Reason::UndefinedFluent(t) => write!(f, "the action cost {t} has no value in `:init`"),
            Reason::GoalUnmet(g) => write!(f, "after the last step the goal {g} does not hold"),
        }
    }
}

impl std::error::Error for ValidationFailure {}

struct World<'a> {
    types: TypeTable,
    /// Every object (constants included) with its declared types.
    objects: Vec<(&'a str, &'a [Name])>,
    fluents: HashMap<(String, Vec<String>), u32>,
    members_cache: RefCell<HashMap<Vec<String>, Rc<[String]>>>,
}

type Binding<'a> = Vec<(&'a str, String)>;

fn lookup<'b>(binding: &'b Binding, t: &'b Term) -> &'b str {
    match t {
        Term::Variable(v) => binding
            .iter()
            .rev()
            .find(|(n, _)| *n == v.text)
            .map_or(v.text.as_str(), |(_, o)| o.as_str()),
        Term::Constant(c) => &c.text,
    }
}

fn ground_atom(a: &Atom, binding: &Binding) -> GroundAtom {
    GroundAtom {
        predicate: a.predicate.text.clone(),
        args: a
            .args
            .iter()
            .map(|t| lookup(binding, t).to_string())
            .collect(),
    }
}

/// The condition with bound variables replaced by their objects.
fn print(c: &Condition, binding: &Binding) -> String {
    let list = |head: &str, parts: &[Condition]| {
        let inner: Vec<String> = parts.iter().map(|p| print(p, binding)).collect();
        format!("({head} {})", inner.join(" "))
    };
    match c {
        Condition::Atom(a) => ground_atom(a, binding).to_string(),
        Condition::Equal(a, b, _) => format!("(= {} {})", lookup(binding, a), lookup(binding, b)),
        Condition::Not(inner, _) => format!("(not {})", print(inner, binding)),
        Condition::And(parts, _) => list("and", parts),
        Condition::Or(parts, _) => list("or", parts),
        Condition::Imply(a, b, _) => format!("(imply {} {})", print(a, binding), print(b, binding)),
        Condition::Exists(..) | Condition::Forall(..) => {
            // Quantified variables stay as written; bound outer ones are replaced.
            let text = c.to_string();
            binding
                .iter()
                .fold(text, |t, (var, obj)| replace_var(&t, var, obj))
        }
    }
}

fn replace_var(text: &str, var: &str, obj: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find(var) {
        let end = i + var.len();
        let boundary = rest[end..]
            .chars()
            .next()
            .is_none_or(|c| c == ' ' || c == ')');
        out.push_str(&rest[..i]);
        out.push_str(if boundary { obj } else { var });
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

impl<'a> World<'a> {
    /// The objects of `types`, computed once per type list: rule bodies are evaluated
    /// for every binding of every state, and each quantifier asks again.
    fn members(&self, types: &[Name]) -> Rc<[String]> {
        let key: Vec<String> = types.iter().map(|t| t.text.clone()).collect();
        if let Some(found) = self.members_cache.borrow().get(&key) {
            return Rc::clone(found);
        }
        let members: Rc<[String]> = self
            .objects
            .iter()
            .filter(|(_, ot)| self.types.fits(ot, types))
            .map(|(o, _)| o.to_string())
            .collect();
        self.members_cache
            .borrow_mut()
            .insert(key, Rc::clone(&members));
        members
    }

    fn holds(
        &self,
        c: &'a Condition,
        state: &HashSet<GroundAtom>,
        binding: &mut Binding<'a>,
    ) -> bool {
        match c {
            Condition::Atom(a) => state.contains(&ground_atom(a, binding)),
            Condition::Equal(a, b, _) => lookup(binding, a) == lookup(binding, b),
            Condition::Not(inner, _) => !self.holds(inner, state, binding),
            Condition::And(parts, _) => parts.iter().all(|p| self.holds(p, state, binding)),
            Condition::Or(parts, _) => parts.iter().any(|p| self.holds(p, state, binding)),
            Condition::Imply(a, b, _) => {
                !self.holds(a, state, binding) || self.holds(b, state, binding)
            }
            Condition::Exists(vars, body, _) => self.quantified(vars, body, state, binding, true),
            Condition::Forall(vars, body, _) => self.quantified(vars, body, state, binding, false),
        }
    }

    /// `exists` (`any` true) or `forall` over the objects of the variables' types.
    fn quantified(
        &self,
        vars: &'a [TypedName],
        body: &'a Condition,
        state: &HashSet<GroundAtom>,
        binding: &mut Binding<'a>,
        any: bool,
    ) -> bool {
        let Some((first, rest)) = vars.split_first() else {
            return self.holds(body, state, binding);
        };
        for obj in self.members(&first.types).iter() {
            binding.push((&first.name.text, obj.clone()));
            let value = self.quantified(rest, body, state, binding, any);
            binding.pop();
            if value == any {
                return any;
            }
        }
        !any
    }

    /// The first part of `c` that does not hold: a literal inside conjunctions,
    /// otherwise the smallest enclosing formula.
    fn first_unmet(
        &self,
        c: &'a Condition,
        state: &HashSet<GroundAtom>,
        binding: &mut Binding<'a>,
    ) -> Option<String> {
        if let Condition::And(parts, _) = c {
            return parts
                .iter()
                .find_map(|p| self.first_unmet(p, state, binding));
        }
        if let Condition::Forall(vars, body, _) = c
            && vars.len() == 1
        {
            for obj in self.members(&vars[0].types).iter() {
                binding.push((&vars[0].name.text, obj.clone()));
                let unmet = self.first_unmet(body, state, binding);
                binding.pop();
                if unmet.is_some() {
                    return unmet;
                }
            }
            return None;
        }
        (!self.holds(c, state, binding)).then(|| print(c, binding))
    }

    fn effects(
        &self,
        e: &'a Effect,
        state: &HashSet<GroundAtom>,
        binding: &mut Binding<'a>,
        adds: &mut Vec<GroundAtom>,
        deletes: &mut Vec<GroundAtom>,
        cost: &mut u64,
    ) -> Result<(), Reason> {
        match e {
            Effect::And(es, _) => {
                for e in es {
                    self.effects(e, state, binding, adds, deletes, cost)?;
                }
            }
            Effect::Add(a) => adds.push(ground_atom(a, binding)),
            Effect::Delete(a, _) => deletes.push(ground_atom(a, binding)),
            Effect::Forall(vars, body, _) => {
                self.forall_effects(vars, body, state, binding, adds, deletes, cost)?;
            }
            Effect::When(c, body, _) => {
                if self.holds(c, state, binding) {
                    self.effects(body, state, binding, adds, deletes, cost)?;
                }
            }
            Effect::IncreaseCost(CostValue::Number(n, _), _) => *cost += u64::from(*n),
            Effect::IncreaseCost(CostValue::Fluent(f), _) => {
                let args: Vec<String> = f
                    .args
                    .iter()
                    .map(|t| lookup(binding, t).to_string())
                    .collect();
                let key = (f.name.text.clone(), args);
                match self.fluents.get(&key) {
                    Some(v) => *cost += u64::from(*v),
                    None => {
                        let mut term = format!("({}", key.0);
                        for a in &key.1 {
                            term.push(' ');
                            term.push_str(a);
                        }
                        term.push(')');
                        return Err(Reason::UndefinedFluent(term));
                    }
                }
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn forall_effects(
        &self,
        vars: &'a [TypedName],
        body: &'a Effect,
        state: &HashSet<GroundAtom>,
        binding: &mut Binding<'a>,
        adds: &mut Vec<GroundAtom>,
        deletes: &mut Vec<GroundAtom>,
        cost: &mut u64,
    ) -> Result<(), Reason> {
        let Some((first, rest)) = vars.split_first() else {
            return self.effects(body, state, binding, adds, deletes, cost);
        };
        for obj in self.members(&first.types).iter() {
            binding.push((&first.name.text, obj.clone()));
            let result = self.forall_effects(rest, body, state, binding, adds, deletes, cost);
            binding.pop();
            result?;
        }
        Ok(())
    }

    /// `basic` together with every derived atom the rules derive from it. Each stratum
    /// is iterated to its fixpoint, trying every typed binding of each rule's head.
    fn with_derived(
        &self,
        strata: &[Vec<&'a DerivedRule>],
        basic: &HashSet<GroundAtom>,
    ) -> HashSet<GroundAtom> {
        let mut state = basic.clone();
        for rules in strata {
            let heads: Vec<(&'a DerivedRule, Vec<Binding<'a>>)> = rules
                .iter()
                .map(|rule| (*rule, self.bindings(&rule.head.params)))
                .collect();
            let mut changed = true;
            while changed {
                changed = false;
                for (rule, bindings) in &heads {
                    for binding in bindings {
                        let atom = GroundAtom {
                            predicate: rule.head.name.text.clone(),
                            args: binding.iter().map(|(_, o)| o.clone()).collect(),
                        };
                        if state.contains(&atom) {
                            continue;
                        }
                        let mut binding = binding.clone();
                        if self.holds(&rule.condition, &state, &mut binding) {
                            state.insert(atom);
                            changed = true;
                        }
                    }
                }
            }
        }
        state
    }

    /// Every binding of `params` to objects of their types.
    fn bindings(&self, params: &'a [TypedName]) -> Vec<Binding<'a>> {
        let mut out: Vec<Binding<'a>> = vec![Vec::new()];
        for p in params {
            let members = self.members(&p.types);
            out = out
                .into_iter()
                .flat_map(|b| {
                    members.iter().map(move |o| {
                        let mut b = b.clone();
                        b.push((p.name.text.as_str(), o.clone()));
                        b
                    })
                })
                .collect();
        }
        out
    }

    fn bind(&self, action: &'a Action, step: &PlanStep) -> Result<Binding<'a>, Reason> {
        if action.params.len() != step.args.len() {
            return Err(Reason::WrongArity {
                expected: action.params.len(),
                found: step.args.len(),
            });
        }
        let mut binding = Vec::new();
        for (param, arg) in action.params.iter().zip(&step.args) {
            let Some((_, types)) = self.objects.iter().find(|(o, _)| o == arg) else {
                return Err(Reason::UnknownObject(arg.clone()));
            };
            if !self.types.fits(types, &param.types) {
                let expected: Vec<&str> = param.types.iter().map(Name::as_str).collect();
                return Err(Reason::WrongType {
                    object: arg.clone(),
                    expected: format!("`{}`", expected.join("` or `")),
                });
            }
            binding.push((param.name.text.as_str(), arg.clone()));
        }
        Ok(binding)
    }
}

/// Checks `steps` against the lifted domain and problem: every step applicable in turn,
/// the goal true at the end.
pub fn validate(
    domain: &Domain,
    problem: &Problem,
    steps: &[PlanStep],
) -> Result<ValidPlan, ValidationFailure> {
    let fail = |step: Option<usize>, action: String, reason: Reason| ValidationFailure {
        step,
        action,
        reason,
    };
    check(domain, Some(problem))
        .map_err(|d| fail(None, String::new(), Reason::InvalidTask(d.to_string())))?;
    let strata: Vec<Vec<&DerivedRule>> = stratify(domain)
        .map_err(|e| fail(None, String::new(), Reason::InvalidTask(e.to_string())))?
        .rules
        .iter()
        .map(|rules| rules.iter().map(|&r| &domain.derived[r]).collect())
        .collect();
    let (types, _) = TypeTable::new(domain);
    let mut objects: Vec<(&str, &[Name])> = Vec::new();
    for o in domain.constants.iter().chain(&problem.objects) {
        if !objects.iter().any(|(n, _)| *n == o.name.text) {
            objects.push((&o.name.text, &o.types));
        }
    }
    let fluents = problem
        .fluent_values
        .iter()
        .map(|v| {
            let args = v
                .function
                .args
                .iter()
                .map(|t| t.name().text.clone())
                .collect();
            ((v.function.name.text.clone(), args), v.value)
        })
        .collect();
    let world = World {
        types,
        objects,
        fluents,
        members_cache: RefCell::new(HashMap::new()),
    };
    let mut basic: HashSet<GroundAtom> = problem
        .init
        .iter()
        .map(|a| ground_atom(a, &Vec::new()))
        .collect();
    let mut state = world.with_derived(&strata, &basic);
    let general_cost = problem.metric.is_some();
    let mut total = 0u64;
    for (i, step) in steps.iter().enumerate() {
        let text = step.to_string();
        let Some(action) = domain.action(&step.action) else {
            return Err(fail(Some(i), text, Reason::UnknownAction));
        };
        let mut binding = world
            .bind(action, step)
            .map_err(|r| fail(Some(i), text.clone(), r))?;
        if let Some(pre) = &action.precondition
            && let Some(unmet) = world.first_unmet(pre, &state, &mut binding)
        {
            return Err(fail(Some(i), text, Reason::Unmet(unmet)));
        }
        let (mut adds, mut deletes, mut cost) = (Vec::new(), Vec::new(), 0u64);
        if let Some(effect) = &action.effect {
            world
                .effects(
                    effect,
                    &state,
                    &mut binding,
                    &mut adds,
                    &mut deletes,
                    &mut cost,
                )
                .map_err(|r| fail(Some(i), text.clone(), r))?;
        }
        for d in deletes {
            basic.remove(&d);
        }
        basic.extend(adds);
        state = world.with_derived(&strata, &basic);
        total += if general_cost { cost } else { 1 };
    }
    if let Some(unmet) = world.first_unmet(&problem.goal, &state, &mut Vec::new()) {
        return Err(fail(None, String::new(), Reason::GoalUnmet(unmet)));
    }
    Ok(ValidPlan {
        cost: total,
        general_cost,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::syntax::{parse_domain, parse_problem};

    const DOMAIN: &str = "(define (domain g) (:requirements :adl :action-costs)
      (:types room ball)
      (:predicates (robot ?r - room) (at ?b - ball ?r - room) (holding ?b - ball) (free))
      (:functions (total-cost) - number (dist ?a ?b - room) - number)
      (:action move :parameters (?a ?b - room) :precondition (and (robot ?a) (not (= ?a ?b)))
        :effect (and (robot ?b) (not (robot ?a)) (increase (total-cost) (dist ?a ?b))
                     (forall (?x - ball) (when (holding ?x) (and (at ?x ?b) (not (at ?x ?a)))))))
      (:action pick :parameters (?x - ball ?r - room) :precondition (and (free) (robot ?r) (at ?x ?r))
        :effect (and (holding ?x) (not (free)) (increase (total-cost) 1))))";
    const PROBLEM: &str = "(define (problem p) (:domain g) (:objects r1 r2 - room b - ball)
      (:init (robot r1) (at b r1) (free) (= (dist r1 r2) 4) (= (dist r2 r1) 3))
      (:goal (and (at b r2) (forall (?r - room) (imply (robot ?r) (= ?r r1)))))
      (:metric minimize (total-cost)))";

    /// Validates `steps` (each `name arg...`) on the domain and problem texts.
    fn validate_texts(
        domain: &str,
        problem: &str,
        steps: &[&str],
    ) -> Result<ValidPlan, ValidationFailure> {
        let d = parse_domain(domain, "d.pddl").unwrap();
        let p = parse_problem(problem, "p.pddl").unwrap();
        let steps: Vec<PlanStep> = steps
            .iter()
            .map(|s| {
                let words: Vec<&str> = s.split_whitespace().collect();
                PlanStep::new(words[0], &words[1..])
            })
            .collect();
        validate(&d, &p, &steps)
    }

    fn run(steps: &[&str]) -> Result<ValidPlan, ValidationFailure> {
        validate_texts(DOMAIN, PROBLEM, steps)
    }

    #[test]
    fn a_valid_plan_with_conditional_effects_and_fluent_costs() {
        let ok = run(&["pick b r1", "move r1 r2", "move r2 r1"]);
        // conditional effect: b travels with the robot; the goal wants b in r2 but the
        // robot back in r1, which this plan breaks by bringing b back as well.
        let err = ok.unwrap_err();
        assert_eq!(err.step, None);
        assert_eq!(
            err.to_string(),
            "after the last step the goal (at b r2) does not hold"
        );
        let d = parse_domain(DOMAIN, "d.pddl").unwrap();
        let p = parse_problem(&PROBLEM.replace("(at b r2)", "(at b r1)"), "p.pddl").unwrap();
        let steps = [
            PlanStep::new("pick", &["b", "r1"]),
            PlanStep::new("move", &["r1", "r2"]),
            PlanStep::new("move", &["r2", "r1"]),
        ];
        assert_eq!(
            validate(&d, &p, &steps),
            Ok(ValidPlan {
                cost: 8,
                general_cost: true
            })
        );
    }

    #[test]
    fn names_the_first_failing_step_and_precondition() {
        let err = run(&["move r1 r2", "pick b r2"]).unwrap_err();
        assert_eq!(err.step, Some(1));
        assert_eq!(err.reason, Reason::Unmet("(at b r2)".into()));
        assert_eq!(
            err.to_string(),
            "step 2 (pick b r2): precondition (at b r2) does not hold"
        );
        let err = run(&["move r1 r1"]).unwrap_err();
        assert_eq!(err.reason, Reason::Unmet("(not (= r1 r1))".into()));
        let err = run(&["fly r1"]).unwrap_err();
        assert_eq!(err.to_string(), "step 1 (fly r1): unknown action");
        let err = run(&["move r1"]).unwrap_err();
        assert_eq!(
            err.reason,
            Reason::WrongArity {
                expected: 2,
                found: 1
            }
        );
        let err = run(&["move r1 b"]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "step 1 (move r1 b): object `b` is not of type `room`"
        );
        let err = run(&["move r1 r9"]).unwrap_err();
        assert_eq!(err.reason, Reason::UnknownObject("r9".into()));
    }

    #[test]
    fn goal_failures_print_the_unmet_literal() {
        let err = run(&["pick b r1", "move r1 r2"]).unwrap_err();
        assert_eq!(
            err.reason,
            Reason::GoalUnmet("(imply (robot r2) (= r2 r1))".into())
        );
    }

    const REACH: &str = "(define (domain reach) (:requirements :adl :derived-predicates)
      (:constants a)
      (:predicates (edge ?x ?y) (spare ?x ?y) (path ?x ?y) (cut ?x) (home ?x) (visited ?x))
      (:derived (path ?x ?y) (or (edge ?x ?y) (exists (?z) (and (edge ?x ?z) (path ?z ?y)))))
      (:derived (cut ?x) (not (exists (?h) (and (home ?h) (path ?h ?x)))))
      (:action link :parameters (?x ?y) :precondition (spare ?x ?y)
        :effect (and (edge ?x ?y) (not (spare ?x ?y))))
      (:action visit :parameters (?x) :precondition (and (path a ?x) (not (cut ?x)))
        :effect (visited ?x)))";
    const REACH_PROBLEM: &str = "(define (problem p) (:domain reach) (:objects b c)
      (:init (home a) (edge a b) (spare b c))
      (:goal (visited c)))";

    fn run_reach(steps: &[&str]) -> Result<ValidPlan, ValidationFailure> {
        validate_texts(REACH, REACH_PROBLEM, steps)
    }

    #[test]
    fn a_precondition_on_a_derived_fact_that_does_not_hold_fails_the_step() {
        let err = run_reach(&["visit c"]).unwrap_err();
        assert_eq!(err.step, Some(0));
        assert_eq!(err.reason, Reason::Unmet("(path a c)".into()));
        // (path a b) is derived from the edge alone, so visiting b applies.
        let err = run_reach(&["visit b"]).unwrap_err();
        assert_eq!(err.step, None);
        assert_eq!(err.reason, Reason::GoalUnmet("(visited c)".into()));
    }

    #[test]
    fn derived_facts_follow_each_step_through_recursion_and_negation() {
        // After the link, (path a c) holds through (path b c), and (cut c) no longer does.
        assert_eq!(
            run_reach(&["link b c", "visit c"]),
            Ok(ValidPlan {
                cost: 2,
                general_cost: false
            })
        );
    }
}
