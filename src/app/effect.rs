//! What flows in and out of [`App::update`](super::App::update): messages in (commands,
//! typed text, reports of background work, ticks) and effects out (slow work for the
//! runtime to start). Reports carry plain view data, so the core modules' types stay
//! behind the runtime that calls them; a failure carries the service's typed error,
//! which the update renders as text where it shows it.

use serde::Serialize;

use super::command::{Command, PlanMode};
use super::services::Failure;
use super::state::{Connection, LabellingView, Picture, PlanStep, TextEdit};
use crate::robot::GroundAction;

/// Everything the application reacts to, through one channel.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// A named command from a key, the palette, a mouse click or a script.
    Command(Command),
    /// A key typed into the open prompt or palette.
    Text(TextEdit),
    /// The result of background work.
    Report(Report),
    /// Time passed (drives playback on the labelling screen).
    Tick,
}

impl From<Command> for Message {
    fn from(command: Command) -> Self {
        Message::Command(command)
    }
}

impl From<Report> for Message {
    fn from(report: Report) -> Self {
        Message::Report(report)
    }
}

/// A request to plan the sequence, or its rest.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The function calls of the whole sequence, in text form.
    pub calls: Vec<String>,
    pub mode: PlanMode,
    /// The first step to plan (0-based); the steps before it are kept.
    pub from_step: usize,
    /// The facts to start from; `None` starts from the scene's initial state.
    pub start: Option<Vec<String>>,
}

/// Slow work or I/O that the runtime carries out; results come back as [`Report`]s.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Convert the recipe text into a function sequence.
    Convert { recipe: String },
    /// Plan (part of) the sequence.
    Plan(PlanRequest),
    /// Plan the actions that make the kitchen safe from these facts.
    PlanSafeShutdown { start: Vec<String> },
    /// Send one approved action to the robot.
    Execute {
        step: usize,
        action: usize,
        ground: GroundAction,
    },
    /// Tell the robot to stop now.
    Stop,
    /// The operator confirmed that the awaited food state is reached.
    ConfirmChange { step: usize, action: usize },
    /// Add a state-change label at this time to the current recording.
    MarkChange { at: f64 },
    /// Retrain the probe of this state from its labelled recordings.
    Retrain { state: String },
    /// Save the sequence, the planning mode and an edited world state in the session.
    Save(SavedSession),
    /// Open a recording on the labelling screen (`None`: the latest).
    OpenRecording { name: Option<String> },
    /// Decode the recording's frame at this time.
    LoadFrame { at: f64 },
    /// Write (or remove, when `present` is false) a label of the open recording.
    WriteLabel {
        state: String,
        at: f64,
        present: bool,
    },
    /// Append an event to the session journal (and, headless, print it).
    Record(Event),
    /// End the application.
    Quit,
}

/// What the console saves in a session, and reads back when it opens.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SavedSession {
    /// The function calls of the sequence, in text form.
    pub calls: Vec<String>,
    /// The recipe section of each call, when known.
    pub sections: Vec<Option<usize>>,
    /// The planning mode.
    pub mode: PlanMode,
    /// The world state, when the operator edited it.
    pub world: Option<Vec<String>>,
    /// The backend and model that converted the recipe.
    pub backend: String,
    pub model: String,
}

/// A line of the application's journal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Seconds on the application clock.
    pub t: f64,
    /// What happened, e.g. `command`, `action-done`, `plan`.
    pub event: String,
    /// Details as JSON.
    pub detail: serde_json::Value,
}

/// The result of a conversion, as the console shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Converted {
    pub backend: String,
    pub model: String,
    /// Each call with the recipe section it came from, when known.
    pub calls: Vec<(String, Option<usize>)>,
    /// Per attempt, what was wrong with the reply.
    pub attempts: Vec<Vec<String>>,
    pub warnings: Vec<String>,
}

/// The result of planning, as the console shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    pub mode: PlanMode,
    /// The first step these steps replace (0-based).
    pub from_step: usize,
    pub steps: Vec<PlanStep>,
    /// The facts before `steps[0]`.
    pub initial_state: Vec<String>,
}

/// Background results and robot events.
#[derive(Debug, Clone, PartialEq)]
pub enum Report {
    Converted(Result<Converted, Failure>),
    Planned(Result<Planned, Failure>),
    /// The safe-shutdown plan, to run as one step.
    SafeShutdownPlanned(Result<PlanStep, Failure>),
    ActionStarted {
        step: usize,
        action: usize,
    },
    /// The action completed; `facts` is the world state the robot's confirmation leads to.
    ActionDone {
        step: usize,
        action: usize,
        facts: Vec<String>,
    },
    ActionFailed {
        step: usize,
        action: usize,
        reason: String,
    },
    /// The robot acknowledged the stop; `facts` is the world as it is after it (what the
    /// robot completed before the stop reached it included), when a kitchen ran.
    Stopped {
        facts: Option<Vec<String>>,
    },
    Connection(Connection),
    /// The running action waits on a food state that has no recogniser.
    NeedsConfirmation {
        target: String,
        reason: String,
    },
    /// The recogniser started watching the running action.
    Watching {
        target: GroundAction,
        encoder: String,
        probe: Option<String>,
        threshold: f64,
    },
    /// One recognition result: `t` is its frame's time on the kitchen clock, `fps` the
    /// frames recognised per second, `camera_fps` the camera's own rate.
    Confidence {
        t: f64,
        p: f64,
        /// Whether the frame looked like the probe's training frames (see
        /// [`crate::vision::familiarity`]); one that did not was not counted.
        familiar: bool,
        fps: f64,
        camera_fps: f64,
    },
    /// The running action waits `seconds`, until `until` on the kitchen clock.
    Timing {
        target: String,
        seconds: f64,
        until: f64,
    },
    /// The newest gazing-area crop.
    Crop(Picture),
    /// The detector decided the change happened at `t`, the time of the frame that
    /// declared it.
    ChangeDetected {
        t: f64,
    },
    RecordingOpened(Result<LabellingView, Failure>),
    /// The recording's frame at `at` seconds, decoded for the labelling desk.
    Frame {
        at: f64,
        picture: Picture,
    },
    /// A label was written (or removed) on disk.
    LabelWritten(Result<String, Failure>),
    Saved(Result<String, Failure>),
    Retrained(Result<String, Failure>),
    /// A note for the log.
    Log {
        error: bool,
        text: String,
    },
}
