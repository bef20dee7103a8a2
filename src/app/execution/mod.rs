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
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::{Duration, Instant};

use super::clock::Clock;
use super::effect::Report;
use super::executor::{
    Executor, ExecutorError, Input, Output, Phase, PlannedAction, Recognisers, Runner, Step,
    StopGate,
};
use super::runtime::Reporter;
use super::screen_feed::ScreenFeed;
use super::state::Connection;
use crate::robot::ActionId;
use crate::robot::rosbridge::RosbridgeRobot;
use crate::robot::sim::{Fault, SimConfig, SimKitchen};
use crate::robot::world::TaskModel;
use crate::robot::{ConnectionState, GroundAction, Robot, RobotEvent};
use crate::session::journal::Event;
use crate::session::recording::RecordingWriter;

mod backend;
mod journal;
mod kitchen;
mod recording;
#[cfg(test)]
mod tests;
mod watch;

pub use backend::{BackendError, RobotBackend};
use journal::JournalHandle;
pub use journal::SharedJournal;
pub(crate) use kitchen::ground_kitchen;
pub use kitchen::{KitchenError, KitchenTask, kitchen_task};
pub use recording::MarkError;
use recording::{OpenRecording, Tail};
use watch::RecognisersOf;
pub use watch::{NoRecognition, Reading, Recognition, RecognitionError, Watch};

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
        ground: GroundAction,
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
        reply: Sender<Result<String, MarkError>>,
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
        ground: &GroundAction,
        filled_in: bool,
        reports: &Reporter,
    ) {
        let order = Order::Execute {
            step,
            action,
            ground: ground.clone(),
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
    pub fn mark(&self, at: f64) -> Result<String, MarkError> {
        let (reply, answer) = channel();
        self.orders
            .send(Order::Mark { at, reply })
            .map_err(|_| MarkError::DriverGone)?;
        answer
            .recv_timeout(Duration::from_secs(10))
            .map_err(|_| MarkError::DriverSilent)?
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
                ground,
                filled_in,
                stops_before,
            } => self.execute(step, action, ground, filled_in, stops_before),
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
        if let Err(error) = self.setup.journal.append(start) {
            self.report(Report::Log {
                error: true,
                text: error.to_string(),
            });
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
        ground: GroundAction,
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
