//! The runtime carries out the [`Effect`]s of [`App::update`](super::App::update): slow
//! work (conversion, planning, recordings, training) on tokio's blocking pool, robot I/O
//! through the [`Services`] it is given, and every result back as a [`Report`] through
//! the one application channel. The console and the headless runner share it.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};

use super::effect::{
    Converted, Effect, Event, Message, PlanRequest, Planned, Report, SavedSession,
};
use super::services::{Failure, ServiceError};
use super::state::{LabellingView, Picture, PlanStep};
use crate::robot::GroundAction;

/// The sending end of the application channel, for background work to report back.
#[derive(Debug, Clone)]
pub struct Reporter {
    tx: UnboundedSender<Message>,
}

impl Reporter {
    /// Sends a report; a closed channel means the application ended, which is fine.
    pub fn report(&self, report: Report) {
        let _ = self.tx.send(Message::Report(report));
    }

    /// Sends any message (e.g. a command from a timer).
    pub fn send(&self, message: Message) {
        let _ = self.tx.send(message);
    }
}

/// A new application channel.
pub fn channel() -> (Reporter, UnboundedReceiver<Message>) {
    let (tx, rx) = unbounded_channel();
    (Reporter { tx }, rx)
}

/// What the application needs from the kitchen, the robot and the session. Blocking
/// methods run on the blocking pool; `execute`, `stop` and `confirm_change` must return
/// quickly and report progress through the reporter.
pub trait Services: Send + Sync + 'static {
    /// Converts a recipe into a function sequence.
    fn convert(&self, recipe: &str) -> Result<Converted, ServiceError>;
    /// Plans the request.
    fn plan(&self, request: &PlanRequest) -> Result<Planned, ServiceError>;
    /// Plans the actions that make the kitchen safe from these facts.
    fn plan_safe_shutdown(&self, start: &[String]) -> Result<PlanStep, ServiceError>;
    /// Starts an approved action; reports started, done or failed.
    fn execute(&self, step: usize, action: usize, ground: &GroundAction, reports: Reporter);
    /// Stops the robot now; reports `Stopped`.
    fn stop(&self, reports: Reporter);
    /// The operator confirmed the awaited food state of the running action.
    fn confirm_change(&self, step: usize, action: usize, reports: Reporter);
    /// Labels a state change now in the current recording.
    fn mark_change(&self, at: f64) -> Result<String, ServiceError>;
    /// Retrains a probe from its labelled recordings.
    fn retrain(&self, state: &str) -> Result<String, ServiceError>;
    /// Saves the sequence, the planning mode and an edited world state, durably.
    fn save(&self, saved: &SavedSession) -> Result<String, ServiceError>;
    /// Opens a recording for labelling (`None`: the latest).
    fn open_recording(&self, name: Option<&str>) -> Result<LabellingView, ServiceError>;
    /// Decodes the open recording's frame at a time.
    fn load_frame(&self, at: f64) -> Result<Picture, ServiceError>;
    /// Writes or removes a label of the open recording, durably.
    fn write_label(&self, state: &str, at: f64, present: bool) -> Result<String, ServiceError>;
    /// Appends an event to the session journal.
    fn journal(&self, event: &Event) -> Result<(), ServiceError>;
}

/// Carries out effects against a [`Services`] implementation.
pub struct Runtime {
    services: Arc<dyn Services>,
    reporter: Reporter,
    latest_frame: Arc<AtomicU64>,
    /// The journal writer: events are appended (and fsynced) in order on their own
    /// thread, so that a key press never waits for the disk.
    journal: Option<JournalWriter>,
}

struct JournalWriter {
    events: std::sync::mpsc::Sender<Event>,
    thread: std::thread::JoinHandle<()>,
}

fn journal_writer(services: &Arc<dyn Services>, reporter: &Reporter) -> Option<JournalWriter> {
    let (events, inbox) = std::sync::mpsc::channel::<Event>();
    let services = Arc::clone(services);
    let reporter = reporter.clone();
    let thread = std::thread::Builder::new()
        .name("journal".into())
        .spawn(move || {
            for event in inbox {
                if let Err(error) = services.journal(&event) {
                    reporter.report(Report::Log {
                        error: true,
                        text: format!("journal: {error}"),
                    });
                }
            }
        })
        .ok()?;
    Some(JournalWriter { events, thread })
}

impl Drop for Runtime {
    /// Waits until every event sent is in the journal.
    fn drop(&mut self) {
        if let Some(writer) = self.journal.take() {
            drop(writer.events);
            let _ = writer.thread.join();
        }
    }
}

impl Runtime {
    /// A runtime reporting through `reporter`.
    pub fn new(services: Arc<dyn Services>, reporter: Reporter) -> Self {
        let journal = journal_writer(&services, &reporter);
        Runtime {
            services,
            reporter,
            latest_frame: Arc::new(AtomicU64::new(0)),
            journal,
        }
    }

    /// The reporter background work uses.
    pub fn reporter(&self) -> &Reporter {
        &self.reporter
    }

    fn blocking<F>(&self, work: F)
    where
        F: FnOnce(&dyn Services) -> Report + Send + 'static,
    {
        let services = Arc::clone(&self.services);
        let reporter = self.reporter.clone();
        tokio::task::spawn_blocking(move || reporter.report(work(services.as_ref())));
    }

    /// Starts one effect. Returns false for [`Effect::Quit`].
    pub fn run(&self, effect: Effect) -> bool {
        match effect {
            Effect::Convert { recipe } => {
                self.blocking(move |s| {
                    Report::Converted(s.convert(&recipe).map_err(Failure::from))
                });
            }
            Effect::Plan(request) => {
                self.blocking(move |s| Report::Planned(s.plan(&request).map_err(Failure::from)));
            }
            Effect::PlanSafeShutdown { start } => {
                self.blocking(move |s| {
                    Report::SafeShutdownPlanned(s.plan_safe_shutdown(&start).map_err(Failure::from))
                });
            }
            Effect::Execute {
                step,
                action,
                ground,
            } => {
                self.services
                    .execute(step, action, &ground, self.reporter.clone());
            }
            Effect::Stop => self.services.stop(self.reporter.clone()),
            Effect::ConfirmChange { step, action } => {
                self.services
                    .confirm_change(step, action, self.reporter.clone());
            }
            Effect::MarkChange { at } => {
                self.blocking(move |s| {
                    Report::LabelWritten(s.mark_change(at).map_err(Failure::from))
                });
            }
            Effect::Retrain { state } => {
                self.blocking(move |s| Report::Retrained(s.retrain(&state).map_err(Failure::from)));
            }
            Effect::Save(saved) => {
                self.blocking(move |s| Report::Saved(s.save(&saved).map_err(Failure::from)));
            }
            Effect::OpenRecording { name } => {
                self.blocking(move |s| {
                    Report::RecordingOpened(
                        s.open_recording(name.as_deref()).map_err(Failure::from),
                    )
                });
            }
            Effect::LoadFrame { at } => {
                // Latest wins: a frame asked for before a newer request is dropped.
                let ticket = self.latest_frame.fetch_add(1, Ordering::SeqCst) + 1;
                let latest = Arc::clone(&self.latest_frame);
                let services = Arc::clone(&self.services);
                let reporter = self.reporter.clone();
                tokio::task::spawn_blocking(move || {
                    if latest.load(Ordering::SeqCst) != ticket {
                        return;
                    }
                    match services.load_frame(at) {
                        Ok(picture) if latest.load(Ordering::SeqCst) == ticket => {
                            reporter.report(Report::Frame { at, picture });
                        }
                        Ok(_) => {}
                        Err(error) => reporter.report(Report::Log {
                            error: true,
                            text: error.to_string(),
                        }),
                    }
                });
            }
            Effect::WriteLabel { state, at, present } => {
                self.blocking(move |s| {
                    Report::LabelWritten(s.write_label(&state, at, present).map_err(Failure::from))
                });
            }
            Effect::Record(event) => {
                let event = match &self.journal {
                    Some(writer) => match writer.events.send(event) {
                        Ok(()) => return true,
                        Err(unsent) => unsent.0,
                    },
                    None => event,
                };
                if let Err(error) = self.services.journal(&event) {
                    self.reporter.report(Report::Log {
                        error: true,
                        text: format!("journal: {error}"),
                    });
                }
            }
            Effect::Quit => return false,
        }
        true
    }
}
