//! Cooking on top of `pddl`: the ten cooking functions, the function-sequence text
//! format, the kitchen's scenes, the compiler from functions to planning goals (with the
//! default and end conditions), step-by-step and whole-recipe planning, the offline
//! converter, and the vocabulary of the domain's actions.

pub mod bundled;
pub mod clause;
pub mod compile;
pub mod explain;
pub mod function;
pub mod goals;
pub mod lexicon;
pub mod offline;
pub mod plan;
pub mod scene;
pub mod segment;
pub mod sequence;
mod sexpr;
pub mod vocabulary;

use std::fmt;

pub use function::{CookingFunction, Kind};
pub use goals::{Literal, StepGoal, StepKind, compile_goals};
pub use scene::{Atom, Scene};
pub use sequence::{
    FunctionCall, FunctionSequence, SequenceError, SequenceProblem, SequenceReport,
    analyse_sequence, parse_sequence,
};

/// A position in a text: line and column, both counted from 1 (columns in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    /// Line number, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl Span {
    /// The position at `line`, `column`.
    pub fn new(line: usize, column: usize) -> Span {
        Span { line, column }
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// What can go wrong in the recipe layer.
#[derive(Debug, thiserror::Error)]
pub enum RecipeError {
    /// A scene file that is not a valid kitchen problem fragment.
    #[error("{file}:{line}:{column}: {message}")]
    Scene {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A function sequence with problems (each with its position).
    #[error("{}", render_sequence_errors(.0))]
    Sequence(Vec<SequenceError>),
}

fn render_sequence_errors(errors: &[SequenceError]) -> String {
    let lines: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    lines.join("\n")
}
