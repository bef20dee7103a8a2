//! Supervised execution of an approved plan, action by action.
//!
//! [`Executor`] is a state machine driven by [`Input`]s (robot events, detections,
//! operator answers, stop, clock ticks) at times given by its caller, so the console,
//! the headless runner and tests drive it alike and nothing in it sleeps. It returns
//! [`Output`]s for its driver to carry out (send, finish or stop on the robot, watch a
//! probe, ask the operator, offer re-planning or the safe-shutdown plan). Every
//! transition is written to the journal before the executor changes state, so what an
//! operator is shown is already on disk.
//!
//! How an open-ended cooking action (heat, boil, cook, stir, stir-fry) ends is decided
//! by its target state: a duration (`thirty-seconds`, `3-minutes`) is a timer; a visual
//! state with a trained probe waits for the detector, with a timeout that asks the
//! operator; a visual state without one asks the operator to confirm it, saying that
//! no recogniser exists for it. The world state advances only by the effects of
//! actions the robot confirmed. [`Runner`] wires an executor to a [`Robot`] and a clock.

use std::path::PathBuf;
use std::time::Duration;

use serde_json::json;

use crate::robot::world::{ActionModel, AtomSet};
use crate::robot::{ActionId, GroundAction, RobotEvent};
use crate::session::journal::{Event, Journal, JournalError};

mod ending;
mod runner;
#[cfg(test)]
mod tests;

pub use ending::{Ending, NoRecognisers, Recognisers, ending_for, parse_duration_state};
pub(crate) use runner::{Runner, Step, StopGate};

/// One approved action of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedAction {
    pub action: GroundAction,
    /// The recipe step it serves, when known.
    pub step: Option<usize>,
    /// True when the planner added it (not one of the recipe's functions).
    pub filled_in: bool,
}

/// The journal note that the robot refused a send before anything reached it.
pub const NOT_SENT: &str = "executor.not-sent";

/// Why an event could not be written to the journal; each names the journal's file.
#[derive(Debug, thiserror::Error)]
pub enum JournalWriteError {
    /// An earlier writer panicked while it held the journal.
    #[error("the journal is unusable after an earlier failure")]
    Poisoned,
    /// The journal file could not be opened (or created).
    #[error("cannot open {path}: {source}")]
    Open {
        /// The journal file.
        path: PathBuf,
        /// Why it could not be opened.
        #[source]
        source: JournalError,
    },
    /// The event could not be appended, or not synced to disk.
    #[error("cannot append to {path}: {source}")]
    Append {
        /// The journal file.
        path: PathBuf,
        /// Why the append failed.
        #[source]
        source: JournalError,
    },
}

/// Where the journal goes. [`Journal`] is the real one; tests may keep events in memory.
pub trait JournalSink {
    /// Writes `event` durably before returning.
    fn record(&mut self, event: Event) -> Result<(), JournalWriteError>;
}

impl JournalSink for Journal {
    fn record(&mut self, event: Event) -> Result<(), JournalWriteError> {
        self.append(event)
            .map(|_| ())
            .map_err(|source| JournalWriteError::Append {
                path: self.path().to_path_buf(),
                source,
            })
    }
}

impl JournalSink for Vec<Event> {
    fn record(&mut self, event: Event) -> Result<(), JournalWriteError> {
        self.push(event);
        Ok(())
    }
}

/// Something that happens to the executor.
#[derive(Debug, Clone)]
pub enum Input {
    /// The operator approved the plan: start it.
    Start,
    /// The operator (or auto mode) approved one more action: it runs after the actions
    /// approved before it. After a stop or a failure it replaces the action that did
    /// not complete, so a new plan (the safe shutdown, a re-plan) can run.
    Approved(PlannedAction),
    /// The robot reported something.
    Robot(RobotEvent),
    /// The robot refused the action before it was sent (e.g. not connected).
    NotSent { id: ActionId, reason: String },
    /// The detector of `probe` declared the change.
    ChangeDetected {
        probe: String,
        probability: f64,
        log_time_ns: Option<u64>,
    },
    /// The operator confirmed the awaited state.
    OperatorConfirmed,
    /// After a detector timeout, the operator chose to keep waiting.
    OperatorKeepWaiting,
    /// Stop now.
    Stop,
    /// Time passed.
    Tick,
}

/// What the driver must do.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    Send {
        id: ActionId,
        action: GroundAction,
    },
    Finish {
        id: ActionId,
    },
    StopRobot,
    /// Start feeding the frames of the action's vessel to this probe's detector.
    Watch {
        id: ActionId,
        probe: String,
    },
    Unwatch {
        id: ActionId,
    },
    /// Ask the operator (confirm the state, or keep waiting after a timeout).
    Ask {
        id: ActionId,
        question: String,
    },
    /// The plan cannot continue; offer to re-plan from the observed state.
    OfferReplan {
        from: AtomSet,
        reason: String,
    },
    /// Execution was stopped; offer the plan that makes the kitchen safe.
    OfferSafeShutdown {
        from: AtomSet,
    },
    /// Every action is confirmed.
    Completed,
}

/// What the running action waits for.
#[derive(Debug, Clone, PartialEq)]
pub enum Wait {
    Robot,
    Timer {
        until: Duration,
    },
    Detector {
        probe: String,
        deadline: Duration,
        timed_out: bool,
    },
    Operator,
    /// Finish was asked; waiting for the robot to confirm.
    Finishing,
}

/// Where execution is.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Approved, not started.
    Ready,
    /// Action `index` is on the robot.
    Running {
        index: usize,
        id: ActionId,
        since: Duration,
        wait: Wait,
    },
    /// Action `index` could not be sent because the robot is unreachable; it is sent
    /// when the robot is back.
    WaitingForRobot { index: usize },
    /// Action `index` failed.
    Failed { index: usize, reason: String },
    /// The robot was told to stop and has not acknowledged it yet. `running` is the
    /// action that was on the robot: if the robot reports it done before the
    /// acknowledgement, it was done, and the world follows.
    Stopping {
        index: usize,
        running: Option<ActionId>,
    },
    /// Stopped (and acknowledged by the robot) before action `index` completed.
    Stopped { index: usize },
    /// Every action confirmed.
    Completed,
}

/// Errors of the executor.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    #[error("cannot write the journal, so execution halts: {0}")]
    Journal(#[source] JournalWriteError),
}

/// The executor.
pub struct Executor {
    plan: Vec<PlannedAction>,
    endings: Vec<Ending>,
    phase: Phase,
    world: AtomSet,
    model: Box<dyn ActionModel>,
    journal: Box<dyn JournalSink>,
    next_id: ActionId,
    connected: bool,
    /// A finish held back while the robot was unreachable.
    pending_finish: bool,
    /// Execution index (in the session's journal) of the plan's first action.
    first_index: u64,
    recognisers: Option<std::sync::Arc<dyn Recognisers + Send + Sync>>,
}

impl Executor {
    /// An executor of `plan` from the observed state `world`; `model` gives the effects
    /// of confirmed actions.
    pub fn new(
        plan: Vec<PlannedAction>,
        world: AtomSet,
        model: Box<dyn ActionModel>,
        recognisers: &dyn Recognisers,
        journal: Box<dyn JournalSink>,
    ) -> Self {
        let endings = plan
            .iter()
            .map(|p| ending_for(&p.action, recognisers))
            .collect();
        Executor {
            plan,
            endings,
            phase: Phase::Ready,
            world,
            model,
            journal,
            next_id: 1,
            connected: true,
            pending_finish: false,
            first_index: 0,
            recognisers: None,
        }
    }

    /// Numbers the plan's actions in the journal from `index` on (the session's
    /// execution index of the first action), so a resumed session continues its count.
    pub fn starting_at(mut self, index: u64) -> Self {
        self.first_index = index;
        self
    }

    /// Keeps `recognisers` to decide how actions approved later end.
    pub fn with_recognisers(
        mut self,
        recognisers: std::sync::Arc<dyn Recognisers + Send + Sync>,
    ) -> Self {
        self.recognisers = Some(recognisers);
        self
    }

    /// The execution index the next approved action will get.
    pub fn next_index(&self) -> u64 {
        self.first_index + self.plan.len() as u64
    }

    /// The actions approved so far (those cancelled by a stop and replaced are gone).
    pub fn plan(&self) -> &[PlannedAction] {
        &self.plan
    }

    /// How many of the approved actions the robot confirmed.
    pub fn confirmed_count(&self) -> usize {
        match &self.phase {
            Phase::Ready => 0,
            Phase::Running { index, .. }
            | Phase::WaitingForRobot { index }
            | Phase::Failed { index, .. }
            | Phase::Stopping { index, .. }
            | Phase::Stopped { index } => *index,
            Phase::Completed => self.plan.len(),
        }
    }

    /// True from the stop until the robot acknowledges it: nothing may be approved.
    pub fn is_stopping(&self) -> bool {
        matches!(self.phase, Phase::Stopping { .. })
    }

    /// Replaces the believed world state (the operator edited it) while nothing runs;
    /// false, and nothing changes, while an action is on the robot.
    pub fn set_world(&mut self, world: AtomSet) -> bool {
        if matches!(
            self.phase,
            Phase::Running { .. } | Phase::WaitingForRobot { .. } | Phase::Stopping { .. }
        ) {
            return false;
        }
        self.world = world;
        true
    }

    /// Where execution is.
    pub fn phase(&self) -> &Phase {
        &self.phase
    }

    /// The world state as the robot's confirmations made it.
    pub fn world(&self) -> &AtomSet {
        &self.world
    }

    /// How each action will end.
    pub fn endings(&self) -> &[Ending] {
        &self.endings
    }

    /// The next time at which a [`Input::Tick`] changes something, if any.
    pub fn next_deadline(&self) -> Option<Duration> {
        match &self.phase {
            Phase::Running {
                wait: Wait::Timer { until },
                ..
            } => Some(*until),
            Phase::Running {
                wait:
                    Wait::Detector {
                        deadline,
                        timed_out: false,
                        ..
                    },
                ..
            } => Some(*deadline),
            _ => None,
        }
    }

    fn record(&mut self, event: Event) -> Result<(), ExecutorError> {
        self.journal.record(event).map_err(ExecutorError::Journal)
    }

    fn note(&mut self, name: &str, payload: serde_json::Value) -> Result<(), ExecutorError> {
        self.record(Event::Other {
            name: format!("executor.{name}"),
            payload,
        })
    }

    /// Handles one input at time `now`.
    pub fn handle(&mut self, now: Duration, input: Input) -> Result<Vec<Output>, ExecutorError> {
        match input {
            Input::Start => match self.phase {
                Phase::Ready => self.send(now, 0),
                _ => Ok(Vec::new()),
            },
            Input::Approved(action) => self.on_approved(now, action),
            Input::Robot(event) => self.on_robot(now, event),
            Input::NotSent { id, reason } => self.on_not_sent(id, reason),
            Input::ChangeDetected {
                probe,
                probability,
                log_time_ns,
            } => self.on_detection(probe, probability, log_time_ns),
            Input::OperatorConfirmed => self.on_confirmed(),
            Input::OperatorKeepWaiting => self.on_keep_waiting(now),
            Input::Stop => self.on_stop(),
            Input::Tick => self.on_tick(now),
        }
    }

    fn on_approved(
        &mut self,
        now: Duration,
        action: PlannedAction,
    ) -> Result<Vec<Output>, ExecutorError> {
        if let Phase::Stopping { index, .. } = self.phase {
            // Until the robot acknowledges the stop, the world is not known: an approval
            // now would run on a guess, so it is refused (the driver tells the operator).
            self.note(
                "approval-refused",
                json!({"index": index, "action": action.action.to_string(), "why": "stopping"}),
            )?;
            return Ok(Vec::new());
        }
        let ending = match &self.recognisers {
            Some(recognisers) => ending_for(&action.action, recognisers.as_ref()),
            None => ending_for(&action.action, &NoRecognisers),
        };
        let idle_at = match self.phase {
            Phase::Ready if self.plan.is_empty() => Some(0),
            Phase::Completed => Some(self.plan.len()),
            // What did not complete is dropped: the new action follows the last
            // confirmed one.
            Phase::Stopped { index } | Phase::Failed { index, .. } => Some(index),
            _ => None,
        };
        if let Some(index) = idle_at {
            self.plan.truncate(index);
            self.endings.truncate(index);
        }
        self.plan.push(action);
        self.endings.push(ending);
        match idle_at {
            Some(index) => self.send(now, index),
            None => Ok(Vec::new()),
        }
    }

    fn running_id(&self) -> Option<ActionId> {
        match self.phase {
            Phase::Running { id, .. } => Some(id),
            _ => None,
        }
    }

    fn send(&mut self, now: Duration, index: usize) -> Result<Vec<Output>, ExecutorError> {
        let Some(planned) = self.plan.get(index).cloned() else {
            self.note("completed", json!({"actions": self.plan.len()}))?;
            self.phase = Phase::Completed;
            return Ok(vec![Output::Completed]);
        };
        if !self.connected {
            self.note(
                "waiting-for-robot",
                json!({"index": index, "action": planned.action.to_string()}),
            )?;
            self.phase = Phase::WaitingForRobot { index };
            return Ok(Vec::new());
        }
        let id = self.next_id;
        self.next_id += 1;
        self.record(Event::ActionSent {
            index: self.first_index + index as u64,
            action: planned.action.to_string(),
        })?;
        let mut out = vec![Output::Send {
            id,
            action: planned.action.clone(),
        }];
        let wait = match self.endings[index].clone() {
            Ending::Robot => Wait::Robot,
            Ending::Timer(d) => Wait::Timer { until: now + d },
            Ending::Detector { probe, timeout } => {
                out.push(Output::Watch {
                    id,
                    probe: probe.clone(),
                });
                Wait::Detector {
                    probe,
                    deadline: now + timeout,
                    timed_out: false,
                }
            }
            Ending::Operator { why } => {
                out.push(Output::Ask {
                    id,
                    question: format!(
                        "Is {} reached? {why}",
                        planned.action.target_state().unwrap_or("the state")
                    ),
                });
                Wait::Operator
            }
        };
        self.pending_finish = false;
        self.phase = Phase::Running {
            index,
            id,
            since: now,
            wait,
        };
        Ok(out)
    }

    /// Asks the robot to end the running open-ended action (held while unreachable).
    fn finish(&mut self, outputs: &mut Vec<Output>) {
        if let Phase::Running { id, wait, .. } = &mut self.phase {
            if matches!(wait, Wait::Detector { .. }) {
                outputs.push(Output::Unwatch { id: *id });
            }
            *wait = Wait::Finishing;
            if self.connected {
                outputs.push(Output::Finish { id: *id });
            } else {
                self.pending_finish = true;
            }
        }
    }

    fn on_robot(&mut self, now: Duration, event: RobotEvent) -> Result<Vec<Output>, ExecutorError> {
        if let Phase::Stopping { index, running } = self.phase {
            return self.while_stopping(index, running, event);
        }
        match event {
            RobotEvent::Done { id } if Some(id) == self.running_id() => self.on_done(now),
            RobotEvent::Failed { id, reason } if Some(id) == self.running_id() => self.fail(reason),
            // The robot stopped by itself (its own emergency stop, a person at the arm):
            // what ran did not complete, and the kitchen must be made safe as after ours.
            RobotEvent::Stopped { .. }
                if matches!(
                    self.phase,
                    Phase::Running { .. } | Phase::WaitingForRobot { .. }
                ) =>
            {
                let index = self.confirmed_count();
                self.record(Event::Stop {
                    reason: "the robot stopped by itself".into(),
                })?;
                let mut out = Vec::new();
                if let Some(id) = self.running_id() {
                    out.push(Output::Unwatch { id });
                }
                self.phase = Phase::Stopped { index };
                out.push(Output::OfferSafeShutdown {
                    from: self.world.clone(),
                });
                Ok(out)
            }
            RobotEvent::Connection(state) => {
                let up = state.is_connected();
                if up == self.connected {
                    return Ok(Vec::new());
                }
                self.note(
                    if up { "robot-back" } else { "robot-lost" },
                    json!({"state": format!("{state:?}")}),
                )?;
                self.connected = up;
                let mut out = Vec::new();
                if up {
                    if let Phase::WaitingForRobot { index } = self.phase {
                        return self.send(now, index);
                    }
                    if self.pending_finish
                        && let Some(id) = self.running_id()
                    {
                        self.pending_finish = false;
                        out.push(Output::Finish { id });
                    }
                }
                Ok(out)
            }
            // Progress, frames, stops and events about other actions change nothing here.
            _ => Ok(Vec::new()),
        }
    }

    /// What the robot reports between our stop and its acknowledgement: an action it
    /// completed before the stop reached it still changed the kitchen.
    fn while_stopping(
        &mut self,
        index: usize,
        running: Option<ActionId>,
        event: RobotEvent,
    ) -> Result<Vec<Output>, ExecutorError> {
        match event {
            RobotEvent::Done { id } if Some(id) == running => {
                let action = self.plan[index].action.clone();
                let mut next_world = self.world.clone();
                if let Err(reason) = self.model.apply(&action, &mut next_world) {
                    let reason = format!(
                        "the robot reported {action} done during the stop, but the known state does not allow it: {reason}"
                    );
                    self.record(Event::ActionFailed {
                        index: self.first_index + index as u64,
                        action: action.to_string(),
                        reason,
                    })?;
                    self.phase = Phase::Stopping {
                        index,
                        running: None,
                    };
                    return Ok(Vec::new());
                }
                self.record(Event::ActionConfirmed {
                    index: self.first_index + index as u64,
                    action: action.to_string(),
                })?;
                self.world = next_world;
                self.phase = Phase::Stopping {
                    index: index + 1,
                    running: None,
                };
                Ok(Vec::new())
            }
            RobotEvent::Failed { id, reason } if Some(id) == running => {
                self.record(Event::ActionFailed {
                    index: self.first_index + index as u64,
                    action: self.plan[index].action.to_string(),
                    reason,
                })?;
                self.phase = Phase::Stopping {
                    index,
                    running: None,
                };
                Ok(Vec::new())
            }
            RobotEvent::Stopped { id } => {
                self.note(
                    "stop-acknowledged",
                    json!({
                        "index": self.first_index + index as u64,
                        "cancelled": id.is_some() && id == running,
                    }),
                )?;
                self.phase = Phase::Stopped { index };
                Ok(vec![Output::OfferSafeShutdown {
                    from: self.world.clone(),
                }])
            }
            _ => Ok(Vec::new()),
        }
    }

    fn on_done(&mut self, now: Duration) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running {
            index, wait, id, ..
        } = self.phase.clone()
        else {
            return Ok(Vec::new());
        };
        let action = self.plan[index].action.clone();
        let mut next_world = self.world.clone();
        if let Err(reason) = self.model.apply(&action, &mut next_world) {
            let reason = format!(
                "the robot reported {action} done, but the known state does not allow it: {reason}"
            );
            return self.fail(reason);
        }
        self.record(Event::ActionConfirmed {
            index: self.first_index + index as u64,
            action: action.to_string(),
        })?;
        self.world = next_world;
        let mut out = Vec::new();
        if matches!(wait, Wait::Detector { .. }) {
            out.push(Output::Unwatch { id });
        }
        out.extend(self.send(now, index + 1)?);
        Ok(out)
    }

    fn fail(&mut self, reason: String) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running { index, id, .. } = self.phase.clone() else {
            return Ok(Vec::new());
        };
        let action = self.plan[index].action.to_string();
        self.record(Event::ActionFailed {
            index: self.first_index + index as u64,
            action,
            reason: reason.clone(),
        })?;
        self.phase = Phase::Failed {
            index,
            reason: reason.clone(),
        };
        Ok(vec![
            Output::Unwatch { id },
            Output::OfferReplan {
                from: self.world.clone(),
                reason,
            },
        ])
    }

    fn on_not_sent(&mut self, id: ActionId, reason: String) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running {
            index, id: running, ..
        } = self.phase.clone()
        else {
            return Ok(Vec::new());
        };
        if running != id {
            return Ok(Vec::new());
        }
        // Nothing reached the robot: wait for it and send the same action again.
        self.record(Event::Other {
            name: NOT_SENT.into(),
            payload: json!({"index": self.first_index + index as u64, "reason": reason}),
        })?;
        // The refusal may be the first news of the lost link (it can come before the
        // robot's connection report): the journal says so, so that the `robot-back`
        // that follows has the loss it ends.
        if self.connected {
            self.note("robot-lost", json!({ "state": reason }))?;
            self.connected = false;
        }
        self.phase = Phase::WaitingForRobot { index };
        Ok(vec![Output::Unwatch { id }])
    }

    fn on_detection(
        &mut self,
        probe: String,
        probability: f64,
        log_time_ns: Option<u64>,
    ) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running {
            index,
            wait: Wait::Detector { probe: watched, .. },
            ..
        } = self.phase.clone()
        else {
            return Ok(Vec::new());
        };
        if watched != probe {
            return Ok(Vec::new());
        }
        let action = &self.plan[index].action;
        let vessel = action.vessel().unwrap_or_default().to_string();
        let state = action.target_state().unwrap_or("").to_string();
        self.record(Event::Detection {
            vessel,
            state,
            probability,
            log_time_ns,
        })?;
        let mut out = Vec::new();
        self.finish(&mut out);
        Ok(out)
    }

    fn on_confirmed(&mut self) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running { index, wait, .. } = self.phase.clone() else {
            return Ok(Vec::new());
        };
        if !matches!(wait, Wait::Operator | Wait::Detector { .. }) {
            return Ok(Vec::new());
        }
        let state = self.plan[index]
            .action
            .target_state()
            .unwrap_or("")
            .to_string();
        self.record(Event::Mark {
            state: Some(state),
            note: "operator confirmed the state".into(),
            log_time_ns: None,
        })?;
        let mut out = Vec::new();
        self.finish(&mut out);
        Ok(out)
    }

    fn on_keep_waiting(&mut self, now: Duration) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running {
            index,
            wait:
                Wait::Detector {
                    probe,
                    timed_out: true,
                    ..
                },
            ..
        } = self.phase.clone()
        else {
            return Ok(Vec::new());
        };
        let Ending::Detector { timeout, .. } = self.endings[index].clone() else {
            return Ok(Vec::new());
        };
        self.note(
            "keep-waiting",
            json!({"index": index, "for_s": timeout.as_secs_f64()}),
        )?;
        if let Phase::Running { wait, .. } = &mut self.phase {
            *wait = Wait::Detector {
                probe,
                deadline: now + timeout,
                timed_out: false,
            };
        }
        Ok(Vec::new())
    }

    /// The robot is told to stop; the safe shutdown is offered only when it has
    /// acknowledged, from the world as it is then.
    fn on_stop(&mut self) -> Result<Vec<Output>, ExecutorError> {
        let index = self.confirmed_count();
        let running = match self.phase {
            Phase::Running { id, .. } => Some(id),
            Phase::Stopping { running, .. } => running,
            _ => None,
        };
        self.record(Event::Stop {
            reason: "operator".into(),
        })?;
        let mut out = Vec::new();
        if let Some(id) = self.running_id() {
            out.push(Output::Unwatch { id });
        }
        out.push(Output::StopRobot);
        self.pending_finish = false;
        self.phase = Phase::Stopping { index, running };
        Ok(out)
    }

    fn on_tick(&mut self, now: Duration) -> Result<Vec<Output>, ExecutorError> {
        let Phase::Running {
            index,
            id,
            since,
            wait,
        } = self.phase.clone()
        else {
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        match wait {
            Wait::Timer { until } if now >= until => {
                self.note(
                    "timer-elapsed",
                    json!({"index": index, "after_s": (now - since).as_secs_f64()}),
                )?;
                self.finish(&mut out);
            }
            Wait::Detector {
                probe,
                deadline,
                timed_out: false,
            } if now >= deadline => {
                let waited = (now - since).as_secs_f64();
                self.note(
                    "detector-timeout",
                    json!({"index": index, "probe": probe, "after_s": waited}),
                )?;
                if let Phase::Running { wait, .. } = &mut self.phase {
                    *wait = Wait::Detector {
                        probe: probe.clone(),
                        deadline,
                        timed_out: true,
                    };
                }
                let state = self.plan[index]
                    .action
                    .target_state()
                    .unwrap_or("the state")
                    .to_string();
                out.push(Output::Ask {
                    id,
                    question: format!("{probe} has not seen `{state}` after {waited:.0} s. Is it reached, or keep waiting?"),
                });
            }
            _ => {}
        }
        Ok(out)
    }
}
