//! What each action of the kitchen domain means to the executor, read off the domain
//! itself: which actions run until their food reaches a target state, and which of
//! their parameters name the food, that state and the vessel it cooks in.
//!
//! The rule, so that a domain with new cooking actions needs no code: an action is
//! *open-ended* when one of its effects says that an ingredient parameter has reached a
//! state parameter (`(heated ?i ?st)`), because only the food's look can tell when that
//! happens. The vessel is what its precondition puts the food in (`(in ?i ?v)`, or a
//! constant such as `(in ?i pot)`).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::pddl::check::TypeTable;
use crate::pddl::syntax::{Action, Condition, Domain, Effect, Term};

/// The type of the food an open-ended action works on.
const FOOD_TYPE: &str = "ingredient";
/// The type of the state it waits for.
const STATE_TYPE: &str = "state";
/// The predicate that says which vessel an ingredient is in.
const CONTAINMENT: &str = "in";

/// Who decides that an action is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Completion {
    /// The robot reports done when its motion is complete (walking, grasping, pouring).
    ByRobot,
    /// The action keeps going (waiting on the heat, stirring) until the executor ends
    /// it; the robot then confirms that it stopped.
    ByExecutor,
}

/// Where an open-ended action's vessel comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VesselSlot {
    /// One of the action's arguments (0-based).
    Parameter(usize),
    /// A vessel the schema names itself (`cook` always uses the frying pan).
    Fixed(String),
}

/// One action schema of the domain, as the executor, the simulator and the robot
/// backends need it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ActionKind {
    /// The schema's name, lower case.
    pub name: String,
    /// How many arguments a ground action of it has.
    pub arity: usize,
    pub completion: Completion,
    /// The parameter naming the food an open-ended action works on.
    pub food: Option<usize>,
    /// The parameter naming the state it waits for.
    pub target: Option<usize>,
    /// The vessel the food is in while it cooks.
    pub vessel: Option<VesselSlot>,
}

impl ActionKind {
    /// True when the executor, not the robot, ends actions of this kind.
    pub fn is_open_ended(&self) -> bool {
        self.completion == Completion::ByExecutor
    }

    /// The food among a ground action's arguments.
    pub(crate) fn food_of<'a>(&self, args: &'a [String]) -> Option<&'a str> {
        self.food.and_then(|i| args.get(i)).map(String::as_str)
    }

    /// The target state among a ground action's arguments.
    pub(crate) fn target_of<'a>(&self, args: &'a [String]) -> Option<&'a str> {
        self.target.and_then(|i| args.get(i)).map(String::as_str)
    }

    /// The vessel of a ground action with these arguments.
    pub(crate) fn vessel_of<'a>(&'a self, args: &'a [String]) -> Option<&'a str> {
        match self.vessel.as_ref()? {
            VesselSlot::Parameter(i) => args.get(*i).map(String::as_str),
            VesselSlot::Fixed(name) => Some(name),
        }
    }

    fn of_schema(action: &Action, types: &TypeTable) -> ActionKind {
        let position = |variable: &str| action.params.iter().position(|p| p.name.text == variable);
        let typed = |index: usize, ty: &str| {
            action.params[index]
                .types
                .iter()
                .all(|t| types.is_subtype(&t.text, ty))
        };
        let mut added = Vec::new();
        if let Some(effect) = &action.effect {
            added_atoms(effect, &mut added);
        }
        // The first effect that ties an ingredient parameter to a state parameter.
        let reached = added.iter().find_map(|atom| {
            let params: Vec<usize> = atom
                .args
                .iter()
                .filter_map(|t| match t {
                    Term::Variable(v) => position(&v.text),
                    Term::Constant(_) => None,
                })
                .collect();
            let food = params.iter().copied().find(|&i| typed(i, FOOD_TYPE))?;
            let target = params.iter().copied().find(|&i| typed(i, STATE_TYPE))?;
            Some((food, target))
        });
        let kind = |completion, food, target, vessel| ActionKind {
            name: action.name.text.clone(),
            arity: action.params.len(),
            completion,
            food,
            target,
            vessel,
        };
        let Some((food, target)) = reached else {
            return kind(Completion::ByRobot, None, None, None);
        };
        let food_variable = &action.params[food].name.text;
        let mut held = Vec::new();
        if let Some(pre) = &action.precondition {
            positive_atoms(pre, &mut held);
        }
        let vessel = held.iter().find_map(|atom| match atom.args.as_slice() {
            [Term::Variable(f), vessel] if atom.predicate.text == CONTAINMENT => {
                if &f.text != food_variable {
                    return None;
                }
                Some(match vessel {
                    Term::Variable(v) => VesselSlot::Parameter(position(&v.text)?),
                    Term::Constant(c) => VesselSlot::Fixed(c.text.clone()),
                })
            }
            _ => None,
        });
        kind(Completion::ByExecutor, Some(food), Some(target), vessel)
    }
}

/// The atoms an effect adds, conditional ones included.
fn added_atoms<'a>(effect: &'a Effect, out: &mut Vec<&'a crate::pddl::syntax::Atom>) {
    match effect {
        Effect::Add(atom) => out.push(atom),
        Effect::And(parts, _) => parts.iter().for_each(|e| added_atoms(e, out)),
        Effect::Forall(_, inner, _) | Effect::When(_, inner, _) => added_atoms(inner, out),
        Effect::Delete(..) | Effect::IncreaseCost(..) => {}
    }
}

/// The atoms a precondition requires to hold (under conjunctions only).
fn positive_atoms<'a>(condition: &'a Condition, out: &mut Vec<&'a crate::pddl::syntax::Atom>) {
    match condition {
        Condition::Atom(atom) => out.push(atom),
        Condition::And(parts, _) => parts.iter().for_each(|c| positive_atoms(c, out)),
        _ => {}
    }
}

/// Every action schema of a domain, by name.
#[derive(Debug, Clone, Default)]
pub struct Vocabulary {
    kinds: BTreeMap<String, ActionKind>,
}

impl Vocabulary {
    /// The vocabulary of a parsed domain.
    pub(crate) fn of_domain(domain: &Domain) -> Vocabulary {
        // An ill-typed hierarchy still yields a table; `pddl::check` reports it.
        let (types, _) = TypeTable::new(domain);
        Vocabulary {
            kinds: domain
                .actions
                .iter()
                .map(|a| (a.name.text.clone(), ActionKind::of_schema(a, &types)))
                .collect(),
        }
    }

    /// The vocabulary of the bundled kitchen domain, read once.
    pub fn kitchen() -> &'static Vocabulary {
        static KITCHEN: OnceLock<Vocabulary> = OnceLock::new();
        KITCHEN.get_or_init(|| {
            // The bundled domain is embedded at build time and the tests below read it,
            // so the empty vocabulary is never what a build ships.
            crate::pddl::parse_domain(super::bundled::DOMAIN, "pddl/kitchen/domain.pddl")
                .map(|d| Vocabulary::of_domain(&d))
                .unwrap_or_default()
        })
    }

    /// The schema of that (lower-case) name.
    pub fn kind(&self, name: &str) -> Option<&ActionKind> {
        self.kinds.get(name)
    }

    /// The open-ended schemas, by name.
    pub fn open_ended(&self) -> impl Iterator<Item = &ActionKind> {
        self.kinds.values().filter(|k| k.is_open_ended())
    }

    /// True when actions of that name wait on their food.
    pub fn is_open_ended(&self, name: &str) -> bool {
        self.kind(name).is_some_and(ActionKind::is_open_ended)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &Vocabulary) -> Vec<&str> {
        v.open_ended().map(|k| k.name.as_str()).collect()
    }

    #[test]
    fn the_kitchen_domain_has_five_open_ended_actions() {
        let v = Vocabulary::kitchen();
        assert_eq!(names(v), ["boil", "cook", "heat", "stir", "stir-fry"]);
        // Setting the stove takes a level, which is a state, but nothing reaches it.
        assert!(!v.is_open_ended("set-stove"));
        assert!(!v.is_open_ended("turn-off-stove"));
        assert!(!v.is_open_ended("mix"));
        assert_eq!(v.kind("hold").unwrap().completion, Completion::ByRobot);
    }

    #[test]
    fn parameters_are_found_where_each_schema_puts_them() {
        let v = Vocabulary::kitchen();
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let heat = v.kind("heat").unwrap();
        let a = args(&["butter", "frying-pan", "melted-butter"]);
        assert_eq!(heat.food_of(&a), Some("butter"));
        assert_eq!(heat.target_of(&a), Some("melted-butter"));
        assert_eq!(heat.vessel_of(&a), Some("frying-pan"));
        let stir = v.kind("stir").unwrap();
        let a = args(&["egg", "spatula", "bowl", "beaten", "counter", "arm1"]);
        assert_eq!(stir.target_of(&a), Some("beaten"));
        assert_eq!(stir.vessel_of(&a), Some("bowl"));
        let cook = v.kind("cook").unwrap();
        let a = args(&["egg", "cooked-egg"]);
        assert_eq!(cook.vessel_of(&a), Some("frying-pan"));
        assert_eq!(cook.target_of(&a), Some("cooked-egg"));
        assert_eq!(v.kind("boil").unwrap().vessel_of(&a), Some("pot"));
        let fry = v.kind("stir-fry").unwrap();
        let a = args(&[
            "broccoli",
            "frying-pan",
            "spatula",
            "done",
            "stove",
            "a1",
            "a2",
        ]);
        assert_eq!(fry.vessel_of(&a), Some("frying-pan"));
        assert_eq!(fry.target_of(&a), Some("done"));
        assert_eq!(fry.arity, 7);
    }

    #[test]
    fn a_new_cooking_action_is_read_from_its_schema() {
        // Parameters in another order, a subtype of ingredient, a conditional effect.
        let text = "(define (domain bakery)
          (:requirements :typing :conditional-effects)
          (:types dough - ingredient ingredient oven state - object crust - state)
          (:constants tin - oven)
          (:predicates (in ?i - ingredient ?o - object) (baked ?i - ingredient ?c - crust)
                       (hot ?o - oven))
          (:action bake
            :parameters (?c - crust ?d - dough)
            :precondition (and (in ?d tin) (hot tin))
            :effect (when (hot tin) (baked ?d ?c)))
          (:action preheat
            :parameters (?o - oven)
            :effect (hot ?o)))";
        let domain = crate::pddl::parse_domain(text, "bakery.pddl").unwrap();
        let v = Vocabulary::of_domain(&domain);
        let bake = v.kind("bake").unwrap();
        assert!(bake.is_open_ended());
        assert_eq!((bake.food, bake.target), (Some(1), Some(0)));
        assert_eq!(bake.vessel, Some(VesselSlot::Fixed("tin".into())));
        assert!(!v.is_open_ended("preheat"));
        assert!(!v.is_open_ended("no-such-action"));
    }
}
