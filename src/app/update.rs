//! [`App`]: the one owner of the state. `update` applies a message and returns the
//! effects to carry out; it does no I/O, so tests drive it directly.

use std::sync::Arc;

use serde_json::json;

use super::clock::Clock;
use super::command::{Command, Pane};
use super::effect::{
    Converted, Effect, Event, Message, PlanRequest, Planned, Report, SavedSession,
};
use super::state::{
    ActionStatus, AppState, Attempt, ExecMode, LabellingView, Level, LineInput, LogEntry, Overlay,
    PlanStep, ProbeEntry, PromptPurpose, Question, SavedBaseline, Screen, SequenceStep, TextEdit,
    TimelineLabel, WorkStatus,
};
use crate::recipe::Kind;

/// Checks the function sequence as the operator edits it (live validation).
pub trait CallChecker: Send + Sync {
    /// For each call, in order: its canonical form, or what is wrong with it. Calls are
    /// checked in context, so a mixture made by an earlier call is known to later ones.
    fn check(&self, calls: &[String]) -> Vec<Result<String, String>>;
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
pub fn waits_on_food(action: &str) -> bool {
    let name = action
        .trim_start_matches('(')
        .split_whitespace()
        .next()
        .unwrap_or("");
    matches!(name, "heat" | "boil" | "cook" | "stir" | "stir-fry")
}

/// The application: its state, its clock and the checker of typed calls.
pub struct App {
    state: AppState,
    clock: Arc<dyn Clock>,
    checker: Arc<dyn CallChecker>,
    /// What the save in flight writes; the session's baseline once it is written.
    saving: Option<SavedBaseline>,
}

impl App {
    /// An application over `state` with the given clock and call checker.
    pub fn new(state: AppState, clock: Arc<dyn Clock>, checker: Arc<dyn CallChecker>) -> Self {
        App {
            state,
            clock,
            checker,
            saving: None,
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
            Command::InsertStep(text) => self.insert_step(text),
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
        let (value, len) = match s.focus {
            Pane::Recipe => (&mut s.recipe_scroll, s.recipe.lines.len()),
            Pane::Conversion | Pane::Plan => (
                &mut s.selected_step,
                s.sequence.len().max(s.plan.steps.len()),
            ),
            Pane::World => (&mut s.selected_fact, s.world.facts.len()),
            Pane::Log => (&mut s.log_scroll, s.log.len()),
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

    /// False, with a warning, while a stop is not acknowledged.
    fn may_approve(&mut self) -> bool {
        if self.state.exec == ExecMode::Stopping {
            self.warn("the robot has not acknowledged the stop yet: approve once it has");
            return false;
        }
        true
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

    fn plan_safe_shutdown(&mut self, out: &mut Vec<Effect>) {
        if self.state.robot.moving {
            self.warn("an action is running: stop first, then plan the safe shutdown");
            return;
        }
        if self.state.world.facts.is_empty() {
            self.warn("there is no world state to make safe: plan first");
            return;
        }
        let start = self.state.world.facts.iter().cloned().collect();
        self.say("planning the safe shutdown");
        out.push(Effect::PlanSafeShutdown { start });
    }

    /// The operator checked the kitchen: the world shown is the kitchen's. Journalled
    /// with the facts, so that a later opening starts from them.
    fn accept_world(&mut self, out: &mut Vec<Effect>) {
        if self.state.robot.moving {
            self.warn("an action is running: the world changes with it");
            return;
        }
        let facts: Vec<String> = self.state.world.facts.iter().cloned().collect();
        self.record(
            out,
            super::resume::ACCEPT_WORLD_EVENT,
            json!({"facts": facts, "doubt": self.state.world.doubt}),
        );
        self.state.world.doubt = None;
        self.state.world.edited = true;
        self.mark_plan_stale();
        self.say(
            "the world shown is now taken as the kitchen's: replan-from-state (R) goes on from it",
        );
    }

    /// False, with the reason, while the world is in doubt.
    fn world_trusted(&mut self) -> bool {
        match &self.state.world.doubt {
            Some(why) => {
                let text = format!(
                    "{why}: only the safe shutdown may run (safe-shutdown); or check the kitchen, \
                     correct the world and accept-world"
                );
                self.warn(text);
                false
            }
            None => true,
        }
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

    fn convert(&mut self, out: &mut Vec<Effect>) {
        if self.state.conversion.status == WorkStatus::Running {
            self.warn("a conversion is already running");
            return;
        }
        if self.state.recipe.lines.is_empty() {
            self.warn("there is no recipe to convert");
            return;
        }
        self.state.conversion.status = WorkStatus::Running;
        self.say("converting the recipe");
        out.push(Effect::Convert {
            recipe: self.state.recipe.text(),
        });
    }

    fn state_before_step(&self, step: usize) -> Option<Vec<String>> {
        let plan = &self.state.plan;
        if step == 0 || plan.steps.is_empty() {
            return None;
        }
        plan.steps
            .get(step - 1)
            .filter(|s| s.explanation.is_none())
            .map(|s| s.state_after.clone())
    }

    fn plan(&mut self, from: usize, start: Option<Vec<String>>, out: &mut Vec<Effect>) {
        if self.state.plan.status == WorkStatus::Running {
            self.warn("planning is already running");
            return;
        }
        if self.state.robot.moving {
            self.warn("wait for the running action to end (or stop) before re-planning");
            return;
        }
        if self.state.sequence.is_empty() {
            self.warn("no function sequence yet: convert the recipe first");
            return;
        }
        if let Some((i, step)) = self
            .state
            .sequence
            .iter()
            .enumerate()
            .find(|(_, s)| s.problem.is_some())
        {
            let problem = step.problem.clone().unwrap_or_default();
            self.warn(format!("step {} is not valid: {problem}", i + 1));
            return;
        }
        let from = from.min(self.state.sequence.len().saturating_sub(1));
        self.state.plan.status = WorkStatus::Running;
        self.say(format!(
            "planning ({}) from step {}",
            self.state.plan.mode.name(),
            from + 1
        ));
        out.push(Effect::Plan(PlanRequest {
            calls: self.state.sequence.iter().map(|s| s.call.clone()).collect(),
            mode: self.state.plan.mode,
            from_step: from,
            start,
        }));
    }

    fn mark_plan_stale(&mut self) {
        if !self.state.plan.steps.is_empty() {
            self.state.plan.stale = true;
        }
    }

    fn unchecked(call: &str, section: Option<usize>) -> SequenceStep {
        SequenceStep {
            call: call.trim().to_string(),
            section,
            problem: None,
        }
    }

    /// Runs live validation over the whole sequence.
    fn revalidate(&mut self) {
        let calls: Vec<String> = self.state.sequence.iter().map(|s| s.call.clone()).collect();
        let results = self.checker.check(&calls);
        for (step, result) in self.state.sequence.iter_mut().zip(results) {
            match result {
                Ok(canonical) => {
                    step.call = canonical;
                    step.problem = None;
                }
                Err(problem) => step.problem = Some(problem),
            }
        }
    }

    fn sequence_edited(&mut self) {
        self.revalidate();
        self.mark_plan_stale();
    }

    fn edit_step(&mut self, text: Option<String>) {
        let Some(current) = self.state.sequence.get(self.state.selected_step) else {
            self.warn("no step selected to edit");
            return;
        };
        match text {
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::EditStep,
                    input: LineInput::with_text(&current.call),
                };
            }
            Some(text) => {
                let i = self.state.selected_step;
                self.state.sequence[i] = App::unchecked(&text, current.section);
                self.sequence_edited();
                self.report_problem(i);
            }
        }
    }

    fn report_problem(&mut self, index: usize) {
        let Some(step) = self.state.sequence.get(index).cloned() else {
            return;
        };
        match &step.problem {
            Some(problem) => self.warn(format!("step {}: {problem}", index + 1)),
            None => self.say(format!("step {}: {}", index + 1, step.call)),
        }
    }

    fn insert_step(&mut self, text: Option<String>) {
        match text {
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::InsertStep,
                    input: LineInput::default(),
                };
            }
            Some(text) => {
                let at = if self.state.sequence.is_empty() {
                    0
                } else {
                    (self.state.selected_step + 1).min(self.state.sequence.len())
                };
                self.state.sequence.insert(at, App::unchecked(&text, None));
                self.state.selected_step = at;
                self.sequence_edited();
                self.report_problem(at);
            }
        }
    }

    fn delete_step(&mut self) {
        let i = self.state.selected_step;
        if i >= self.state.sequence.len() {
            self.warn("no step selected to delete");
            return;
        }
        let removed = self.state.sequence.remove(i);
        self.say(format!("deleted step {}: {}", i + 1, removed.call));
        self.state.selected_step = i.min(self.state.sequence.len().saturating_sub(1));
        self.sequence_edited();
    }

    fn move_step(&mut self, delta: isize) {
        let i = self.state.selected_step;
        let j = i as isize + delta;
        if i >= self.state.sequence.len() || j < 0 || j as usize >= self.state.sequence.len() {
            return;
        }
        self.state.sequence.swap(i, j as usize);
        self.state.selected_step = j as usize;
        self.sequence_edited();
    }

    fn selected_fact(&self) -> Option<String> {
        super::world::display_order(&self.state.world.facts)
            .into_iter()
            .nth(self.state.selected_fact)
    }

    fn toggle_fact(&mut self, fact: Option<String>) {
        let fact = match fact {
            Some(text) => text,
            None if self.state.focus == Pane::World => match self.selected_fact() {
                Some(fact) => fact,
                None => return,
            },
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::ToggleFact,
                    input: LineInput::with_text("("),
                };
                return;
            }
        };
        let fact = match normalize_fact(&fact) {
            Ok(fact) => fact,
            Err(problem) => return self.warn(problem),
        };
        let world = &mut self.state.world;
        let mut facts = world.facts.clone();
        let added = facts.insert(fact.clone());
        if !added {
            facts.remove(&fact);
        }
        world.advance(facts);
        world.edited = true;
        let verb = if added { "added" } else { "removed" };
        self.say(format!("{verb} {fact}; re-plan from the state to use it"));
        self.sequence_edited();
    }

    fn move_object(&mut self, text: Option<String>) {
        let Some(text) = text else {
            self.state.overlay = Overlay::Prompt {
                purpose: PromptPurpose::MoveObject,
                input: LineInput::default(),
            };
            return;
        };
        let words: Vec<&str> = text.split_whitespace().collect();
        let [object, spot] = words[..] else {
            return self.warn(format!("move-object wants `object spot`, got `{text}`"));
        };
        let world = &mut self.state.world;
        let at_prefix = format!("(at {object} ");
        let mut facts: Vec<String> = world
            .facts
            .iter()
            .filter(|f| !f.starts_with(&at_prefix))
            .filter(|f| !(f.starts_with("(holding ") && f.ends_with(&format!(" {object})"))))
            .cloned()
            .collect();
        facts.push(format!("(at {object} {spot})"));
        world.advance(facts);
        world.edited = true;
        self.say(format!("moved {object} to {spot}"));
        self.sequence_edited();
    }

    fn running_action(&self) -> Option<(usize, usize)> {
        let plan = &self.state.plan;
        plan.steps.iter().enumerate().find_map(|(s, step)| {
            step.actions
                .iter()
                .position(|a| a.status == ActionStatus::Running)
                .map(|a| (s, a))
        })
    }

    fn retrain(&mut self, state: Option<String>, out: &mut Vec<Effect>) {
        if let Some(busy) = &self.state.recognition.retraining {
            let text = format!("the probe of `{busy}` is being retrained: wait for it to finish");
            return self.warn(text);
        }
        match self.retrain_target(state) {
            Ok((key, why)) => {
                self.say(format!(
                    "retraining the probe of `{key}` ({why}) from its labelled recordings"
                ));
                self.state.recognition.retraining = Some(key.clone());
                out.push(Effect::Retrain { state: key });
            }
            Err(problem) => self.warn(problem),
        }
    }

    /// The `[probes]` key to retrain, with where it came from: the state named, else on
    /// the labelling screen the state being labelled, else the watched step's, the
    /// selected step's, or the one watched last (whose recording was just marked).
    fn retrain_target(&self, named: Option<String>) -> Result<(String, String), String> {
        let probes = &self.state.session.probes;
        if let Some(state) = named {
            return probe_key(probes, None, &state).map(|key| (key, "named".to_string()));
        }
        if self.state.screen == Screen::Labelling {
            let Some(state) = self.state.labelling.as_ref().and_then(|v| v.state()) else {
                return Err("no recording is open to label: name the state (retrain STATE)".into());
            };
            return probe_key(probes, None, state)
                .map(|key| (key, "the state being labelled".to_string()))
                .map_err(|e| format!("the state being labelled: {e}"));
        }
        let r = &self.state.recognition;
        if let Some((ingredient, state)) = r.target.as_deref().and_then(awaited_food_state) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, "the watched step".to_string()));
        }
        // The sequence is what the operator edits; a plan made before an edit is stale.
        let index = self.state.selected_step;
        let selected = self
            .state
            .sequence
            .get(index)
            .map(|s| s.call.as_str())
            .or_else(|| {
                self.state
                    .plan
                    .steps
                    .get(index)
                    .map(|s| s.function.as_str())
            });
        let Some(call) = selected else {
            return Err(
                "no step is selected: select a heat/boil/cook/stir step, or name the \
                 state (retrain STATE)"
                    .into(),
            );
        };
        if let Some((ingredient, state)) = awaited_food_state(call) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, format!("step {}", index + 1)))
                .map_err(|e| format!("step {} `{call}`: {e}", index + 1));
        }
        if let Some((ingredient, state)) = r.last_target.as_deref().and_then(awaited_food_state) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, "the step watched last".to_string()));
        }
        Err(format!(
            "step {} `{call}` waits on no food state: select a heat/boil/cook/stir step, or \
             name the state (retrain STATE)",
            index + 1
        ))
    }

    fn approve_next(&mut self, out: &mut Vec<Effect>) {
        if let Some((step, action)) = self.running_action() {
            let text = self.state.plan.steps[step].actions[action].text.clone();
            self.warn(format!("{text} is still running"));
            return;
        }
        let at_safe_shutdown = self.state.plan.current().map(|(step, _)| step)
            == self.state.plan.safe_shutdown_step
            && self.state.plan.safe_shutdown_step.is_some();
        if !at_safe_shutdown && !self.world_trusted() {
            self.state.exec = ExecMode::Manual;
            return;
        }
        if self.state.plan.stale {
            self.warn("the plan is stale (the sequence, mode or state changed): re-plan first");
            self.state.exec = ExecMode::Manual;
            return;
        }
        let Some((step, action)) = self.state.plan.current() else {
            if self.state.plan.steps.is_empty() {
                self.warn("nothing to approve: plan first");
            } else {
                self.plan_done();
            }
            self.state.exec = ExecMode::Manual;
            return;
        };
        if self.state.plan.steps[step].explanation.is_some() {
            self.warn(format!("step {} has no plan", step + 1));
            self.state.exec = ExecMode::Manual;
            return;
        }
        let planned = &mut self.state.plan.steps[step].actions[action];
        planned.status = ActionStatus::Running;
        let text = planned.text.clone();
        self.state.robot.moving = true;
        self.state.selected_step = step;
        self.record(
            out,
            "approved",
            json!({"step": step + 1, "action": action + 1, "text": text}),
        );
        self.report_progress(format!("running {text}"));
        out.push(Effect::Execute { step, action, text });
    }

    /// Says that the plan is done and whether the kitchen is left as the end condition
    /// asks, one mark per part of it, so the operator need not read the world pane.
    fn plan_done(&mut self) {
        if self.state.world.facts.is_empty() {
            return self.say("every action of the plan is done");
        }
        let checks = super::world::end_checks(&self.state.world.facts);
        let marks: Vec<String> = checks
            .iter()
            .map(|c| match c.holds() {
                true => format!("✓ {}", c.label),
                false => format!("✗ {} ({})", c.label, c.failing.join(", ")),
            })
            .collect();
        if checks.iter().all(super::world::EndCheck::holds) {
            self.say(format!(
                "the recipe is done and the end condition holds: {}",
                marks.join("  ")
            ));
        } else {
            self.warn(format!(
                "every action of the plan is done, but the end condition does not hold: {}; \
                 safe-shutdown plans the rest",
                marks.join("  ")
            ));
        }
    }

    /// After an action completes, run the next one when the mode allows it.
    fn continue_execution(&mut self, finished_step: usize, out: &mut Vec<Effect>) {
        let next = self.state.plan.current();
        let go = match (self.state.exec, next) {
            (_, None) => {
                self.state.exec = ExecMode::Manual;
                self.plan_done();
                false
            }
            (ExecMode::Step, Some((step, _))) => {
                if step != finished_step {
                    self.state.exec = ExecMode::Manual;
                }
                step == finished_step
            }
            (ExecMode::Auto, Some(at)) => {
                let waits = self
                    .state
                    .plan
                    .action(at)
                    .is_some_and(|a| waits_on_food(&a.text));
                if waits {
                    self.state.exec = ExecMode::Manual;
                    self.say("auto paused before a step that waits on the food: approve it");
                }
                !waits
            }
            _ => false,
        };
        if go {
            self.approve_next(out);
        }
    }

    fn text(&mut self, edit: TextEdit, out: &mut Vec<Effect>) {
        let overlay = std::mem::take(&mut self.state.overlay);
        match overlay {
            Overlay::Palette(mut input) => match edit {
                TextEdit::Cancel => {}
                TextEdit::Submit => {
                    let text = input.text.trim().to_string();
                    if !text.is_empty() {
                        match text.parse::<Command>() {
                            Ok(command) => {
                                self.record(out, "command", json!(command.to_string()));
                                self.command(command, out);
                            }
                            Err(err) => self.warn(err.to_string()),
                        }
                    }
                }
                TextEdit::Complete => {
                    let word = input.text.trim_start();
                    if !word.contains(' ') {
                        let matches = super::command::complete(word);
                        if let Some(first) = matches.first() {
                            let common = common_prefix(matches.iter().map(|s| s.name));
                            let completed = if matches.len() == 1 {
                                format!("{} ", first.name)
                            } else if common.len() > word.len() {
                                common
                            } else {
                                first.name.to_string()
                            };
                            input = LineInput::with_text(&completed);
                        }
                    }
                    self.state.overlay = Overlay::Palette(input);
                }
                edit => {
                    input.edit(&edit);
                    self.state.overlay = Overlay::Palette(input);
                }
            },
            Overlay::Prompt { purpose, mut input } => match edit {
                TextEdit::Cancel => {}
                TextEdit::Submit => {
                    let text = input.text.trim().to_string();
                    let command = match purpose {
                        PromptPurpose::EditStep => Command::EditStep(Some(text)),
                        PromptPurpose::InsertStep => Command::InsertStep(Some(text)),
                        PromptPurpose::ToggleFact => Command::ToggleFact(Some(text)),
                        PromptPurpose::MoveObject => Command::MoveObject(Some(text)),
                        PromptPurpose::Seek => match text.parse::<f64>() {
                            Ok(t) => Command::Seek(Some(t)),
                            Err(_) => return self.warn(format!("`{text}` is not a time")),
                        },
                    };
                    self.record(out, "command", json!(command.to_string()));
                    self.command(command, out);
                }
                edit => {
                    input.edit(&edit);
                    self.state.overlay = Overlay::Prompt { purpose, input };
                }
            },
            other => self.state.overlay = other,
        }
    }

    fn report(&mut self, report: Report, out: &mut Vec<Effect>) {
        match report {
            Report::Converted(Ok(converted)) => self.converted(converted, out),
            Report::Converted(Err(error)) => {
                self.state.conversion.status = WorkStatus::Failed(error.clone());
                self.log(Level::Error, format!("conversion failed: {error}"));
            }
            Report::Planned(Ok(planned)) => self.planned(planned, out),
            Report::Planned(Err(error)) => {
                self.state.plan.status = WorkStatus::Failed(error.clone());
                self.log(Level::Error, format!("planning failed: {error}"));
            }
            Report::SafeShutdownPlanned(Ok(step)) => {
                let n = step.actions.len();
                let plan = &mut self.state.plan;
                plan.steps
                    .retain(|s| s.status() == super::state::StepStatus::Done);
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
                let text = match self.action_mut(step, action) {
                    Some(a) => {
                        a.status = ActionStatus::Done;
                        a.text.clone()
                    }
                    None => return,
                };
                self.state.robot.moving = false;
                self.record(
                    out,
                    "action-done",
                    json!({"step": step + 1, "action": action + 1, "text": text}),
                );
                self.state.world.advance(facts);
                self.state.world.edited = false;
                if self.state.recognition.target.is_some() && waits_on_food(&text) {
                    self.state.recognition.last_target = self.state.recognition.target.take();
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
                self.state.exec = ExecMode::Stopped;
                self.state.robot.moving = false;
                if let Some(facts) = facts {
                    let facts: std::collections::BTreeSet<String> = facts.into_iter().collect();
                    if facts != self.state.world.facts {
                        self.state.world.advance(facts);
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
                r.samples.clear();
                r.change_at = None;
            }
            Report::Confidence { t, p, fps } => {
                self.state.recognition.push(t, p);
                self.state.recognition.fps = fps;
            }
            Report::Crop(picture) => self.state.recognition.crop = Some(Arc::new(picture)),
            Report::ChangeDetected { t } => {
                self.state.recognition.change_at = Some(t);
                self.say(format!("state change detected at {t:.1} s"));
                self.record(out, "change-detected", json!({"t": t}));
            }
            Report::RecordingOpened(Ok(view)) => {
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
            Report::LabelWritten(Err(error)) => self.log(Level::Error, error),
            Report::Saved(Err(error)) => {
                self.saving = None;
                self.log(Level::Error, error);
            }
            Report::Retrained(Err(error)) => {
                self.state.recognition.retraining = None;
                self.log(Level::Error, format!("retrain: {error}"));
            }
            Report::Log { error, text } => {
                self.log(if error { Level::Error } else { Level::Info }, text);
            }
        }
    }

    fn action_mut(&mut self, step: usize, action: usize) -> Option<&mut super::state::PlanAction> {
        self.state.plan.steps.get_mut(step)?.actions.get_mut(action)
    }

    fn converted(&mut self, converted: Converted, out: &mut Vec<Effect>) {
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

    fn planned(&mut self, planned: Planned, out: &mut Vec<Effect>) {
        let plan = &mut self.state.plan;
        plan.status = WorkStatus::Done;
        plan.mode = planned.mode;
        plan.stale = false;
        if planned.from_step == 0 {
            plan.steps = planned.steps;
            plan.initial_state = planned.initial_state.clone();
            self.state.world.advance(planned.initial_state);
            self.state.world.before = self.state.world.facts.clone();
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

    fn tick(&mut self, out: &mut Vec<Effect>) {
        let Some(view) = &mut self.state.labelling else {
            return;
        };
        if !view.playing {
            return;
        }
        let step = view.frame_step() * view.speed.max(0.0);
        let next = (view.cursor + step).min(view.duration);
        if next >= view.duration {
            view.playing = false;
        }
        if next != view.cursor {
            view.cursor = next;
            out.push(Effect::LoadFrame { at: next });
        }
    }

    fn labelling(&mut self, command: Command, out: &mut Vec<Effect>) {
        let Some(view) = &mut self.state.labelling else {
            self.warn("no recording is open: open-labelling first");
            return;
        };
        let before = view.cursor;
        match command {
            Command::PlayPause => view.playing = !view.playing,
            Command::FrameNext => view.cursor += view.frame_step(),
            Command::FramePrev => view.cursor -= view.frame_step(),
            Command::Jump(seconds) => view.cursor += seconds,
            Command::Faster => view.speed = (view.speed * 2.0).min(16.0),
            Command::Slower => view.speed = (view.speed / 2.0).max(0.125),
            Command::Seek(Some(t)) => view.cursor = t,
            Command::Seek(None) => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::Seek,
                    input: LineInput::default(),
                };
                return;
            }
            Command::NextLabelState if !view.states.is_empty() => {
                view.current_state = (view.current_state + 1) % view.states.len();
            }
            Command::ToggleLabel => {
                let Some(state) = view.state().map(str::to_string) else {
                    self.warn("this recording has no state to label");
                    return;
                };
                let cursor = view.cursor;
                let tolerance = view.frame_step() / 2.0 + 1e-9;
                let existing = view
                    .labels
                    .iter()
                    .position(|l| l.state == state && (l.at - cursor).abs() <= tolerance);
                let (at, present) = match existing {
                    Some(i) => (view.labels.remove(i).at, false),
                    None => {
                        // One change per state and recording: a new mark replaces the old.
                        view.labels.retain(|l| l.state != state);
                        view.labels.push(TimelineLabel {
                            state: state.clone(),
                            at: cursor,
                        });
                        (cursor, true)
                    }
                };
                out.push(Effect::WriteLabel { state, at, present });
            }
            _ => {}
        }
        view.cursor = view.cursor.clamp(0.0, view.duration.max(0.0));
        if view.cursor != before {
            out.push(Effect::LoadFrame { at: view.cursor });
        }
    }
}

/// The food state a watched target waits for: a ground action `(heat butter
/// frying-pan melt)` or a function call `heat(butter, melt)`.
pub fn watched_state(target: &str) -> Option<String> {
    awaited_food_state(target).map(|(_, state)| state)
}

/// The (ingredient, state) a step or action waits on: of a ground action `(heat butter
/// frying-pan melt)`, or of a cooking-function call `heat(butter, melt)` read by the
/// recipe's own reader; none for steps the robot ends by itself.
pub fn awaited_food_state(text: &str) -> Option<(String, String)> {
    let text = text.trim();
    if text.starts_with('(') {
        let action = crate::robot::GroundAction::parse(text)?;
        let state = action.target_state()?.to_string();
        return Some((action.ingredient()?.to_string(), state));
    }
    let report = crate::recipe::sequence::analyse_sequence(text, "step", None);
    let [call] = &report.sequence.calls[..] else {
        return None;
    };
    if !report.errors.is_empty() {
        return None;
    }
    let params = call.function.params();
    // Only a target state is awaited: a heat level (set-stove) is set, not waited on.
    let state = params.iter().position(|p| p.kind == Kind::State)?;
    let ingredient = params.iter().position(|p| p.kind.is_a(Kind::Ingredient))?;
    Some((
        call.arg(ingredient).to_string(),
        call.arg(state).to_string(),
    ))
}

/// The `[probes]` key of the probe that recognises `state` (of `ingredient`, when
/// known). Recordings made elsewhere label a state with the probe's own name
/// (`melted-butter` for `melt`), so that name is accepted too.
pub fn probe_key(
    probes: &[ProbeEntry],
    ingredient: Option<&str>,
    state: &str,
) -> Result<String, String> {
    let named: Vec<&ProbeEntry> = probes
        .iter()
        .filter(|p| p.key == state || p.trained_state.as_deref() == Some(state))
        .collect();
    if named.is_empty() {
        let known: Vec<&str> = probes.iter().map(|p| p.key.as_str()).collect();
        return Err(if known.is_empty() {
            format!(
                "session.toml names no probes: add `{state} = \"probes/{state}.json\"` under [probes]"
            )
        } else {
            format!(
                "session.toml [probes] has no probe for `{state}` (it has {})",
                known.join(", ")
            )
        });
    }
    let fits = |p: &&&ProbeEntry| match ingredient {
        Some(ingredient) => {
            p.ingredients.is_empty() || p.ingredients.iter().any(|i| i == ingredient)
        }
        None => true,
    };
    let chosen = named
        .iter()
        .filter(fits)
        .min_by_key(|p| p.key != state)
        .ok_or_else(|| {
            let whose: Vec<&str> = named
                .iter()
                .flat_map(|p| p.ingredients.iter().map(String::as_str))
                .collect();
            format!(
                "the probe of `{state}` recognises it of {}, not of {}",
                whose.join(", "),
                ingredient.unwrap_or_default()
            )
        })?;
    Ok(chosen.key.clone())
}

fn common_prefix<'a>(mut names: impl Iterator<Item = &'a str>) -> String {
    let Some(first) = names.next() else {
        return String::new();
    };
    let mut prefix = first.to_string();
    for name in names {
        while !name.starts_with(&prefix) {
            prefix.pop();
        }
    }
    prefix
}

/// A fact in canonical form `(pred arg ...)`: lower case, single spaces.
pub fn normalize_fact(text: &str) -> Result<String, String> {
    let trimmed = text.trim();
    let inner = trimmed
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(|| format!("`{trimmed}` is not a fact: write it as (predicate arg ...)"))?;
    let words: Vec<String> = inner
        .split_whitespace()
        .map(str::to_ascii_lowercase)
        .collect();
    if words.is_empty()
        || words
            .iter()
            .any(|w| w.contains(['(', ')']) || w.starts_with('?'))
    {
        return Err(format!("`{trimmed}` is not a ground fact"));
    }
    Ok(format!("({})", words.join(" ")))
}

/// The labelling view a fresh recording opens with.
pub fn new_labelling_view(
    recording: &str,
    duration: f64,
    fps: f64,
    states: Vec<String>,
) -> LabellingView {
    LabellingView {
        recording: recording.to_string(),
        duration,
        fps,
        speed: 1.0,
        states,
        ..LabellingView::default()
    }
}

/// The plan step with these actions, all waiting (for tests and adapters).
pub fn waiting_step(function: &str, actions: &[(&str, bool)], state_after: &[&str]) -> PlanStep {
    PlanStep {
        function: function.to_string(),
        actions: actions
            .iter()
            .map(|&(text, filled_in)| super::state::PlanAction {
                text: text.to_string(),
                filled_in,
                status: ActionStatus::Waiting,
            })
            .collect(),
        state_after: state_after.iter().map(|s| s.to_string()).collect(),
        explanation: None,
    }
}
