//! The kitchen task grounded for the simulator's and the executor's action model.

use std::collections::BTreeSet;
use std::sync::Arc;

use crate::pddl::task::Task;
use crate::pddl::{ground::ground, parse_domain, parse_problem};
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

/// Grounds the kitchen task of a scene (and its extra objects) for the simulator's and
/// the executor's action model.
pub fn kitchen_task(scene: &Scene, start: &BTreeSet<Atom>) -> Result<KitchenTask, String> {
    let text = problem_text("console-kitchen", scene, start, &end_condition());
    ground_kitchen(&text)
}

pub(crate) fn ground_kitchen(problem: &str) -> Result<KitchenTask, String> {
    let domain = parse_domain(crate::recipe::bundled::DOMAIN, "pddl/kitchen/domain.pddl")
        .map_err(|d| d.to_string())?;
    let parsed = parse_problem(problem, "console-kitchen.pddl").map_err(|d| d.to_string())?;
    let grounded = ground(&domain, &parsed).map_err(|e| e.to_string())?;
    Ok(KitchenTask {
        task: Arc::new(grounded.task),
        problem: problem.to_string(),
    })
}
