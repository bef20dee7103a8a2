//! What an operator keeps: the session directory, MCAP recordings of ROS 2 images, the
//! state-change labels and the crash-safe journal of everything that happened.
//!
//! `directory` is the session directory and its `session.toml`; `loader` reads a session
//! as every driver opens it (recipe, scene, probes resolved and checked); `journal` the append-only
//! log replayed after a crash; `recording` reads and writes camera timelines as ROS 2 bags (`ros2` holds the CDR
//! layouts, `image` the decoded frames); `labels` keeps the state-change annotations that
//! train the recognisers; `scaffold` makes what a new session holds (its scene, its
//! bundled probes); `fs` holds the durable writes every file here goes through.

pub mod directory;
pub mod foxglove;
pub mod fs;
pub mod image;
pub mod journal;
pub mod labelling;
pub mod labels;
pub mod loader;
pub mod recording;
pub mod ros2;
pub mod scaffold;

pub use directory::{
    Finding, SceneRef, Session, SessionConfig, SessionError, Severity, ViewConfig,
};

pub use loader::{LoadError, LoadedSession, ProbeReader, ProbeStatus, SessionScene};
