//! The console's link to the robot: a driver thread runs the [`Executor`] on a robot
//! (the simulated kitchen by default) with the session's recognisers and journal, and
//! turns what happens into reports for the screen.
//!
//! The operator approves actions one at a time (or a step, or auto mode); each approved
//! action goes to the executor, which decides how it ends (the robot, a timer, the
//! detector of a trained probe, or the operator), journals every transition before it
//! is reported, and advances the world state only by what the robot confirmed. While a
//! probe watches a vessel, its camera frames are recorded in the session, so that the
//! operator's "state changed now" key labels a real recording for retraining.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use chrono::Utc;
use image::RgbImage;

use super::clock::Clock;
use super::effect::Report;
use super::executor::{
    Executor, ExecutorError, Input, JournalSink, Output, Phase, PlannedAction, Recognisers, Runner,
    Step, StopGate, detection_vessel,
};
use super::runtime::Reporter;
use super::screen_feed::ScreenFeed;
use super::state::Connection;
use crate::pddl::task::Task;
use crate::pddl::{ground::ground, parse_domain, parse_problem};
use crate::recipe::compile::problem_text;
use crate::recipe::goals::end_condition;
use crate::recipe::{Atom, Scene};
use crate::robot::rosbridge::{RosbridgeConfig, RosbridgeRobot, RosbridgeView, is_websocket_url};
use crate::robot::sim::world::TaskModel;
use crate::robot::sim::{CAMERA_BACKLOG, Fault, SimConfig, SimKitchen};
use crate::robot::{ActionId, TrueChange, ViewInfo};
use crate::robot::{CameraFrame, ConnectionState, FrameImage, GroundAction, Robot, RobotEvent};
use crate::session::directory::{RobotConfig, ViewConfig};
use crate::session::image::CompressedFormat;
use crate::session::journal::{Event, Journal};
use crate::session::labels::{Label, LabelSet, LabelSource};
use crate::session::recording::{RecordingOptions, RecordingWriter};

/// How often the driver polls the robot when nothing else wakes it: often enough that
/// a kitchen run ten times faster than real time still renders 10 frames a second.
const POLL: Duration = Duration::from_millis(10);
/// Seconds of clock time a watched view is still recorded after its watch ends, so
/// that the recording holds frames after the change to retrain from.
const RECORDING_TAIL_S: f64 = 3.0;
/// How far ahead a kitchen left as it is is followed for changes still to come.
const LEFT_ALONE_HORIZON: Duration = Duration::from_secs(600);
/// The journal event of the simulator's ground truth of a watched change: the
/// recording, the state, its stamp, whether it lies within the recorded frames, and
/// whether it is when the kitchen left alone makes it happen (the session ended first).
pub const TRUE_CHANGE_EVENT: &str = "recording.true-change";
/// Longest a recording goes on after its watch to film a change the simulator says is
/// still to come (an early detection), in seconds of the kitchen's clock.
const RECORDING_TAIL_MAX_S: f64 = 20.0;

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

/// The session journal, shared by the console's events and the executor's
/// transitions; opened on first use, every event fsynced before `record` returns.
pub struct SharedJournal {
    path: PathBuf,
    journal: Mutex<Option<Journal>>,
}

impl SharedJournal {
    /// The journal at `path` (opened, and created when missing, on first write).
    pub fn new(path: PathBuf) -> Self {
        SharedJournal {
            path,
            journal: Mutex::new(None),
        }
    }

    /// Where the journal is.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Appends `event` and returns once it is on disk.
    pub fn append(&self, event: Event) -> Result<(), String> {
        let mut journal = self
            .journal
            .lock()
            .map_err(|_| "the journal is unusable after an earlier failure".to_string())?;
        if journal.is_none() {
            let (opened, _replay) = Journal::open(&self.path)
                .map_err(|e| format!("cannot open {}: {e}", self.path.display()))?;
            *journal = Some(opened);
        }
        match journal.as_mut() {
            Some(journal) => journal
                .append(event)
                .map(|_| ())
                .map_err(|e| format!("cannot append to {}: {e}", self.path.display())),
            None => Err(format!("cannot open {}", self.path.display())),
        }
    }
}

/// The executor's view of the shared journal.
struct JournalHandle(Arc<SharedJournal>);

impl JournalSink for JournalHandle {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.0.append(event)
    }
}

/// One recognition result of a [`Watch`].
#[derive(Debug, Clone)]
pub struct Reading {
    /// p(post-change) of the frame.
    pub probability: f64,
    /// True on the frame at which the detector declares the change.
    pub changed: bool,
    /// The gazing-area crop the encoder saw, for the screen.
    pub crop: Option<RgbImage>,
}

/// A trained recogniser watching one vessel view.
pub trait Watch: Send {
    /// The encoder in use, as the screen names it.
    fn encoder(&self) -> String;
    /// The probability above which a frame counts as post-change.
    fn threshold(&self) -> f64;
    /// Recognises frames of the watched view that arrived together, oldest first:
    /// one reading each, in order. On an error the watch is as it was before.
    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, String>;
    /// Frames the encoder takes in one run.
    fn max_batch(&self) -> usize;
    /// Frames a second it has recognised, from the time its work took; `None` before
    /// the first.
    fn frames_per_second(&self) -> Option<f64>;
}

/// Seconds of recognition work a backlog of frames may cost: beyond it the oldest
/// frames of the backlog are recorded but not recognised.
const BACKLOG_BUDGET_S: f64 = 0.5;

/// How many of `arrived` frames of the watched view to recognise, the newest ones: all
/// of them while the recogniser keeps up. A recogniser slower than the camera (CLIP on
/// a small machine, a fast camera) would otherwise fall further behind with every
/// frame, and declare a change that happened long ago; so a backlog is cut to what it
/// takes in [`BACKLOG_BUDGET_S`] at its measured `rate` (at least one batch of
/// `batch`), and the decision never lags the camera by much more than that.
fn frames_to_recognise(arrived: usize, rate: Option<f64>, batch: usize) -> usize {
    let Some(rate) = rate.filter(|r| r.is_finite() && *r > 0.0) else {
        return arrived;
    };
    let budget = ((rate * BACKLOG_BUDGET_S) as usize).max(batch).max(1);
    arrived.min(budget)
}

/// The session's recognisers: which states have a trained probe, and a live watch on a
/// view for one of them.
pub trait Recognition: Recognisers + Send + Sync {
    /// Starts watching `view` with `probe`.
    fn watch(&self, probe: &str, view: &ViewInfo) -> Result<Box<dyn Watch>, String>;

    /// The session's probes changed on disk (one was retrained): read them again, and
    /// let running watches go on with the new probe.
    fn reload(&self) -> Result<(), String> {
        Ok(())
    }
}

/// No trained recogniser: the operator confirms every visual state.
pub struct NoRecognition;

impl Recognisers for NoRecognition {
    fn probe_for(&self, _ingredient: &str, _state: &str) -> Option<(String, Duration)> {
        None
    }
}

impl Recognition for NoRecognition {
    fn watch(&self, probe: &str, _view: &ViewInfo) -> Result<Box<dyn Watch>, String> {
        Err(format!("no recogniser named {probe}"))
    }
}

/// Adapts [`Recognition`] to the executor's object-safe recogniser bound.
struct RecognisersOf(Arc<dyn Recognition>);

impl Recognisers for RecognisersOf {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        self.0.probe_for(ingredient, state)
    }
}

/// The robot that runs approved actions.
#[derive(Debug, Clone, Default)]
pub enum RobotBackend {
    /// The simulated kitchen, rebuilt from each new plan's task and state.
    #[default]
    Simulated,
    /// A real robot behind a rosbridge server; one connection for the whole session.
    Rosbridge(RosbridgeConfig),
}

impl RobotBackend {
    /// The robot a session names: its `[robot]` section, with `url` (when given)
    /// choosing a rosbridge robot there instead. The session's camera views become
    /// the rosbridge client's image subscriptions.
    pub fn for_session(
        robot: Option<&RobotConfig>,
        views: &[ViewConfig],
        url: Option<&str>,
    ) -> Result<Self, String> {
        let section = robot.cloned().unwrap_or_default();
        let url = match url {
            Some(url) => Some(url.to_string()),
            None if section.backend == "rosbridge" => section.url.clone(),
            None => None,
        };
        let Some(url) = url else {
            return Ok(RobotBackend::Simulated);
        };
        if !is_websocket_url(&url) {
            return Err(format!(
                "robot url `{url}` is not a ws:// or wss:// address"
            ));
        }
        let views = views
            .iter()
            .map(|view| RosbridgeView {
                name: view.name.clone(),
                vessel: view.vessel.clone(),
                topic: view.topic.clone(),
            })
            .collect();
        let command = section.command.unwrap_or_default();
        Ok(RobotBackend::Rosbridge(RosbridgeConfig::new(
            &url, command, views,
        )))
    }

    /// The name the status bar shows.
    pub fn name(&self) -> &'static str {
        match self {
            RobotBackend::Simulated => "sim",
            RobotBackend::Rosbridge(_) => "rosbridge",
        }
    }
}

/// What the driver runs on.
#[derive(Clone)]
pub struct ExecutionSetup {
    /// Time of the session (the same clock as the application's).
    pub clock: Arc<dyn Clock>,
    pub journal: Arc<SharedJournal>,
    pub recognition: Arc<dyn Recognition>,
    /// Which robot runs the actions.
    pub robot: RobotBackend,
    /// Settings of the simulated kitchen (its seed decides the run's physics).
    pub sim: SimConfig,
    /// Faults the simulated kitchen will show, their times counted from the kitchen's
    /// start (tests and drills).
    pub faults: Vec<Fault>,
    /// The session directory: recordings and labels go there.
    pub session_dir: PathBuf,
    /// Execution index of the first action (the journal's count so far).
    pub first_index: u64,
}

/// The recording made while a probe watches a view.
#[derive(Debug, Clone, PartialEq)]
struct OpenRecording {
    /// Relative to the session directory (`recordings/....mcap`).
    name: String,
    topic: String,
    state: String,
    /// What is watched: the ingredient and the vessel it cooks in.
    ingredient: String,
    vessel: String,
    /// Clock time (s) and stamp (ns) of its first frame.
    start: Option<(f64, u64)>,
    /// Stamp (ns) of its last frame.
    end_ns: u64,
}

impl OpenRecording {
    /// The true change among `changes` of what this recording watches, from its first
    /// frame on; `None` before the first frame.
    fn truth_in<'c>(&self, changes: &'c [TrueChange]) -> Option<&'c TrueChange> {
        let (_, start_ns) = self.start?;
        changes.iter().find(|c| {
            c.ingredient == self.ingredient
                && c.vessel == self.vessel
                && c.stamp.as_nanos() as u64 >= start_ns
        })
    }
}

enum Order {
    Start {
        kitchen: KitchenTask,
        atoms: BTreeSet<String>,
    },
    SetWorld {
        atoms: BTreeSet<String>,
    },
    Execute {
        step: usize,
        action: usize,
        text: String,
        filled_in: bool,
        /// Stops counted when it was approved: a later stop cancels it.
        stops_before: u64,
    },
    Confirm,
    /// Carries a stop already counted by the gate (its number) to the driver, which
    /// acts on it unless it already has.
    Stop {
        stop: u64,
    },
    Mark {
        at: f64,
        reply: Sender<Result<String, String>>,
    },
}

/// A handle on the driver thread; dropping it ends the thread and waits for it, so
/// that the recording it films is finished before the process exits.
pub struct ExecutionPort {
    orders: Sender<Order>,
    gate: Arc<StopGate>,
    driver: Option<std::thread::JoinHandle<()>>,
}

impl Drop for ExecutionPort {
    fn drop(&mut self) {
        // Closing the orders channel is what tells the driver to finish.
        let (closed, _) = channel();
        drop(std::mem::replace(&mut self.orders, closed));
        if let Some(driver) = self.driver.take() {
            let _ = driver.join();
        }
    }
}

impl ExecutionPort {
    /// Starts the driver thread (the kitchen itself starts with [`ExecutionPort::start`]).
    pub fn spawn(setup: ExecutionSetup, reports: Reporter) -> Self {
        let (orders, inbox) = channel();
        let gate = Arc::new(StopGate::default());
        let driver_gate = Arc::clone(&gate);
        // When the thread cannot start, the orders channel is closed and every order
        // reports that the kitchen is not running.
        let driver = std::thread::Builder::new()
            .name("execution".into())
            .spawn(move || Driver::new(setup, reports, driver_gate).run(inbox))
            .ok();
        ExecutionPort {
            orders,
            gate,
            driver,
        }
    }

    /// Builds (or rebuilds) the kitchen from a task and its current atoms.
    pub fn start(&self, kitchen: KitchenTask, atoms: BTreeSet<String>) {
        let _ = self.orders.send(Order::Start { kitchen, atoms });
    }

    /// Replaces the believed world state (the operator edited it), when nothing runs.
    pub fn set_world(&self, atoms: BTreeSet<String>) {
        let _ = self.orders.send(Order::SetWorld { atoms });
    }

    /// Runs one approved action after those approved before it.
    pub fn execute(
        &self,
        step: usize,
        action: usize,
        text: &str,
        filled_in: bool,
        reports: &Reporter,
    ) {
        let order = Order::Execute {
            step,
            action,
            text: text.to_string(),
            filled_in,
            stops_before: self.gate.stops(),
        };
        if self.orders.send(order).is_err() {
            reports.report(Report::ActionFailed {
                step,
                action,
                reason: "the robot driver is not running".into(),
            });
        }
    }

    /// The operator confirmed the awaited food state.
    pub fn confirm(&self) {
        let _ = self.orders.send(Order::Confirm);
    }

    /// Stops the robot: from the moment this returns nothing more is sent to it, even
    /// an action approved before; the robot's acknowledgement comes as a report.
    pub fn stop(&self, reports: &Reporter) {
        let stop = self.gate.stop();
        if self.orders.send(Order::Stop { stop }).is_err() {
            // No driver: nothing can reach the robot, and nothing ever did from here.
            reports.report(Report::Stopped { facts: None });
        }
    }

    /// Labels a state change at clock time `at` in the recording being made; returns
    /// once the label is on disk.
    pub fn mark(&self, at: f64) -> Result<String, String> {
        let (reply, answer) = channel();
        self.orders
            .send(Order::Mark { at, reply })
            .map_err(|_| "the robot driver is not running".to_string())?;
        answer
            .recv_timeout(Duration::from_secs(10))
            .map_err(|_| "the robot driver did not answer".to_string())?
    }
}

struct Watching {
    id: ActionId,
    view: String,
    watch: Box<dyn Watch>,
    recording: Option<(RecordingWriter, OpenRecording)>,
    frames: u64,
    /// The operator was told that recognition fell behind and skips frames.
    told_skipping: bool,
    started: Instant,
    /// The watched view's pictures for the screen, and its camera's rate.
    feed: ScreenFeed,
}

/// A recording that goes on after its watch ended, until `until` (clock seconds).
struct Tail {
    view: String,
    writer: RecordingWriter,
    open: OpenRecording,
    /// The stamp (ns) of the last frame to film: frames arrive behind the clock when
    /// the driver is loaded, so the tail ends by the frames' time, not the clock's.
    until_ns: u64,
    /// Clock time (s) at which the tail ends anyway, should frames stop coming.
    deadline: f64,
}

struct Driver {
    setup: ExecutionSetup,
    reports: Reporter,
    gate: Arc<StopGate>,
    runner: Option<Runner<Box<dyn Robot>>>,
    /// (step, action) of each approved action of the runner's executor, by index.
    positions: Vec<(usize, usize)>,
    /// Confirmed actions already reported done.
    reported_done: usize,
    /// The running action already reported started: (executor index, robot id).
    reported_running: Option<(usize, ActionId)>,
    next_index: u64,
    watching: Option<Watching>,
    /// The view of the vessel the operator is asked to judge by eye, while asked.
    eye: Option<ScreenFeed>,
    /// The recording of a watch that ended, still filming its view for a moment.
    tail: Option<Tail>,
    /// The last recording made while watching, which marks still label.
    last_recording: Option<OpenRecording>,
    /// Recordings whose watched change had not truly happened when they ended (an
    /// early detection); they get their ground-truth label when it does.
    awaiting_truth: Vec<OpenRecording>,
    /// The network runtime of a rosbridge robot, made when it first connects.
    network: Option<tokio::runtime::Runtime>,
    /// Why the robot could not be reached, for the actions sent to it.
    robot_error: Option<String>,
}

impl Driver {
    fn new(setup: ExecutionSetup, reports: Reporter, gate: Arc<StopGate>) -> Self {
        let next_index = setup.first_index;
        Driver {
            setup,
            reports,
            gate,
            runner: None,
            positions: Vec::new(),
            reported_done: 0,
            reported_running: None,
            next_index,
            watching: None,
            eye: None,
            tail: None,
            last_recording: None,
            awaiting_truth: Vec::new(),
            network: None,
            robot_error: None,
        }
    }

    fn run(mut self, inbox: Receiver<Order>) {
        loop {
            match inbox.recv_timeout(POLL) {
                Ok(order) => self.order(order),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    self.close_recording();
                    self.label_awaited_left_alone();
                    return;
                }
            }
            self.poll();
        }
    }

    fn report(&self, report: Report) {
        self.reports.report(report);
    }

    fn order(&mut self, order: Order) {
        match order {
            Order::Start { kitchen, atoms } => self.start(kitchen, atoms),
            Order::SetWorld { atoms } => {
                if let Some(runner) = self.runner.as_mut()
                    && !runner.executor.set_world(atoms)
                {
                    self.reports.report(Report::Log {
                        error: true,
                        text: "the world state cannot change while an action runs".into(),
                    });
                }
            }
            Order::Execute {
                step,
                action,
                text,
                filled_in,
                stops_before,
            } => self.execute(step, action, &text, filled_in, stops_before),
            Order::Confirm => self.input(Input::OperatorConfirmed),
            Order::Stop { stop } => {
                if let Some(runner) = self.runner.as_mut() {
                    let result = runner.stop(stop);
                    self.after(result);
                } else {
                    // Nothing was ever started, so nothing moves.
                    self.report(Report::Stopped { facts: None });
                }
            }
            Order::Mark { at, reply } => {
                let _ = reply.send(self.mark(at));
            }
        }
    }

    fn start(&mut self, kitchen: KitchenTask, atoms: BTreeSet<String>) {
        if let Some(runner) = &self.runner {
            self.next_index = runner.executor.next_index();
        }
        self.close_recording();
        self.label_awaited_left_alone();
        let model = TaskModel::new(kitchen.task.clone());
        let problem = kitchen.problem;
        // A new kitchen ends what the old one was doing: the simulated kitchen is
        // dropped, a real robot is stopped before the new executor takes it over.
        let previous = self.runner.take().map(|mut runner| {
            if matches!(runner.executor.phase(), Phase::Running { .. }) {
                let now = runner.now();
                runner.robot.stop(now);
            }
            runner.robot
        });
        let robot = match self.robot(&model, &atoms, previous) {
            Ok(robot) => robot,
            Err(reason) => {
                self.report(Report::Log {
                    error: true,
                    text: format!("the robot cannot be reached: {reason}"),
                });
                self.report(Report::Connection(Connection::Disconnected));
                self.robot_error = Some(reason);
                return;
            }
        };
        self.robot_error = None;
        let connection = connection_of(&robot.connection());
        let recognisers: Arc<dyn Recognisers + Send + Sync> =
            Arc::new(RecognisersOf(self.setup.recognition.clone()));
        let executor = Executor::new(
            Vec::new(),
            atoms.clone(),
            Box::new(model),
            recognisers.as_ref(),
            Box::new(JournalHandle(self.setup.journal.clone())),
        )
        .starting_at(self.next_index)
        .with_recognisers(recognisers);
        self.runner = Some(
            Runner::new(executor, robot, Box::new(self.setup.clock.clone()))
                .with_gate(Arc::clone(&self.gate)),
        );
        self.positions.clear();
        self.awaiting_truth.clear();
        self.reported_done = 0;
        self.reported_running = None;
        // The journal says where a fresh kitchen starts, so a replay knows which
        // confirmed actions to apply to which state.
        let start = Event::Other {
            name: KITCHEN_START.into(),
            payload: serde_json::json!({
                "facts": atoms,
                "first_index": self.next_index,
                "problem": problem,
            }),
        };
        if let Err(text) = self.setup.journal.append(start) {
            self.report(Report::Log { error: true, text });
        }
        self.report(Report::Connection(connection));
    }

    /// The robot for a fresh kitchen: a new simulated kitchen in `atoms`, or the
    /// session's rosbridge robot (connected once, then kept across plans: the real
    /// kitchen does not restart when the plan changes).
    fn robot(
        &mut self,
        model: &TaskModel,
        atoms: &BTreeSet<String>,
        previous: Option<Box<dyn Robot>>,
    ) -> Result<Box<dyn Robot>, String> {
        match &self.setup.robot {
            RobotBackend::Simulated => {
                let mut kitchen = SimKitchen::new(
                    self.setup.sim.clone(),
                    Box::new(model.clone()),
                    atoms.clone(),
                );
                let now = clock_now(&self.setup.clock);
                for fault in &self.setup.faults {
                    kitchen.inject(shifted(fault, now));
                }
                // Simulation time follows the session's clock from now on.
                kitchen.start_at(now);
                Ok(Box::new(kitchen))
            }
            RobotBackend::Rosbridge(config) => {
                if let Some(robot) = previous {
                    return Ok(robot);
                }
                if self.network.is_none() {
                    let runtime = tokio::runtime::Builder::new_multi_thread()
                        .worker_threads(1)
                        .thread_name("rosbridge")
                        .enable_all()
                        .build()
                        .map_err(|err| format!("cannot start the network runtime: {err}"))?;
                    self.network = Some(runtime);
                }
                let Some(network) = self.network.as_ref() else {
                    return Err("no network runtime".into());
                };
                let robot = RosbridgeRobot::connect(config.clone(), network.handle())
                    .map_err(|err| err.to_string())?;
                Ok(Box::new(robot))
            }
        }
    }

    fn execute(
        &mut self,
        step: usize,
        action: usize,
        text: &str,
        filled_in: bool,
        stops_before: u64,
    ) {
        let fail = |reason: String| {
            self.reports.report(Report::ActionFailed {
                step,
                action,
                reason,
            });
        };
        let Some(ground) = GroundAction::parse(text) else {
            return fail(format!("`{text}` is not an action"));
        };
        let Some(runner) = self.runner.as_ref() else {
            let reason = match &self.robot_error {
                Some(why) => format!("the robot cannot be reached: {why}"),
                None => "the kitchen has not started (plan first)".into(),
            };
            return fail(reason);
        };
        if runner.executor.is_stopping() {
            return fail(
                "the robot has not acknowledged the stop yet: approve again once it has".into(),
            );
        }
        // The executor drops what a stop or failure left incomplete; so do we.
        let kept = runner.executor.confirmed_count();
        if matches!(
            runner.executor.phase(),
            Phase::Stopped { .. } | Phase::Failed { .. } | Phase::Completed
        ) {
            self.positions.truncate(kept);
            self.reported_done = self.reported_done.min(kept);
        }
        self.positions.push((step, action));
        let planned = PlannedAction {
            action: ground,
            step: Some(step),
            filled_in,
        };
        let Some(runner) = self.runner.as_mut() else {
            return;
        };
        match runner.approve(planned, stops_before) {
            Ok((step, true)) => self.after(Ok(step)),
            Ok((step, false)) => {
                // Approved before a stop that came after it: cancelled by that stop,
                // whose report puts the action back to waiting.
                self.positions.pop();
                self.after(Ok(step));
            }
            Err(error) => self.after(Err(error)),
        }
    }

    fn input(&mut self, input: Input) {
        let Some(runner) = self.runner.as_mut() else {
            return;
        };
        let result = runner.input(input);
        self.after(result);
    }

    fn poll(&mut self) {
        let Some(runner) = self.runner.as_mut() else {
            return;
        };
        let result = runner.step();
        self.after(result);
        if self
            .tail
            .as_ref()
            .is_some_and(|t| clock_now(&self.setup.clock).as_secs_f64() >= t.deadline)
        {
            self.finish_tail();
        }
        self.label_awaited_truths();
    }

    /// Reports what an executor step changed and carries out its outputs.
    fn after(&mut self, result: Result<Step, ExecutorError>) {
        let step = match result {
            Ok(step) => step,
            Err(error) => {
                // The journal cannot be written: nothing may go on unrecorded.
                self.report(Report::Log {
                    error: true,
                    text: error.to_string(),
                });
                if let Some(runner) = self.runner.as_mut() {
                    let now = runner.now();
                    runner.robot.stop(now);
                }
                self.report(Report::Stopped { facts: None });
                return;
            }
        };
        for event in &step.events {
            match event {
                // The executor turns the robot's acknowledgement into the safe-shutdown
                // offer; a stop while nothing ran changes nothing but is worth a line.
                RobotEvent::Stopped { .. }
                    if !matches!(
                        self.runner.as_ref().map(|r| r.executor.phase()),
                        Some(Phase::Stopped { .. })
                    ) =>
                {
                    self.report(Report::Log {
                        error: false,
                        text: "the robot reports a stop".into(),
                    });
                }
                RobotEvent::Connection(state) => {
                    self.report(Report::Connection(connection_of(state)));
                }
                _ => {}
            }
        }
        self.report_progress();
        for output in step.outputs {
            self.output(output);
        }
        // While a probe watches the same view, its crops already reach the screen.
        let watched_view = self.watching.as_ref().map(|w| w.feed.view().to_string());
        if let Some(eye) = self.eye.as_mut()
            && watched_view.as_deref() != Some(eye.view())
            && let Some(picture) = eye.offer_frames(&step.frames)
        {
            self.reports.report(Report::Crop(picture));
        }
        let mut watched = Vec::new();
        for frame in &step.frames {
            if self.record_frame(frame) {
                watched.push(frame);
            }
        }
        self.recognise(&watched);
    }

    /// Started and done reports, from where the executor is now.
    fn report_progress(&mut self) {
        let Some(runner) = self.runner.as_ref() else {
            return;
        };
        let confirmed = runner.executor.confirmed_count();
        let facts: Vec<String> = runner.executor.world().iter().cloned().collect();
        let running = match runner.executor.phase() {
            Phase::Running { index, id, .. } => Some((*index, *id)),
            _ => None,
        };
        let mut reports = Vec::new();
        while self.reported_done < confirmed {
            if let Some(&(step, action)) = self.positions.get(self.reported_done) {
                reports.push(Report::ActionDone {
                    step,
                    action,
                    facts: facts.clone(),
                });
            }
            self.reported_done += 1;
        }
        if running != self.reported_running {
            // The question by eye was about the action that ran before.
            self.eye = None;
            if let Some((index, _)) = running
                && let Some(&(step, action)) = self.positions.get(index)
            {
                reports.push(Report::ActionStarted { step, action });
            }
            if let Phase::Running {
                index,
                since,
                wait: super::executor::Wait::Timer { until },
                ..
            } = runner.executor.phase()
                && let Some(planned) = runner.executor.plan().get(*index)
            {
                reports.push(Report::Timing {
                    target: planned.action.to_string(),
                    seconds: until.saturating_sub(*since).as_secs_f64(),
                    until: until.as_secs_f64(),
                });
            }
        }
        self.reported_running = running;
        for report in reports {
            self.report(report);
        }
    }

    fn output(&mut self, output: Output) {
        match output {
            Output::Watch { id, probe } => self.watch(id, &probe),
            Output::Unwatch { id } => {
                if self.watching.as_ref().is_some_and(|w| w.id == id) {
                    self.end_watch();
                }
            }
            Output::Ask { question, .. } => {
                self.show_by_eye();
                let target = self
                    .running_action()
                    .and_then(|a| a.target_state().map(str::to_string))
                    .unwrap_or_else(|| "the state".into());
                self.report(Report::NeedsConfirmation {
                    target,
                    reason: question,
                });
            }
            Output::OfferReplan { reason, .. } => {
                let failed = self.runner.as_ref().and_then(|r| match r.executor.phase() {
                    Phase::Failed { index, .. } => self.positions.get(*index).copied(),
                    _ => None,
                });
                if let Some((step, action)) = failed {
                    self.report(Report::ActionFailed {
                        step,
                        action,
                        reason,
                    });
                }
            }
            // The robot acknowledged the stop: the console offers the safe shutdown from
            // the world as it is now. Completion shows as each action's done report.
            Output::OfferSafeShutdown { from } => self.report(Report::Stopped {
                facts: Some(from.into_iter().collect()),
            }),
            Output::Completed => {}
            // Robot-facing outputs are carried out by the runner.
            Output::Send { .. } | Output::Finish { .. } | Output::StopRobot => {}
        }
    }

    fn running_action(&self) -> Option<GroundAction> {
        let runner = self.runner.as_ref()?;
        match runner.executor.phase() {
            Phase::Running { index, .. } => {
                runner.executor.plan().get(*index).map(|p| p.action.clone())
            }
            _ => None,
        }
    }

    fn watch(&mut self, id: ActionId, probe: &str) {
        self.close_recording();
        let Some(action) = self.running_action() else {
            return;
        };
        let state = action.target_state().unwrap_or("").to_string();
        let vessel = detection_vessel(&action);
        let Some(view) = self
            .runner
            .as_ref()
            .and_then(|r| r.robot.views().into_iter().find(|v| v.vessel == vessel))
        else {
            return self.cannot_watch(&state, format!("no camera films {vessel}"));
        };
        let watch = match self.setup.recognition.watch(probe, &view) {
            Ok(watch) => watch,
            Err(reason) => return self.cannot_watch(&state, reason),
        };
        self.report(Report::Watching {
            target: action.to_string(),
            encoder: watch.encoder(),
            probe: Some(probe.to_string()),
            threshold: watch.threshold(),
        });
        let ingredient = action.ingredient().unwrap_or("").to_string();
        let recording = self.open_recording(&view, &state, &ingredient);
        self.watching = Some(Watching {
            id,
            view: view.name.clone(),
            watch,
            recording,
            frames: 0,
            told_skipping: false,
            started: Instant::now(),
            feed: ScreenFeed::new(&view.name, view.content.or(view.entire)),
        });
    }

    /// The probe cannot run: the operator decides, told plainly why.
    fn cannot_watch(&mut self, state: &str, reason: String) {
        self.show_by_eye();
        self.report(Report::NeedsConfirmation {
            target: state.to_string(),
            reason: format!("the recogniser cannot watch: {reason}"),
        });
    }

    /// Sends the running action's vessel view to the screen, for the operator who is
    /// asked whether the food is ready: a question by eye needs the picture.
    fn show_by_eye(&mut self) {
        let Some(action) = self.running_action() else {
            return;
        };
        let vessel = detection_vessel(&action);
        let view = self
            .runner
            .as_ref()
            .and_then(|r| r.robot.views().into_iter().find(|v| v.vessel == vessel));
        self.eye = view.map(|v| ScreenFeed::new(&v.name, v.entire.or(v.content)));
    }

    fn open_recording(
        &self,
        view: &ViewInfo,
        state: &str,
        ingredient: &str,
    ) -> Option<(RecordingWriter, OpenRecording)> {
        let dir = self.setup.session_dir.join("recordings");
        let stamp = Utc::now().format("%Y%m%dT%H%M%S");
        let name = format!("recordings/{stamp}-{state}.mcap");
        let created = std::fs::create_dir_all(&dir)
            .map_err(|e| e.to_string())
            .and_then(|()| {
                RecordingWriter::create(
                    self.setup.session_dir.join(&name),
                    RecordingOptions::default(),
                )
                .map_err(|e| e.to_string())
            });
        match created {
            Ok(writer) => Some((
                writer,
                OpenRecording {
                    name,
                    topic: view.topic.clone(),
                    state: state.to_string(),
                    ingredient: ingredient.to_string(),
                    vessel: view.vessel.clone(),
                    start: None,
                    end_ns: 0,
                },
            )),
            Err(reason) => {
                self.report(Report::Log {
                    error: true,
                    text: format!("not recording the watched view: {reason}"),
                });
                None
            }
        }
    }

    /// Ends the watch; its recording goes on for [`RECORDING_TAIL_S`] seconds.
    fn end_watch(&mut self) {
        self.finish_tail();
        let Some(watching) = self.watching.take() else {
            return;
        };
        if let Some((writer, open)) = watching.recording {
            let length = self.tail_length(&open);
            let until_ns = open.end_ns + (length * 1e9) as u64;
            // Frames lag the clock by at most the simulator's camera backlog; a robot's
            // by its link's delay, which this also covers.
            let slack = CAMERA_BACKLOG.as_secs_f64() + 1.0;
            let deadline = clock_now(&self.setup.clock).as_secs_f64() + length + slack;
            self.tail = Some(Tail {
                view: watching.view,
                writer,
                open,
                until_ns,
                deadline,
            });
        }
    }

    /// How long (s of frame time) an ended watch's recording goes on after its last
    /// frame: [`RECORDING_TAIL_S`], or, when the simulator says the watched change
    /// comes later than that frame (the detection was early), until a second past it,
    /// up to [`RECORDING_TAIL_MAX_S`], so that the recording holds the change its label
    /// marks.
    fn tail_length(&self, open: &OpenRecording) -> f64 {
        // The change may have happened in the kitchen already but not yet in the
        // frames recorded, when they lag behind it.
        let stamp =
            |changes: Vec<TrueChange>| open.truth_in(&changes).map(|c| c.stamp.as_nanos() as u64);
        let truth = stamp(self.true_changes()).or_else(|| stamp(self.true_changes_left_alone()));
        match truth {
            Some(stamp_ns) if stamp_ns > open.end_ns => {
                let ahead = (stamp_ns - open.end_ns) as f64 / 1e9 + 1.0;
                ahead.clamp(RECORDING_TAIL_S, RECORDING_TAIL_MAX_S)
            }
            _ => RECORDING_TAIL_S,
        }
    }

    /// Completes the recording of an ended watch.
    fn finish_tail(&mut self) {
        if let Some(tail) = self.tail.take() {
            self.finish_recording(tail.writer, tail.open);
        }
    }

    /// Ends the watch and completes its recording (and an ended watch's) now.
    fn close_recording(&mut self) {
        self.finish_tail();
        let Some(watching) = self.watching.take() else {
            return;
        };
        if let Some((writer, open)) = watching.recording {
            self.finish_recording(writer, open);
        }
    }

    /// Completes a recording with the labels marked in it.
    fn finish_recording(&mut self, mut writer: RecordingWriter, open: OpenRecording) {
        let labels_path = self.setup.session_dir.join("labels.toml");
        let changes = self.true_changes();
        match self.label_true_change(&open, &labels_path, &changes, false) {
            Ok(true) => {}
            // The change is still to come: its truth is journalled once it happens.
            Ok(false) => self.awaiting_truth.push(open.clone()),
            Err(text) => self.report(Report::Log { error: true, text }),
        }
        if let Ok(labels) = LabelSet::load(&labels_path) {
            let mine: Vec<Label> = labels
                .for_recording(&open.name)
                .into_iter()
                .cloned()
                .collect();
            if let Err(e) = writer.set_labels(&mine) {
                self.report(Report::Log {
                    error: true,
                    text: e.to_string(),
                });
            }
        }
        match writer.finish() {
            Ok(path) => self.report(Report::Log {
                error: false,
                text: format!("recorded {}", path.display()),
            }),
            Err(e) => self.report(Report::Log {
                error: true,
                text: e.to_string(),
            }),
        }
        self.last_recording = Some(open);
    }

    /// Journals the simulator's ground truth of the watched change among `changes`
    /// (`left_alone`: as the kitchen left as it is would make it happen), and labels
    /// the recording with it when it lies within the recorded frames, unless the
    /// operator labelled that state in it. A truth outside the frames labels nothing:
    /// a label must point at a frame of its recording, or training learns the wrong
    /// side of the change. False when `changes` hold no such change.
    fn label_true_change(
        &self,
        open: &OpenRecording,
        labels_path: &std::path::Path,
        changes: &[TrueChange],
        left_alone: bool,
    ) -> Result<bool, String> {
        let (Some(_), Some((_, start_ns))) = (self.runner.as_ref(), open.start) else {
            return Ok(true);
        };
        let Some(truth) = open.truth_in(changes) else {
            return Ok(false);
        };
        let stamp_ns = truth.stamp.as_nanos() as u64;
        let recorded = stamp_ns <= open.end_ns;
        self.setup.journal.append(Event::Other {
            name: TRUE_CHANGE_EVENT.to_string(),
            payload: serde_json::json!({
                "recording": open.name,
                "state": open.state,
                "stamp_ns": stamp_ns,
                "at_s": (stamp_ns - start_ns) as f64 / 1e9,
                "recorded": recorded,
                "left_alone": left_alone,
            }),
        })?;
        if !recorded {
            return Ok(true);
        }
        let mut labels = LabelSet::load(labels_path).map_err(|e| e.to_string())?;
        if labels
            .for_recording(&open.name)
            .iter()
            .any(|l| l.state == open.state)
        {
            return Ok(true);
        }
        labels
            .add(Label {
                recording: open.name.clone(),
                topic: open.topic.clone(),
                state: open.state.clone(),
                at_s: (stamp_ns - start_ns) as f64 / 1e9,
                stamp_ns,
                source: LabelSource::Simulator,
                created_at: Utc::now(),
            })
            .map_err(|(field, reason)| format!("label.{field}: {reason}"))?;
        labels.save(labels_path).map_err(|e| e.to_string())?;
        Ok(true)
    }

    /// The robot's true changes so far (none for a real robot).
    fn true_changes(&self) -> Vec<TrueChange> {
        self.runner
            .as_ref()
            .map(|r| r.robot.true_changes())
            .unwrap_or_default()
    }

    /// Labels the recordings still waiting for their true change, once it happened.
    fn label_awaited_truths(&mut self) {
        if self.awaiting_truth.is_empty() {
            return;
        }
        let changes = self.true_changes();
        self.label_awaited_from(&changes, false);
    }

    /// The kitchen is left as it is (the session quits, another kitchen replaces
    /// it): a change still to come goes on without anyone watching, as an egg in a
    /// pan off the burner goes on setting, so the recordings waiting for it keep the
    /// label of when the simulator says it happens.
    fn label_awaited_left_alone(&mut self) {
        if self.awaiting_truth.is_empty() {
            return;
        }
        let changes = self.true_changes_left_alone();
        self.label_awaited_from(&changes, true);
        self.awaiting_truth.clear();
    }

    /// The robot's true changes so far and to come if left as it is now.
    fn true_changes_left_alone(&self) -> Vec<TrueChange> {
        self.runner
            .as_ref()
            .map(|r| r.robot.true_changes_left_alone(LEFT_ALONE_HORIZON))
            .unwrap_or_default()
    }

    fn label_awaited_from(&mut self, changes: &[TrueChange], left_alone: bool) {
        let labels_path = self.setup.session_dir.join("labels.toml");
        let waiting = std::mem::take(&mut self.awaiting_truth);
        for open in waiting {
            match self.label_true_change(&open, &labels_path, changes, left_alone) {
                Ok(true) => {}
                Ok(false) => self.awaiting_truth.push(open),
                Err(text) => self.report(Report::Log { error: true, text }),
            }
        }
    }

    /// Films an ended watch's view until its tail is over.
    fn tail_frame(&mut self, frame: &CameraFrame) {
        let Some(tail) = self.tail.as_mut() else {
            return;
        };
        // The frames decide, not the clock: after the driver stalled, the frames it
        // gets at once still reach the tail's end. The deadline (checked on each poll,
        // after the frames) is for a camera that stopped.
        if frame.view != tail.view {
            return;
        }
        let stamp_ns = frame.stamp.as_nanos() as u64;
        if stamp_ns > tail.until_ns {
            return self.finish_tail();
        }
        tail.open.end_ns = tail.open.end_ns.max(stamp_ns);
        if let Some((format, bytes)) = compressed(&frame.image)
            && let Err(e) = tail.writer.write_image(
                &tail.open.topic,
                stamp_ns as i64,
                &frame.view,
                format,
                &bytes,
            )
        {
            self.report(Report::Log {
                error: true,
                text: format!("recording stopped: {e}"),
            });
            self.finish_tail();
        }
    }

    /// Records a camera frame where a recording is open; true when it is of the
    /// watched view, to be recognised.
    fn record_frame(&mut self, frame: &CameraFrame) -> bool {
        let now = clock_now(&self.setup.clock).as_secs_f64();
        self.tail_frame(frame);
        let Some(watching) = self.watching.as_mut() else {
            return false;
        };
        if frame.view != watching.view {
            return false;
        }
        watching.feed.saw(frame);
        let stamp_ns = frame.stamp.as_nanos() as u64;
        if let Some((writer, open)) = watching.recording.as_mut() {
            if open.start.is_none() {
                open.start = Some((now, stamp_ns));
            }
            open.end_ns = open.end_ns.max(stamp_ns);
            if let Some((format, bytes)) = compressed(&frame.image)
                && let Err(e) =
                    writer.write_image(&open.topic, stamp_ns as i64, &frame.view, format, &bytes)
            {
                self.reports.report(Report::Log {
                    error: true,
                    text: format!("recording stopped: {e}"),
                });
                watching.recording = None;
            }
        }
        true
    }

    /// Recognises the watched view's frames that arrived together, oldest first,
    /// skipping the oldest when recognition has fallen behind the camera.
    fn recognise(&mut self, frames: &[&CameraFrame]) {
        let now = clock_now(&self.setup.clock).as_secs_f64();
        let Some(watching) = self.watching.as_mut() else {
            return;
        };
        if frames.is_empty() {
            return;
        }
        let rate = watching.watch.frames_per_second();
        let arrived = frames.len();
        let keep = frames_to_recognise(arrived, rate, watching.watch.max_batch());
        let frames = &frames[arrived - keep..];
        if keep < arrived && !watching.told_skipping {
            watching.told_skipping = true;
            self.reports.report(Report::Log {
                error: false,
                text: format!(
                    "recognition ({:.1} frames/s) is slower than the camera: it reads the newest frames and records all",
                    rate.unwrap_or(0.0)
                ),
            });
        }
        let read: Vec<(&CameraFrame, Reading)> = match watching.watch.push_batch(frames) {
            Ok(readings) => frames.iter().copied().zip(readings).collect(),
            // A failed batch left the watch as it was: each frame is tried alone, so
            // a frame that cannot be read costs only itself, up to the one that
            // declares the change.
            Err(_) if frames.len() > 1 => {
                let mut read = Vec::new();
                for &frame in frames {
                    match watching.watch.push_batch(&[frame]) {
                        Ok(mut one) => {
                            if let Some(reading) = one.pop() {
                                let changed = reading.changed;
                                read.push((frame, reading));
                                if changed {
                                    break;
                                }
                            }
                        }
                        Err(text) => self.reports.report(Report::Log { error: true, text }),
                    }
                }
                read
            }
            Err(text) => {
                self.reports.report(Report::Log { error: true, text });
                return;
            }
        };
        // Each reading is placed at its own frame's time, counted back from the newest
        // frame that arrived, which is now: a batch read together is still a curve,
        // and the change is declared at the frame that showed it.
        let newest = frames.last().map_or(Duration::ZERO, |f| f.stamp);
        let frame_time =
            |frame: &CameraFrame| now - newest.saturating_sub(frame.stamp).as_secs_f64();
        let shown = read
            .iter()
            .position(|(_, reading)| reading.changed)
            .unwrap_or(read.len().saturating_sub(1));
        for (position, (frame, reading)) in read.into_iter().enumerate() {
            let Some(watching) = self.watching.as_mut() else {
                return;
            };
            watching.frames += 1;
            let fps = watching.frames as f64 / watching.started.elapsed().as_secs_f64().max(1e-3);
            let t = frame_time(frame);
            self.reports.report(Report::Confidence {
                t,
                p: reading.probability,
                fps,
                camera_fps: watching.feed.camera_fps(),
            });
            // The newest reading's crop (or the declaring one's) is what the eye needs.
            if position == shown
                && let Some(crop) = &reading.crop
                && let Some(picture) = watching.feed.offer_crop(crop)
            {
                self.reports.report(Report::Crop(picture));
            }
            if reading.changed {
                let Some(runner) = self.runner.as_ref() else {
                    return;
                };
                let probe = match runner.executor.phase() {
                    Phase::Running {
                        wait: super::executor::Wait::Detector { probe, .. },
                        ..
                    } => probe.clone(),
                    _ => return,
                };
                self.report(Report::ChangeDetected { t });
                self.input(Input::ChangeDetected {
                    probe,
                    probability: reading.probability,
                    log_time_ns: Some(frame.stamp.as_nanos() as u64),
                });
                return;
            }
        }
    }

    fn mark(&self, at: f64) -> Result<String, String> {
        let open = self
            .watching
            .as_ref()
            .and_then(|w| w.recording.as_ref().map(|(_, open)| open))
            .or(self.tail.as_ref().map(|t| &t.open))
            .or(self.last_recording.as_ref())
            .ok_or("no recording to label: marks label the recording of a watched step")?;
        let (start_t, start_ns) = open
            .start
            .ok_or("the recording has no frame yet: mark again in a moment")?;
        // The operator sees the latest frame: when recognition lags the clock, the
        // change is at that frame, not later.
        let latest_s = open.end_ns.saturating_sub(start_ns) as f64 / 1e9;
        let at_s = (at - start_t).clamp(0.0, latest_s.max(0.0));
        let labels_path = self.setup.session_dir.join("labels.toml");
        let mut labels = LabelSet::load(&labels_path).map_err(|e| e.to_string())?;
        labels
            .add(Label {
                recording: open.name.clone(),
                topic: open.topic.clone(),
                state: open.state.clone(),
                at_s,
                stamp_ns: start_ns + (at_s * 1e9) as u64,
                source: LabelSource::Operator,
                created_at: Utc::now(),
            })
            .map_err(|(field, reason)| format!("label.{field}: {reason}"))?;
        labels.save(&labels_path).map_err(|e| e.to_string())?;
        Ok(format!(
            "labelled {} at {at_s:.1} s in {}",
            open.state, open.name
        ))
    }
}

/// The journal event that starts a fresh kitchen: its payload has the starting facts.
pub const KITCHEN_START: &str = "kitchen.start";

/// A fault with its times moved from the kitchen's start to the session's clock.
fn shifted(fault: &Fault, start: Duration) -> Fault {
    match fault.clone() {
        Fault::CameraDropout { from, until } => Fault::CameraDropout {
            from: start + from,
            until: start + until,
        },
        Fault::Disconnect { from, until } => Fault::Disconnect {
            from: start + from,
            until: start + until,
        },
        other => other,
    }
}

fn clock_now(clock: &Arc<dyn Clock>) -> Duration {
    Duration::from_secs_f64(clock.now().max(0.0))
}

fn connection_of(state: &ConnectionState) -> Connection {
    match state {
        ConnectionState::Connected => Connection::Connected,
        ConnectionState::Connecting { .. } => Connection::Connecting,
        ConnectionState::Disconnected { .. } => Connection::Disconnected,
    }
}

/// A frame as recorded: compressed images as the robot sent them, pixels as JPEG.
fn compressed(image: &FrameImage) -> Option<(CompressedFormat, Vec<u8>)> {
    match image {
        FrameImage::Jpeg(bytes) => Some((CompressedFormat::Jpeg, bytes.as_ref().clone())),
        FrameImage::Png(bytes) => Some((CompressedFormat::Png, bytes.as_ref().clone())),
        FrameImage::Rgb(rgb) => {
            let mut out = Vec::with_capacity(16 * 1024);
            let mut encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 85);
            encoder.encode_image(rgb.as_ref()).ok()?;
            Some((CompressedFormat::Jpeg, out))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::clock::ScaledClock;
    use crate::app::effect::Message;
    use crate::app::runtime::channel;
    use crate::robot::rosbridge::CommandChannel;
    use crate::robot::sim::DEFAULT_EPOCH;
    use crate::session::journal::replay;

    fn bundled_scene() -> (Scene, BTreeSet<Atom>) {
        let text =
            crate::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
        let scene = Scene::parse(text, "scene.pddl").unwrap();
        let init = scene.init.iter().cloned().collect();
        (scene, init)
    }

    /// The butter already in the lit pan, so heating is the next action: the task and
    /// its starting facts.
    fn butter_in_the_lit_pan() -> (KitchenTask, BTreeSet<String>) {
        let (scene, mut init) = bundled_scene();
        init.insert(Atom::new("in", &["butter", "frying-pan"]));
        init.insert(Atom::new("stove-on", &["frying-pan"]));
        let task = kitchen_task(&scene, &init).unwrap();
        (task, init.iter().map(ToString::to_string).collect())
    }

    fn next_report(inbox: &mut tokio::sync::mpsc::UnboundedReceiver<Message>) -> Report {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            match inbox.try_recv() {
                Ok(Message::Report(report)) => return report,
                Ok(_) => {}
                Err(_) => {
                    assert!(Instant::now() < deadline, "no report from the kitchen");
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        }
    }

    fn setup(dir: &std::path::Path) -> ExecutionSetup {
        ExecutionSetup {
            clock: Arc::new(ScaledClock::new(20.0)),
            journal: Arc::new(SharedJournal::new(dir.join("journal.jsonl"))),
            recognition: Arc::new(NoRecognition),
            robot: RobotBackend::Simulated,
            sim: SimConfig::default(),
            faults: Vec::new(),
            session_dir: dir.to_path_buf(),
            first_index: 7,
        }
    }

    #[test]
    fn a_recogniser_slower_than_the_camera_reads_only_the_newest_frames() {
        // Not measured yet, or keeping up: every frame that arrived.
        assert_eq!(frames_to_recognise(5, None, 8), 5);
        assert_eq!(frames_to_recognise(40, Some(1500.0), 64), 40);
        // 40 frames a second: half a second of work is 20 frames.
        assert_eq!(frames_to_recognise(30, Some(40.0), 8), 20);
        // 12 frames a second: 6 frames would fit, but a batch is 8.
        assert_eq!(frames_to_recognise(30, Some(12.0), 8), 8);
        assert_eq!(frames_to_recognise(3, Some(12.0), 8), 3);
        assert_eq!(frames_to_recognise(0, Some(12.0), 8), 0);
    }

    /// Recognition with one probe, `melt` of the butter, whose watches `watch` makes.
    struct OneProbe(Box<dyn Fn() -> Box<dyn Watch> + Send + Sync>);

    impl Recognisers for OneProbe {
        fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
            (ingredient, state)
                .eq(&("butter", "melt"))
                .then(|| ("melt".to_string(), Duration::from_secs(600)))
        }
    }

    impl Recognition for OneProbe {
        fn watch(&self, _probe: &str, _view: &ViewInfo) -> Result<Box<dyn Watch>, String> {
            Ok((self.0)())
        }
    }

    /// A kitchen heating the butter (approved), watched by `recognition`.
    fn heating_with(
        dir: &std::path::Path,
        recognition: OneProbe,
    ) -> (ExecutionPort, tokio::sync::mpsc::UnboundedReceiver<Message>) {
        heating_at(dir, recognition, 20.0)
    }

    /// [`heating_with`] on a kitchen `speed` times faster than real time.
    fn heating_at(
        dir: &std::path::Path,
        recognition: OneProbe,
        speed: f64,
    ) -> (ExecutionPort, tokio::sync::mpsc::UnboundedReceiver<Message>) {
        let (task, atoms) = butter_in_the_lit_pan();
        let (reporter, mut inbox) = channel();
        let mut setup = setup(dir);
        setup.clock = Arc::new(ScaledClock::new(speed));
        setup.recognition = Arc::new(recognition);
        let port = ExecutionPort::spawn(setup, reporter.clone());
        port.start(task, atoms);
        next_report(&mut inbox);
        port.execute(0, 0, "(heat butter frying-pan melt)", false, &reporter);
        (port, inbox)
    }

    /// A recogniser that takes 60 ms a call and says it manages 4 frames a second:
    /// slower than the simulated camera on a clock 20 times faster than real time.
    struct SlowWatch {
        batches: Arc<Mutex<Vec<usize>>>,
    }

    impl Watch for SlowWatch {
        fn encoder(&self) -> String {
            "slow".into()
        }
        fn threshold(&self) -> f64 {
            0.5
        }
        fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, String> {
            std::thread::sleep(Duration::from_millis(60));
            let mut batches = self.batches.lock().unwrap();
            batches.push(frames.len());
            let declare = batches.len() == 6;
            Ok((0..frames.len())
                .map(|i| Reading {
                    probability: if declare { 0.9 } else { 0.1 },
                    changed: declare && i + 1 == frames.len(),
                    crop: None,
                })
                .collect())
        }
        fn max_batch(&self) -> usize {
            1
        }
        fn frames_per_second(&self) -> Option<f64> {
            Some(4.0)
        }
    }

    /// A recogniser that cannot read every fifth frame of the simulated camera
    /// (10 frames a second) and refuses any batch holding one, as a corrupt JPEG
    /// makes the live recogniser do; it declares the change at its 30th reading.
    struct FlakyWatch {
        read: Arc<Mutex<Vec<Duration>>>,
    }

    fn unreadable(frame: &CameraFrame) -> bool {
        (frame.stamp.as_millis() / 100).is_multiple_of(5)
    }

    impl Watch for FlakyWatch {
        fn encoder(&self) -> String {
            "flaky".into()
        }
        fn threshold(&self) -> f64 {
            0.5
        }
        fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, String> {
            // Slow batches, so that frames pile up between polls.
            if frames.len() > 1 {
                std::thread::sleep(Duration::from_millis(60));
            }
            if let Some(bad) = frames.iter().find(|f| unreadable(f)) {
                return Err(format!("frame at {:?} cannot be decoded", bad.stamp));
            }
            let mut read = self.read.lock().unwrap();
            Ok(frames
                .iter()
                .map(|f| {
                    read.push(f.stamp);
                    let declare = read.len() == 30;
                    Reading {
                        probability: if declare { 0.9 } else { 0.1 },
                        changed: declare,
                        crop: None,
                    }
                })
                .collect())
        }
        fn max_batch(&self) -> usize {
            8
        }
        fn frames_per_second(&self) -> Option<f64> {
            None
        }
    }

    #[test]
    fn a_frame_that_cannot_be_read_costs_only_itself() {
        let dir = tempfile::tempdir().unwrap();
        let read = Arc::new(Mutex::new(Vec::new()));
        let shared = read.clone();
        let (_port, mut inbox) = heating_with(
            dir.path(),
            OneProbe(Box::new(move || {
                Box::new(FlakyWatch {
                    read: shared.clone(),
                })
            })),
        );
        let (mut errors, mut confidences) = (0, 0);
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            assert!(
                Instant::now() < deadline,
                "no change declared: {confidences} readings, {errors} errors"
            );
            match next_report(&mut inbox) {
                Report::Log { error: true, text } => {
                    assert!(text.contains("cannot be decoded"), "{text}");
                    errors += 1;
                }
                Report::Confidence { .. } => confidences += 1,
                Report::ActionDone { .. } => break,
                _ => {}
            }
        }
        let read = read.lock().unwrap().clone();
        // Readings up to the declaring one reach the screen, and no further.
        assert_eq!(confidences, 30);
        // Every frame up to the 30th reading was read, but for the unreadable ones,
        // each of which was reported.
        let (first, last) = (read[0].as_millis() / 100, read[29].as_millis() / 100);
        let expected: Vec<u128> = (first..=last).filter(|i| !i.is_multiple_of(5)).collect();
        let got: Vec<u128> = read[..30].iter().map(|t| t.as_millis() / 100).collect();
        assert_eq!(got, expected);
        assert!(errors >= (last - first) as usize / 5, "{errors} errors");
    }

    #[test]
    fn a_recogniser_behind_the_camera_skips_old_frames_and_still_declares() {
        let dir = tempfile::tempdir().unwrap();
        let batches = Arc::new(Mutex::new(Vec::new()));
        let shared = batches.clone();
        let (_port, mut inbox) = heating_with(
            dir.path(),
            OneProbe(Box::new(move || {
                Box::new(SlowWatch {
                    batches: shared.clone(),
                })
            })),
        );
        let mut told = false;
        let mut confidences = 0;
        let mut times = Vec::new();
        let mut declared_at = None;
        loop {
            match next_report(&mut inbox) {
                Report::Log { error: false, text } if text.contains("slower than the camera") => {
                    told = true;
                }
                Report::Log { error: true, text } => panic!("{text}"),
                Report::Confidence { t, .. } => {
                    confidences += 1;
                    times.push(t);
                }
                Report::ChangeDetected { t } => declared_at = Some(t),
                Report::ActionDone { .. } => break,
                _ => {}
            }
        }
        let batches = batches.lock().unwrap().clone();
        assert!(told, "the operator is told that frames are skipped");
        // Frames read together are still placed at their own times, so the curve
        // rises frame by frame, and the change is at the frame that declared it.
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        assert_eq!(declared_at, times.last().copied());
        // Half a second of work at 4 frames a second: never more than 2 frames a call,
        // however many arrived while the previous call ran.
        assert!(batches.iter().all(|&n| (1..=2).contains(&n)), "{batches:?}");
        assert_eq!(batches.len(), 6, "the declaring call ends the watch");
        assert_eq!(confidences, batches.iter().sum::<usize>());
    }

    /// A recogniser slower than the camera (30 ms a call, 4 frames a second) that
    /// declares the change far too early: at its first frame 35 s into the kitchen's
    /// run (the butter melts after about 50 s).
    struct EarlyWatch;

    impl Watch for EarlyWatch {
        fn encoder(&self) -> String {
            "early".into()
        }
        fn threshold(&self) -> f64 {
            0.5
        }
        fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, String> {
            std::thread::sleep(Duration::from_millis(30));
            Ok(frames
                .iter()
                .map(|f| {
                    let declare = f.stamp >= DEFAULT_EPOCH + Duration::from_secs(35);
                    Reading {
                        probability: if declare { 0.9 } else { 0.1 },
                        changed: declare,
                        crop: None,
                    }
                })
                .collect())
        }
        fn max_batch(&self) -> usize {
            1
        }
        fn frames_per_second(&self) -> Option<f64> {
            Some(4.0)
        }
    }

    #[test]
    fn an_early_detection_under_load_leaves_a_recording_holding_its_true_change() {
        let dir = tempfile::tempdir().unwrap();
        // At 5 times real time, a stall of the loaded driver shorter than 2 s loses
        // no frame (the camera keeps CAMERA_BACKLOG of kitchen time).
        let (_port, mut inbox) =
            heating_at(dir.path(), OneProbe(Box::new(|| Box::new(EarlyWatch))), 5.0);
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut recorded = None;
        while recorded.is_none() {
            assert!(Instant::now() < deadline, "the recording never ended");
            match next_report(&mut inbox) {
                Report::Log { error: false, text } if text.starts_with("recorded ") => {
                    recorded = Some(text);
                }
                Report::Log { error: true, text } => panic!("{text}"),
                _ => {}
            }
        }
        let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
        let detected_ns = journal
            .entries
            .iter()
            .find_map(|e| match &e.event {
                Event::Detection { log_time_ns, .. } => *log_time_ns,
                _ => None,
            })
            .expect("the early detection is journalled");
        let truth = journal
            .entries
            .iter()
            .find_map(|e| match &e.event {
                Event::Other { name, payload } if name == TRUE_CHANGE_EVENT => {
                    Some(payload.clone())
                }
                _ => None,
            })
            .expect("the butter melted within the recording's tail");
        let truth_ns = truth["stamp_ns"].as_u64().unwrap();
        assert!(truth_ns > detected_ns, "the detection was early");
        // The melt came within the longest tail, so the recording holds it.
        assert!(
            (truth_ns - detected_ns) as f64 / 1e9 < RECORDING_TAIL_MAX_S - 1.0,
            "{truth}"
        );
        assert_eq!(truth["recorded"], true, "{truth}");
        let name = truth["recording"].as_str().unwrap();
        let labels = LabelSet::load(&dir.path().join("labels.toml")).unwrap();
        let label = labels.for_recording(name)[0].clone();
        assert_eq!(
            (label.stamp_ns, label.source),
            (truth_ns, LabelSource::Simulator)
        );
        let reader =
            crate::session::recording::RecordingReader::open(dir.path().join(name)).unwrap();
        let (start, end) = (reader.start_ns().unwrap(), reader.end_ns().unwrap());
        assert!(
            (start..=end).contains(&truth_ns),
            "label at {truth_ns} ns, frames {start}..={end} ns"
        );
        assert!(
            end >= truth_ns + 900_000_000,
            "filmed a second past the change"
        );
    }

    #[test]
    fn a_session_names_its_robot_and_a_url_overrides_it() {
        let views = vec![ViewConfig {
            name: "pan".into(),
            vessel: "frying-pan".into(),
            topic: "/kitchen/pan/image/compressed".into(),
            width: 320,
            height: 240,
            content: None,
            entire: None,
        }];
        let backend = RobotBackend::for_session(None, &views, None).unwrap();
        assert!(matches!(backend, RobotBackend::Simulated));

        let section = RobotConfig {
            backend: "rosbridge".into(),
            url: Some("ws://robot:9090".into()),
            command: Some(CommandChannel::Service {
                name: "/cook".into(),
            }),
        };
        let Ok(RobotBackend::Rosbridge(config)) =
            RobotBackend::for_session(Some(&section), &views, None)
        else {
            panic!("the session names a rosbridge robot");
        };
        assert_eq!(config.url, "ws://robot:9090");
        assert_eq!(
            config.command,
            CommandChannel::Service {
                name: "/cook".into()
            }
        );
        assert_eq!(config.views[0].topic, "/kitchen/pan/image/compressed");
        assert_eq!(config.views[0].vessel, "frying-pan");

        // A url on the command line reaches a rosbridge robot with the default action.
        let Ok(RobotBackend::Rosbridge(config)) =
            RobotBackend::for_session(None, &views, Some("ws://127.0.0.1:9"))
        else {
            panic!("a url chooses rosbridge");
        };
        assert_eq!(config.url, "ws://127.0.0.1:9");
        assert_eq!(config.command, CommandChannel::default());

        let err = RobotBackend::for_session(None, &views, Some("http://robot")).unwrap_err();
        assert!(err.contains("http://robot"), "{err}");
    }

    #[test]
    fn an_unreachable_robot_runs_nothing_and_still_stops() {
        let dir = tempfile::tempdir().unwrap();
        let (scene, init) = bundled_scene();
        let task = kitchen_task(&scene, &init).unwrap();
        let atoms: BTreeSet<String> = init.iter().map(ToString::to_string).collect();
        let (reporter, mut inbox) = channel();
        let mut setup = setup(dir.path());
        // Nothing listens on port 9 of the loopback: the client keeps retrying.
        let config = RosbridgeConfig::new("ws://127.0.0.1:9", CommandChannel::default(), vec![]);
        setup.robot = RobotBackend::Rosbridge(config);
        let port = ExecutionPort::spawn(setup, reporter.clone());
        port.start(task, atoms);
        assert_eq!(
            next_report(&mut inbox),
            Report::Connection(Connection::Connecting)
        );
        // The approved action waits for the robot instead of being marked done.
        port.execute(0, 0, "(move-to stove kitchen)", true, &reporter);
        let until = Instant::now() + Duration::from_millis(400);
        while Instant::now() < until {
            if let Ok(Message::Report(report)) = inbox.try_recv() {
                assert!(
                    !matches!(report, Report::ActionDone { .. }),
                    "nothing is done that the robot did not confirm"
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        port.stop(&reporter);
        while !matches!(next_report(&mut inbox), Report::Stopped { .. }) {}
        let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
        assert!(
            !journal
                .entries
                .iter()
                .any(|e| matches!(e.event, Event::ActionConfirmed { .. }))
        );
    }

    #[test]
    fn approved_actions_run_through_the_executor_and_are_journalled_first() {
        let dir = tempfile::tempdir().unwrap();
        let (scene, init) = bundled_scene();
        let task = kitchen_task(&scene, &init).unwrap();
        let atoms: BTreeSet<String> = init.iter().map(ToString::to_string).collect();
        let (reporter, mut inbox) = channel();
        let port = ExecutionPort::spawn(setup(dir.path()), reporter.clone());
        port.start(task, atoms);
        assert_eq!(
            next_report(&mut inbox),
            Report::Connection(Connection::Connected)
        );
        port.execute(0, 0, "(turn-on-stove frying-pan arm1)", false, &reporter);
        assert_eq!(
            next_report(&mut inbox),
            Report::ActionStarted { step: 0, action: 0 }
        );
        match next_report(&mut inbox) {
            Report::ActionDone {
                step: 0,
                action: 0,
                facts,
            } => assert!(
                facts.contains(&"(stove-on frying-pan)".to_string()),
                "{facts:?}"
            ),
            other => panic!("{other:?}"),
        }
        // The confirmation was on disk before the report, numbered after the journal's
        // earlier actions.
        let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
        assert_eq!(
            journal.last_confirmed(),
            Some((7, "(turn-on-stove frying-pan arm1)"))
        );
        // An action the kitchen refuses fails with its reason and offers a re-plan.
        port.execute(1, 0, "(fetch-water arm1)", false, &reporter);
        let failed = (0..4).any(|_| {
            matches!(next_report(&mut inbox),
                Report::ActionFailed { step: 1, action: 0, reason } if !reason.is_empty())
        });
        assert!(failed, "an impossible action must fail");
        // A stop is confirmed even with nothing running, and journalled.
        port.stop(&reporter);
        assert!((0..4).any(|_| matches!(next_report(&mut inbox), Report::Stopped { .. })));
        let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
        assert!(journal.resume_point().stopped);
    }

    #[test]
    fn a_visual_wait_without_a_recogniser_asks_the_operator_and_marks_need_a_recording() {
        let dir = tempfile::tempdir().unwrap();
        let (task, atoms) = butter_in_the_lit_pan();
        let (reporter, mut inbox) = channel();
        let port = ExecutionPort::spawn(setup(dir.path()), reporter.clone());
        port.start(task, atoms);
        next_report(&mut inbox);
        port.execute(0, 0, "(heat butter frying-pan melt)", false, &reporter);
        let asked = (0..4).find_map(|_| match next_report(&mut inbox) {
            Report::NeedsConfirmation { target, reason } => Some((target, reason)),
            _ => None,
        });
        let (target, reason) = asked.expect("the operator is asked");
        assert_eq!(target, "melt");
        assert!(reason.contains("no recogniser"), "{reason}");
        assert!(port.mark(1.0).unwrap_err().contains("no recording"));
        port.confirm();
        assert!((0..4).any(|_| matches!(
            next_report(&mut inbox),
            Report::ActionDone {
                step: 0,
                action: 0,
                ..
            }
        )));
    }
}
