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

use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde_json::json;

use super::clock::Clock;
use crate::robot::sim::world::{ActionModel, AtomSet};
use crate::robot::{
    ActionId, CameraFrame, Completion, GroundAction, Robot, RobotError, RobotEvent,
};
use crate::session::journal::{Event, Journal};

/// One approved action of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedAction {
    pub action: GroundAction,
    /// The recipe step it serves, when known.
    pub step: Option<usize>,
    /// True when the planner added it (not one of the recipe's functions).
    pub filled_in: bool,
}

/// How an action ends.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The robot reports done.
    Robot,
    /// After this long.
    Timer(Duration),
    /// When the detector of `probe` sees the change; after `timeout` the operator is asked.
    Detector { probe: String, timeout: Duration },
    /// When the operator confirms the state; `why` says why no recogniser decides it.
    Operator { why: String },
}

/// What the executor knows about trained recognisers.
pub trait Recognisers {
    /// The probe that recognises `state` of `ingredient`, with the timeout to wait for
    /// it (by convention 3x the longest training timeline).
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)>;
}

/// No recognisers at all: every visual state is confirmed by the operator.
pub struct NoRecognisers;

impl Recognisers for NoRecognisers {
    fn probe_for(&self, _ingredient: &str, _state: &str) -> Option<(String, Duration)> {
        None
    }
}

/// A state name that is a duration (`thirty-seconds`, `3-minutes`, `half-a-minute`,
/// `1-hour`), as the time it stands for.
pub fn parse_duration_state(state: &str) -> Option<Duration> {
    let words: Vec<&str> = state
        .split(['-', '_', ' '])
        .filter(|w| !w.is_empty())
        .collect();
    let (unit, count) = words.split_last()?;
    let unit_s = match *unit {
        "second" | "seconds" | "sec" | "secs" | "s" => 1.0,
        "minute" | "minutes" | "min" | "mins" => 60.0,
        "hour" | "hours" => 3600.0,
        _ => return None,
    };
    let amount = match count {
        [] => 1.0,
        ["half", "a"] | ["half", "an"] | ["half"] => 0.5,
        ["a"] | ["an"] => 1.0,
        words => number_words(words)?,
    };
    (amount > 0.0).then(|| Duration::from_secs_f64(amount * unit_s))
}

fn number_words(words: &[&str]) -> Option<f64> {
    if let [single] = words
        && let Ok(n) = single.parse::<f64>()
    {
        return n.is_finite().then_some(n);
    }
    let mut total = 0.0;
    for word in words {
        let value = match *word {
            "one" => 1.0,
            "two" => 2.0,
            "three" => 3.0,
            "four" => 4.0,
            "five" => 5.0,
            "six" => 6.0,
            "seven" => 7.0,
            "eight" => 8.0,
            "nine" => 9.0,
            "ten" => 10.0,
            "eleven" => 11.0,
            "twelve" => 12.0,
            "fifteen" => 15.0,
            "twenty" => 20.0,
            "thirty" => 30.0,
            "forty" => 40.0,
            "fifty" => 50.0,
            "sixty" => 60.0,
            "ninety" => 90.0,
            "and" => 0.0,
            _ => return None,
        };
        total += value;
    }
    Some(total)
}

/// How `action` ends, given the recognisers at hand.
pub fn ending_for(action: &GroundAction, recognisers: &dyn Recognisers) -> Ending {
    if action.completion() == Completion::ByRobot {
        return Ending::Robot;
    }
    let Some(state) = action.target_state() else {
        return Ending::Operator {
            why: format!("{action} names no target state"),
        };
    };
    if let Some(duration) = parse_duration_state(state) {
        return Ending::Timer(duration);
    }
    let ingredient = action.ingredient().unwrap_or("");
    match recognisers.probe_for(ingredient, state) {
        Some((probe, timeout)) => Ending::Detector { probe, timeout },
        None => Ending::Operator {
            why: format!(
                "no recogniser exists for `{state}` of {ingredient}: confirm when it is reached"
            ),
        },
    }
}

/// Where the journal goes. [`Journal`] is the real one; tests may keep events in memory.
pub trait JournalSink {
    /// Writes `event` durably before returning.
    fn record(&mut self, event: Event) -> Result<(), String>;
}

impl JournalSink for Journal {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.append(event)
            .map(|_| ())
            .map_err(|err| err.to_string())
    }
}

impl JournalSink for Vec<Event> {
    fn record(&mut self, event: Event) -> Result<(), String> {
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
    Journal(String),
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
        self.note("not-sent", json!({"index": index, "reason": reason}))?;
        self.connected = false;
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
        let vessel = detection_vessel(action);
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

/// The vessel an open-ended action cooks in.
pub fn detection_vessel(action: &GroundAction) -> String {
    match action.name.as_str() {
        "cook" => "frying-pan".into(),
        "boil" => "pot".into(),
        "stir" => action.args.get(2).cloned().unwrap_or_default(),
        _ => action.args.get(1).cloned().unwrap_or_default(),
    }
}

/// The operator's stops, counted, shared between whoever takes the operator's stop
/// and the thread that talks to the robot.
///
/// A stop counts the moment [`StopGate::stop`] returns, before any queue carries it to
/// the driver. The [`Runner`] turns each input into robot commands while holding the
/// gate, and first acts on any stop it has not seen; approvals carry the count of stops
/// they were given after. So once `stop` returns, nothing reaches the robot but the stop
/// itself and what the operator approves afterwards, whatever the driver was doing.
#[derive(Debug, Default)]
pub struct StopGate {
    stops: Mutex<u64>,
}

impl StopGate {
    /// Counts a stop; returns the new count.
    pub fn stop(&self) -> u64 {
        let mut stops = self.hold();
        *stops += 1;
        *stops
    }

    /// Stops counted so far: an approval given now carries it.
    pub fn stops(&self) -> u64 {
        *self.hold()
    }

    fn hold(&self) -> std::sync::MutexGuard<'_, u64> {
        // The count stays right even if a holder panicked: it is only ever incremented.
        self.stops
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// An executor wired to a robot and a clock: polls the robot, feeds its events to the
/// executor and carries out the robot-facing outputs.
pub struct Runner<R: Robot> {
    pub executor: Executor,
    pub robot: R,
    clock: Box<dyn Clock>,
    gate: Arc<StopGate>,
    /// Stops of the gate that are history for this runner: acted on, or counted
    /// before it was made.
    stops_seen: u64,
    /// The latest stop of the gate this runner's executor was given.
    stops_acted: u64,
}

/// What one [`Runner::step`] produced for the driver.
#[derive(Debug, Default)]
pub struct Step {
    /// Outputs the driver handles (watch, ask, offers, completed).
    pub outputs: Vec<Output>,
    /// Camera frames received, for the detector and the display.
    pub frames: Vec<CameraFrame>,
    /// The robot's other events (stops, connection changes, progress), for display.
    pub events: Vec<RobotEvent>,
}

impl<R: Robot> Runner<R> {
    /// A runner of `executor` on `robot`, with time from `clock`.
    pub fn new(executor: Executor, robot: R, clock: Box<dyn Clock>) -> Self {
        Runner {
            executor,
            robot,
            clock,
            gate: Arc::default(),
            stops_seen: 0,
            stops_acted: 0,
        }
    }

    /// Takes stops from `gate` (stops counted before now are history).
    pub fn with_gate(mut self, gate: Arc<StopGate>) -> Self {
        self.stops_seen = gate.stops();
        self.gate = gate;
        self
    }

    /// Time now.
    pub fn now(&self) -> Duration {
        Duration::from_secs_f64(self.clock.now().max(0.0))
    }

    /// Gives the executor an input and carries out what follows. An [`Input::Stop`]
    /// acts on the stops of the gate not acted on yet (or is one more, without a gate).
    pub fn input(&mut self, input: Input) -> Result<Step, ExecutorError> {
        let mut step = Step::default();
        let gate = Arc::clone(&self.gate);
        let stops = gate.hold();
        let caught_up = self.catch_up(*stops, &mut step)?;
        if !(caught_up && matches!(input, Input::Stop)) {
            self.transition(input, &mut step)?;
        }
        Ok(step)
    }

    /// Acts on the gate's stop number `stop` (counted by [`StopGate::stop`]), unless the
    /// executor already was: every stop reaches the robot and gets its acknowledgement,
    /// also one counted before this runner was made.
    pub fn stop(&mut self, stop: u64) -> Result<Step, ExecutorError> {
        let mut step = Step::default();
        let gate = Arc::clone(&self.gate);
        let stops = gate.hold();
        self.catch_up(*stops, &mut step)?;
        if stop > self.stops_acted {
            self.stops_acted = stop;
            self.transition(Input::Stop, &mut step)?;
        }
        Ok(step)
    }

    /// Gives the executor an approval made after `stops_before` stops of the gate: one
    /// made before a later stop is dropped, never sent. True when it was taken.
    pub fn approve(
        &mut self,
        action: PlannedAction,
        stops_before: u64,
    ) -> Result<(Step, bool), ExecutorError> {
        let mut step = Step::default();
        let gate = Arc::clone(&self.gate);
        let stops = gate.hold();
        self.catch_up(*stops, &mut step)?;
        if stops_before != *stops {
            self.executor.note(
                "approval-cancelled",
                json!({"action": action.action.to_string(), "why": "a stop came after it"}),
            )?;
            return Ok((step, false));
        }
        self.transition(Input::Approved(action), &mut step)?;
        Ok((step, true))
    }

    /// Polls the robot at the clock's time and advances the executor.
    pub fn step(&mut self) -> Result<Step, ExecutorError> {
        let now = self.now();
        let mut step = Step::default();
        // Polling the robot (the simulator renders its frames here) is the slow part and
        // changes nothing the gate guards; only what follows from it holds the gate.
        let events = self.robot.poll(now);
        let gate = Arc::clone(&self.gate);
        let stops = gate.hold();
        self.catch_up(*stops, &mut step)?;
        for event in events {
            if let RobotEvent::Frame(frame) = event {
                step.frames.push(frame);
                continue;
            }
            self.transition(Input::Robot(event.clone()), &mut step)?;
            step.events.push(event);
        }
        self.transition(Input::Tick, &mut step)?;
        Ok(step)
    }

    /// Acts on stops counted by the gate (`stops`, read while holding it) that the
    /// executor has not seen; true when there were any.
    fn catch_up(&mut self, stops: u64, step: &mut Step) -> Result<bool, ExecutorError> {
        if stops == self.stops_seen {
            return Ok(false);
        }
        self.stops_seen = stops;
        self.stops_acted = stops;
        self.transition(Input::Stop, step)?;
        Ok(true)
    }

    fn transition(&mut self, input: Input, step: &mut Step) -> Result<(), ExecutorError> {
        let outputs = self.executor.handle(self.now(), input)?;
        self.carry_out(outputs, step)
    }

    fn carry_out(&mut self, outputs: Vec<Output>, step: &mut Step) -> Result<(), ExecutorError> {
        let mut queue: std::collections::VecDeque<Output> = outputs.into();
        while let Some(output) = queue.pop_front() {
            let now = self.now();
            match output {
                Output::Send { id, action } => {
                    if let Err(err) = self.robot.execute(now, id, &action) {
                        let reason = err.to_string();
                        let follow = match err {
                            RobotError::NotConnected(_) => {
                                self.executor.handle(now, Input::NotSent { id, reason })?
                            }
                            _ => self
                                .executor
                                .handle(now, Input::Robot(RobotEvent::Failed { id, reason }))?,
                        };
                        queue.extend(follow);
                    }
                }
                Output::Finish { id } => {
                    if let Err(err) = self.robot.finish(now, id) {
                        // Unreachable now: the executor holds the finish until the robot
                        // is back; other refusals mean the action is not what we think.
                        let follow = match err {
                            RobotError::NotConnected(reason) => self.executor.handle(
                                now,
                                Input::Robot(RobotEvent::Connection(
                                    crate::robot::ConnectionState::Disconnected { reason },
                                )),
                            )?,
                            other => self.executor.handle(
                                now,
                                Input::Robot(RobotEvent::Failed {
                                    id,
                                    reason: other.to_string(),
                                }),
                            )?,
                        };
                        if let Phase::Running {
                            wait: Wait::Finishing,
                            ..
                        } = self.executor.phase()
                        {
                            self.executor.pending_finish = !self.executor.connected;
                        }
                        queue.extend(follow);
                    }
                }
                Output::StopRobot => self.robot.stop(now),
                other => step.outputs.push(other),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;
    use crate::app::clock::ManualClock;
    use crate::robot::sim::world::TaskModel;
    use crate::robot::sim::world::tests::task_from;
    use crate::robot::sim::{Fault, SimConfig, SimKitchen};

    /// A journal kept in memory and shared with the test.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<Event>>>);

    impl JournalSink for Shared {
        fn record(&mut self, event: Event) -> Result<(), String> {
            self.0.lock().unwrap().push(event);
            Ok(())
        }
    }

    struct Broken;

    impl JournalSink for Broken {
        fn record(&mut self, _event: Event) -> Result<(), String> {
            Err("disk full".into())
        }
    }

    struct ButterProbe;

    impl Recognisers for ButterProbe {
        fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
            (ingredient == "butter" && state == "melt")
                .then(|| ("butter-melting".to_string(), Duration::from_secs(300)))
        }
    }

    fn task() -> Arc<crate::pddl::task::Task> {
        Arc::new(task_from(
            &[
                "(in butter frying-pan)",
                "(holding arm1 butter)",
                "(stove-on frying-pan)",
                "(heat-level frying-pan middle)",
                "(heated butter frying-pan melt)",
                "(heated butter frying-pan thirty-seconds)",
            ],
            &["(holding arm1 butter)"],
            &[
                (
                    "pour",
                    &["butter", "frying-pan", "arm1", "stove"],
                    &["(holding arm1 butter)"],
                    &["(in butter frying-pan)"],
                    &[],
                ),
                (
                    "turn-on-stove",
                    &["frying-pan", "arm2"],
                    &["!(stove-on frying-pan)"],
                    &["(stove-on frying-pan)", "(heat-level frying-pan middle)"],
                    &[],
                ),
                (
                    "turn-off-stove",
                    &["middle", "frying-pan", "arm2"],
                    &["(stove-on frying-pan)"],
                    &[],
                    &["(stove-on frying-pan)", "(heat-level frying-pan middle)"],
                ),
                (
                    "heat",
                    &["butter", "frying-pan", "melt"],
                    &["(stove-on frying-pan)", "(in butter frying-pan)"],
                    &["(heated butter frying-pan melt)"],
                    &[],
                ),
                (
                    "heat",
                    &["butter", "frying-pan", "thirty-seconds"],
                    &["(stove-on frying-pan)", "(in butter frying-pan)"],
                    &["(heated butter frying-pan thirty-seconds)"],
                    &[],
                ),
            ],
        ))
    }

    fn plan(actions: &[&str]) -> Vec<PlannedAction> {
        actions
            .iter()
            .map(|a| PlannedAction {
                action: GroundAction::parse(a).unwrap(),
                step: None,
                filled_in: false,
            })
            .collect()
    }

    fn runner(
        actions: &[&str],
        recognisers: &dyn Recognisers,
    ) -> (Runner<SimKitchen>, ManualClock, Shared) {
        let model = TaskModel::new(task());
        let atoms = model.initial_atoms();
        let journal = Shared::default();
        let executor = Executor::new(
            plan(actions),
            atoms.clone(),
            Box::new(TaskModel::new(task())),
            recognisers,
            Box::new(journal.clone()),
        );
        let sim = SimKitchen::new(
            SimConfig {
                fps: 0.0,
                seed: 3,
                ..SimConfig::default()
            },
            Box::new(model),
            atoms,
        );
        let clock = ManualClock::new();
        (
            Runner::new(executor, sim, Box::new(clock.clone())),
            clock,
            journal,
        )
    }

    /// Advances the clock in steps, collecting outputs, until `until` says stop.
    fn run(
        runner: &mut Runner<SimKitchen>,
        clock: &ManualClock,
        seconds: f64,
        until: impl Fn(&Output) -> bool,
    ) -> Vec<Output> {
        let mut seen = Vec::new();
        let mut t = 0.0;
        while t < seconds {
            clock.advance(0.1);
            t += 0.1;
            let step = runner.step().unwrap();
            let stop = step.outputs.iter().any(&until);
            seen.extend(step.outputs);
            if stop {
                break;
            }
        }
        seen
    }

    #[test]
    fn duration_states_parse_in_words_and_digits() {
        assert_eq!(
            parse_duration_state("thirty-seconds"),
            Some(Duration::from_secs(30))
        );
        assert_eq!(
            parse_duration_state("3-minutes"),
            Some(Duration::from_secs(180))
        );
        assert_eq!(
            parse_duration_state("three-minutes"),
            Some(Duration::from_secs(180))
        );
        assert_eq!(
            parse_duration_state("twenty-seconds"),
            Some(Duration::from_secs(20))
        );
        assert_eq!(
            parse_duration_state("twenty-five-seconds"),
            Some(Duration::from_secs(25))
        );
        assert_eq!(
            parse_duration_state("half-a-minute"),
            Some(Duration::from_secs(30))
        );
        assert_eq!(
            parse_duration_state("a-minute"),
            Some(Duration::from_secs(60))
        );
        assert_eq!(parse_duration_state("melted"), None);
        assert_eq!(parse_duration_state("cooked-egg"), None);
        assert_eq!(parse_duration_state("0-seconds"), None);
    }

    #[test]
    fn the_target_state_decides_how_an_action_ends() {
        let heat = |state: &str| GroundAction::new("heat", &["butter", "frying-pan", state]);
        assert_eq!(
            ending_for(&heat("thirty-seconds"), &ButterProbe),
            Ending::Timer(Duration::from_secs(30))
        );
        assert!(
            matches!(ending_for(&heat("melt"), &ButterProbe), Ending::Detector { probe, .. } if probe == "butter-melting")
        );
        match ending_for(
            &GroundAction::new("cook", &["egg", "cooked-egg"]),
            &ButterProbe,
        ) {
            Ending::Operator { why } => assert!(
                why.contains("no recogniser exists for `cooked-egg`"),
                "{why}"
            ),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            ending_for(
                &GroundAction::new("move-to", &["stove", "sink"]),
                &ButterProbe
            ),
            Ending::Robot
        );
    }

    #[test]
    fn a_timer_ends_the_action_and_the_plan_completes_in_order() {
        let (mut runner, clock, journal) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
                "(heat butter frying-pan thirty-seconds)",
            ],
            &NoRecognisers,
        );
        runner.input(Input::Start).unwrap();
        let outputs = run(&mut runner, &clock, 120.0, |o| *o == Output::Completed);
        assert!(outputs.contains(&Output::Completed), "{outputs:?}");
        assert!(
            runner
                .executor
                .world()
                .contains("(heated butter frying-pan thirty-seconds)")
        );
        let events = journal.0.lock().unwrap().clone();
        let timer = events.iter().find_map(|e| match e {
            Event::Other { name, payload } if name == "executor.timer-elapsed" => {
                payload["after_s"].as_f64()
            }
            _ => None,
        });
        assert!(
            timer.is_some_and(|t| (30.0..30.2).contains(&t)),
            "{timer:?}"
        );
        // Sent and confirmed alternate, in plan order.
        let order: Vec<String> = events
            .iter()
            .filter_map(|e| match e {
                Event::ActionSent { index, .. } => Some(format!("sent {index}")),
                Event::ActionConfirmed { index, .. } => Some(format!("done {index}")),
                _ => None,
            })
            .collect();
        assert_eq!(
            order,
            ["sent 0", "done 0", "sent 1", "done 1", "sent 2", "done 2"]
        );
    }

    #[test]
    fn a_visual_state_waits_for_the_detector_or_asks_after_the_timeout() {
        let (mut runner, clock, journal) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
                "(heat butter frying-pan melt)",
            ],
            &ButterProbe,
        );
        runner.input(Input::Start).unwrap();
        let outputs = run(&mut runner, &clock, 60.0, |o| {
            matches!(o, Output::Watch { .. })
        });
        assert!(
            outputs
                .iter()
                .any(|o| matches!(o, Output::Watch { probe, .. } if probe == "butter-melting"))
        );
        // No detection for the whole timeout: the operator is asked, and may keep waiting.
        let asked = run(&mut runner, &clock, 400.0, |o| {
            matches!(o, Output::Ask { .. })
        });
        assert!(
            matches!(asked.last(), Some(Output::Ask { question, .. }) if question.contains("keep waiting")),
            "{asked:?}"
        );
        assert!(runner.executor.world().contains("(stove-on frying-pan)"));
        assert!(
            !runner
                .executor
                .world()
                .contains("(heated butter frying-pan melt)")
        );
        runner.input(Input::OperatorKeepWaiting).unwrap();
        assert!(runner.executor.next_deadline().is_some());
        // The detector then sees the change: the action finishes and the plan completes.
        runner
            .input(Input::ChangeDetected {
                probe: "butter-melting".into(),
                probability: 0.93,
                log_time_ns: Some(5),
            })
            .unwrap();
        let outputs = run(&mut runner, &clock, 5.0, |o| *o == Output::Completed);
        assert!(outputs.contains(&Output::Completed));
        assert!(
            runner
                .executor
                .world()
                .contains("(heated butter frying-pan melt)")
        );
        assert!(journal.0.lock().unwrap().iter().any(|e| matches!(e, Event::Detection { state, vessel, .. } if state == "melt" && vessel == "frying-pan")));
    }

    #[test]
    fn without_a_recogniser_the_operator_confirms() {
        let (mut runner, clock, _) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
                "(heat butter frying-pan melt)",
            ],
            &NoRecognisers,
        );
        runner.input(Input::Start).unwrap();
        let outputs = run(&mut runner, &clock, 60.0, |o| {
            matches!(o, Output::Ask { .. })
        });
        assert!(
            matches!(outputs.last(), Some(Output::Ask { question, .. }) if question.contains("no recogniser exists"))
        );
        let idle = run(&mut runner, &clock, 100.0, |o| *o == Output::Completed);
        assert!(
            !idle.contains(&Output::Completed),
            "nothing ends it but the operator"
        );
        runner.input(Input::OperatorConfirmed).unwrap();
        assert!(
            run(&mut runner, &clock, 5.0, |o| *o == Output::Completed).contains(&Output::Completed)
        );
    }

    #[test]
    fn a_failed_action_stops_and_offers_replanning_from_the_observed_state() {
        let (mut runner, clock, journal) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
            ],
            &NoRecognisers,
        );
        runner.robot.inject(Fault::FailNext {
            action: Some("turn-on-stove".into()),
            reason: "the knob did not turn".into(),
        });
        runner.input(Input::Start).unwrap();
        let outputs = run(&mut runner, &clock, 60.0, |o| {
            matches!(o, Output::OfferReplan { .. })
        });
        match outputs.last() {
            Some(Output::OfferReplan { from, reason }) => {
                assert_eq!(reason, "the knob did not turn");
                assert!(
                    from.contains("(in butter frying-pan)"),
                    "the confirmed pour holds"
                );
                assert!(!from.contains("(stove-on frying-pan)"));
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            runner.executor.phase(),
            Phase::Failed { index: 1, .. }
        ));
        assert!(
            journal
                .0
                .lock()
                .unwrap()
                .iter()
                .any(|e| matches!(e, Event::ActionFailed { index: 1, .. }))
        );
    }

    #[test]
    fn stop_cancels_the_action_and_offers_the_safe_shutdown() {
        let (mut runner, clock, journal) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
                "(heat butter frying-pan melt)",
            ],
            &NoRecognisers,
        );
        runner.input(Input::Start).unwrap();
        run(&mut runner, &clock, 60.0, |o| {
            matches!(o, Output::Ask { .. })
        });
        let step = runner.input(Input::Stop).unwrap();
        // Nothing is offered until the robot acknowledges the stop.
        assert!(
            !step
                .outputs
                .iter()
                .any(|o| matches!(o, Output::OfferSafeShutdown { .. })),
            "{:?}",
            step.outputs
        );
        assert!(runner.executor.is_stopping());
        let outputs = run(&mut runner, &clock, 1.0, |o| {
            matches!(o, Output::OfferSafeShutdown { .. })
        });
        match outputs.last() {
            Some(Output::OfferSafeShutdown { from }) => assert!(
                from.contains("(stove-on frying-pan)"),
                "the burner is known to be on"
            ),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            runner.executor.phase(),
            Phase::Stopped { index: 2 }
        ));
        assert!(
            journal
                .0
                .lock()
                .unwrap()
                .iter()
                .any(|e| matches!(e, Event::Stop { .. }))
        );
        // The robot was told: the heat action never completes.
        runner.input(Input::OperatorConfirmed).unwrap();
        run(&mut runner, &clock, 10.0, |_| false);
        assert!(
            !runner
                .robot
                .atoms()
                .contains("(heated butter frying-pan melt)")
        );
    }

    #[test]
    fn a_disconnect_pauses_without_losing_or_repeating_an_action() {
        let (mut runner, clock, journal) = runner(
            &[
                "(pour butter frying-pan arm1 stove)",
                "(turn-on-stove frying-pan arm2)",
                "(heat butter frying-pan thirty-seconds)",
            ],
            &NoRecognisers,
        );
        runner.robot.inject(Fault::Disconnect {
            from: Duration::from_secs(2),
            until: Duration::from_secs(60),
        });
        runner.input(Input::Start).unwrap();
        run(&mut runner, &clock, 50.0, |_| false);
        assert!(
            !runner.executor.world().contains("(in butter frying-pan)"),
            "not confirmed while unreachable"
        );
        let outputs = run(&mut runner, &clock, 120.0, |o| *o == Output::Completed);
        assert!(outputs.contains(&Output::Completed));
        let events = journal.0.lock().unwrap().clone();
        let sent = events
            .iter()
            .filter(|e| matches!(e, Event::ActionSent { .. }))
            .count();
        let confirmed = events
            .iter()
            .filter(|e| matches!(e, Event::ActionConfirmed { .. }))
            .count();
        assert_eq!((sent, confirmed), (3, 3), "each action once: {events:?}");
    }

    #[test]
    fn a_journal_that_cannot_be_written_halts_before_anything_is_sent() {
        let model = TaskModel::new(task());
        let atoms = model.initial_atoms();
        let mut executor = Executor::new(
            plan(&["(pour butter frying-pan arm1 stove)"]),
            atoms,
            Box::new(model),
            &NoRecognisers,
            Box::new(Broken),
        );
        let err = executor.handle(Duration::ZERO, Input::Start).unwrap_err();
        assert!(err.to_string().contains("disk full"));
        assert_eq!(*executor.phase(), Phase::Ready);
    }
}
