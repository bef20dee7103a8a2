//! What an operator keeps: the session directory, MCAP recordings of ROS 2 images, the
//! state-change labels and the crash-safe journal of everything that happened.
//!
//! `directory` is the session directory and its `session.toml`; `journal` the append-only
//! log replayed after a crash; `recording` reads and writes camera timelines as ROS 2 bags (`ros2` holds the CDR
//! layouts, `image` the decoded frames); `labels` keeps the state-change annotations that
//! train the recognisers; `fs` holds the durable writes every file here goes through.

pub mod directory;
pub mod foxglove;
pub mod fs;
pub mod image;
pub mod journal;
pub mod labelling;
pub mod labels;
pub mod recording;
pub mod ros2;

pub use directory::{
    Finding, SceneRef, Session, SessionConfig, SessionError, Severity, ViewConfig,
};
