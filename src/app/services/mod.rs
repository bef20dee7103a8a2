//! The services the application runs on: the session directory, the kitchen scene, and
//! the core modules behind the [`Services`] trait. Parts whose module is missing from a
//! build answer with an error that says so, and the console shows it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use super::clock::{Clock, SystemClock};
use super::command::PlanMode;
use super::effect::{Converted, Event, PlanRequest, Planned, Report, SavedSession};
use super::execution::{
    ExecutionPort, ExecutionSetup, KitchenTask, MarkError, NoRecognition, Recognition,
    RobotBackend, SharedJournal, kitchen_task,
};
use super::labelling::LabellingDesk;
use super::resume::{ResumeError, Resumed, resume_from_journal};
use super::runtime::{Reporter, Services};
use super::state::{ActionStatus, PlanAction};
use super::state::{LabellingView, Picture, PlanStep, ProbeEntry, RecipeView, SessionView};
use super::update::{CallChecker, ShapeChecker};
use crate::llm::config::LlmSection;
use crate::llm::conversion::{Converter, Overrides};
use crate::recipe::goals::end_condition;
use crate::recipe::plan::{Kitchen, PlanConfig, PlanError, PlannedStep};
use crate::recipe::{self, Scene};
use crate::recipe::{Atom, StepGoal, StepKind};
use crate::robot::GroundAction;
use crate::robot::sim::{Fault, SimConfig};
use crate::session::journal::Event as JournalEvent;
use crate::session::{LoadError, LoadedSession, Session, SessionConfig, SessionError};

mod error;
pub use error::{Failure, ServiceError};

/// A session as the console opens it: its directory, recipe and scene.
#[derive(Debug, Clone)]
pub struct SessionSetup {
    pub dir: PathBuf,
    /// The session's name: `name` in `session.toml`, else the directory's name.
    pub name: String,
    pub recipe: String,
    /// The recipe whose bundled scenes a bare scene name picks (the session's name).
    pub recipe_name: String,
    /// The scene as the operator sees it named (`all-in-kitchen`, `scene`).
    pub scene_name: String,
    pub scene: Option<Scene>,
    /// The sequence file, relative to `dir`, as `session.toml` names it (`functions`).
    pub functions: PathBuf,
}

impl SessionSetup {
    /// Opens the session in `dir` as its `session.toml` describes it (name, recipe,
    /// scene); `scene`, when given (the command line's `--scene`), replaces its scene.
    pub fn load(dir: &Path, scene: Option<&str>) -> Result<SessionSetup, ServiceError> {
        Ok(Self::from_loaded(&LoadedSession::load_with_scene(
            dir,
            scene,
            crate::vision::probe_check::probe_status,
        )?))
    }

    /// Opens the session in `dir` with the scene `scene_name` instead of the one its
    /// `session.toml` names. A directory without `session.toml` (a scratch directory
    /// holding a recipe) opens with the defaults of a new session.
    pub fn open(dir: &Path, scene_name: &str) -> Result<SessionSetup, ServiceError> {
        match LoadedSession::load_with_scene(
            dir,
            Some(scene_name),
            crate::vision::probe_check::probe_status,
        ) {
            Ok(loaded) => Ok(Self::from_loaded(&loaded)),
            Err(LoadError::Session(SessionError::NotASession { .. })) => {
                let session = Session::unconfigured(dir, SessionConfig::new(scene_name));
                Ok(Self::from_loaded(&LoadedSession::resolve(
                    session,
                    Some(scene_name),
                    crate::vision::probe_check::probe_status,
                )?))
            }
            Err(err) => Err(err.into()),
        }
    }

    /// The console's view of a session the loader read.
    pub fn from_loaded(loaded: &LoadedSession) -> SessionSetup {
        SessionSetup {
            dir: loaded.dir().to_path_buf(),
            name: loaded.name.clone(),
            recipe: loaded.recipe.clone(),
            recipe_name: loaded.name.clone(),
            scene_name: loaded.scene.short_name(),
            scene: Some(loaded.scene.scene.clone()),
            functions: loaded.session.config.functions.clone(),
        }
    }

    /// The recipe pane's view of the recipe.
    pub(crate) fn recipe_view(&self) -> RecipeView {
        RecipeView::from_text(&self.name, &self.recipe)
    }

    /// The status bar's view of the session.
    pub(crate) fn session_view(&self) -> SessionView {
        SessionView {
            name: self.name.clone(),
            dir: Some(self.dir.clone()),
            unsaved: false,
            probes: probe_entries(&self.dir),
            saved: Default::default(),
        }
    }

    /// The live validation the session's scene allows.
    pub fn checker(&self) -> Arc<dyn CallChecker> {
        match &self.scene {
            Some(scene) => Arc::new(SceneChecker {
                scene: scene.clone(),
            }),
            None => Arc::new(ShapeChecker),
        }
    }
}

/// Checks calls with the recipe module's sequence reader against a scene.
#[derive(Debug, Clone)]
pub(crate) struct SceneChecker {
    pub scene: Scene,
}

impl CallChecker for SceneChecker {
    fn check(&self, calls: &[String]) -> Vec<Result<String, String>> {
        let text: String = calls.iter().map(|c| format!("{c}\n")).collect();
        let report = recipe::analyse_sequence(&text, "sequence", Some(&self.scene));
        let mut results: Vec<Result<String, String>> =
            calls.iter().map(|c| Ok(c.trim().to_string())).collect();
        for call in &report.sequence.calls {
            if let Some(slot) = results.get_mut(call.span.line.saturating_sub(1)) {
                *slot = Ok(call.to_string());
            }
        }
        for error in &report.errors {
            if let Some(slot) = results.get_mut(error.span.line.saturating_sub(1)) {
                *slot = Err(error.problem.to_string());
            }
        }
        results
    }

    fn check_fact(&self, fact: &str, calls: &[String]) -> Result<(), ServiceError> {
        let atom = Atom::parse(fact).ok_or_else(|| ServiceError::NotAFact {
            fact: fact.to_string(),
        })?;
        // Mixtures and target states the recipe names are objects of its kitchen too.
        let text: String = calls.iter().map(|c| format!("{c}\n")).collect();
        let report = recipe::analyse_sequence(&text, "sequence", Some(&self.scene));
        let scene = report.sequence.extend_scene(&self.scene);
        Ok(kitchen()?.check_fact(&scene, &atom)?)
    }
}

/// The kitchen domain, parsed once.
fn kitchen() -> Result<&'static Kitchen, ServiceError> {
    static KITCHEN: OnceLock<Result<Kitchen, Arc<PlanError>>> = OnceLock::new();
    KITCHEN
        .get_or_init(|| Kitchen::bundled().map_err(Arc::new))
        .as_ref()
        .map_err(|error| ServiceError::Domain(Arc::clone(error)))
}

/// Reads facts in the form `(pred arg ...)`.
fn parse_atoms(facts: &[String]) -> Result<BTreeSet<Atom>, ServiceError> {
    facts
        .iter()
        .map(|fact| {
            Atom::parse(fact).ok_or_else(|| ServiceError::NotAFact {
                fact: fact.to_string(),
            })
        })
        .collect()
}

/// The `[probes]` entries of the session in `dir`, each with the state its file was
/// trained on and whose state it is; none when the directory has no `session.toml`.
pub fn probe_entries(dir: &Path) -> Vec<ProbeEntry> {
    let Ok(session) = Session::open(dir) else {
        return Vec::new();
    };
    let index = crate::vision::live::trained_probes(&session);
    session
        .config
        .probes
        .keys()
        .map(|key| {
            let trained: Vec<_> = index.probes.iter().filter(|p| &p.state == key).collect();
            ProbeEntry {
                key: key.clone(),
                trained_state: trained.first().map(|p| p.trained_state.clone()),
                ingredients: trained.iter().map(|p| p.ingredient.clone()).collect(),
            }
        })
        .collect()
}

/// The console's view of a planned step.
fn plan_step_view(step: &PlannedStep) -> PlanStep {
    PlanStep {
        function: step.kind.to_string(),
        actions: step
            .actions
            .iter()
            .map(|a| PlanAction {
                action: GroundAction::new(&a.name, &a.args),
                filled_in: a.filled_in,
                status: ActionStatus::Waiting,
            })
            .collect(),
        state_after: step.state_after.iter().map(ToString::to_string).collect(),
        explanation: None,
    }
}

/// The simulated kitchen's link and the task it should run on.
#[derive(Default)]
struct SimLink {
    port: Option<ExecutionPort>,
    /// The grounded kitchen of the latest plan and the atoms that plan started from.
    task: Option<(KitchenTask, BTreeSet<String>)>,
    version: u64,
    started: u64,
    /// The objects of the scene the task was grounded for.
    objects: Vec<String>,
}

/// How the services run the kitchen.
#[derive(Clone)]
pub struct ServiceOptions {
    /// The session's clock, shared with the application.
    pub clock: Arc<dyn Clock>,
    /// The trained recognisers that end visual waits.
    pub recognition: Arc<dyn Recognition>,
    /// The robot that runs approved actions (the simulated kitchen by default).
    pub robot: RobotBackend,
    /// The simulated kitchen's settings.
    pub sim: SimConfig,
    /// Faults the simulated kitchen will show, their times counted from the kitchen's
    /// start (tests and drills).
    pub faults: Vec<Fault>,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        ServiceOptions {
            clock: Arc::new(SystemClock::new()),
            recognition: Arc::new(NoRecognition),
            robot: RobotBackend::Simulated,
            sim: SimConfig::default(),
            faults: Vec::new(),
        }
    }
}

/// The services of a session, backed by the core modules of this build.
pub struct KitchenServices {
    pub setup: SessionSetup,
    desk: LabellingDesk,
    sim: Mutex<SimLink>,
    options: ServiceOptions,
    /// The session's journal, shared with the executor.
    journal: Arc<SharedJournal>,
    /// Where an unfinished earlier run left the kitchen, from the journal.
    resumed: Result<Option<Resumed>, ResumeError>,
}

impl KitchenServices {
    /// Services for an opened session, on the system clock, without recognisers.
    pub fn new(setup: SessionSetup) -> Self {
        Self::with_options(setup, ServiceOptions::default())
    }

    /// Services for an opened session with the given clock, recognisers and kitchen.
    pub fn with_options(setup: SessionSetup, options: ServiceOptions) -> Self {
        let desk = LabellingDesk::new(&setup.dir);
        let journal = Arc::new(SharedJournal::new(
            setup.dir.join(crate::session::directory::JOURNAL_FILE),
        ));
        let resumed = resume_from_journal(journal.path());
        KitchenServices {
            setup,
            desk,
            sim: Mutex::new(SimLink::default()),
            options,
            journal,
            resumed,
        }
    }

    /// Where an unfinished earlier run of this session left the kitchen.
    pub fn resumed(&self) -> Option<&Resumed> {
        self.resumed.as_ref().ok().and_then(Option::as_ref)
    }

    /// The state the console opens with: the session, and the kitchen as the journal
    /// left it when an earlier run ended without quitting.
    pub fn opening_state(&self) -> super::state::AppState {
        use super::state::Level;
        let mut state = initial_state(&self.setup);
        state.robot.backend = self.options.robot.name().to_string();
        let loaded = super::saved::load(
            &self.setup.dir,
            &self.setup.functions,
            self.setup.scene.as_ref(),
        );
        let go_on = if loaded.steps.is_empty() {
            "convert (c), then plan (p) to go on from here"
        } else {
            "plan (p) to go on from here"
        };
        match &self.resumed {
            Ok(Some(resumed)) => {
                let mut facts = resumed.facts.clone();
                if facts.is_empty() {
                    // The journal lost where the kitchen started: the scene is the only
                    // guess, and it is shown as one.
                    if let Some(scene) = &self.setup.scene {
                        facts = scene.init.iter().map(ToString::to_string).collect();
                    }
                }
                state.world.advance(facts);
                let mut text = format!(
                    "resumed: the journal shows {} confirmed action(s); the world state follows from them",
                    resumed.confirmed
                );
                if !resumed.quit_unsafe.is_empty() {
                    text.push_str(&format!(
                        "; souschef was quit with the kitchen not safe ({})",
                        resumed.quit_unsafe.join(", ")
                    ));
                }
                match &resumed.doubt {
                    Some(why) => {
                        state.world.doubt = Some(why.clone());
                        state.overlay =
                            super::state::Overlay::Confirm(super::state::Question::Doubt {
                                why: why.clone(),
                            });
                        state.message = Some((Level::Error, format!("{text}; but {why}")));
                    }
                    None => {
                        text.push_str(&format!("; {go_on}"));
                        state.message = Some((Level::Warn, text));
                    }
                }
            }
            Ok(None) => {}
            Err(error) => {
                // Confirmed actions do not apply: the world cannot be known from the
                // journal, so it is in doubt, never the scene's as if nothing happened.
                let why = format!("the journal cannot be replayed: {error}");
                if let Some(scene) = &self.setup.scene {
                    state
                        .world
                        .advance(scene.init.iter().map(ToString::to_string));
                }
                state.world.doubt = Some(why.clone());
                state.overlay = super::state::Overlay::Confirm(super::state::Question::Doubt {
                    why: why.clone(),
                });
                state.message = Some((Level::Error, why));
            }
        }
        super::saved::apply(
            loaded,
            &mut state,
            self.resumed.is_err() || self.resumed().is_some(),
        );
        state
    }

    /// What the robot driver runs on; its execution count continues the journal's.
    fn execution_setup(&self) -> ExecutionSetup {
        let first_index = crate::session::journal::replay(self.journal.path())
            .map(|replay| replay.resume_point().next_index)
            .unwrap_or(0);
        ExecutionSetup {
            clock: self.options.clock.clone(),
            journal: self.journal.clone(),
            recognition: self.options.recognition.clone(),
            robot: self.options.robot.clone(),
            sim: self.options.sim.clone(),
            faults: self.options.faults.clone(),
            session_dir: self.setup.dir.clone(),
            first_index,
        }
    }

    /// True when `scene` has objects the simulated kitchen's task lacks (and records
    /// the new set).
    fn sim_objects_changed(&self, scene: &Scene) -> bool {
        let objects: Vec<String> = scene.all_names().map(str::to_string).collect();
        match self.sim.lock() {
            Ok(mut sim) if sim.objects != objects => {
                sim.objects = objects;
                true
            }
            Ok(_) => false,
            Err(_) => true,
        }
    }

    /// True once a plan gave the kitchen a task to run.
    fn has_sim_task(&self) -> bool {
        self.sim.lock().is_ok_and(|sim| sim.task.is_some())
    }

    /// Makes `task` (from `atoms`) the kitchen the next approved action runs in.
    fn set_sim_task(&self, task: KitchenTask, atoms: BTreeSet<String>) {
        if let Ok(mut sim) = self.sim.lock() {
            sim.task = Some((task, atoms));
            sim.version += 1;
        }
    }

    fn scene(&self) -> Result<&Scene, ServiceError> {
        self.setup
            .scene
            .as_ref()
            .ok_or_else(|| ServiceError::NoScene {
                session: self.setup.name.clone(),
            })
    }

    /// Plans `steps[from..]` from `start`; a step without a plan comes back as a step
    /// with its explanation after the steps before it.
    fn plan_steps(
        &self,
        scene: &Scene,
        steps: &[StepGoal],
        from: usize,
        start: &BTreeSet<Atom>,
        mode: PlanMode,
    ) -> Result<Vec<PlanStep>, ServiceError> {
        let kitchen = kitchen()?;
        let config = PlanConfig::default();
        let run = |steps: &[StepGoal]| match mode {
            PlanMode::Stepwise => kitchen.plan_stepwise(scene, steps, from, start, &config),
            PlanMode::Whole => kitchen.plan_whole(scene, steps, from, start, &config),
        };
        match run(steps) {
            Ok(plan) => Ok(plan.steps.iter().map(plan_step_view).collect()),
            Err(PlanError::NoPlan {
                step,
                function,
                explanation,
            }) => {
                let mut planned = if step > from {
                    run(&steps[..step])
                        .map(|p| p.steps.iter().map(plan_step_view).collect())
                        .unwrap_or_default()
                } else {
                    Vec::new()
                };
                planned.push(PlanStep {
                    function,
                    actions: Vec::new(),
                    state_after: Vec::new(),
                    explanation: Some(explanation.to_string()),
                });
                Ok(planned)
            }
            Err(other) => Err(other.into()),
        }
    }

    /// The running simulated kitchen, started (or restarted on a new task) as needed.
    fn with_sim<R>(
        &self,
        reports: &Reporter,
        use_port: impl FnOnce(&ExecutionPort) -> R,
    ) -> Result<R, ServiceError> {
        let mut sim = self
            .sim
            .lock()
            .map_err(|_| ServiceError::RobotLinkPoisoned)?;
        if sim.port.is_none() {
            sim.port = Some(ExecutionPort::spawn(
                self.execution_setup(),
                reports.clone(),
            ));
        }
        if sim.started != sim.version {
            let Some((task, atoms)) = sim.task.clone() else {
                return Err(ServiceError::KitchenNotStarted);
            };
            if let Some(port) = &sim.port {
                port.start(task, atoms);
            }
            sim.started = sim.version;
        }
        match &sim.port {
            Some(port) => Ok(use_port(port)),
            None => Err(ServiceError::KitchenNotRunning),
        }
    }
}

impl Services for KitchenServices {
    fn convert(&self, recipe: &str) -> Result<Converted, ServiceError> {
        // A session directory with its session.toml converts with the backend it (or
        // the configuration file) names; a bare directory with the offline converter.
        let converter = if self
            .setup
            .dir
            .join(crate::session::directory::SESSION_FILE)
            .exists()
        {
            Converter::for_session_dir(&self.setup.dir)
        } else {
            Converter::from_config(&LlmSection::default(), "defaults", &Overrides::default())
        }?
        .with_scene(self.setup.scene.clone());
        let conversion = converter.convert(recipe)?;
        if conversion.calls.is_empty() {
            return Err(ServiceError::NoFunctions {
                problems: conversion.errors().to_vec(),
            });
        }
        let mut warnings = conversion.warnings.clone();
        if !conversion.ok {
            warnings.extend(conversion.errors().iter().cloned());
        }
        Ok(Converted {
            backend: conversion.backend.clone(),
            model: conversion.model.clone(),
            calls: conversion.sectioned(),
            attempts: conversion.attempt_errors(),
            warnings,
        })
    }

    fn plan(&self, request: &PlanRequest) -> Result<Planned, ServiceError> {
        let base = self.scene()?;
        let text: String = request.calls.iter().map(|c| format!("{c}\n")).collect();
        let sequence = recipe::parse_sequence(&text, "sequence", Some(base))
            .map_err(|errors| ServiceError::Sequence { errors })?;
        let scene = sequence.extend_scene(base);
        let steps = recipe::compile_goals(&sequence);
        let (from, start) = match &request.start {
            Some(facts) => (request.from_step.min(steps.len() - 1), parse_atoms(facts)?),
            // The kitchen is where the journal left it, or as the scene sets it.
            None => match self.resumed() {
                Some(resumed) => (
                    0,
                    parse_atoms(&resumed.facts.iter().cloned().collect::<Vec<_>>())?,
                ),
                None => (0, scene.init.iter().cloned().collect::<BTreeSet<Atom>>()),
            },
        };
        let planned = self.plan_steps(&scene, &steps, from, &start, request.mode)?;
        let start_facts: BTreeSet<String> = start.iter().map(ToString::to_string).collect();
        // A plan from the scene starts a fresh kitchen; a re-plan keeps the running one
        // unless the recipe brought new objects the kitchen does not know.
        let objects_changed = self.sim_objects_changed(&scene);
        let restart = request.start.is_none() || objects_changed || !self.has_sim_task();
        if restart {
            let task = kitchen_task(&scene, &start)?;
            self.set_sim_task(task, start_facts.clone());
        }
        Ok(Planned {
            mode: request.mode,
            from_step: from,
            steps: planned,
            initial_state: start_facts.into_iter().collect(),
        })
    }

    fn plan_safe_shutdown(&self, start: &[String]) -> Result<PlanStep, ServiceError> {
        let scene = self.scene()?.clone();
        let start_facts: BTreeSet<String> = start.iter().cloned().collect();
        let start = parse_atoms(start)?;
        // After a crash no kitchen runs yet: the shutdown runs in one that starts from
        // the world it was planned from.
        if !self.has_sim_task() {
            let task = kitchen_task(&scene, &start)?;
            self.set_sim_task(task, start_facts);
        }
        let steps = [StepGoal {
            kind: StepKind::End,
            function_goal: Vec::new(),
            condition: end_condition(),
        }];
        let plan = kitchen()?
            .plan_stepwise(&scene, &steps, 0, &start, &PlanConfig::default())
            .map_err(|error| match error {
                PlanError::NoPlan { explanation, .. } => {
                    ServiceError::NoSafeShutdown { explanation }
                }
                other => other.into(),
            })?;
        let mut step = plan
            .steps
            .last()
            .map(plan_step_view)
            .ok_or(ServiceError::NoStep)?;
        step.function = "safe shutdown: burners off, tap closed, hands free".to_string();
        Ok(step)
    }

    fn execute(&self, step: usize, action: usize, ground: &GroundAction, reports: Reporter) {
        let sent = self.with_sim(&reports, |port| {
            port.execute(step, action, ground, false, &reports)
        });
        if let Err(error) = sent {
            reports.report(Report::ActionFailed {
                step,
                action,
                reason: error.to_string(),
            });
        }
    }

    fn stop(&self, reports: Reporter) {
        // A stop never starts a kitchen: it goes to the driver that runs, if any. A
        // poisoned lock must not keep the stop from the robot either.
        let sim = self
            .sim
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        match &sim.port {
            Some(port) => port.stop(&reports),
            // Nothing was ever started, so nothing moves.
            None => reports.report(Report::Stopped { facts: None }),
        }
    }

    fn confirm_change(&self, _step: usize, _action: usize, reports: Reporter) {
        if let Err(error) = self.with_sim(&reports, |port| port.confirm()) {
            reports.report(Report::Log {
                error: true,
                text: error.to_string(),
            });
        }
    }

    fn mark_change(&self, at: f64) -> Result<String, ServiceError> {
        let sim = self
            .sim
            .lock()
            .map_err(|_| ServiceError::RobotLinkPoisoned)?;
        match &sim.port {
            Some(port) => Ok(port.mark(at)?),
            None => Err(MarkError::NoRecording.into()),
        }
    }

    fn retrain(&self, state: &str) -> Result<String, ServiceError> {
        let retrained = super::retrain::retrain_probe(&self.setup.dir, state, true)?;
        let mut text = retrained.summary();
        match self.options.recognition.reload() {
            Ok(()) => text.push_str("; recognition uses it from the next frame"),
            Err(e) => text.push_str(&format!("; the live recognition could not read it: {e}")),
        }
        Ok(text)
    }

    fn save(&self, saved: &SavedSession) -> Result<String, ServiceError> {
        super::saved::save(&self.setup.dir, &self.setup.functions, saved)
            .map_err(ServiceError::Save)
    }

    fn open_recording(&self, name: Option<&str>) -> Result<LabellingView, ServiceError> {
        Ok(self.desk.open(name)?)
    }

    fn load_frame(&self, at: f64) -> Result<Picture, ServiceError> {
        Ok(self.desk.frame(at)?)
    }

    fn write_label(&self, state: &str, at: f64, present: bool) -> Result<String, ServiceError> {
        Ok(self.desk.write_label(state, at, present)?)
    }

    fn journal(&self, event: &Event) -> Result<(), ServiceError> {
        // The console's events keep their own names; the session journal stores them as
        // area events so that a replay shows exactly what the console did.
        Ok(self.journal.append(JournalEvent::Other {
            name: event.event.clone(),
            payload: serde_json::json!({ "t": event.t, "detail": event.detail }),
        })?)
    }
}

/// The bundled example session, embedded so the main job works from any directory.
pub(crate) const BUNDLED_SESSION_NAME: &str = "butter-sunny-side-up";
const BUNDLED_SESSION_FILES: &[(&str, &str)] = &[
    (
        "recipe.md",
        include_str!("../../../sessions/butter-sunny-side-up/recipe.md"),
    ),
    (
        "functions.txt",
        include_str!("../../../sessions/butter-sunny-side-up/functions.txt"),
    ),
    (
        "session.toml",
        include_str!("../../../sessions/butter-sunny-side-up/session.toml"),
    ),
    (
        "labels.toml",
        include_str!("../../../sessions/butter-sunny-side-up/labels.toml"),
    ),
    (
        "probes/melted-butter.json",
        include_str!("../../../sessions/butter-sunny-side-up/probes/melted-butter.json"),
    ),
    (
        "probes/cooked-egg.json",
        include_str!("../../../sessions/butter-sunny-side-up/probes/cooked-egg.json"),
    ),
];

/// The working copy of the bundled session under `data_root` (created from the embedded
/// files when missing), so running the example never writes into the source tree.
pub fn bundled_session_dir(data_root: &Path) -> std::io::Result<PathBuf> {
    let dir = data_root.join("sessions").join(BUNDLED_SESSION_NAME);
    std::fs::create_dir_all(&dir)?;
    for (name, text) in BUNDLED_SESSION_FILES {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        if !path.exists() {
            crate::session::fs::write_atomic(&path, text.as_bytes())?;
        }
    }
    Ok(dir)
}

/// Where souschef keeps its data: `$SOUSCHEF_DATA`, else the platform's data directory.
pub fn data_root() -> PathBuf {
    if let Some(dir) = std::env::var_os("SOUSCHEF_DATA").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    dirs::data_dir()
        .map(|d| d.join("souschef"))
        .unwrap_or_else(|| PathBuf::from(".souschef"))
}

/// The state the console opens a session with.
pub fn initial_state(setup: &SessionSetup) -> super::state::AppState {
    let mut state = super::state::AppState {
        recipe: setup.recipe_view(),
        session: setup.session_view(),
        ..Default::default()
    };
    state.robot.backend = "sim".to_string();
    state.message = Some((
        super::state::Level::Info,
        "welcome: c converts the recipe, p plans, a approves, space stops, ? lists the keys"
            .to_string(),
    ));
    state
}

#[cfg(test)]
mod tests;
