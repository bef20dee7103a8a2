//! Plans checked and read back: validation, the facts a plan needs, the states along it and which actions the planner filled in.

use std::collections::BTreeSet;

use crate::pddl::ground::GroundedTask;
use crate::pddl::task::{OpId, State, Task};
use crate::pddl::{Domain, PlanStep, Problem, validate};

use crate::recipe::compile::may_realise;
use crate::recipe::goals::{Literal, StepGoal, StepKind};
use crate::recipe::scene::Atom;

use super::PlannedAction;

/// Checks actions against the lifted domain and a problem with the PDDL validator.
pub(super) fn validate_actions(
    domain: &Domain,
    problem: &Problem,
    actions: &[PlannedAction],
) -> Result<(), String> {
    let steps: Vec<PlanStep> = actions
        .iter()
        .map(|a| {
            let args: Vec<&str> = a.args.iter().map(String::as_str).collect();
            PlanStep::new(&a.name, &args)
        })
        .collect();
    validate(domain, problem, &steps)
        .map(|_| ())
        .map_err(|f| f.to_string())
}

pub(super) fn find_operator(task: &Task, name: &str, args: &[String]) -> Option<usize> {
    task.operators
        .iter()
        .position(|o| o.name == name && o.args == args)
}

pub(super) fn literal_holds(task: &GroundedTask, state: &State, literal: &Literal) -> bool {
    let atom = literal.atom.clone();
    let is_true = match task.fact_of(&atom) {
        Some(f) => state.contains(f),
        None => task.is_static_true(&atom),
    };
    is_true == literal.positive
}

/// The true atoms of `state`, with the static atoms of `before` (which the grounded
/// task leaves out) kept.
pub(super) fn atoms_after(
    task: &GroundedTask,
    state: &State,
    before: &BTreeSet<Atom>,
) -> BTreeSet<Atom> {
    let mut atoms: BTreeSet<Atom> = task.atoms_of_state(state).into_iter().collect();
    for atom in before {
        if task.is_static_true(atom) {
            atoms.insert(atom.clone());
        }
    }
    atoms
}

/// Applies a step's plan, marking the action that realises the function (the last one
/// of a realising kind that makes a function goal literal true) and the filled-in rest.
pub(super) fn label_actions(
    task: &Task,
    initial: &State,
    ops: &[OpId],
    step: &StepGoal,
) -> Result<(State, Vec<PlannedAction>), String> {
    let function = match &step.kind {
        StepKind::Function(call) => Some(call.function),
        StepKind::End => None,
    };
    let goal_facts: Vec<(u32, bool)> = step
        .function_goal
        .iter()
        .filter_map(|l| {
            let f = task.facts.iter().position(|f| {
                f.kind == crate::pddl::task::FactKind::Atom
                    && f.predicate == l.atom.predicate
                    && f.args == l.atom.args
            })?;
            Some((f as u32, l.positive))
        })
        .collect();
    let mut state = initial.clone();
    let mut actions = Vec::new();
    let mut realiser = None;
    for &op in ops {
        let o = &task.operators[op as usize];
        if !o.is_applicable(&state) {
            return Err(format!("{} is not applicable", o.ipc_line()));
        }
        let next = o.apply(&state);
        if o.auxiliary {
            state = next;
            continue;
        }
        let achieves = goal_facts
            .iter()
            .any(|&(f, positive)| state.contains(f) != positive && next.contains(f) == positive);
        if function.is_some_and(|func| may_realise(func, &o.name)) && achieves {
            realiser = Some(actions.len());
        }
        actions.push(PlannedAction {
            name: o.name.clone(),
            args: o.args.clone(),
            filled_in: true,
        });
        state = next;
    }
    if let Some(i) = realiser {
        actions[i].filled_in = false;
    }
    Ok((state, actions))
}

/// The facts a plan suffix needs from the state it starts in: preconditions (and goal
/// facts) that no earlier action of the suffix provides.
pub(super) fn needed_facts(task: &Task, start: &State, suffix: &[OpId]) -> Vec<u32> {
    let mut provided: BTreeSet<u32> = BTreeSet::new();
    let mut needed: BTreeSet<u32> = BTreeSet::new();
    let mut state = start.clone();
    for &op in suffix {
        let o = &task.operators[op as usize];
        for &f in &o.precondition {
            if !provided.contains(&f) {
                needed.insert(f);
            }
        }
        let next = o.apply(&state);
        for f in next.iter() {
            if !state.contains(f) {
                provided.insert(f);
            }
        }
        for f in state.iter() {
            if !next.contains(f) {
                provided.remove(&f);
            }
        }
        state = next;
    }
    for &f in &task.goal {
        if !provided.contains(&f) {
            needed.insert(f);
        }
    }
    needed.into_iter().collect()
}

/// Replays a plan, returning the state before each action and the final state.
pub(super) fn states_along(task: &Task, initial: &State, plan: &[OpId]) -> Option<Vec<State>> {
    let mut states = vec![initial.clone()];
    for &op in plan {
        let o = &task.operators[op as usize];
        let last = states.last()?;
        if !o.is_applicable(last) {
            return None;
        }
        states.push(o.apply(last));
    }
    Some(states)
}
