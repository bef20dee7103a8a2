//! PDDL text for planning a recipe: one problem per step for step-by-step planning,
//! and, for whole-recipe planning, a domain and problem compiled from the kitchen
//! domain in which the functions' goals must be reached in recipe order.
//!
//! The whole-recipe compilation adds a step counter (0-ary facts `(step-K)`), and for
//! each function K a copy of the action that realises it, with the function's arguments
//! bound and the counter advanced from K to K+1; a `skip-K` action advances the counter
//! when the function's goal already holds. The original actions stay available to fill
//! in what the recipe leaves out, but may not undo what an earlier function set up: a
//! content in a vessel, a burner's level, a lit or a switched-off burner is *protected*
//! (facts `protected-in`, `protected-heat-level`, `protected-stove-on`, `protected-off`)
//! from the function that set it up until a later function that changes it (or the last
//! function). Scene objects become constants of the compiled domain because the copies
//! name them.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use super::RecipeError;
use super::Span;
use super::function::{CookingFunction, Kind};
use super::goals::{Literal, StepGoal, StepKind};
use super::scene::{Atom, Scene};
use super::sequence::FunctionCall;
use super::sexpr::{self, Sexpr};

/// PDDL problem text with the scene's objects, the given true atoms and the goal.
pub fn problem_text(name: &str, scene: &Scene, state: &BTreeSet<Atom>, goal: &[Literal]) -> String {
    let mut out = format!("(define (problem {name})\n  (:domain kitchen)\n  (:objects");
    write_objects(&mut out, scene, "    ");
    out.push_str(")\n  (:init");
    for atom in state {
        let _ = write!(out, "\n    {atom}");
    }
    out.push_str(")\n  (:goal (and");
    for literal in goal {
        let _ = write!(out, "\n    {literal}");
    }
    out.push_str(")))\n");
    out
}

fn write_objects(out: &mut String, scene: &Scene, indent: &str) {
    for kind in Kind::ALL {
        let names: Vec<&str> = scene
            .objects()
            .filter(|&(_, k)| k == kind)
            .map(|(n, _)| n)
            .collect();
        if !names.is_empty() {
            let _ = write!(out, "\n{indent}{} - {}", names.join(" "), kind);
        }
    }
}

/// The name of a step problem, e.g. `step-03` (steps counted from 1).
pub(crate) fn step_problem_name(index: usize) -> String {
    format!("step-{:02}", index + 1)
}

/// A predicate whose facts a function can set up and later fill-in actions could undo.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Guard {
    /// `(in ?c ?v)` must stay true: `protected-in`.
    In,
    /// `(heat-level ?v ?l)` must stay true: `protected-heat-level`.
    HeatLevel,
    /// `(stove-on ?v)` must stay true: `protected-stove-on`.
    StoveOn,
    /// `(stove-on ?v)` must stay false: `protected-off`.
    Off,
}

impl Guard {
    fn predicate(self) -> &'static str {
        match self {
            Guard::In => "protected-in",
            Guard::HeatLevel => "protected-heat-level",
            Guard::StoveOn => "protected-stove-on",
            Guard::Off => "protected-off",
        }
    }

    fn declaration(self) -> &'static str {
        match self {
            Guard::In => "(protected-in ?c - ingredient ?v - vessel)",
            Guard::HeatLevel => "(protected-heat-level ?v - vessel ?l - level)",
            Guard::StoveOn => "(protected-stove-on ?v - vessel)",
            Guard::Off => "(protected-off ?v - vessel)",
        }
    }

    /// The guard of a goal literal, if it can be undone by an action.
    fn of(literal: &Literal) -> Option<Guard> {
        match (literal.atom.predicate.as_str(), literal.positive) {
            ("in", true) => Some(Guard::In),
            ("heat-level", true) => Some(Guard::HeatLevel),
            ("stove-on", true) => Some(Guard::StoveOn),
            ("stove-on", false) => Some(Guard::Off),
            _ => None,
        }
    }

    const ALL: [Guard; 4] = [Guard::In, Guard::HeatLevel, Guard::StoveOn, Guard::Off];
}

/// A protected goal literal: which guard, on which atom.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Protection {
    guard: Guard,
    atom: Atom,
}

impl Protection {
    fn fact(&self) -> String {
        let mut s = format!("({}", self.guard.predicate());
        for a in &self.atom.args {
            s.push(' ');
            s.push_str(a);
        }
        s.push(')');
        s
    }
}

/// True when `call`, a later function, is meant to change the protected literal.
fn changes(call: &FunctionCall, protection: &Protection) -> bool {
    let args = &protection.atom.args;
    let arg = |i: usize| args.get(i).map_or("", String::as_str);
    match (protection.guard, call.function) {
        (Guard::In, CookingFunction::Pour) => call.arg(0) == arg(0) && call.arg(1) != arg(1),
        (Guard::In, CookingFunction::Mix) => {
            (call.arg(0) == arg(0) || call.arg(1) == arg(0)) && call.arg(3) == arg(1)
        }
        (Guard::HeatLevel, CookingFunction::SetStove) => {
            call.arg(1) == arg(0) && call.arg(0) != arg(1)
        }
        (Guard::HeatLevel | Guard::StoveOn, CookingFunction::TurnOffStove) => call.arg(0) == arg(0),
        (Guard::Off, CookingFunction::TurnOnStove | CookingFunction::SetStove) => {
            call.arg(call.function.arity() - 1) == arg(0)
        }
        (Guard::Off, CookingFunction::Boil) => arg(0) == "pot",
        (Guard::Off, CookingFunction::Cook) => arg(0) == "frying-pan",
        (Guard::Off, CookingFunction::Heat | CookingFunction::StirFry) => true,
        _ => false,
    }
}

/// The domain actions that realise a function, each with the binding of the action's
/// parameters to the call's arguments (parameter name, argument position).
fn realisers(
    function: CookingFunction,
) -> &'static [(&'static str, &'static [(&'static str, usize)])] {
    match function {
        CookingFunction::Pour => &[
            ("pour", &[("?i", 0), ("?v", 1)]),
            ("transfer", &[("?i", 0), ("?to", 1)]),
        ],
        CookingFunction::Mix => &[(
            "mix",
            &[("?i1", 0), ("?i2", 1), ("?m", 2), ("?v", 3), ("?t", 4)],
        )],
        CookingFunction::TurnOnStove => &[("turn-on-stove", &[("?v", 0)])],
        CookingFunction::SetStove => &[("set-stove", &[("?to", 0), ("?v", 1)])],
        CookingFunction::TurnOffStove => &[("turn-off-stove", &[("?v", 0)])],
        CookingFunction::Stir => &[("stir", &[("?i", 0), ("?st", 1), ("?t", 2)])],
        CookingFunction::Heat => &[("heat", &[("?i", 0), ("?st", 1)])],
        CookingFunction::Cook => &[("cook", &[("?i", 0), ("?st", 1)])],
        CookingFunction::Boil => &[("boil", &[("?i", 0), ("?st", 1)])],
        CookingFunction::StirFry => &[("stir-fry", &[("?i", 0), ("?st", 1), ("?t", 2)])],
    }
}

/// True when an action of the domain named `action` may realise `function` (the
/// distinction between realising and filled-in actions).
pub(crate) fn may_realise(function: CookingFunction, action: &str) -> bool {
    realisers(function).iter().any(|(name, _)| *name == action)
}

/// One action schema of the domain, as read from its text.
#[derive(Debug, Clone)]
pub(super) struct Schema {
    pub(super) name: String,
    /// Parameter names with their type, in order.
    pub(super) params: Vec<(String, String)>,
    pub(super) precondition: Vec<Sexpr>,
    pub(super) effect: Vec<Sexpr>,
}

/// The parts of the kitchen domain the compiler rewrites.
#[derive(Debug, Clone)]
pub(super) struct DomainParts {
    requirements: Vec<String>,
    types: Vec<Sexpr>,
    constants: Vec<Sexpr>,
    predicates: Vec<Sexpr>,
    pub(super) actions: Vec<Schema>,
}

fn domain_error(file: &str, span: Span, message: impl Into<String>) -> RecipeError {
    RecipeError::Scene {
        file: file.to_string(),
        line: span.line,
        column: span.column,
        message: message.into(),
    }
}

/// Flattens `(and a b ...)` into its conjuncts; a single literal stays itself.
fn conjuncts(form: &Sexpr) -> Vec<Sexpr> {
    match form.list() {
        Some([head, rest @ ..]) if head.atom() == Some("and") => rest.to_vec(),
        Some([]) => Vec::new(),
        _ => vec![form.clone()],
    }
}

pub(super) fn read_domain(text: &str, file: &str) -> Result<DomainParts, RecipeError> {
    let forms = sexpr::parse(text).map_err(|(span, m)| domain_error(file, span, m))?;
    let define = forms
        .first()
        .and_then(Sexpr::list)
        .ok_or_else(|| domain_error(file, Span::new(1, 1), "expected (define (domain ...) ...)"))?;
    let mut parts = DomainParts {
        requirements: Vec::new(),
        types: Vec::new(),
        constants: Vec::new(),
        predicates: Vec::new(),
        actions: Vec::new(),
    };
    for section in define.iter().skip(2) {
        let Some([head, rest @ ..]) = section.list() else {
            continue;
        };
        match head.atom() {
            Some(":requirements") => {
                parts.requirements = rest
                    .iter()
                    .filter_map(|r| r.atom().map(String::from))
                    .collect()
            }
            Some(":types") => parts.types = rest.to_vec(),
            Some(":constants") => parts.constants = rest.to_vec(),
            Some(":predicates") => parts.predicates = rest.to_vec(),
            Some(":action") => parts.actions.push(read_schema(rest, section.span(), file)?),
            _ => {
                return Err(domain_error(
                    file,
                    section.span(),
                    "the whole-recipe compiler handles :requirements, :types, :constants, \
                     :predicates and :action sections only",
                ));
            }
        }
    }
    Ok(parts)
}

fn read_schema(rest: &[Sexpr], span: Span, file: &str) -> Result<Schema, RecipeError> {
    let name = rest
        .first()
        .and_then(Sexpr::atom)
        .ok_or_else(|| domain_error(file, span, "an action needs a name"))?
        .to_string();
    let mut schema = Schema {
        name,
        params: Vec::new(),
        precondition: Vec::new(),
        effect: Vec::new(),
    };
    let mut i = 1;
    while i + 1 < rest.len() {
        let value = &rest[i + 1];
        match rest[i].atom() {
            Some(":parameters") => {
                let items = value.list().unwrap_or_default();
                let mut pending = Vec::new();
                let mut j = 0;
                while j < items.len() {
                    match items[j].atom() {
                        Some("-") => {
                            let ty = items.get(j + 1).and_then(Sexpr::atom).unwrap_or("object");
                            for p in pending.drain(..) {
                                schema.params.push((p, ty.to_string()));
                            }
                            j += 2;
                        }
                        Some(p) => {
                            pending.push(p.to_string());
                            j += 1;
                        }
                        None => j += 1,
                    }
                }
                for p in pending {
                    schema.params.push((p, "object".to_string()));
                }
            }
            Some(":precondition") => schema.precondition = conjuncts(value),
            Some(":effect") => schema.effect = conjuncts(value),
            _ => {
                return Err(domain_error(
                    file,
                    rest[i].span(),
                    "unexpected part of an action",
                ));
            }
        }
        i += 2;
    }
    Ok(schema)
}

/// Prints a form back as PDDL text.
fn print(form: &Sexpr) -> String {
    match form {
        Sexpr::Atom(w, _) => w.clone(),
        Sexpr::List(items, _) => {
            let inner: Vec<String> = items.iter().map(print).collect();
            format!("({})", inner.join(" "))
        }
    }
}

/// Replaces bound parameters by objects.
fn substitute(form: &Sexpr, binding: &[(String, String)]) -> Sexpr {
    match form {
        Sexpr::Atom(w, s) => match binding.iter().find(|(p, _)| p == w) {
            Some((_, object)) => Sexpr::Atom(object.clone(), *s),
            None => form.clone(),
        },
        Sexpr::List(items, s) => {
            Sexpr::List(items.iter().map(|i| substitute(i, binding)).collect(), *s)
        }
    }
}

/// The atom of an effect or condition literal: (is it positive, predicate, args).
fn literal_parts(form: &Sexpr) -> Option<(bool, &str, Vec<&str>)> {
    let items = form.list()?;
    if items.first()?.atom()? == "not" {
        let (_, p, a) = literal_parts(items.get(1)?)?;
        return Some((false, p, a));
    }
    let predicate = items.first()?.atom()?;
    let args = items[1..].iter().filter_map(Sexpr::atom).collect();
    Some((true, predicate, args))
}

/// The preconditions that keep a fill-in action from undoing a protected literal.
fn guard_preconditions(schema: &Schema) -> Vec<String> {
    let mut extra = Vec::new();
    for effect in &schema.effect {
        let Some((positive, predicate, args)) = literal_parts(effect) else {
            continue;
        };
        let guard = match (predicate, positive) {
            ("in", false) => Some(Guard::In),
            ("heat-level", false) => Some(Guard::HeatLevel),
            ("stove-on", false) => Some(Guard::StoveOn),
            ("stove-on", true) => Some(Guard::Off),
            _ => None,
        };
        if let Some(guard) = guard {
            extra.push(format!("(not ({} {}))", guard.predicate(), args.join(" ")));
        }
    }
    extra
}

fn write_action(
    out: &mut String,
    name: &str,
    params: &[(String, String)],
    pre: &[String],
    eff: &[String],
) {
    let params: Vec<String> = params.iter().map(|(p, t)| format!("{p} - {t}")).collect();
    let _ = write!(
        out,
        "\n  (:action {name}\n    :parameters ({})\n    :precondition (and {})\n    :effect (and {}))\n",
        params.join(" "),
        pre.join(" "),
        eff.join(" ")
    );
}

/// Cooking actions that only ever realise their function: as fill-ins they could only
/// produce a result fact that the realising copy produces anyway, so the whole-recipe
/// task leaves them out.
const ONLY_REALISING: [&str; 6] = ["mix", "stir", "heat", "cook", "boil", "stir-fry"];

/// What a compiled whole-recipe action stands for in the kitchen domain.
#[derive(Debug, Clone, PartialEq, Eq)]
enum CompiledAction {
    /// An action of the kitchen domain used to fill in (same name and arguments).
    FillIn,
    /// A fill-in action with some arguments bound (slots as in `Realise`).
    Bound {
        name: String,
        args: Vec<Option<String>>,
    },
    /// The action realising function `step`: the kitchen action `name` with the bound
    /// arguments put back at their parameter positions.
    Realise {
        step: usize,
        name: String,
        /// For every parameter of the kitchen action: `Some(object)` when bound by the
        /// function, `None` when it is a parameter of the compiled copy.
        args: Vec<Option<String>>,
    },
    /// The counter advance for a function whose goal already held.
    Skip { step: usize },
}

/// A whole-recipe task: the compiled domain and problem texts, and how to read its
/// plans back in terms of the kitchen domain.
#[derive(Debug, Clone)]
pub struct WholeRecipeTask {
    /// The compiled domain text.
    pub domain: String,
    /// The compiled problem text.
    pub problem: String,
    /// The number of functions (the counter runs from 0 to this).
    pub functions: usize,
    compiled: Vec<(String, CompiledAction)>,
}

impl WholeRecipeTask {
    /// Translates a plan action of the compiled task (name and arguments, lower case)
    /// back into the kitchen action it stands for: `(step, name, args)` where `step` is
    /// `Some(k)` for the action realising function k, or `None` for a skip (whose name is
    /// empty). Fill-in actions come back unchanged with step `None`.
    pub fn translate(&self, name: &str, args: &[String]) -> Translated {
        let fill = |slots: &[Option<String>]| -> Vec<String> {
            let mut rest = args.iter();
            slots
                .iter()
                .map(|slot| match slot {
                    Some(object) => object.clone(),
                    None => rest.next().cloned().unwrap_or_default(),
                })
                .collect()
        };
        match self
            .compiled
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c)
        {
            Some(CompiledAction::Realise {
                step,
                name,
                args: slots,
            }) => Translated::Realise {
                step: *step,
                name: name.clone(),
                args: fill(slots),
            },
            Some(CompiledAction::Bound { name, args: slots }) => Translated::FillIn {
                name: name.clone(),
                args: fill(slots),
            },
            Some(CompiledAction::Skip { step }) => Translated::Skip { step: *step },
            Some(CompiledAction::FillIn) | None => Translated::FillIn {
                name: name.to_string(),
                args: args.to_vec(),
            },
        }
    }
}

/// A compiled plan action read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Translated {
    /// A kitchen action filled in by the planner.
    FillIn { name: String, args: Vec<String> },
    /// The kitchen action that realises function `step`.
    Realise {
        step: usize,
        name: String,
        args: Vec<String>,
    },
    /// Function `step` already held; nothing to do.
    Skip { step: usize },
}

/// Compiles the whole recipe (its steps, the end step last) over `scene` with initial
/// atoms `state` into one task, from the kitchen domain text `domain`.
pub fn compile_whole_recipe(
    domain: &str,
    domain_file: &str,
    scene: &Scene,
    state: &BTreeSet<Atom>,
    steps: &[StepGoal],
) -> Result<WholeRecipeTask, RecipeError> {
    let parts = read_domain(domain, domain_file)?;
    let calls: Vec<&FunctionCall> = steps
        .iter()
        .filter_map(|s| match &s.kind {
            StepKind::Function(call) => Some(call),
            StepKind::End => None,
        })
        .collect();
    let end_goal: Vec<&Literal> = steps
        .iter()
        .filter(|s| s.kind == StepKind::End)
        .flat_map(|s| s.literals())
        .collect();
    let n = calls.len();

    // Which protections each step adds, and which it lifts.
    let mut adds: Vec<Vec<Protection>> = vec![Vec::new(); n];
    let mut lifts: Vec<Vec<Protection>> = vec![Vec::new(); n];
    for k in 0..n {
        for literal in steps[k].function_goal.iter() {
            let Some(guard) = Guard::of(literal) else {
                continue;
            };
            let protection = Protection {
                guard,
                atom: literal.atom.clone(),
            };
            let until = (k + 1..n).find(|&j| changes(calls[j], &protection));
            match until {
                Some(j) => lifts[j].push(protection.clone()),
                None if k + 1 < n => lifts[n - 1].push(protection.clone()),
                None => continue,
            }
            adds[k].push(protection);
        }
    }

    let mut out = String::new();
    let _ = write!(
        out,
        "; Compiled from the kitchen domain for whole-recipe planning of {n} functions.\n(define (domain kitchen)\n  (:requirements {})\n  (:types {})\n  (:constants {}",
        parts.requirements.join(" "),
        parts.types.iter().map(print).collect::<Vec<_>>().join(" "),
        parts
            .constants
            .iter()
            .map(print)
            .collect::<Vec<_>>()
            .join(" ")
    );
    write_objects(&mut out, scene, "    ");
    out.push_str(")\n  (:predicates");
    for p in &parts.predicates {
        let _ = write!(out, "\n    {}", print(p));
    }
    for guard in Guard::ALL {
        let _ = write!(out, "\n    {}", guard.declaration());
    }
    for k in 0..=n {
        let _ = write!(out, "\n    (step-{k})");
    }
    out.push_str(")\n");

    let mut compiled = Vec::new();
    for schema in &parts.actions {
        if ONLY_REALISING.contains(&schema.name.as_str()) {
            continue;
        }
        let mut pre: Vec<String> = schema.precondition.iter().map(print).collect();
        pre.extend(guard_preconditions(schema));
        let eff: Vec<String> = schema.effect.iter().map(print).collect();
        if schema.name == "hold" {
            // The arms are interchangeable: taking with arm2 while arm1 is free only
            // mirrors a plan that takes with arm1, so only the latter is searched.
            for (arm, extra) in [("arm1", None), ("arm2", Some("(not (arm-free arm1))"))] {
                let binding = vec![("?a".to_string(), arm.to_string())];
                let mut pre_arm: Vec<String> = schema
                    .precondition
                    .iter()
                    .map(|f| print(&substitute(f, &binding)))
                    .collect();
                pre_arm.extend(guard_preconditions(schema));
                pre_arm.extend(extra.map(String::from));
                let eff_arm: Vec<String> = schema
                    .effect
                    .iter()
                    .map(|f| print(&substitute(f, &binding)))
                    .collect();
                let params: Vec<(String, String)> = schema
                    .params
                    .iter()
                    .filter(|(p, _)| p != "?a")
                    .cloned()
                    .collect();
                let slots = schema
                    .params
                    .iter()
                    .map(|(p, _)| (p == "?a").then(|| arm.to_string()))
                    .collect();
                let name = format!("hold-with-{arm}");
                write_action(&mut out, &name, &params, &pre_arm, &eff_arm);
                compiled.push((
                    name,
                    CompiledAction::Bound {
                        name: schema.name.clone(),
                        args: slots,
                    },
                ));
            }
            continue;
        }
        write_action(&mut out, &schema.name, &schema.params, &pre, &eff);
        compiled.push((schema.name.clone(), CompiledAction::FillIn));
    }
    for (k, call) in calls.iter().enumerate() {
        let mut bookkeeping = vec![format!("(not (step-{k}))"), format!("(step-{})", k + 1)];
        bookkeeping.extend(lifts[k].iter().map(|p| format!("(not {})", p.fact())));
        bookkeeping.extend(adds[k].iter().map(Protection::fact));
        for (action, bound) in realisers(call.function) {
            let Some(schema) = parts.actions.iter().find(|s| s.name == *action) else {
                return Err(domain_error(
                    domain_file,
                    Span::new(1, 1),
                    format!(
                        "the domain has no action `{action}` to realise `{}`",
                        call.function
                    ),
                ));
            };
            let binding: Vec<(String, String)> = bound
                .iter()
                .map(|(param, position)| (param.to_string(), call.arg(*position).to_string()))
                .collect();
            let params: Vec<(String, String)> = schema
                .params
                .iter()
                .filter(|(p, _)| !binding.iter().any(|(b, _)| b == p))
                .cloned()
                .collect();
            let slots: Vec<Option<String>> = schema
                .params
                .iter()
                .map(|(p, _)| binding.iter().find(|(b, _)| b == p).map(|(_, o)| o.clone()))
                .collect();
            let mut pre: Vec<String> = schema
                .precondition
                .iter()
                .map(|f| print(&substitute(f, &binding)))
                .collect();
            pre.push(format!("(step-{k})"));
            let mut eff: Vec<String> = schema
                .effect
                .iter()
                .map(|f| print(&substitute(f, &binding)))
                .collect();
            eff.extend(bookkeeping.iter().cloned());
            let name = format!("step-{k}-{action}");
            write_action(&mut out, &name, &params, &pre, &eff);
            compiled.push((
                name,
                CompiledAction::Realise {
                    step: k,
                    name: action.to_string(),
                    args: slots,
                },
            ));
        }
        // A function may be skipped only when its goal holds from the start or an
        // earlier function asked for the same; otherwise a fill-in could reach it ahead
        // of its turn (pouring the egg before the water is stirred).
        let goal = &steps[k].function_goal;
        let holds_initially = goal.iter().all(|l| state.contains(&l.atom) == l.positive);
        let asked_before = steps[..k].iter().any(|s| s.function_goal == *goal);
        if holds_initially || asked_before {
            let mut pre: Vec<String> = goal.iter().map(|l| l.to_string()).collect();
            pre.push(format!("(step-{k})"));
            let name = format!("skip-{k}");
            write_action(&mut out, &name, &[], &pre, &bookkeeping);
            compiled.push((name, CompiledAction::Skip { step: k }));
        }
    }
    out.push_str(")\n");

    let mut problem =
        String::from("(define (problem whole-recipe)\n  (:domain kitchen)\n  (:init\n    (step-0)");
    for atom in state {
        let _ = write!(problem, "\n    {atom}");
    }
    let _ = write!(problem, ")\n  (:goal (and\n    (step-{n})");
    for literal in end_goal {
        let _ = write!(problem, "\n    {literal}");
    }
    problem.push_str(")))\n");
    Ok(WholeRecipeTask {
        domain: out,
        problem,
        functions: n,
        compiled,
    })
}
