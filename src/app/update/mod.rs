//! [`App`]: the one owner of the state. `update` applies a message and returns the
//! effects to carry out; it does no I/O, so tests drive it directly.

use std::sync::Arc;

use serde_json::json;

use super::clock::Clock;
use super::command::{Command, Pane};
use super::effect::{
    Converted, Effect, Event, Message, PlanRequest, Planned, Report, SavedSession,
};
use super::services::ServiceError;
use super::state::{
    ActionStatus, AppState, Attempt, ExecMode, LabellingView, Level, LineInput, LogEntry, Overlay,
    PlanStep, ProbeEntry, PromptPurpose, Question, SavedBaseline, Screen, SequenceStep, TextEdit,
    WorkStatus,
};
use crate::recipe::Kind;
use crate::robot::{Completion, GroundAction};

mod approval;
mod details;
mod editing;
mod planning;
mod probes;
mod reports;
mod text;
mod timeline;
mod undo;

pub(crate) use editing::normalize_fact;
pub use probes::{awaited_food_state, probe_key};
pub use timeline::new_labelling_view;

/// Checks the function sequence as the operator edits it (live validation).
pub trait CallChecker: Send + Sync {
    /// For each call, in order: its canonical form, or what is wrong with it. Calls are
    /// checked in context, so a mixture made by an earlier call is known to later ones.
    fn check(&self, calls: &[String]) -> Vec<Result<String, String>>;

    /// Why `fact` (canonical `(pred arg ...)`) cannot be a fact of the kitchen the calls
    /// cook in; nothing when it can, or when no kitchen is known.
    fn check_fact(&self, _fact: &str, _calls: &[String]) -> Result<(), ServiceError> {
        Ok(())
    }
}

/// Checks only the shape `name(arg, ...)`; used when no scene is known.
#[derive(Debug, Default)]
pub struct ShapeChecker;

impl ShapeChecker {
    fn check_one(call: &str) -> Result<String, String> {
        let call = call.trim();
        let open = call
            .find('(')
            .ok_or_else(|| format!("`{call}` is not a call: expected name(arg, ...)"))?;
        let rest = call[open + 1..]
            .strip_suffix(')')
            .ok_or_else(|| format!("`{call}` lacks its closing parenthesis"))?;
        let name = call[..open].trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
            return Err(format!("`{name}` is not a function name"));
        }
        let args: Vec<&str> = rest.split(',').map(str::trim).collect();
        if args.iter().any(|a| a.is_empty()) {
            return Err(format!("`{call}` has an empty argument"));
        }
        Ok(format!("{name}({})", args.join(", ")))
    }
}

impl CallChecker for ShapeChecker {
    fn check(&self, calls: &[String]) -> Vec<Result<String, String>> {
        calls.iter().map(|c| ShapeChecker::check_one(c)).collect()
    }
}

/// Actions whose end is decided by the food's state or a timer rather than the robot.
pub(crate) fn waits_on_food(action: &GroundAction) -> bool {
    action.completion() == Completion::ByExecutor
}

/// The application: its state, its clock and the checker of typed calls.
pub struct App {
    state: AppState,
    clock: Arc<dyn Clock>,
    checker: Arc<dyn CallChecker>,
    /// What the save in flight writes; the session's baseline once it is written.
    saving: Option<SavedBaseline>,
    /// The operator's edits that can be undone and redone.
    history: undo::History,
}

impl App {
    /// An application over `state` with the given clock and call checker.
    pub fn new(state: AppState, clock: Arc<dyn Clock>, checker: Arc<dyn CallChecker>) -> Self {
        App {
            state,
            clock,
            checker,
            saving: None,
            history: undo::History::default(),
        }
    }

    /// The state, for drawing and for scripts' conditions.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// The application clock.
    pub fn clock(&self) -> &Arc<dyn Clock> {
        &self.clock
    }

    /// Applies one message; returns the effects for the runtime to carry out.
    pub fn update(&mut self, message: Message) -> Vec<Effect> {
        let mut out = Vec::new();
        self.state.now = self.clock.now();
        match message {
            Message::Command(command) => {
                if !matches!(command, Command::NoOp) {
                    self.record(&mut out, "command", json!(command.to_string()));
                }
                self.command(command, &mut out);
            }
            Message::Text(edit) => self.text(edit, &mut out),
            Message::Report(report) => self.report(report, &mut out),
            Message::Tick => self.tick(&mut out),
        }
        // Derived rather than flagged by each edit, so that undoing an edit, or a
        // conversion that gives back the saved sequence, leaves nothing to ask about.
        self.state.session.unsaved = self.has_unsaved_changes();
        self.state.revision += 1;
        out
    }

    /// True when a save would change the session on disk: the sequence or the planning
    /// mode differ from the saved ones, or an edit of the world is not saved. An edit of
    /// the world counts only until a plan or an action replaces it; after that the
    /// journal, not the saved edit, tells where the kitchen is.
    fn has_unsaved_changes(&self) -> bool {
        let state = &self.state;
        let saved = &state.session.saved;
        let calls_differ = state.sequence.len() != saved.calls.len()
            || state
                .sequence
                .iter()
                .zip(&saved.calls)
                .any(|(step, call)| step.call != *call);
        let world_unsaved = state.world.edited
            && saved
                .world
                .as_ref()
                .is_none_or(|facts| !facts.iter().eq(state.world.facts.iter()));
        calls_differ || state.plan.mode != saved.mode || world_unsaved
    }

    fn now(&self) -> f64 {
        self.clock.now()
    }

    fn record(&self, out: &mut Vec<Effect>, event: &str, detail: serde_json::Value) {
        out.push(Effect::Record(Event {
            t: self.now(),
            event: event.to_string(),
            detail,
        }));
    }

    fn log(&mut self, level: Level, text: impl Into<String>) {
        let text = text.into();
        if level != Level::Info {
            self.state.message = Some((level, text.clone()));
        }
        self.state.log.push(LogEntry {
            at: self.now(),
            level,
            text,
        });
    }

    fn say(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.state.message = Some((Level::Info, text.clone()));
        self.log(Level::Info, text);
    }

    /// The robot's progress on the message line, so that it never shows an action as
    /// running once it has ended; an error stays shown, progress must not hide it.
    fn report_progress(&mut self, text: String) {
        if matches!(self.state.message, Some((Level::Error, _))) {
            self.log(Level::Info, text);
        } else {
            self.say(text);
        }
    }

    fn command(&mut self, command: Command, out: &mut Vec<Effect>) {
        // Stop comes first and works whatever is open.
        if command == Command::Stop {
            self.stop(out);
            return;
        }
        if let Overlay::Confirm(question) = &self.state.overlay {
            let question = question.clone();
            match command {
                Command::Yes => self.answer(question, true, out),
                Command::No | Command::Close => self.answer(question, false, out),
                Command::ForceQuit => self.force_quit(out),
                Command::Help | Command::Palette => {}
                _ => self.warn("answer the question first (y / n)"),
            }
            return;
        }
        if let Overlay::Detail(detail) = &mut self.state.overlay {
            // The detail view scrolls with the moving keys; any other command closes it
            // and then does what it says.
            let step = match command {
                Command::Down => Some(1),
                Command::Up => Some(-1),
                Command::PageDown => Some(10),
                Command::PageUp => Some(-10),
                Command::First => Some(isize::MIN / 2),
                Command::Last => Some(isize::MAX / 2),
                _ => None,
            };
            if let Some(step) = step {
                detail.scroll = (detail.scroll as isize + step).clamp(0, 10_000) as usize;
                return;
            }
            self.state.overlay = Overlay::None;
            if matches!(command, Command::Close | Command::Details) {
                return;
            }
        }
        match command {
            Command::NoOp | Command::Stop => {}
            Command::Help => {
                self.state.help_scroll = 0;
                self.state.overlay = if self.state.overlay == Overlay::Help {
                    Overlay::None
                } else {
                    Overlay::Help
                };
            }
            Command::Palette => self.state.overlay = Overlay::Palette(LineInput::default()),
            Command::Close => {
                if self.state.overlay != Overlay::None {
                    self.state.overlay = Overlay::None;
                } else if self.state.zoomed {
                    self.state.zoomed = false;
                } else if self.state.screen == Screen::Labelling {
                    self.state.screen = Screen::Main;
                }
            }
            Command::Quit => self.quit(out),
            Command::ForceQuit => self.force_quit(out),
            Command::Yes | Command::No => self.warn("there is no question to answer"),
            Command::Save => self.save(out),
            Command::FocusNext => self.cycle_focus(1),
            Command::FocusPrev => self.cycle_focus(-1),
            Command::Focus(pane) => {
                if pane == Pane::Log {
                    self.state.show_log = true;
                }
                self.state.focus = pane;
            }
            Command::Zoom => self.state.zoomed = !self.state.zoomed,
            Command::ToggleLog => {
                self.state.show_log = !self.state.show_log;
                if !self.state.show_log && self.state.focus == Pane::Log {
                    self.state.focus = Pane::Plan;
                }
            }
            Command::Down => self.scroll(1),
            Command::Up => self.scroll(-1),
            Command::PageDown => self.scroll(10),
            Command::PageUp => self.scroll(-10),
            Command::First => self.scroll(isize::MIN / 2),
            Command::Last => self.scroll(isize::MAX / 2),
            Command::SelectStep(n) => {
                if n == 0 || n > self.state.sequence.len().max(self.state.plan.steps.len()) {
                    self.warn(format!("there is no step {n}"));
                } else {
                    self.state.selected_step = n - 1;
                }
            }
            Command::Convert => self.convert(out),
            Command::Plan | Command::Replan | Command::ReplanFromState if !self.world_trusted() => {
            }
            Command::Plan => self.plan(0, None, out),
            Command::Replan => {
                let from = self.state.selected_step;
                let start = self.state_before_step(from);
                self.plan(from, start, out);
            }
            Command::ReplanFromState => {
                let from = self
                    .state
                    .plan
                    .current()
                    .map_or(self.state.selected_step, |(s, _)| s);
                let start = Some(self.state.world.facts.iter().cloned().collect());
                self.plan(from, start, out);
            }
            Command::SwitchMode(mode) => {
                let mode = mode.unwrap_or(self.state.plan.mode.toggled());
                if mode != self.state.plan.mode {
                    self.state.plan.mode = mode;
                    self.mark_plan_stale();
                }
                self.say(format!("planning mode: {}", mode.name()));
            }
            Command::EditStep(text) => self.edit_step(text),
            Command::InsertStep(text) => self.insert_step(text, true),
            Command::InsertStepBefore(text) => self.insert_step(text, false),
            Command::Undo => self.undo(out),
            Command::Redo => self.redo(out),
            Command::Details => self.open_details(),
            Command::DeleteStep => self.delete_step(),
            Command::MoveStepUp => self.move_step(-1),
            Command::MoveStepDown => self.move_step(1),
            Command::ToggleFact(fact) => self.toggle_fact(fact),
            Command::MoveObject(text) => self.move_object(text),
            Command::Approve => {
                if !self.may_approve() {
                    return;
                }
                if self.state.exec == ExecMode::Stopped {
                    self.state.exec = ExecMode::Manual;
                }
                self.approve_next(out);
            }
            Command::ApproveStep => {
                if !self.may_approve() {
                    return;
                }
                self.state.exec = ExecMode::Step;
                self.approve_next(out);
            }
            Command::Auto => {
                if !self.may_approve() {
                    return;
                }
                self.state.exec = ExecMode::Auto;
                self.say("auto: running until the next step that waits on the food");
                self.approve_next(out);
            }
            Command::SafeShutdown => self.plan_safe_shutdown(out),
            Command::AcceptWorld => self.accept_world(out),
            Command::ConfirmChange => match self.running_action() {
                Some((step, action)) => out.push(Effect::ConfirmChange { step, action }),
                None => self.warn("no action is waiting on the food"),
            },
            Command::MarkChange => {
                let at = self.now();
                out.push(Effect::MarkChange { at });
                self.say(format!("change marked at {at:.1} s"));
            }
            Command::Retrain(state) => self.retrain(state, out),
            Command::OpenLabelling(name) => out.push(Effect::OpenRecording { name }),
            Command::MainScreen => self.state.screen = Screen::Main,
            Command::PlayPause
            | Command::FrameNext
            | Command::FramePrev
            | Command::Jump(_)
            | Command::Faster
            | Command::Slower
            | Command::Seek(_)
            | Command::ToggleLabel
            | Command::NextLabelState => self.labelling(command, out),
        }
    }

    fn warn(&mut self, text: impl Into<String>) {
        self.log(Level::Warn, text);
    }

    fn cycle_focus(&mut self, delta: isize) {
        let panes = self.state.focusable_panes();
        let at = panes
            .iter()
            .position(|p| *p == self.state.focus)
            .unwrap_or(0) as isize;
        let next = (at + delta).rem_euclid(panes.len() as isize) as usize;
        self.state.focus = panes[next];
    }

    fn scroll(&mut self, delta: isize) {
        let s = &mut self.state;
        if s.overlay == Overlay::Help {
            s.help_scroll = (s.help_scroll as isize + delta).clamp(0, 200) as usize;
            return;
        }
        // Each pane selects among its own lines: the plan has the end step past the
        // last function, the sequence has not.
        let (value, len) = match s.focus {
            Pane::Recipe => (&mut s.recipe_scroll, s.recipe.lines.len()),
            Pane::Conversion => (&mut s.selected_step, s.sequence.len()),
            Pane::Plan if s.plan.steps.is_empty() => (&mut s.selected_step, s.sequence.len()),
            Pane::Plan => (&mut s.selected_step, s.plan.steps.len()),
            Pane::World => (&mut s.selected_fact, s.world.facts.len()),
            Pane::Log => {
                // The log's selection counts from its newest entry: down goes newer.
                let max = s.log.len().saturating_sub(1) as isize;
                s.log_scroll = (s.log_scroll as isize - delta).clamp(0, max) as usize;
                return;
            }
            Pane::Recognition => return,
        };
        let max = len.saturating_sub(1) as isize;
        *value = (*value as isize + delta).clamp(0, max) as usize;
    }

    /// The stop goes out before anything else this update produces (the journal line of
    /// the command included), so that nothing journalled after it was sent after it. The
    /// safe shutdown is offered once the robot has acknowledged, from the world then.
    fn stop(&mut self, out: &mut Vec<Effect>) {
        out.insert(0, Effect::Stop);
        if self.state.exec != ExecMode::Stopped {
            self.state.exec = ExecMode::Stopping;
        }
        self.log(
            Level::Warn,
            "STOP: the robot was told to stop; waiting for it to acknowledge",
        );
        if matches!(self.state.overlay, Overlay::Confirm(_)) {
            self.state.overlay = Overlay::None;
        }
    }

    fn answer(&mut self, question: Question, yes: bool, out: &mut Vec<Effect>) {
        self.state.overlay = Overlay::None;
        match (question, yes) {
            (Question::Quit { .. }, true) => self.force_quit(out),
            (Question::SafeShutdown | Question::Doubt { .. }, true) => {
                self.plan_safe_shutdown(out);
            }
            (Question::ConfirmState { .. }, true) => match self.running_action() {
                Some((step, action)) => out.push(Effect::ConfirmChange { step, action }),
                None => self.warn("the action no longer runs"),
            },
            (Question::ReplanAfterFailure { .. }, true) => {
                self.command(Command::ReplanFromState, out);
            }
            (Question::Reconvert { .. }, true) => self.start_conversion(out),
            (Question::PlanFromStart { .. }, true) => self.start_planning(0, None, out),
            (Question::MoveLabel { state, to, .. }, true) => self.place_label(&state, to, out),
            (Question::ConfirmState { target, .. }, false) => {
                self.say(format!(
                    "still waiting for `{target}`; confirm-change when it is"
                ));
            }
            (_, false) => {}
        }
    }

    fn quit(&mut self, out: &mut Vec<Effect>) {
        let unsafe_now = self.kitchen_not_safe();
        let reason = if self.state.robot.moving {
            Some("The robot is moving".to_string())
        } else if !unsafe_now.is_empty() {
            Some(format!(
                "The kitchen is not safe ({}); souschef reopens it as it is",
                unsafe_now.join(", ")
            ))
        } else if self.state.session.unsaved {
            Some("There are unsaved changes".to_string())
        } else {
            None
        };
        match reason {
            Some(reason) => self.state.overlay = Overlay::Confirm(Question::Quit { reason }),
            None => self.force_quit(out),
        }
    }

    /// What keeps the kitchen from being left (none when no kitchen is shown).
    fn kitchen_not_safe(&self) -> Vec<String> {
        if self.state.world.facts.is_empty() {
            return Vec::new();
        }
        super::world::unsafe_conditions(&self.state.world.facts)
    }

    /// Quits for good. The journal's `quit` line is what ends the run for the next
    /// opening; it is written only here, when the quit takes effect.
    fn force_quit(&mut self, out: &mut Vec<Effect>) {
        if self.state.robot.moving {
            out.insert(0, Effect::Stop);
        }
        self.record(
            out,
            super::resume::QUIT_EVENT,
            json!({"kitchen_not_safe": self.kitchen_not_safe()}),
        );
        self.state.quit = true;
        out.push(Effect::Quit);
    }

    fn save(&mut self, out: &mut Vec<Effect>) {
        let world = &self.state.world;
        let saved = SavedSession {
            calls: self.state.sequence.iter().map(|s| s.call.clone()).collect(),
            sections: self.state.sequence.iter().map(|s| s.section).collect(),
            mode: self.state.plan.mode,
            world: world.edited.then(|| world.facts.iter().cloned().collect()),
            backend: self.state.conversion.backend.clone(),
            model: self.state.conversion.model.clone(),
        };
        self.saving = Some(SavedBaseline {
            calls: saved.calls.clone(),
            mode: saved.mode,
            world: saved.world.clone(),
        });
        out.push(Effect::Save(saved));
    }
}

/// The plan step with these actions, all waiting (for tests and adapters).
pub fn waiting_step(
    function: &str,
    actions: &[(GroundAction, bool)],
    state_after: &[&str],
) -> PlanStep {
    PlanStep {
        function: function.to_string(),
        actions: actions
            .iter()
            .map(|(action, filled_in)| super::state::PlanAction {
                action: action.clone(),
                filled_in: *filled_in,
                status: ActionStatus::Waiting,
            })
            .collect(),
        state_after: state_after.iter().map(|s| s.to_string()).collect(),
        explanation: None,
    }
}

#[cfg(test)]
mod tests;
