//! The goal compiler: each cooking function becomes the goal literals of one planning
//! step, with the default condition (both arms free) added to every step and the end
//! condition (arms free, every burner off, tap closed) as a last step.

use std::fmt;

use super::function::CookingFunction;
use super::scene::{Atom, BURNER_VESSELS};
use super::sequence::{FunctionCall, FunctionSequence};

/// A goal literal: an atom that must hold, or must not.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Literal {
    /// False for `(not ATOM)`.
    pub positive: bool,
    /// The atom.
    pub atom: Atom,
}

impl Literal {
    /// `ATOM`.
    pub fn pos(predicate: &str, args: &[&str]) -> Literal {
        Literal {
            positive: true,
            atom: Atom::new(predicate, args),
        }
    }

    /// `(not ATOM)`.
    pub(crate) fn neg(predicate: &str, args: &[&str]) -> Literal {
        Literal {
            positive: false,
            atom: Atom::new(predicate, args),
        }
    }

    /// True when the literal holds in a state given by its true atoms.
    pub(crate) fn holds_in(&self, holds: impl Fn(&Atom) -> bool) -> bool {
        holds(&self.atom) == self.positive
    }
}

impl fmt::Display for Literal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.positive {
            write!(f, "{}", self.atom)
        } else {
            write!(f, "(not {})", self.atom)
        }
    }
}

/// What a planning step stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepKind {
    /// A cooking function of the recipe.
    Function(FunctionCall),
    /// The end condition after the last function.
    End,
}

impl fmt::Display for StepKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepKind::Function(call) => write!(f, "{call}"),
            StepKind::End => write!(f, "end"),
        }
    }
}

/// The goal of one planning step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepGoal {
    /// The function (or the end condition) the step realises.
    pub kind: StepKind,
    /// The literals the function itself asks for (empty for the end step).
    pub function_goal: Vec<Literal>,
    /// The literals added to every step (the default condition) or, for the end step,
    /// the end condition.
    pub condition: Vec<Literal>,
}

impl StepGoal {
    /// Every literal of the step's goal: the function's, then the condition's.
    pub fn literals(&self) -> impl Iterator<Item = &Literal> {
        self.function_goal.iter().chain(&self.condition)
    }
}

/// The literals a function call asks for (the design's function -> goal table).
pub(crate) fn function_goal(call: &FunctionCall) -> Vec<Literal> {
    let a = |i: usize| call.arg(i);
    match call.function {
        CookingFunction::Pour => vec![Literal::pos("in", &[a(0), a(1)])],
        CookingFunction::Mix => vec![
            Literal::pos("mixed", &[a(2), a(0), a(1), a(4)]),
            Literal::pos("in", &[a(2), a(3)]),
        ],
        CookingFunction::TurnOnStove => vec![Literal::pos("stove-on", &[a(0)])],
        CookingFunction::SetStove => vec![Literal::pos("heat-level", &[a(1), a(0)])],
        CookingFunction::TurnOffStove => vec![Literal::neg("stove-on", &[a(0)])],
        CookingFunction::Stir => vec![Literal::pos("stirred", &[a(0), a(1), a(2)])],
        CookingFunction::Heat => vec![Literal::pos("heated", &[a(0), a(1)])],
        CookingFunction::Cook => vec![Literal::pos("cooked", &[a(0), a(1)])],
        CookingFunction::Boil => vec![Literal::pos("boiled", &[a(0), a(1)])],
        CookingFunction::StirFry => vec![Literal::pos("stir-fried", &[a(0), a(1), a(2)])],
    }
}

/// The default condition of every step: both arms free.
pub(crate) fn default_condition() -> Vec<Literal> {
    vec![
        Literal::pos("arm-free", &["arm1"]),
        Literal::pos("arm-free", &["arm2"]),
    ]
}

/// The end condition: both arms free, every burner off, the tap closed.
pub(crate) fn end_condition() -> Vec<Literal> {
    let mut literals = default_condition();
    for vessel in BURNER_VESSELS {
        literals.push(Literal::neg("stove-on", &[vessel]));
    }
    literals.push(Literal::neg("tap-open", &[]));
    literals
}

/// The steps of a sequence: one per function, each with the default condition, then
/// the end step.
pub fn compile_goals(sequence: &FunctionSequence) -> Vec<StepGoal> {
    let mut steps: Vec<StepGoal> = sequence
        .calls
        .iter()
        .map(|call| StepGoal {
            kind: StepKind::Function(call.clone()),
            function_goal: function_goal(call),
            condition: default_condition(),
        })
        .collect();
    steps.push(StepGoal {
        kind: StepKind::End,
        function_goal: Vec::new(),
        condition: end_condition(),
    });
    steps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recipe::parse_sequence;

    fn goals_of(text: &str) -> Vec<Vec<String>> {
        let seq = parse_sequence(text, "t", None).unwrap();
        compile_goals(&seq)
            .iter()
            .map(|s| s.literals().map(|l| l.to_string()).collect())
            .collect()
    }

    #[test]
    fn each_function_gets_its_goal_and_the_default_condition() {
        let g = goals_of(
            "pour(water, pot)\nmix(egg, milk, egg-mixture, bowl, whisk)\nset-stove(low, pot)\nturn-off-stove(pot)\nstir-fry(broccoli, twenty-seconds, spatula)",
        );
        assert_eq!(g.len(), 6);
        assert_eq!(
            g[0],
            ["(in water pot)", "(arm-free arm1)", "(arm-free arm2)"]
        );
        assert_eq!(
            g[1][..2],
            [
                "(mixed egg-mixture egg milk whisk)",
                "(in egg-mixture bowl)"
            ]
        );
        assert_eq!(g[2][0], "(heat-level pot low)");
        assert_eq!(g[3][0], "(not (stove-on pot))");
        assert_eq!(g[4][0], "(stir-fried broccoli twenty-seconds spatula)");
        assert_eq!(
            g[5],
            [
                "(arm-free arm1)",
                "(arm-free arm2)",
                "(not (stove-on pot))",
                "(not (stove-on frying-pan))",
                "(not (tap-open))"
            ]
        );
    }
}
