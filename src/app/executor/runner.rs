//! The operator's stop gate, and the runner that wires an executor to a robot and a clock.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde_json::json;

use super::{Executor, ExecutorError, Input, Output, Phase, PlannedAction, Wait};
use crate::app::clock::Clock;
use crate::robot::{CameraFrame, Robot, RobotError, RobotEvent};

/// The operator's stops, counted, shared between whoever takes the operator's stop
/// and the thread that talks to the robot.
///
/// A stop counts the moment [`StopGate::stop`] returns, before any queue carries it to
/// the driver. The [`Runner`] turns each input into robot commands while holding the
/// gate, and first acts on any stop it has not seen; approvals carry the count of stops
/// they were given after. So once `stop` returns, nothing reaches the robot but the stop
/// itself and what the operator approves afterwards, whatever the driver was doing.
#[derive(Debug, Default)]
pub(crate) struct StopGate {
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
pub(crate) struct Runner<R: Robot> {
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
pub(crate) struct Step {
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
    pub(crate) fn with_gate(mut self, gate: Arc<StopGate>) -> Self {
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
