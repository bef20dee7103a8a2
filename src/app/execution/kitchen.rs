//! The kitchen task grounded for the simulator's and the executor's action model.

use std::collections::BTreeSet;
use std::sync::Arc;

use crate::pddl::ground::{GroundError, ground};
use crate::pddl::task::Task;
use crate::pddl::{Diagnostics, parse_domain, parse_problem};
use crate::recipe::compile::problem_text;
use crate::recipe::goals::end_condition;
use crate::recipe::{Atom, Scene};

/// A grounded kitchen with the PDDL problem it was grounded from (the journal keeps
/// the text, so that a replay can apply the confirmed actions again).
#[derive(Clone)]
pub struct KitchenTask {
    pub task: Arc<Task>,
    pub problem: String,
}

/// Why the kitchen task cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum KitchenError {
    /// The bundled domain does not parse (a build that changed it without its tests).
    #[error("the kitchen domain: {0}")]
    Domain(Diagnostics),
    /// The problem made from the scene and the start facts does not parse.
    #[error("the kitchen problem: {0}")]
    Problem(Diagnostics),
    /// The task cannot be grounded.
    #[error("the kitchen cannot be grounded: {0}")]
    Ground(#[from] GroundError),
}

/// Grounds the kitchen task of a scene (and its extra objects) for the simulator's and
/// the executor's action model.
pub fn kitchen_task(scene: &Scene, start: &BTreeSet<Atom>) -> Result<KitchenTask, KitchenError> {
    let text = problem_text("console-kitchen", scene, start, &end_condition());
    ground_kitchen(&text)
}

pub(crate) fn ground_kitchen(problem: &str) -> Result<KitchenTask, KitchenError> {
    let domain = parse_domain(crate::recipe::bundled::DOMAIN, "pddl/kitchen/domain.pddl")
        .map_err(KitchenError::Domain)?;
    let parsed = parse_problem(problem, "console-kitchen.pddl").map_err(KitchenError::Problem)?;
    let grounded = ground(&domain, &parsed)?;
    Ok(KitchenTask {
        task: Arc::new(grounded.task),
        problem: problem.to_string(),
    })
}
