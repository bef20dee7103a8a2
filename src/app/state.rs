//! The application state: plain data that [`App::update`](super::App::update) changes
//! and the drawing code only reads. Every pane has a view model here, filled from the
//! core modules' results by the runtime, so that tests can build any screen directly.

use std::collections::{BTreeSet, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;

use serde::Serialize;

use super::command::{Pane, PlanMode};
use crate::robot::GroundAction;

/// Which screen is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Screen {
    #[default]
    Main,
    Labelling,
}

impl Screen {
    /// The screen's name, as keymap sections write it.
    pub fn name(self) -> &'static str {
        match self {
            Screen::Main => "main",
            Screen::Labelling => "labelling",
        }
    }
}

/// A line of text being typed, with the cursor as a char index.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LineInput {
    pub text: String,
    pub cursor: usize,
}

impl LineInput {
    /// An input holding `text` with the cursor at its end.
    pub fn with_text(text: &str) -> Self {
        LineInput {
            text: text.to_string(),
            cursor: text.chars().count(),
        }
    }

    fn byte_at(&self, char_index: usize) -> usize {
        self.text
            .char_indices()
            .nth(char_index)
            .map_or(self.text.len(), |(i, _)| i)
    }

    /// Applies one editing key.
    pub fn edit(&mut self, edit: &TextEdit) {
        let len = self.text.chars().count();
        match edit {
            TextEdit::Insert(c) => {
                let at = self.byte_at(self.cursor);
                self.text.insert(at, *c);
                self.cursor += 1;
            }
            TextEdit::Backspace if self.cursor > 0 => {
                let at = self.byte_at(self.cursor - 1);
                self.text.remove(at);
                self.cursor -= 1;
            }
            TextEdit::Delete if self.cursor < len => {
                let at = self.byte_at(self.cursor);
                self.text.remove(at);
            }
            TextEdit::Left => self.cursor = self.cursor.saturating_sub(1),
            TextEdit::Right => self.cursor = (self.cursor + 1).min(len),
            TextEdit::Home => self.cursor = 0,
            TextEdit::End => self.cursor = len,
            TextEdit::Clear => {
                self.text.clear();
                self.cursor = 0;
            }
            _ => {}
        }
    }
}

/// A key typed into a line input, or what ends it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TextEdit {
    Insert(char),
    Backspace,
    Delete,
    Left,
    Right,
    Home,
    End,
    /// Complete the command name (palette only).
    Complete,
    /// Run what was typed.
    Submit,
    /// Clear the line (ctrl-u, as in shells and readline).
    Clear,
    /// Leave without running anything.
    Cancel,
}

/// What a prompt's typed text becomes when submitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptPurpose {
    EditStep,
    InsertStep,
    InsertStepBefore,
    ToggleFact,
    MoveObject,
    Seek,
}

impl PromptPurpose {
    /// The question shown before the input.
    pub fn label(self) -> &'static str {
        match self {
            PromptPurpose::EditStep => "edit step",
            PromptPurpose::InsertStep => "insert step after",
            PromptPurpose::InsertStepBefore => "insert step before",
            PromptPurpose::ToggleFact => "toggle fact",
            PromptPurpose::MoveObject => "move object (object spot)",
            PromptPurpose::Seek => "seek to (seconds)",
        }
    }
}

/// A yes/no question the operator must answer before anything else happens.
#[derive(Debug, Clone, PartialEq)]
pub enum Question {
    /// Quit although something is unsaved or the robot moves.
    Quit { reason: String },
    /// After a stop: plan and run the actions that make the kitchen safe.
    SafeShutdown,
    /// No recogniser exists for this state: has the food reached it?
    ConfirmState { target: String, reason: String },
    /// An action failed: re-plan from the observed state?
    ReplanAfterFailure { reason: String },
    /// The world shown may not be the kitchen's (the journal lost events, an action's
    /// outcome is unknown): plan the safe shutdown from it?
    Doubt { why: String },
    /// Convert again, replacing a sequence that has edits or a plan that has run.
    Reconvert { why: String },
    /// Plan from step 1, which starts the kitchen again from the scene, although
    /// actions of the plan have run.
    PlanFromStart { done: usize },
    /// Move the label of `state` from `from` to `to` seconds (one change per state and
    /// recording).
    MoveLabel { state: String, from: f64, to: f64 },
}

impl Question {
    /// The text of the question.
    pub fn text(&self) -> String {
        match self {
            Question::Quit { reason } => format!("{reason}. Quit anyway?"),
            Question::SafeShutdown => {
                "Stopped. Plan and run the safe shutdown (burners off, tap closed, hands free)?"
                    .to_string()
            }
            Question::ConfirmState { target, reason } => {
                format!("{reason}. Has the food reached `{target}`?")
            }
            Question::ReplanAfterFailure { reason } => {
                format!("{reason}. Re-plan from the observed state?")
            }
            Question::Doubt { why } => format!(
                "{why}. Plan the safe shutdown from the world shown? Otherwise check the kitchen, \
                 correct the world and accept-world"
            ),
            Question::Reconvert { why } => {
                format!("{why}. Convert again and replace the sequence (undo brings it back)?")
            }
            Question::PlanFromStart { done } => format!(
                "{done} action{} of this plan ran. Planning from step 1 starts the kitchen \
                 again from the scene; replan-from-state goes on from where it is. Plan from \
                 step 1 anyway?",
                if *done == 1 { "" } else { "s" }
            ),
            Question::MoveLabel { state, from, to } => format!(
                "`{state}` is labelled at {from:.2} s (one change per state and recording). \
                 Move the label to {to:.2} s?"
            ),
        }
    }
}

/// What covers the screen on top of the panes.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Overlay {
    #[default]
    None,
    Help,
    Palette(LineInput),
    Prompt {
        purpose: PromptPurpose,
        input: LineInput,
    },
    Confirm(Question),
    /// A text shown in full, wrapped and scrolled: a step, a log entry, a message.
    Detail(Detail),
}

/// What the detail view shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detail {
    pub title: String,
    pub text: String,
    /// The first line shown (of the wrapped text).
    pub scroll: usize,
}

/// The progress of a piece of slow work.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "kebab-case", tag = "status", content = "detail")]
pub enum WorkStatus {
    #[default]
    NotStarted,
    Running,
    Done,
    Failed(String),
}

/// One line of the recipe text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecipeLine {
    /// The section number, for lines that are not blank.
    pub section: Option<usize>,
    pub text: String,
}

/// The recipe pane's data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecipeView {
    pub title: String,
    pub lines: Vec<RecipeLine>,
}

impl RecipeView {
    /// Splits a recipe text into lines, numbering every non-blank one.
    pub fn from_text(title: &str, text: &str) -> Self {
        let mut section = 0;
        let lines = text
            .lines()
            .map(|line| {
                let blank = line.trim().is_empty();
                if !blank {
                    section += 1;
                }
                RecipeLine {
                    section: (!blank).then_some(section),
                    text: line.trim_end().to_string(),
                }
            })
            .collect();
        RecipeView {
            title: title.to_string(),
            lines,
        }
    }

    /// The whole text back, as the converter reads it.
    pub fn text(&self) -> String {
        let mut text = String::new();
        for line in &self.lines {
            text.push_str(&line.text);
            text.push('\n');
        }
        text
    }
}

/// One attempt of the converter and what was wrong with its reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Attempt {
    pub errors: Vec<String>,
}

/// The conversion pane's data, apart from the sequence itself.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConversionView {
    pub status: WorkStatus,
    pub backend: String,
    pub model: String,
    pub attempts: Vec<Attempt>,
    pub warnings: Vec<String>,
}

/// One cooking-function call of the sequence, as the operator sees and edits it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SequenceStep {
    /// The call in text form, e.g. `heat(butter, melted-butter)`.
    pub call: String,
    /// The recipe section the call came from, when known (1-based).
    pub section: Option<usize>,
    /// What is wrong with the call, from live validation.
    pub problem: Option<String>,
}

/// The status of one planned action.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActionStatus {
    #[default]
    Waiting,
    Running,
    Done,
    Failed,
}

/// One planned action.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanAction {
    /// The ground action, e.g. `(hold butter arm1 kitchen)`.
    pub action: GroundAction,
    /// True when the planner filled it in; false when it realises the step's function.
    pub filled_in: bool,
    pub status: ActionStatus,
}

/// One planned step: a function and the actions that reach its goal.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanStep {
    /// The function call, or `end` for the end condition.
    pub function: String,
    pub actions: Vec<PlanAction>,
    /// The true facts after the step, in PDDL form.
    pub state_after: Vec<String>,
    /// Why the step has no plan, when it has none.
    pub explanation: Option<String>,
}

/// The status of a step, derived from its actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepStatus {
    Waiting,
    Running,
    Done,
    Failed,
    Unplanned,
}

impl PlanStep {
    /// Done when every action is, failed or running when one is, else waiting.
    pub fn status(&self) -> StepStatus {
        if self.explanation.is_some() {
            StepStatus::Unplanned
        } else if self
            .actions
            .iter()
            .any(|a| a.status == ActionStatus::Failed)
        {
            StepStatus::Failed
        } else if self.actions.iter().all(|a| a.status == ActionStatus::Done) {
            StepStatus::Done
        } else if self
            .actions
            .iter()
            .any(|a| matches!(a.status, ActionStatus::Running | ActionStatus::Done))
        {
            StepStatus::Running
        } else {
            StepStatus::Waiting
        }
    }
}

/// The plan pane's data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanView {
    pub mode: PlanMode,
    pub status: WorkStatus,
    pub steps: Vec<PlanStep>,
    /// The facts before the first step.
    pub initial_state: Vec<String>,
    /// True when the sequence, the mode or the world changed since the plan was made.
    pub stale: bool,
    /// The step that is the safe shutdown, when one was planned.
    pub safe_shutdown_step: Option<usize>,
}

impl PlanView {
    /// The next action to run or the running one: (step, action) indices.
    pub fn current(&self) -> Option<(usize, usize)> {
        self.steps.iter().enumerate().find_map(|(s, step)| {
            step.actions
                .iter()
                .position(|a| a.status != ActionStatus::Done)
                .map(|a| (s, a))
        })
    }

    /// The action at (step, action).
    pub fn action(&self, at: (usize, usize)) -> Option<&PlanAction> {
        self.steps.get(at.0)?.actions.get(at.1)
    }

    /// Number of actions in the plan.
    pub fn total_actions(&self) -> usize {
        self.steps.iter().map(|s| s.actions.len()).sum()
    }
}

/// The world state pane's data: the true facts and what the last step changed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WorldView {
    pub facts: BTreeSet<String>,
    /// The facts before the last step (or edit), to mark what changed.
    pub before: BTreeSet<String>,
    /// True when the operator edited the state since the last plan.
    pub edited: bool,
    /// Why the facts may not be the kitchen's; until the operator accepts the world,
    /// only the safe shutdown may be planned and run.
    pub doubt: Option<String>,
}

impl WorldView {
    /// Facts that are true now and were not before the last step.
    pub fn added(&self) -> impl Iterator<Item = &String> {
        self.facts.difference(&self.before)
    }

    /// Facts that were true before the last step and are not now.
    pub fn removed(&self) -> impl Iterator<Item = &String> {
        self.before.difference(&self.facts)
    }

    /// Replaces the facts, remembering the old ones as the "before" of the marks.
    pub fn advance(&mut self, facts: impl IntoIterator<Item = String>) {
        self.before = std::mem::take(&mut self.facts);
        self.facts = facts.into_iter().collect();
    }
}

/// A fresh generation number for a [`Picture`], unique in this process.
pub(crate) fn next_picture_generation() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// A small RGB picture (a gazing-area crop or a recorded frame).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Picture {
    pub width: u32,
    pub height: u32,
    /// Row-major RGB bytes, `width * height * 3` of them.
    pub rgb: Vec<u8>,
    /// Changes whenever the picture does, so drawing can cache its encoding.
    pub generation: u64,
}

/// The recognition pane's data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecognitionView {
    /// The action being watched, e.g. `(heat butter frying-pan melted-butter)`.
    pub target: Option<GroundAction>,
    pub encoder: String,
    pub probe: Option<String>,
    pub threshold: f64,
    /// (seconds, p(post-change)) samples, oldest first.
    pub samples: VecDeque<(f64, f64)>,
    /// The samples whose frames did not count towards the change (they looked unlike
    /// the probe's training frames), oldest first: drawn apart on the chart so that a
    /// rise the detector ignored reads as ignored.
    pub not_counted: VecDeque<(f64, f64)>,
    /// When the detector decided the change happened.
    pub change_at: Option<f64>,
    /// Frames recognised per second of wall time.
    pub fps: f64,
    /// Frames per second of the watched camera's own time.
    pub camera_fps: f64,
    /// The newest picture of the watched view (or of the view the operator is asked
    /// to judge by eye).
    pub crop: Option<Arc<Picture>>,
    /// The (seconds, p) sample whose frame declared the change.
    pub trigger: Option<(f64, f64)>,
    /// Since when (seconds) the watched view has looked unlike anything the probe
    /// was trained on, so that its frames are not counted; `None` while it looks
    /// familiar.
    pub unfamiliar_since: Option<f64>,
    /// The timed wait of the running step, while it runs.
    pub timer: Option<TimerView>,
    /// The state whose probe is being retrained, while it is.
    pub retraining: Option<String>,
    /// The action watched before, once its step is done.
    pub last_target: Option<GroundAction>,
}

impl RecognitionView {
    /// The most samples kept for the chart.
    pub(crate) const MAX_SAMPLES: usize = 2400;

    /// Adds a sample, and whether its frame counted towards the change; drops the
    /// oldest beyond [`Self::MAX_SAMPLES`].
    pub fn push(&mut self, t: f64, p: f64, counted: bool) {
        if self.samples.len() == Self::MAX_SAMPLES
            && let Some((dropped, _)) = self.samples.pop_front()
        {
            while self
                .not_counted
                .front()
                .is_some_and(|&(at, _)| at <= dropped)
            {
                self.not_counted.pop_front();
            }
        }
        let sample = (t, p.clamp(0.0, 1.0));
        self.samples.push_back(sample);
        if !counted {
            self.not_counted.push_back(sample);
        }
    }

    /// Forgets the curve, for a new watch.
    pub fn clear_samples(&mut self) {
        self.samples.clear();
        self.not_counted.clear();
    }
}

/// Seconds as a countdown reads them: `2:05`, `0:09`, `1:02:05`.
pub(crate) fn clock_text(seconds: f64) -> String {
    let total = seconds.max(0.0).ceil() as u64;
    let (h, m, s) = (total / 3600, total / 60 % 60, total % 60);
    if h > 0 {
        format!("{h}:{m:02}:{s:02}")
    } else {
        format!("{m}:{s:02}")
    }
}

/// A step that ends after a set time (`boil(broccoli, three-minutes)`), as the
/// countdown shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct TimerView {
    /// The action that waits, e.g. `(boil broccoli pot three-minutes)`.
    pub target: String,
    /// The wait's length in seconds.
    pub seconds: f64,
    /// When it ends, in seconds of the kitchen's clock.
    pub until: f64,
}

impl TimerView {
    /// Seconds left at `now` (never below zero).
    pub fn left(&self, now: f64) -> f64 {
        (self.until - now).max(0.0)
    }
}

/// The robot connection as the status bar shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Connection {
    /// Before the first approval: the kitchen is started on demand.
    #[default]
    NotStarted,
    Disconnected,
    Connecting,
    Connected,
}

/// The robot as the console knows it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotView {
    pub backend: String,
    pub connection: Connection,
    /// True while an action runs.
    pub moving: bool,
}

/// How approved actions run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExecMode {
    /// Each action waits for the operator's approval.
    #[default]
    Manual,
    /// The rest of the current step is approved.
    Step,
    /// Actions run without asking until a step that waits on the food.
    Auto,
    /// The robot was told to stop and has not acknowledged it: nothing can be approved.
    Stopping,
    /// Stopped: nothing runs until the operator approves again.
    Stopped,
}

impl ExecMode {
    /// The mode's name for the status bar.
    pub fn name(self) -> &'static str {
        match self {
            ExecMode::Manual => "manual",
            ExecMode::Step => "step",
            ExecMode::Auto => "auto",
            ExecMode::Stopping => "STOPPING",
            ExecMode::Stopped => "STOPPED",
        }
    }
}

/// How serious a log line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// One line of the log pane.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEntry {
    pub at: f64,
    pub level: Level,
    pub text: String,
}

/// One labelled change on a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct TimelineLabel {
    pub state: String,
    pub at: f64,
}

/// The labelling screen's data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LabellingView {
    pub recording: String,
    pub duration: f64,
    pub fps: f64,
    pub cursor: f64,
    pub playing: bool,
    pub speed: f64,
    /// The states this recording can be labelled with; `current_state` indexes it.
    pub states: Vec<String>,
    pub current_state: usize,
    pub labels: Vec<TimelineLabel>,
    /// (seconds, p) of a probe over the recording, when one exists.
    pub confidence: Vec<(f64, f64)>,
    pub frame: Option<Arc<Picture>>,
    /// The time (seconds into the recording) of `frame`; it trails `cursor` while
    /// the frame at the cursor is being decoded.
    pub frame_at: Option<f64>,
}

impl LabellingView {
    /// Puts the label of `state` at `at`, or removes it when `at` is none; a state has
    /// one label at most. Returns where its label was before.
    pub(crate) fn set_label(&mut self, state: &str, at: Option<f64>) -> Option<f64> {
        let before = self.labels.iter().find(|l| l.state == state).map(|l| l.at);
        self.labels.retain(|l| l.state != state);
        if let Some(at) = at {
            self.labels.push(TimelineLabel {
                state: state.to_string(),
                at,
            });
        }
        before
    }

    /// The state being labelled.
    pub fn state(&self) -> Option<&str> {
        self.states.get(self.current_state).map(String::as_str)
    }

    /// One frame's length in seconds.
    pub(crate) fn frame_step(&self) -> f64 {
        if self.fps > 0.0 { 1.0 / self.fps } else { 0.1 }
    }
}

/// The session as the status bar shows it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SessionView {
    pub name: String,
    pub dir: Option<PathBuf>,
    /// True when the sequence, the planning mode or an edit of the world differs from
    /// what the session has saved; [`App::update`](super::App::update) keeps it so.
    pub unsaved: bool,
    /// What the session has saved, as last read or written.
    pub saved: SavedBaseline,
    /// The probes `session.toml` names under `[probes]`, for the retrain command.
    pub probes: Vec<ProbeEntry>,
}

/// What a save would change on disk, as the session last saved it: the calls, the
/// planning mode and the operator's edit of the world (none when there is none).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SavedBaseline {
    pub calls: Vec<String>,
    pub mode: PlanMode,
    pub world: Option<Vec<String>>,
}

/// One `[probes]` entry of the session: the key the retrain command takes, the state
/// the probe file was trained on (recordings made elsewhere label it so) and whose state
/// it is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ProbeEntry {
    /// The `[probes]` key: the state as the cooking functions name it (`melt`).
    pub key: String,
    /// The state the probe file was trained on (`melted-butter`); none while the file
    /// is missing or unreadable.
    pub trained_state: Option<String>,
    /// The ingredients whose state the probe recognises (empty when not known).
    pub ingredients: Vec<String>,
}

/// Everything the console shows. Only [`App::update`](super::App::update) changes it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AppState {
    pub screen: Screen,
    pub focus: Pane,
    pub zoomed: bool,
    pub show_log: bool,
    pub overlay: Overlay,
    pub session: SessionView,
    pub recipe: RecipeView,
    pub conversion: ConversionView,
    pub sequence: Vec<SequenceStep>,
    /// The selected step of the sequence and the plan (0-based).
    pub selected_step: usize,
    pub plan: PlanView,
    pub world: WorldView,
    pub selected_fact: usize,
    pub recipe_scroll: usize,
    pub log_scroll: usize,
    pub help_scroll: usize,
    pub recognition: RecognitionView,
    pub robot: RobotView,
    pub exec: ExecMode,
    pub log: Vec<LogEntry>,
    pub labelling: Option<LabellingView>,
    /// The kitchen clock's seconds at the last update, for countdowns.
    pub now: f64,
    /// A one-line message for the status bar (the last error or confirmation).
    pub message: Option<(Level, String)>,
    /// True once the application should end.
    pub quit: bool,
    /// Bumped on every change, so drivers redraw only when it moved.
    pub revision: u64,
}

impl AppState {
    /// The panes the focus cycles through.
    pub(crate) fn focusable_panes(&self) -> Vec<Pane> {
        Pane::ORDER
            .into_iter()
            .filter(|p| *p != Pane::Log || self.show_log)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_input_edits_at_the_cursor_with_multibyte_text() {
        let mut input = LineInput::with_text("pöur");
        input.edit(&TextEdit::Left);
        input.edit(&TextEdit::Backspace);
        input.edit(&TextEdit::Insert('x'));
        assert_eq!(input.text, "pöxr");
        input.edit(&TextEdit::Home);
        input.edit(&TextEdit::Delete);
        assert_eq!(input.text, "öxr");
        assert_eq!(input.cursor, 0);
    }

    #[test]
    fn clear_empties_the_line_and_puts_the_cursor_at_its_start() {
        let mut input = LineInput::with_text("heat(butter, melt)");
        input.edit(&TextEdit::Clear);
        assert_eq!((input.text.as_str(), input.cursor), ("", 0));
        input.edit(&TextEdit::Insert('p'));
        assert_eq!(input.text, "p");
    }

    #[test]
    fn the_chart_forgets_not_counted_samples_with_the_samples_they_belong_to() {
        let mut r = RecognitionView::default();
        for i in 0..RecognitionView::MAX_SAMPLES + 3 {
            // Frames 1 and 2 and the newest were unlike the training frames.
            let counted = !matches!(i, 1 | 2) && i != RecognitionView::MAX_SAMPLES + 2;
            r.push(i as f64, 2.0, counted);
        }
        assert_eq!(r.samples.len(), RecognitionView::MAX_SAMPLES);
        assert_eq!(r.samples.front(), Some(&(3.0, 1.0)));
        let newest = (RecognitionView::MAX_SAMPLES + 2) as f64;
        assert_eq!(Vec::from(r.not_counted.clone()), [(newest, 1.0)]);
        r.clear_samples();
        assert!(r.samples.is_empty() && r.not_counted.is_empty());
    }

    #[test]
    fn recipe_sections_number_only_non_blank_lines() {
        let recipe = RecipeView::from_text("t", "Melt butter.\n\nCrack the egg.\n");
        let sections: Vec<_> = recipe.lines.iter().map(|l| l.section).collect();
        assert_eq!(sections, [Some(1), None, Some(2)]);
    }

    #[test]
    fn step_status_follows_its_actions() {
        let action = |status| PlanAction {
            action: GroundAction::new("a", &[] as &[&str]),
            filled_in: false,
            status,
        };
        let mut step = PlanStep {
            function: "f".into(),
            actions: vec![action(ActionStatus::Done), action(ActionStatus::Waiting)],
            state_after: vec![],
            explanation: None,
        };
        assert_eq!(step.status(), StepStatus::Running);
        step.actions[1].status = ActionStatus::Done;
        assert_eq!(step.status(), StepStatus::Done);
        step.actions[0].status = ActionStatus::Failed;
        assert_eq!(step.status(), StepStatus::Failed);
    }
}
