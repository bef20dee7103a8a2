//! Planning a recipe in the kitchen domain, step by step (the paper's method: each
//! function planned from the state the previous one left) or as a whole (one task in
//! which the functions' goals are reached in recipe order and what a function set up
//! stays protected). Both give the same result shape: per step the function, its goal,
//! its actions (each realising the function or filled in) and the state after it.

use std::collections::BTreeSet;
use std::fmt;
use std::time::Duration;

use crate::pddl::ground::{GroundAtom, GroundedTask, ground};
use crate::pddl::search::{Algorithm, Outcome, eliminate_redundant_actions};
use crate::pddl::syntax::Effect;
use crate::pddl::task::{FactId, OpId, State};
use crate::pddl::{Domain, Problem, parse_domain, parse_problem};

use super::compile::{self, Translated, problem_text, step_problem_name};
use super::explain::{Explanation, explain_step};
use super::function::Kind;
use super::goals::{Literal, StepGoal, StepKind};
use super::scene::{Atom, Scene};

mod actions;
mod narrow;
mod stages;
#[cfg(test)]
mod tests;

use actions::{
    atoms_after, find_operator, label_actions, literal_holds, needed_facts, states_along,
    validate_actions,
};
use narrow::{keep_relevant, prefer_first_arm, search, search_narrowed, search_narrowed_within};
use stages::{WindowMemo, improve_by_windows, stagewise};

/// How a recipe is planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// One planning task per step, from the state the previous step left.
    Stepwise,
    /// One task for the whole recipe, goals in recipe order, set-ups protected.
    Whole,
}

impl Mode {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Stepwise => "stepwise",
            Mode::Whole => "whole",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Search settings of recipe planning.
#[derive(Debug, Clone)]
pub struct PlanConfig {
    /// The search of each step in step-by-step planning (optimal by default).
    pub stepwise_algorithm: Algorithm,
    /// The searches tried on the whole-recipe task when planning it stage by stage runs
    /// into a dead end; the shortest plan found wins.
    pub whole_algorithms: Vec<Algorithm>,
    /// A wall-clock budget per search; none by default.
    pub time_limit: Option<Duration>,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            stepwise_algorithm: Algorithm::AstarLmcut,
            whole_algorithms: vec![Algorithm::GbfsFf, Algorithm::LazyFf],
            time_limit: None,
        }
    }
}

/// One action of a recipe plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedAction {
    /// The kitchen action's name.
    pub name: String,
    /// Its arguments.
    pub args: Vec<String>,
    /// True when the planner added it to make the function possible; false for the
    /// action that realises the step's function.
    pub filled_in: bool,
}

impl fmt::Display for PlannedAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// One planned step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedStep {
    /// The function (or the end condition).
    pub kind: StepKind,
    /// The step's goal literals.
    pub goal: Vec<Literal>,
    /// The step's actions in order.
    pub actions: Vec<PlannedAction>,
    /// The true atoms after the step.
    pub state_after: BTreeSet<Atom>,
}

/// A planned recipe.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecipePlan {
    /// How it was planned.
    pub mode: Mode,
    /// The index of the first planned step (0 unless re-planned from a later step).
    pub first_step: usize,
    /// The true atoms before the first planned step.
    pub initial: BTreeSet<Atom>,
    /// The planned steps, from `first_step` to the end step.
    pub steps: Vec<PlannedStep>,
}

impl RecipePlan {
    /// The number of actions over all steps.
    pub fn total_actions(&self) -> usize {
        self.steps.iter().map(|s| s.actions.len()).sum()
    }

    /// The state before step `k` (an index into the recipe's steps), if this plan
    /// covers it: the state to re-plan from.
    pub fn state_before(&self, k: usize) -> Option<&BTreeSet<Atom>> {
        if k == self.first_step {
            return Some(&self.initial);
        }
        let i = k.checked_sub(self.first_step + 1)?;
        self.steps.get(i).map(|s| &s.state_after)
    }

    /// All actions in order.
    pub fn actions(&self) -> impl Iterator<Item = &PlannedAction> {
        self.steps.iter().flat_map(|s| &s.actions)
    }
}

/// Why a recipe could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The domain or a generated problem was rejected by the PDDL front end.
    #[error("{what}: {message}")]
    Pddl { what: String, message: String },
    /// A step has no plan from the state it starts in.
    #[error("step {} `{}` cannot be planned: {}", .step + 1, .function, .explanation)]
    NoPlan {
        step: usize,
        function: String,
        explanation: Explanation,
    },
    /// A search stopped at a limit before deciding.
    #[error("step {} `{}`: {}", .step + 1, .function, .limit)]
    Limit {
        step: usize,
        function: String,
        limit: String,
    },
    /// A state the caller gave holds an atom the scene cannot have.
    #[error("state: {0}")]
    BadState(String),
    /// A plan did not check out against the domain (a bug, reported rather than hidden).
    #[error("step {} `{}`: the plan does not validate: {}", .step + 1, .function, .reason)]
    Invalid {
        step: usize,
        function: String,
        reason: String,
    },
}

/// Why an atom cannot be a fact of a scene's kitchen; each names the offending
/// predicate or argument and what the kitchen has instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FactError {
    /// The domain has no such predicate.
    #[error("the kitchen domain has no predicate `{predicate}` (it has {})", .known.join(", "))]
    UnknownPredicate {
        predicate: String,
        /// The domain's predicates.
        known: Vec<String>,
    },
    /// The predicate takes another number of arguments.
    #[error(
        "`{predicate}` takes {} argument{} ({}), not {given}",
        .wanted.len(),
        if .wanted.len() == 1 { "" } else { "s" },
        .wanted.join(" ")
    )]
    Arity {
        predicate: String,
        /// The predicate's parameters, `?name - type` each.
        wanted: Vec<String>,
        given: usize,
    },
    /// An argument is no object of the scene.
    #[error("the kitchen has no object `{object}` (it has {})", .known.join(", "))]
    UnknownObject {
        object: String,
        /// The scene's objects, sorted.
        known: Vec<String>,
    },
    /// An argument is an object of the wrong type for its place.
    #[error(
        "`{object}` is a {kind}, but `{predicate}` wants a {wanted_type} there ({})",
        .wanted.join(" ")
    )]
    WrongType {
        object: String,
        /// The object's kind.
        kind: String,
        predicate: String,
        /// The type the predicate wants in the argument's place.
        wanted_type: String,
        /// The predicate's parameters, `?name - type` each.
        wanted: Vec<String>,
    },
}

/// The kitchen domain, parsed once, with which recipes are planned.
#[derive(Debug, Clone)]
pub struct Kitchen {
    text: String,
    file: String,
    domain: Domain,
    /// Predicates that some action adds or deletes; the others are static.
    changed: BTreeSet<String>,
}

/// A step problem grounded and ready for search.
struct Grounded {
    problem: Problem,
    task: GroundedTask,
    initial: State,
}

impl Kitchen {
    /// Parses a kitchen domain text (`file` names it in diagnostics).
    pub fn new(text: &str, file: &str) -> Result<Kitchen, PlanError> {
        let domain = parse_domain(text, file).map_err(|d| PlanError::Pddl {
            what: file.to_string(),
            message: d.to_string(),
        })?;
        let changed = changed_predicates(&domain);
        Ok(Kitchen {
            text: text.to_string(),
            file: file.to_string(),
            domain,
            changed,
        })
    }

    /// The domain souschef ships with.
    pub fn bundled() -> Result<Kitchen, PlanError> {
        Kitchen::new(super::bundled::DOMAIN, "pddl/kitchen/domain.pddl")
    }

    /// The domain text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Why `atom` cannot be a fact of `scene`'s kitchen: a predicate the domain does not
    /// have, the wrong number of arguments, or an argument that is no object of the scene
    /// or not of the type the predicate wants. An operator's edit of the world is checked
    /// with it, so that a fact no step could use is refused where it is typed.
    pub fn check_fact(&self, scene: &Scene, atom: &Atom) -> Result<(), FactError> {
        let predicates = &self.domain.predicates;
        let Some(signature) = predicates.iter().find(|p| p.name.text == atom.predicate) else {
            return Err(FactError::UnknownPredicate {
                predicate: atom.predicate.clone(),
                known: predicates.iter().map(|p| p.name.text.clone()).collect(),
            });
        };
        let wanted: Vec<String> = signature
            .params
            .iter()
            .map(|p| format!("{} - {}", p.name.text, param_type(&p.types)))
            .collect();
        if signature.params.len() != atom.args.len() {
            return Err(FactError::Arity {
                predicate: atom.predicate.clone(),
                wanted,
                given: atom.args.len(),
            });
        }
        for (arg, param) in atom.args.iter().zip(&signature.params) {
            let Some(kind) = scene.kind_of(arg) else {
                let mut known: Vec<String> = scene.all_names().map(str::to_string).collect();
                known.sort_unstable();
                return Err(FactError::UnknownObject {
                    object: arg.clone(),
                    known,
                });
            };
            let ty = param_type(&param.types);
            let fits = ty == "object" || Kind::from_name(ty).is_some_and(|k| kind.is_a(k));
            if !fits {
                return Err(FactError::WrongType {
                    object: arg.clone(),
                    kind: kind.name().to_string(),
                    predicate: atom.predicate.clone(),
                    wanted_type: ty.to_string(),
                    wanted,
                });
            }
        }
        Ok(())
    }

    /// `state` with the scene's static facts (of predicates no action changes, such as
    /// which vessels have a burner): they belong to the kitchen, not to a state, so a
    /// state edited or recorded without them still plans in that kitchen.
    pub fn with_scene_statics(&self, scene: &Scene, state: &BTreeSet<Atom>) -> BTreeSet<Atom> {
        let mut full = state.clone();
        full.extend(
            scene
                .init
                .iter()
                .filter(|a| !self.changed.contains(&a.predicate))
                .cloned(),
        );
        full
    }

    fn ground_text(
        &self,
        domain: &Domain,
        problem: &str,
        name: &str,
        state: &BTreeSet<Atom>,
        for_search: bool,
    ) -> Result<Grounded, PlanError> {
        let pddl_error = |message: String| PlanError::Pddl {
            what: name.to_string(),
            message,
        };
        let parsed = parse_problem(problem, name).map_err(|d| pddl_error(d.to_string()))?;
        let mut task = ground(domain, &parsed).map_err(|e| pddl_error(e.to_string()))?;
        if for_search {
            prefer_first_arm(&mut task.task);
            keep_relevant(&mut task.task);
        }
        let atoms: Vec<GroundAtom> = state.iter().cloned().collect();
        let initial = task
            .state_from_atoms(atoms.iter())
            .map_err(|e| PlanError::BadState(e.to_string()))?;
        Ok(Grounded {
            problem: parsed,
            task,
            initial,
        })
    }

    /// The PDDL problem text of one step from `state` (what `--problem-out` writes).
    pub fn step_problem(
        &self,
        scene: &Scene,
        step_index: usize,
        step: &StepGoal,
        state: &BTreeSet<Atom>,
    ) -> String {
        let goal: Vec<Literal> = step.literals().cloned().collect();
        problem_text(&step_problem_name(step_index), scene, state, &goal)
    }

    /// Plans steps `from..` one at a time, starting from `state`; each step's plan is
    /// optimal with the default configuration.
    pub fn plan_stepwise(
        &self,
        scene: &Scene,
        steps: &[StepGoal],
        from: usize,
        state: &BTreeSet<Atom>,
        config: &PlanConfig,
    ) -> Result<RecipePlan, PlanError> {
        let state = &self.with_scene_statics(scene, state);
        let mut current = state.clone();
        let mut planned = Vec::new();
        // Every state a step starts in is reachable from this one, so a task grounded
        // once holds every operator the later steps can use: only the goal and the
        // start state change from step to step.
        let base = steps.get(from).and_then(|first| {
            let problem = self.step_problem(scene, from, first, state);
            let mut grounded = self
                .ground_text(&self.domain, &problem, "recipe.pddl", state, false)
                .ok()?;
            prefer_first_arm(&mut grounded.task.task);
            // Only operators that some step's goal needs matter; dropping the others
            // once makes narrowing each step cheaper.
            let mut needed: Vec<FactId> = steps[from..]
                .iter()
                .filter_map(|s| step_goal_facts(&grounded, s))
                .flatten()
                .collect();
            needed.sort_unstable();
            needed.dedup();
            let task = &mut grounded.task.task;
            task.operators = task.narrowed(&grounded.initial, &needed).0.operators;
            Some(grounded)
        });
        for (index, step) in steps.iter().enumerate().skip(from) {
            let problem = self.step_problem(scene, index, step, &current);
            let name = format!("{}.pddl", step_problem_name(index));
            let function = step.kind.to_string();
            let invalid = |reason: String| PlanError::Invalid {
                step: index,
                function: function.clone(),
                reason,
            };
            let fast = base
                .as_ref()
                .and_then(|b| Some((b, step_start_and_goal(b, step, &current)?)));
            let slow;
            let (grounded, initial, goal, ops) = match fast {
                Some((b, (initial, goal))) => {
                    let task = &b.task.task;
                    match search_narrowed(task, &initial, &goal, config.stepwise_algorithm, config)
                    {
                        Ok(ops) => (b, initial, goal, ops),
                        Err(_) => {
                            // The step grounded on its own explains the failure.
                            let g =
                                self.ground_text(&self.domain, &problem, &name, &current, true)?;
                            let outcome = search(&g, config.stepwise_algorithm, config.time_limit)
                                .err()
                                .unwrap_or(Outcome::Unsolvable);
                            return Err(self.failure(outcome, index, step, &g, &current));
                        }
                    }
                }
                None => {
                    slow = self.ground_text(&self.domain, &problem, &name, &current, true)?;
                    let ops = search(&slow, config.stepwise_algorithm, config.time_limit)
                        .map_err(|outcome| self.failure(outcome, index, step, &slow, &current))?;
                    let goal = slow.task.task.goal.clone();
                    (&slow, slow.initial.clone(), goal, ops)
                }
            };
            let task = &grounded.task.task;
            let (final_state, actions) =
                label_actions(task, &initial, &ops, step).map_err(&invalid)?;
            if !goal.iter().all(|&f| final_state.contains(f)) {
                return Err(invalid("the plan does not reach the step's goal".into()));
            }
            let parsed = parse_problem(&problem, &name).map_err(|d| PlanError::Pddl {
                what: name.clone(),
                message: d.to_string(),
            })?;
            validate_actions(&self.domain, &parsed, &actions).map_err(&invalid)?;
            let next = atoms_after(&grounded.task, &final_state, &current);
            planned.push(PlannedStep {
                kind: step.kind.clone(),
                goal: step.literals().cloned().collect(),
                actions,
                state_after: next.clone(),
            });
            current = next;
        }
        Ok(RecipePlan {
            mode: Mode::Stepwise,
            first_step: from,
            initial: state.clone(),
            steps: planned,
        })
    }

    /// Plans steps `from..` as one task: the functions' goals are reached in recipe
    /// order, the planner may place filled-in actions anywhere before they are needed,
    /// and what a function set up stays protected until a later function changes it.
    pub fn plan_whole(
        &self,
        scene: &Scene,
        steps: &[StepGoal],
        from: usize,
        state: &BTreeSet<Atom>,
        config: &PlanConfig,
    ) -> Result<RecipePlan, PlanError> {
        let state = &self.with_scene_statics(scene, state);
        let rest = &steps[from.min(steps.len())..];
        let compiled = compile::compile_whole_recipe(&self.text, &self.file, scene, state, rest)
            .map_err(|e| PlanError::Pddl {
                what: "whole-recipe domain".into(),
                message: e.to_string(),
            })?;
        let domain = parse_domain(&compiled.domain, "whole-recipe-domain.pddl").map_err(|d| {
            PlanError::Pddl {
                what: "whole-recipe domain".into(),
                message: d.to_string(),
            }
        })?;
        let mut with_counter = state.clone();
        with_counter.insert(Atom::new("step-0", &[]));
        let grounded = self.ground_text(
            &domain,
            &compiled.problem,
            "whole-recipe.pddl",
            &with_counter,
            true,
        )?;
        let mut memo = WindowMemo::default();
        let mut last_failure = None;
        // First the functions one after another, each reached optimally from where the
        // previous one left the kitchen; only when that runs into a dead end, the
        // configured searches over the whole task.
        let mut first = stagewise(&grounded, compiled.functions, config);
        if first.is_none() {
            for &algorithm in &config.whole_algorithms {
                match search(&grounded, algorithm, config.time_limit) {
                    Ok(ops) => {
                        let ops = eliminate_redundant_actions(
                            &grounded.task.task,
                            &grounded.initial,
                            ops,
                            || false,
                        );
                        if first
                            .as_ref()
                            .is_none_or(|b: &Vec<OpId>| ops.len() < b.len())
                        {
                            first = Some(ops);
                        }
                    }
                    Err(outcome) => last_failure = Some(outcome),
                }
            }
        }
        let best =
            first.map(|ops| improve_by_windows(&grounded, ops, config.time_limit, &mut memo));
        let Some(ops) = best else {
            // Find the first step that cannot be reached, step by step, to explain it.
            let outcome = last_failure.unwrap_or(Outcome::Unsolvable);
            self.plan_stepwise(scene, steps, from, state, config)?;
            let end = steps.len().saturating_sub(1);
            return Err(match outcome {
                Outcome::LimitReached(limit) => PlanError::Limit {
                    step: end,
                    function: "whole recipe".into(),
                    limit: limit.to_string(),
                },
                _ => PlanError::NoPlan {
                    step: end,
                    function: "whole recipe".into(),
                    explanation: Explanation::conflict(
                        "each step can be planned on its own, but not with the set-ups of \
                         earlier functions kept",
                    ),
                },
            });
        };
        let task = &grounded.task.task;
        let mut translated = Vec::new();
        for &op in &ops {
            let o = &task.operators[op as usize];
            if o.auxiliary {
                continue;
            }
            translated.push(compiled.translate(&o.name, &o.args));
        }
        self.replay_whole(scene, rest, from, state, &translated)
    }

    /// Splits a translated whole-recipe plan into steps, replaying it in the plain
    /// kitchen domain to check every action and record the states between steps.
    fn replay_whole(
        &self,
        scene: &Scene,
        steps: &[StepGoal],
        from: usize,
        state: &BTreeSet<Atom>,
        plan: &[Translated],
    ) -> Result<RecipePlan, PlanError> {
        let end_goal: Vec<Literal> = steps
            .last()
            .map(|s| s.literals().cloned().collect())
            .unwrap_or_default();
        let problem = problem_text("whole-recipe-check", scene, state, &end_goal);
        let grounded = self.ground_text(
            &self.domain,
            &problem,
            "whole-recipe-check.pddl",
            state,
            false,
        )?;
        let task = &grounded.task.task;
        let mut current = grounded.initial.clone();
        let mut atoms = state.clone();
        let mut planned: Vec<PlannedStep> = Vec::new();
        let mut actions = Vec::new();
        let mut step_index = 0;
        let invalid = |step: usize, reason: String| PlanError::Invalid {
            step: from + step,
            function: steps
                .get(step)
                .map_or_else(|| "end".to_string(), |s| s.kind.to_string()),
            reason,
        };
        for item in plan {
            let (name, args, realises) = match item {
                Translated::FillIn { name, args } => (name, args, None),
                Translated::Realise { step, name, args } => (name, args, Some(*step)),
                Translated::Skip { step } => {
                    self.close_step(
                        &mut planned,
                        &steps[*step],
                        &mut actions,
                        &grounded,
                        &current,
                        &mut atoms,
                    );
                    step_index = step + 1;
                    continue;
                }
            };
            let op = find_operator(task, name, args).ok_or_else(|| {
                invalid(
                    step_index,
                    format!("({name} {}) is not an action of the task", args.join(" ")),
                )
            })?;
            let o = &task.operators[op];
            if !o.is_applicable(&current) {
                return Err(invalid(
                    step_index,
                    format!("({name} {}) is not applicable", args.join(" ")),
                ));
            }
            current = o.apply(&current);
            actions.push(PlannedAction {
                name: name.clone(),
                args: args.clone(),
                filled_in: realises.is_none(),
            });
            if let Some(step) = realises {
                let goal_holds = steps[step]
                    .function_goal
                    .iter()
                    .all(|l| literal_holds(&grounded.task, &current, l));
                if !goal_holds {
                    return Err(invalid(
                        step,
                        "the function's goal does not hold after it".into(),
                    ));
                }
                self.close_step(
                    &mut planned,
                    &steps[step],
                    &mut actions,
                    &grounded,
                    &current,
                    &mut atoms,
                );
                step_index = step + 1;
            }
        }
        if !task.is_goal(&current) {
            return Err(invalid(
                steps.len().saturating_sub(1),
                "the end condition does not hold".into(),
            ));
        }
        let all: Vec<PlannedAction> = planned
            .iter()
            .flat_map(|s| s.actions.iter().cloned())
            .chain(actions.iter().cloned())
            .collect();
        validate_actions(&self.domain, &grounded.problem, &all)
            .map_err(|reason| invalid(steps.len().saturating_sub(1), reason))?;
        if let Some(end) = steps.last() {
            self.close_step(
                &mut planned,
                end,
                &mut actions,
                &grounded,
                &current,
                &mut atoms,
            );
        }
        Ok(RecipePlan {
            mode: Mode::Whole,
            first_step: from,
            initial: state.clone(),
            steps: planned,
        })
    }

    fn close_step(
        &self,
        planned: &mut Vec<PlannedStep>,
        step: &StepGoal,
        actions: &mut Vec<PlannedAction>,
        grounded: &Grounded,
        current: &State,
        atoms: &mut BTreeSet<Atom>,
    ) {
        *atoms = atoms_after(&grounded.task, current, atoms);
        planned.push(PlannedStep {
            kind: step.kind.clone(),
            goal: step.literals().cloned().collect(),
            actions: std::mem::take(actions),
            state_after: atoms.clone(),
        });
    }

    fn failure(
        &self,
        outcome: Outcome,
        index: usize,
        step: &StepGoal,
        grounded: &Grounded,
        state: &BTreeSet<Atom>,
    ) -> PlanError {
        let function = step.kind.to_string();
        match outcome {
            Outcome::LimitReached(limit) => PlanError::Limit {
                step: index,
                function,
                limit: limit.to_string(),
            },
            _ => PlanError::NoPlan {
                step: index,
                function,
                explanation: explain_step(
                    &self.domain,
                    &grounded.problem,
                    &self.text,
                    &grounded.task,
                    step,
                    state,
                ),
            },
        }
    }
}

/// The predicates that an action of the domain adds or deletes.
fn changed_predicates(domain: &Domain) -> BTreeSet<String> {
    fn walk(effect: &Effect, out: &mut BTreeSet<String>) {
        match effect {
            Effect::And(parts, _) => parts.iter().for_each(|e| walk(e, out)),
            Effect::Add(atom) | Effect::Delete(atom, _) => {
                out.insert(atom.predicate.as_str().to_string());
            }
            Effect::Forall(_, inner, _) | Effect::When(_, inner, _) => walk(inner, out),
            Effect::IncreaseCost(..) => {}
        }
    }
    let mut out = BTreeSet::new();
    for action in &domain.actions {
        if let Some(effect) = &action.effect {
            walk(effect, &mut out);
        }
    }
    out
}

/// A step's start state and goal facts in the base task. `None` when a literal or an
/// atom of the state has no fact in the base task (the caller grounds the step then).
fn step_start_and_goal(
    base: &Grounded,
    step: &StepGoal,
    state: &BTreeSet<Atom>,
) -> Option<(State, Vec<FactId>)> {
    let atoms: Vec<GroundAtom> = state.iter().cloned().collect();
    let initial = base.task.state_from_atoms(atoms.iter()).ok()?;
    Some((initial, step_goal_facts(base, step)?))
}

/// A step's goal as facts of the base task, sorted; `None` when a literal has none.
fn step_goal_facts(base: &Grounded, step: &StepGoal) -> Option<Vec<FactId>> {
    use crate::pddl::task::FactKind;
    let grounded = &base.task;
    let mut goal = Vec::new();
    for literal in step.literals() {
        let atom = literal.atom.clone();
        let fact = grounded.fact_of(&atom);
        match (literal.positive, fact) {
            (true, Some(f)) => goal.push(f),
            (true, None) if grounded.is_static_true(&atom) => {}
            (true, None) => return None,
            (false, Some(f)) => {
                let complement = grounded
                    .task
                    .facts
                    .iter()
                    .position(|x| x.kind == FactKind::Complement(f))?;
                goal.push(complement as FactId);
            }
            (false, None) if grounded.is_static_true(&atom) => return None,
            (false, None) => {}
        }
    }
    goal.sort_unstable();
    goal.dedup();
    Some(goal)
}

/// The type a parameter is declared with (`object` when none is written).
fn param_type(types: &[crate::pddl::syntax::Name]) -> &str {
    types.first().map_or("object", |t| t.text.as_str())
}
