//! Reports from the runtime (conversions, plans, the robot's progress, recognition) folded into the state.

use super::*;

impl App {
    pub(super) fn report(&mut self, report: Report, out: &mut Vec<Effect>) {
        match report {
            Report::Converted(Ok(converted)) => self.converted(converted, out),
            Report::Converted(Err(error)) => {
                self.state.conversion.status = WorkStatus::Failed(error.to_string());
                self.log(Level::Error, format!("conversion failed: {error}"));
            }
            Report::Planned(Ok(planned)) => self.planned(planned, out),
            Report::Planned(Err(error)) => {
                self.state.plan.status = WorkStatus::Failed(error.to_string());
                self.log(Level::Error, format!("planning failed: {error}"));
            }
            Report::SafeShutdownPlanned(Ok(step)) => {
                let n = step.actions.len();
                let plan = &mut self.state.plan;
                plan.steps
                    .retain(|s| s.status() == crate::app::state::StepStatus::Done);
                plan.steps.push(step);
                plan.stale = false;
                plan.safe_shutdown_step = Some(plan.steps.len() - 1);
                self.state.selected_step = plan.steps.len() - 1;
                self.say(match n {
                    0 => "safe shutdown: nothing to do, the kitchen is already safe".to_string(),
                    1 => "safe shutdown: 1 action; approve-step runs it".to_string(),
                    _ => format!("safe shutdown: {n} actions; approve-step runs them"),
                });
                self.record(out, "safe-shutdown-planned", json!({"actions": n}));
            }
            Report::SafeShutdownPlanned(Err(error)) => {
                self.log(Level::Error, format!("no safe-shutdown plan: {error}"));
            }
            Report::ActionStarted { step, action } => {
                if let Some(a) = self.action_mut(step, action) {
                    a.status = ActionStatus::Running;
                }
                self.state.robot.moving = true;
            }
            Report::ActionDone {
                step,
                action,
                facts,
            } => {
                let ground = match self.action_mut(step, action) {
                    Some(a) => {
                        a.status = ActionStatus::Done;
                        a.action.clone()
                    }
                    None => return,
                };
                let text = ground.to_string();
                self.state.robot.moving = false;
                self.record(
                    out,
                    "action-done",
                    json!({"step": step + 1, "action": action + 1, "text": text}),
                );
                self.state.world.advance(facts);
                self.state.world.edited = false;
                self.history.forget_world();
                if self.state.recognition.target.is_some() && waits_on_food(&ground) {
                    self.state.recognition.last_target = self.state.recognition.target.take();
                }
                if self
                    .state
                    .recognition
                    .timer
                    .as_ref()
                    .is_some_and(|timer| timer.target == text)
                {
                    self.state.recognition.timer = None;
                }
                self.report_progress(format!("done: {text}"));
                if !matches!(self.state.exec, ExecMode::Stopped | ExecMode::Stopping) {
                    self.continue_execution(step, out);
                }
            }
            Report::ActionFailed {
                step,
                action,
                reason,
            } => {
                if let Some(a) = self.action_mut(step, action) {
                    a.status = ActionStatus::Failed;
                }
                self.state.robot.moving = false;
                self.state.exec = ExecMode::Manual;
                self.record(
                    out,
                    "action-failed",
                    json!({"step": step + 1, "action": action + 1, "reason": reason}),
                );
                self.log(Level::Error, format!("action failed: {reason}"));
                if !matches!(self.state.overlay, Overlay::Confirm(_)) {
                    self.state.overlay = Overlay::Confirm(Question::ReplanAfterFailure { reason });
                }
            }
            Report::Stopped { facts } => {
                // A stopped robot waits for nothing: no countdown runs on.
                self.state.recognition.timer = None;
                self.state.exec = ExecMode::Stopped;
                self.state.robot.moving = false;
                if let Some(facts) = facts {
                    let facts: std::collections::BTreeSet<String> = facts.into_iter().collect();
                    if facts != self.state.world.facts {
                        self.state.world.advance(facts);
                        self.history.forget_world();
                    }
                }
                for step in &mut self.state.plan.steps {
                    for action in &mut step.actions {
                        if action.status == ActionStatus::Running {
                            action.status = ActionStatus::Waiting;
                        }
                    }
                }
                self.log(Level::Warn, "the robot stopped");
                self.record(out, "stopped", json!({}));
                let has_world = !self.state.world.facts.is_empty();
                if has_world
                    && self.state.screen == Screen::Main
                    && !matches!(self.state.overlay, Overlay::Confirm(_))
                {
                    self.state.overlay = Overlay::Confirm(Question::SafeShutdown);
                }
            }
            Report::Connection(connection) => {
                self.state.robot.connection = connection;
                self.log(Level::Info, format!("robot {connection:?}").to_lowercase());
            }
            Report::NeedsConfirmation { target, reason } => {
                self.log(Level::Warn, format!("{reason}: confirm `{target}` by eye"));
                self.state.overlay = Overlay::Confirm(Question::ConfirmState { target, reason });
            }
            Report::Watching {
                target,
                encoder,
                probe,
                threshold,
            } => {
                let r = &mut self.state.recognition;
                r.target = Some(target);
                r.encoder = encoder;
                r.probe = probe;
                r.threshold = threshold;
                r.clear_samples();
                r.change_at = None;
                r.trigger = None;
                r.unfamiliar_since = None;
            }
            Report::Confidence {
                t,
                p,
                familiar,
                fps,
                camera_fps,
            } => {
                let r = &mut self.state.recognition;
                r.push(t, p, familiar);
                r.unfamiliar_since = match (familiar, r.unfamiliar_since) {
                    (true, _) => None,
                    (false, since) => since.or(Some(t)),
                };
                r.fps = fps;
                r.camera_fps = camera_fps;
            }
            Report::Timing {
                target,
                seconds,
                until,
            } => {
                self.log(
                    Level::Info,
                    format!("{target} waits {}", crate::app::state::clock_text(seconds)),
                );
                self.state.recognition.timer = Some(crate::app::state::TimerView {
                    target,
                    seconds,
                    until,
                });
            }
            Report::Crop(picture) => self.state.recognition.crop = Some(Arc::new(picture)),
            Report::ChangeDetected { t } => {
                let r = &mut self.state.recognition;
                r.change_at = Some(t);
                // The declaring frame's reading came just before; the chart marks it.
                r.trigger = r.samples.iter().rev().find(|&&(at, _)| at <= t).copied();
                self.say(format!("state change detected at {t:.1} s"));
                self.record(out, "change-detected", json!({"t": t}));
            }
            Report::RecordingOpened(Ok(view)) => {
                self.history.forget_labels_except(&view.recording);
                out.push(Effect::LoadFrame { at: view.cursor });
                self.say(format!("labelling {}", view.recording));
                self.state.labelling = Some(view);
                self.state.screen = Screen::Labelling;
                self.state.overlay = Overlay::None;
            }
            Report::RecordingOpened(Err(error)) => {
                self.log(Level::Error, format!("cannot open the recording: {error}"));
            }
            Report::Frame { at, picture } => {
                if let Some(view) = &mut self.state.labelling {
                    view.frame = Some(Arc::new(picture));
                    view.frame_at = Some(at);
                }
            }
            Report::Saved(Ok(text)) => {
                if let Some(saved) = self.saving.take() {
                    self.state.session.saved = saved;
                }
                self.say(text);
            }
            Report::LabelWritten(Ok(text)) => self.say(text),
            Report::Retrained(Ok(text)) => {
                self.state.recognition.retraining = None;
                self.say(text);
            }
            Report::LabelWritten(Err(error)) => self.log(Level::Error, error.to_string()),
            Report::Saved(Err(error)) => {
                self.saving = None;
                self.log(Level::Error, error.to_string());
            }
            Report::Retrained(Err(error)) => {
                self.state.recognition.retraining = None;
                // A training failure's causes (the file, the encoder) are what the
                // operator acts on, so the whole chain is shown.
                let text = crate::app::retrain::error_chain(&error);
                self.log(Level::Error, format!("retrain: {text}"));
            }
            Report::Log { error, text } => {
                self.log(if error { Level::Error } else { Level::Info }, text);
            }
        }
    }

    pub(super) fn action_mut(
        &mut self,
        step: usize,
        action: usize,
    ) -> Option<&mut crate::app::state::PlanAction> {
        self.state.plan.steps.get_mut(step)?.actions.get_mut(action)
    }

    pub(super) fn converted(&mut self, converted: Converted, out: &mut Vec<Effect>) {
        let n = converted.calls.len();
        let conversion = &mut self.state.conversion;
        conversion.status = WorkStatus::Done;
        conversion.backend = converted.backend;
        conversion.model = converted.model;
        conversion.attempts = converted
            .attempts
            .into_iter()
            .map(|errors| Attempt { errors })
            .collect();
        conversion.warnings = converted.warnings;
        if !self.state.sequence.is_empty() {
            self.remember_sequence("conversion");
        }
        self.state.sequence = converted
            .calls
            .into_iter()
            .map(|(call, section)| App::unchecked(&call, section))
            .collect();
        self.revalidate();
        self.state.selected_step = 0;
        self.mark_plan_stale();
        self.say(format!("converted: {n} functions; plan them next"));
        self.record(out, "converted", json!({"functions": n}));
    }

    pub(super) fn planned(&mut self, planned: Planned, out: &mut Vec<Effect>) {
        let plan = &mut self.state.plan;
        plan.status = WorkStatus::Done;
        plan.mode = planned.mode;
        plan.stale = false;
        if planned.from_step == 0 {
            plan.steps = planned.steps;
            plan.initial_state = planned.initial_state.clone();
            self.state.world.advance(planned.initial_state);
            self.state.world.before = self.state.world.facts.clone();
            self.history.forget_world();
        } else {
            plan.steps.truncate(planned.from_step);
            plan.steps.extend(planned.steps);
        }
        self.state.world.edited = false;
        self.state.plan.safe_shutdown_step = None;
        let failed = self
            .state
            .plan
            .steps
            .iter()
            .position(|s| s.explanation.is_some());
        let total = self.state.plan.total_actions();
        let filled = self
            .state
            .plan
            .steps
            .iter()
            .flat_map(|s| &s.actions)
            .filter(|a| a.filled_in)
            .count();
        match failed {
            Some(i) => {
                let why = self.state.plan.steps[i]
                    .explanation
                    .clone()
                    .unwrap_or_default();
                self.state.selected_step = i;
                self.log(Level::Error, format!("step {} has no plan: {why}", i + 1));
            }
            None => self.say(format!(
                "planned: {total} actions, {filled} filled in; approve to run the first"
            )),
        }
        self.record(
            out,
            "planned",
            json!({"mode": self.state.plan.mode.name(), "actions": total, "filled_in": filled}),
        );
    }
}
