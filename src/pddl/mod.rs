//! The PDDL language and a general classical planner; it knows nothing about cooking.
//!
//! The pipeline keeps the language front end, the task representation and the search
//! apart: `syntax` (lexer, parser, spans, diagnostics) -> `check` (types, arity, names)
//! -> `derived` (strata of `:derived` rules) -> `ground` (relaxed-reachability
//! grounding into a compact [`task::Task`] and its [`task::Axioms`]) ->
//! `search` (A*, greedy and lazy best-first) over `heuristic` (h_max, h_add, h_FF,
//! LM-cut). `validate` checks a plan against the lifted domain; `plan` reads and writes
//! plans in the IPC format.

pub mod check;
pub mod derived;
pub mod ground;
pub mod heuristic;
pub mod limits;
pub mod plan;
pub mod search;
pub mod syntax;
pub mod task;
pub mod validate;

use std::path::Path;

pub use check::check;
pub use ground::{
    Achiever, GroundAtom, GroundError, GroundedTask, StateError, Unreachable, explain_unreachable,
    ground, ground_within,
};
pub use limits::{Budget, Exceeded};
pub use plan::{PlanStep, format_plan, parse_plan};
pub use syntax::{Diagnostic, Diagnostics, Domain, Problem, parse_domain, parse_problem};
pub use validate::{Reason, ValidPlan, ValidationFailure, validate};

/// Why a domain/problem pair could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum PddlError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{0}")]
    Invalid(Diagnostics),
}

/// Reads a domain file, naming it by its path in diagnostics.
pub(crate) fn load_domain(path: &Path) -> Result<Domain, PddlError> {
    let (text, name) = read(path)?;
    parse_domain(&text, &name).map_err(PddlError::Invalid)
}

/// Reads, parses and checks a domain and a problem file.
pub fn load_files(domain_path: &Path, problem_path: &Path) -> Result<(Domain, Problem), PddlError> {
    let domain = load_domain(domain_path)?;
    let (text, name) = read(problem_path)?;
    let problem = parse_problem(&text, &name).map_err(PddlError::Invalid)?;
    check(&domain, Some(&problem)).map_err(PddlError::Invalid)?;
    Ok((domain, problem))
}

fn read(path: &Path) -> Result<(String, String), PddlError> {
    let name = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((text, name)),
        Err(source) => Err(PddlError::Read { path: name, source }),
    }
}
