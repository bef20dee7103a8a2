//! The application core shared by the console, the headless runner and the CLI.
//!
//! One [`Command`] language names everything the operator can do; [`App`] owns the
//! [`AppState`] and turns each [`Message`] (a command, typed text, a background report
//! or a tick) into state changes and [`Effect`]s; the [`runtime`] carries the effects out
//! on tokio tasks and worker threads and sends their results back as reports through
//! one channel. Time comes from an injectable [`Clock`], so a test runs a timed step
//! without waiting it out.

pub mod clock;
pub mod command;
pub mod effect;
pub mod execution;
pub mod executor;
pub mod labelling;
pub mod recognition;
pub mod resume;
pub mod retrain;
pub mod runtime;
pub mod saved;
pub mod screen_feed;
pub mod services;
pub mod state;
pub mod update;
pub mod world;

pub use clock::{Clock, ManualClock, SystemClock};
pub use command::{Command, Pane, PlanMode};
pub use effect::{Effect, Message, Report};
pub use state::AppState;
pub use update::App;
