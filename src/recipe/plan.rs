//! Planning a recipe in the kitchen domain, step by step (the paper's method: each
//! function planned from the state the previous one left) or as a whole (one task in
//! which the functions' goals are reached in recipe order and what a function set up
//! stays protected). Both give the same result shape: per step the function, its goal,
//! its actions (each realising the function or filled in) and the state after it.

use std::collections::{BTreeSet, HashMap};
use std::fmt;
use std::time::Duration;

use crate::pddl::ground::{GroundAtom, GroundedTask, ground};
use crate::pddl::search::{
    Algorithm, Outcome, Pruning, SearchConfig, eliminate_redundant_actions, solve,
};
use crate::pddl::syntax::Effect;
use crate::pddl::task::{FactId, OpId, State, Task};
use crate::pddl::{Domain, PlanStep, Problem, parse_domain, parse_problem, validate};

use super::compile::{self, Translated, may_realise, problem_text, step_problem_name};
use super::explain::{Explanation, explain_step};
use super::function::Kind;
use super::goals::{Literal, StepGoal, StepKind};
use super::scene::{Atom, Scene};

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

/// The kitchen domain, parsed once, with which recipes are planned.
#[derive(Debug, Clone)]
pub struct Kitchen {
    text: String,
    file: String,
    domain: Domain,
    /// Predicates that some action adds or deletes; the others are static.
    changed: BTreeSet<String>,
}

fn to_ground(atom: &Atom) -> GroundAtom {
    let args: Vec<&str> = atom.args.iter().map(String::as_str).collect();
    GroundAtom::new(&atom.predicate, &args)
}

fn from_ground(atom: &GroundAtom) -> Atom {
    Atom {
        predicate: atom.predicate.clone(),
        args: atom.args.clone(),
    }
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
    pub fn check_fact(&self, scene: &Scene, atom: &Atom) -> Result<(), String> {
        let predicates = &self.domain.predicates;
        let Some(signature) = predicates.iter().find(|p| p.name.text == atom.predicate) else {
            let known: Vec<&str> = predicates.iter().map(|p| p.name.text.as_str()).collect();
            return Err(format!(
                "the kitchen domain has no predicate `{}` (it has {})",
                atom.predicate,
                known.join(", ")
            ));
        };
        let wanted: Vec<String> = signature
            .params
            .iter()
            .map(|p| format!("{} - {}", p.name.text, param_type(&p.types)))
            .collect();
        if signature.params.len() != atom.args.len() {
            return Err(format!(
                "`{}` takes {} argument{} ({}), not {}",
                atom.predicate,
                signature.params.len(),
                if signature.params.len() == 1 { "" } else { "s" },
                wanted.join(" "),
                atom.args.len()
            ));
        }
        for (arg, param) in atom.args.iter().zip(&signature.params) {
            let Some(kind) = scene.kind_of(arg) else {
                let mut names: Vec<&str> = scene.all_names().collect();
                names.sort_unstable();
                return Err(format!(
                    "the kitchen has no object `{arg}` (it has {})",
                    names.join(", ")
                ));
            };
            let ty = param_type(&param.types);
            let fits = ty == "object" || Kind::from_name(ty).is_some_and(|k| kind.is_a(k));
            if !fits {
                return Err(format!(
                    "`{arg}` is a {}, but `{}` wants a {ty} there ({})",
                    kind.name(),
                    atom.predicate,
                    wanted.join(" ")
                ));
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
        let atoms: Vec<GroundAtom> = state.iter().map(to_ground).collect();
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
    let atoms: Vec<GroundAtom> = state.iter().map(to_ground).collect();
    let initial = base.task.state_from_atoms(atoms.iter()).ok()?;
    Some((initial, step_goal_facts(base, step)?))
}

/// A step's goal as facts of the base task, sorted; `None` when a literal has none.
fn step_goal_facts(base: &Grounded, step: &StepGoal) -> Option<Vec<FactId>> {
    use crate::pddl::task::FactKind;
    let grounded = &base.task;
    let mut goal = Vec::new();
    for literal in step.literals() {
        let atom = to_ground(&literal.atom);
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

/// Searches `task` from `initial` to `goal` on the task narrowed to the operators that
/// can matter there ([`Task::narrowed`]); the plan comes back in `task`'s operator ids.
fn search_narrowed(
    task: &Task,
    initial: &State,
    goal: &[FactId],
    algorithm: Algorithm,
    config: &PlanConfig,
) -> Result<Vec<OpId>, Outcome> {
    search_narrowed_within(
        task,
        initial,
        goal,
        algorithm,
        config.time_limit,
        None,
        false,
    )
}

/// [`search_narrowed`] with a cost bound: only plans cheaper than `bound` are sought.
/// With `renumber`, the narrowed task's facts are renumbered by [`renumber_facts`]
/// (which the whole-recipe searches gain from; step searches do not, so they keep the
/// grounder's numbering and with it their plans).
fn search_narrowed_within(
    task: &Task,
    initial: &State,
    goal: &[FactId],
    algorithm: Algorithm,
    time_limit: Option<Duration>,
    bound: Option<u64>,
    renumber: bool,
) -> Result<Vec<OpId>, Outcome> {
    let (mut narrow, mut original) = narrowed_for_search(task, initial, goal);
    project_to_relevant(&mut narrow, &mut original);
    if renumber {
        renumber_facts(&mut narrow);
    }
    let mut search = kitchen_search(algorithm);
    search.time_limit = time_limit;
    search.cost_bound = bound;

    let r = solve(&narrow, &search);
    match r.outcome {
        Outcome::Plan { ops, .. } => Ok(ops.iter().map(|&o| original[o as usize]).collect()),
        other => Err(other),
    }
}

/// Drops the facts that no operator reads or changes and that the goal does not name,
/// and numbers the rest so that the facts with the fewest achievers get the highest ids
/// (among equals, the earlier-grounded fact the higher id). Search does not care how
/// facts are numbered, but LM-cut does: of a relaxed operator's preconditions tied at
/// the largest `h_max`, it chooses the one its exploration reaches last, the order in
/// which facts of equal cost are reached follows their numbers, and its estimate
/// depends on that choice. Numbering this way tends to make the cuts run through the
/// facts only a few actions give (what a hand holds, where a vessel is) rather than the
/// ones many actions give (a free arm, the robot's spot). On the whole-recipe tasks of
/// the bundled recipes under all-in-kitchen it saves a fifth of the instructions for
/// the poached egg, 7% for the broccoli, and costs 18% for the scrambled egg, with
/// plans of the same length. Plans are unaffected otherwise: every
/// operator keeps its place, and states map one to one. Tasks with conditional effects
/// are left as they are (their effect conditions would need renumbering too, and the
/// kitchen has none).
fn renumber_facts(task: &mut Task) {
    use crate::pddl::task::FactKind;
    if task.operators.iter().any(|o| !o.conditional.is_empty()) {
        return;
    }
    let n = task.num_facts();
    let mut used = vec![false; n];
    let mut achievers = vec![0usize; n];
    for &g in &task.goal {
        used[g as usize] = true;
    }
    for o in &task.operators {
        for &f in o.precondition.iter().chain(&o.delete) {
            used[f as usize] = true;
        }
        for &f in &o.add {
            used[f as usize] = true;
            achievers[f as usize] += 1;
        }
    }
    // Old ids from the new id 0 upwards: most achievers first, ties latest-grounded first.
    let mut order: Vec<usize> = (0..n).rev().filter(|&f| used[f]).collect();
    order.sort_by_key(|&f| std::cmp::Reverse(achievers[f]));
    let mut new_id = vec![FactId::MAX; n];
    for (new, &old) in order.iter().enumerate() {
        new_id[old] = new as FactId;
    }
    let renumber = |facts: &mut Vec<FactId>| {
        for f in facts.iter_mut() {
            *f = new_id[*f as usize];
        }
        facts.sort_unstable();
    };
    for o in &mut task.operators {
        renumber(&mut o.precondition);
        renumber(&mut o.add);
        renumber(&mut o.delete);
    }
    renumber(&mut task.goal);
    task.initial = State::from_facts(
        order.len(),
        task.initial
            .iter()
            .map(|f| new_id[f as usize])
            .filter(|&f| f != FactId::MAX),
    );
    task.facts = order
        .iter()
        .map(|&old| {
            let mut fact = task.facts[old].clone();
            if let FactKind::Complement(of) = fact.kind {
                // A complement whose atom was dropped stands for nothing in this task.
                fact.kind = match new_id[of as usize] {
                    FactId::MAX => FactKind::Auxiliary,
                    id => FactKind::Complement(id),
                };
            }
            fact
        })
        .collect();
}

/// What operators must share for one to make another redundant: preconditions,
/// deletes, cost and whether they are auxiliary.
type GroupKey<'a> = (&'a [FactId], &'a [FactId], u32, bool);

/// [`Task::narrowed`] for a search only: the operators that can matter from `initial`
/// to `goal`, with the original id of each, but without the names of operators and
/// facts, which search never reads (the plan is read back through the original ids).
/// Copying the names made up a good part of a short search's time.
fn narrowed_for_search(task: &Task, initial: &State, goal: &[FactId]) -> (Task, Vec<OpId>) {
    use crate::pddl::task::{Fact, Operator};
    let reachable = task.reachable_operators(initial);
    let kept = task.relevant_operators(goal, &reachable);
    let original: Vec<OpId> = (0..task.operators.len() as OpId)
        .filter(|&o| kept[o as usize])
        .collect();
    let operators = original
        .iter()
        .map(|&o| {
            let op = &task.operators[o as usize];
            Operator {
                name: String::new(),
                args: Vec::new(),
                precondition: op.precondition.clone(),
                add: op.add.clone(),
                delete: op.delete.clone(),
                conditional: op.conditional.clone(),
                cost: op.cost,
                auxiliary: op.auxiliary,
            }
        })
        .collect();
    let facts = task
        .facts
        .iter()
        .map(|f| Fact {
            predicate: String::new(),
            args: Vec::new(),
            kind: f.kind.clone(),
        })
        .collect();
    let narrow = Task {
        facts,
        operators,
        initial: initial.clone(),
        goal: goal.to_vec(),
        has_cost_metric: task.has_cost_metric,
    };
    (narrow, original)
}

/// Restricts `task` to the facts its search can observe, without losing any plan or any
/// optimal cost: a fact that is neither a precondition nor a goal never decides
/// anything, so effects on it are dropped (states that differ only there become one).
/// An operator then left without an add effect can only hurt and is dropped, and of
/// operators with the same preconditions, deletes, cost and kind, one whose adds are a
/// subset of another's is dropped (the other reaches a superset state, in which every
/// later precondition and the goal still hold; of equal ones the first stays).
/// `original` maps the kept operators back to ids of the task `task` was narrowed from.
/// Tasks with conditional effects are left as they are.
fn project_to_relevant(task: &mut Task, original: &mut Vec<OpId>) {
    if task.operators.iter().any(|o| !o.conditional.is_empty()) {
        return;
    }
    let mut relevant = vec![false; task.num_facts()];
    for &g in &task.goal {
        relevant[g as usize] = true;
    }
    for o in &task.operators {
        for &f in &o.precondition {
            relevant[f as usize] = true;
        }
    }
    for o in &mut task.operators {
        o.add.retain(|&f| relevant[f as usize]);
        o.delete.retain(|&f| relevant[f as usize]);
        o.add.sort_unstable();
        o.add.dedup();
        o.delete.sort_unstable();
        o.delete.dedup();
    }
    // Operators grouped by what they need, delete and cost; within a group the kept
    // ones have adds of which none contains another's.
    let mut groups: HashMap<GroupKey, Vec<usize>> = HashMap::new();
    let mut keep = vec![false; task.operators.len()];
    let is_subset =
        |small: &[FactId], large: &[FactId]| small.iter().all(|f| large.binary_search(f).is_ok());
    for (i, o) in task.operators.iter().enumerate() {
        if o.add.is_empty() {
            continue;
        }
        let kept = groups
            .entry((&o.precondition, &o.delete, o.cost, o.auxiliary))
            .or_default();
        if kept
            .iter()
            .any(|&k| is_subset(&o.add, &task.operators[k].add))
        {
            continue;
        }
        kept.retain(|&k| {
            let dominated = is_subset(&task.operators[k].add, &o.add);
            if dominated {
                keep[k] = false;
            }
            !dominated
        });
        kept.push(i);
        keep[i] = true;
    }
    drop(groups);
    let mut index = 0;
    task.operators.retain(|_| {
        index += 1;
        keep[index - 1]
    });
    let mut index = 0;
    original.retain(|_| {
        index += 1;
        keep[index - 1]
    });
}

/// Breaks the symmetry of the two arms: an action that needs arm2 free and does not
/// involve arm1 is only used while arm1 is busy. With both arms free the state is the
/// same with the arms swapped, so using arm1 loses no plan and no optimal length.
fn prefer_first_arm(task: &mut Task) {
    use crate::pddl::task::FactKind;
    let atom = |name: &str| {
        task.facts.iter().position(|f| {
            f.kind == FactKind::Atom && f.predicate == "arm-free" && f.args == [name.to_string()]
        })
    };
    let (Some(free1), Some(free2)) = (atom("arm1"), atom("arm2")) else {
        return;
    };
    let Some(busy1) = task
        .facts
        .iter()
        .position(|f| f.kind == FactKind::Complement(free1 as u32))
    else {
        return;
    };
    for o in &mut task.operators {
        let uses_arm1 = o.args.iter().any(|a| a == "arm1");
        if !uses_arm1 && o.precondition.contains(&(free2 as u32)) {
            o.precondition.push(busy1 as u32);
            o.precondition.sort_unstable();
            o.precondition.dedup();
        }
    }
}

/// Keeps only the operators that can contribute to the goal (see
/// [`Task::relevant_operators`]; no plan is lost).
fn keep_relevant(task: &mut Task) {
    let kept = task.relevant_operators(&task.goal, &vec![true; task.operators.len()]);
    let mut index = 0;
    task.operators.retain(|_| {
        let keep = kept[index];
        index += 1;
        keep
    });
}

/// The search settings of kitchen tasks. They have one robot, whose every move
/// interferes with every action at the spots it leaves and reaches, so stubborn sets
/// prune nothing there and only cost time (8% more instructions on the bundled
/// recipes); they are left off.
fn kitchen_search(algorithm: Algorithm) -> SearchConfig {
    let mut config = SearchConfig::new(algorithm);
    config.pruning = Pruning::None;
    config
}

fn search(
    grounded: &Grounded,
    algorithm: Algorithm,
    time_limit: Option<Duration>,
) -> Result<Vec<OpId>, Outcome> {
    let mut task = grounded.task.task.clone();
    task.initial = grounded.initial.clone();
    let mut config = kitchen_search(algorithm);
    config.time_limit = time_limit;
    match solve(&task, &config).outcome {
        Outcome::Plan { ops, .. } => Ok(ops),
        other => Err(other),
    }
}

/// Checks actions against the lifted domain and a problem with the PDDL validator.
fn validate_actions(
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

fn find_operator(task: &Task, name: &str, args: &[String]) -> Option<usize> {
    task.operators
        .iter()
        .position(|o| o.name == name && o.args == args)
}

fn literal_holds(task: &GroundedTask, state: &State, literal: &Literal) -> bool {
    let atom = to_ground(&literal.atom);
    let is_true = match task.fact_of(&atom) {
        Some(f) => state.contains(f),
        None => task.is_static_true(&atom),
    };
    is_true == literal.positive
}

/// The true atoms of `state`, with the static atoms of `before` (which the grounded
/// task leaves out) kept.
fn atoms_after(task: &GroundedTask, state: &State, before: &BTreeSet<Atom>) -> BTreeSet<Atom> {
    let mut atoms: BTreeSet<Atom> = task.atoms_of_state(state).iter().map(from_ground).collect();
    for atom in before {
        if task.is_static_true(&to_ground(atom)) {
            atoms.insert(atom.clone());
        }
    }
    atoms
}

/// Applies a step's plan, marking the action that realises the function (the last one
/// of a realising kind that makes a function goal literal true) and the filled-in rest.
fn label_actions(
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
fn needed_facts(task: &Task, start: &State, suffix: &[OpId]) -> Vec<u32> {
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
fn states_along(task: &Task, initial: &State, plan: &[OpId]) -> Option<Vec<State>> {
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

/// How many functions ahead each stage of [`stagewise`] plans.
const STAGE_LOOKAHEAD: usize = 3;

/// A plan of the whole-recipe task made stage by stage, with lookahead: from the state
/// the previous stage left, the shortest way past functions k..k+[`STAGE_LOOKAHEAD`]
/// (past the last one: to the task's goal), of which the actions up to the one
/// realising function k are kept. Looking ahead places the fill-ins of a function
/// where the next ones need them (fetch the egg bowl on the way), at the price of
/// optimal searches of a few functions each. `None` when a stage has no plan from
/// there, since an earlier stage's choice can rule out a later function.
fn stagewise(grounded: &Grounded, functions: usize, config: &PlanConfig) -> Option<Vec<OpId>> {
    use crate::pddl::task::FactKind;
    let task = &grounded.task.task;
    let counter = |k: usize| {
        let name = format!("step-{k}");
        task.facts
            .iter()
            .position(|f| f.kind == FactKind::Atom && f.predicate == name && f.args.is_empty())
            .map(|f| f as FactId)
    };
    let realising = |op: OpId| {
        let name = &task.operators[op as usize].name;
        name.starts_with("step-") || name.starts_with("skip-")
    };
    let mut state = grounded.initial.clone();
    let mut plan = Vec::new();
    let mut k = 0;
    while k < functions.max(1) {
        let target = k + STAGE_LOOKAHEAD;
        let goal = if target >= functions {
            task.goal.clone()
        } else {
            vec![counter(target)?]
        };
        let ops = search_narrowed_within(
            task,
            &state,
            &goal,
            Algorithm::AstarLmcut,
            config.time_limit,
            None,
            true,
        )
        .ok()?;
        // Keep the plan up to the action realising function k (all of it at the end).
        let keep = if target >= functions {
            ops.len()
        } else {
            ops.iter()
                .position(|&op| realising(op))
                .map_or(ops.len(), |i| i + 1)
        };
        for &op in &ops[..keep] {
            state = task.operators[op as usize].apply(&state);
        }
        plan.extend_from_slice(&ops[..keep]);
        if target >= functions {
            break;
        }
        k += 1;
    }
    task.is_goal(&state).then_some(plan)
}

/// The windows searched during one whole-recipe planning: the plans of different
/// searches, and the passes over one plan, meet the same windows again.
#[derive(Default)]
struct WindowMemo {
    /// Per window (start state, goal facts), what its search found.
    searched: HashMap<(State, Vec<FactId>), Searched>,
}

/// What one window search found: the bound it searched below, and the optimal plan if
/// one costs less.
type Searched = (u64, Option<Vec<OpId>>);

impl WindowMemo {
    /// An optimal plan from `start` to `goal` that costs less than `bound`, if any.
    fn shortest(
        &mut self,
        task: &Task,
        start: &State,
        goal: Vec<FactId>,
        bound: u64,
        time_limit: Option<Duration>,
    ) -> Option<Vec<OpId>> {
        let key = (start.clone(), goal);
        if let Some((searched, found)) = self.searched.get(&key) {
            match found {
                Some(ops) if task.plan_cost(ops) < bound => return Some(ops.clone()),
                Some(_) => return None,
                None if bound <= *searched => return None,
                None => {}
            }
        }
        let found = search_narrowed_within(
            task,
            start,
            &key.1,
            Algorithm::AstarLmcut,
            time_limit,
            Some(bound),
            true,
        )
        .ok();
        self.searched.insert(key, (bound, found.clone()));
        found
    }
}

/// Plan improvement by optimal re-planning of windows: for each stretch of the plan
/// that spans two consecutive functions, A* finds the shortest replacement that reaches
/// what the rest of the plan needs; repeated until no window gets shorter.
fn improve_by_windows(
    grounded: &Grounded,
    mut plan: Vec<OpId>,
    time_limit: Option<Duration>,
    memo: &mut WindowMemo,
) -> Vec<OpId> {
    let task = &grounded.task.task;
    let realising = |op: OpId| {
        let name = &task.operators[op as usize].name;
        name.starts_with("step-") || name.starts_with("skip-")
    };
    // Two passes over the windows; after an improvement the pass goes on with the
    // next window of the changed plan.
    for _ in 0..2 {
        let mut improved = false;
        let mut w = 0;
        loop {
            let Some(states) = states_along(task, &grounded.initial, &plan) else {
                return plan;
            };
            // Window boundaries: the start, after each realising action, the end.
            let mut bounds = vec![0];
            bounds.extend(
                plan.iter()
                    .enumerate()
                    .filter(|&(_, &op)| realising(op))
                    .map(|(i, _)| i + 1),
            );
            bounds.push(plan.len());
            bounds.dedup();
            if w + 1 >= bounds.len() {
                break;
            }
            let from = bounds[w];
            let to = bounds[(w + 2).min(bounds.len() - 1)];
            w += 1;
            if to <= from + 1 {
                continue;
            }
            let goal = needed_facts(task, &states[to], &plan[to..]);
            let bound = task.plan_cost(&plan[from..to]);
            if let Some(ops) = memo.shortest(task, &states[from], goal, bound, time_limit) {
                let mut candidate = plan[..from].to_vec();
                candidate.extend_from_slice(&ops);
                candidate.extend_from_slice(&plan[to..]);
                if states_along(task, &grounded.initial, &candidate)
                    .is_some_and(|s| s.last().is_some_and(|last| task.is_goal(last)))
                {
                    plan = candidate;
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
    plan
}

/// The type a parameter is declared with (`object` when none is written).
fn param_type(types: &[crate::pddl::syntax::Name]) -> &str {
    types.first().map_or("object", |t| t.text.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::task::{Fact, FactKind, Operator};

    /// Facts: 0 start, 1 goal, 2 a precondition of `finish`, 3 a fact nothing needs.
    fn task() -> Task {
        Task {
            facts: (0..4)
                .map(|i| Fact {
                    predicate: format!("f{i}"),
                    args: vec![],
                    kind: FactKind::Atom,
                })
                .collect(),
            operators: vec![
                Operator::unit("note", &[0], &[3], &[]),
                Operator::unit("prepare", &[0], &[2, 3], &[]),
                Operator::unit("prepare-again", &[0], &[2], &[]),
                Operator::unit("half", &[0], &[2], &[0]),
                Operator::unit("finish", &[2], &[1], &[3]),
            ],
            initial: State::from_facts(4, [0]),
            goal: vec![1],
            has_cost_metric: false,
        }
    }

    #[test]
    fn projection_drops_what_nothing_observes_and_keeps_the_optimal_plan() {
        let full = task();
        let (mut narrow, mut original) = narrowed_for_search(&full, &full.initial, &full.goal);
        project_to_relevant(&mut narrow, &mut original);
        // `note` only adds an unobserved fact; `prepare-again` equals `prepare` once
        // fact 3 is dropped; `half` deletes more and stays; `finish` stays.
        assert_eq!(original, vec![1, 3, 4]);
        assert!(narrow.operators.iter().all(|o| !o.add.contains(&3)));
        assert!(narrow.operators.iter().all(|o| !o.delete.contains(&3)));
        let ops = search_narrowed_within(
            &full,
            &full.initial,
            &full.goal,
            Algorithm::AstarLmcut,
            None,
            None,
            false,
        )
        .expect("a plan");
        let names: Vec<&str> = ops
            .iter()
            .map(|&o| full.operators[o as usize].name.as_str())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        assert_eq!(names[1], "finish");
    }

    #[test]
    fn renumbering_drops_unused_facts_orders_by_achievers_and_keeps_the_plans() {
        let full = task();
        let (mut narrow, mut original) = narrowed_for_search(&full, &full.initial, &full.goal);
        project_to_relevant(&mut narrow, &mut original);
        renumber_facts(&mut narrow);
        // Fact 3 is no longer read or changed and goes; fact 2 has two achievers, the
        // goal fact 1 one and the start fact 0 none: 2, 1, 0 become 0, 1, 2.
        assert_eq!(narrow.num_facts(), 3);
        assert_eq!(narrow.goal, vec![1]);
        assert!(narrow.initial.contains(2));
        assert!(!narrow.initial.contains(0) && !narrow.initial.contains(1));
        let names: Vec<&str> = original
            .iter()
            .map(|&o| full.operators[o as usize].name.as_str())
            .collect();
        assert_eq!(names, ["prepare", "half", "finish"]);
        assert_eq!(narrow.operators[0].precondition, vec![2]);
        assert_eq!(narrow.operators[0].add, vec![0]);
        assert_eq!(narrow.operators[1].delete, vec![2]);
        assert_eq!(narrow.operators[2].precondition, vec![0]);
        assert_eq!(narrow.operators[2].add, vec![1]);
        for renumber in [false, true] {
            let ops = search_narrowed_within(
                &full,
                &full.initial,
                &full.goal,
                Algorithm::AstarLmcut,
                None,
                None,
                renumber,
            )
            .expect("a plan");
            let last = states_along(&full, &full.initial, &ops).expect("applicable");
            assert!(full.is_goal(last.last().expect("a state")), "{ops:?}");
            assert_eq!(ops.len(), 2);
        }
    }
}
