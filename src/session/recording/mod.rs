//! MCAP recordings of camera timelines.
//!
//! [`RecordingWriter`] writes ROS 2 bags: `sensor_msgs/msg/CompressedImage` (or `Image`)
//! messages in CDR, zstd or lz4 chunks with message and chunk indexes, a summary section,
//! and souschef's labels as a metadata record; the file appears under its final name only
//! once it is complete. [`RecordingReader`] opens any ROS 2 MCAP bag, lists its topics,
//! iterates a time window, seeks through the chunk indexes, and reads a truncated or
//! damaged file up to the damage, reporting where it is.

mod reader;
mod relabel;
mod writer;

pub use reader::{Frames, RecordingReader, TopicInfo};

pub use relabel::rewrite_labels;
pub use writer::{ChunkCompression, RecordingOptions, RecordingWriter, partial_path};

use std::path::PathBuf;

/// Name of the metadata record that mirrors a recording's labels.
pub(crate) const LABELS_METADATA: &str = "souschef.labels";
/// Key of the labels (a JSON array) inside [`LABELS_METADATA`].
pub(crate) const LABELS_KEY: &str = "labels";
/// Prefix of the `library` header field of recordings written by souschef.
pub(crate) const LIBRARY_PREFIX: &str = "souschef";

/// What can go wrong reading or writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be opened, read, written or renamed.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path}: not an MCAP file (bad magic bytes at byte 0)")]
    NotMcap {
        /// File concerned.
        path: PathBuf,
    },
    /// The mcap library refused a record.
    #[error("{path}: {context}: {source}")]
    Mcap {
        /// File concerned.
        path: PathBuf,
        /// What was being done, and where.
        context: String,
        /// Library error.
        source: mcap::McapError,
    },
    /// A chunk could not be read back (bad CRC, bad compression, cut short).
    #[error("{path}: chunk at byte {offset}: {reason}")]
    Chunk {
        /// File concerned.
        path: PathBuf,
        /// Offset of the chunk record.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// No channel carries this topic.
    #[error("{path}: no topic `{topic}` (topics: {known})")]
    UnknownTopic {
        /// File concerned.
        path: PathBuf,
        /// Topic asked for.
        topic: String,
        /// Topics present, comma separated.
        known: String,
    },
    /// The topic's schema is not an image type souschef reads.
    #[error(
        "{path}: topic `{topic}` has schema `{schema}` ({encoding}), which is not an image type souschef reads (sensor_msgs/msg/CompressedImage and sensor_msgs/msg/Image in cdr, foxglove.CompressedImage in protobuf or json)"
    )]
    UnsupportedSchema {
        /// File concerned.
        path: PathBuf,
        /// Topic asked for.
        topic: String,
        /// Schema name.
        schema: String,
        /// Message encoding.
        encoding: String,
    },
    /// One message could not be decoded.
    #[error("{path}: message on `{topic}` logged at {log_time_ns} ns: {reason}")]
    BadMessage {
        /// File concerned.
        path: PathBuf,
        /// Topic of the message.
        topic: String,
        /// Its log time.
        log_time_ns: u64,
        /// What is wrong.
        reason: String,
    },
    /// A value passed to the writer cannot be recorded.
    #[error("{path}: {reason}")]
    Invalid {
        /// File concerned.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The labels metadata record is not a valid label list.
    #[error("{path}: labels metadata record `{LABELS_METADATA}`: {reason}")]
    Labels {
        /// File concerned.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// A problem found while opening a recording that did not stop it from being read.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct RecordingWarning {
    /// Byte offset of the damage, when known.
    pub offset: Option<u64>,
    /// What is wrong and what was done about it.
    pub message: String,
}

impl std::fmt::Display for RecordingWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.offset {
            Some(offset) => write!(f, "at byte {offset}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// Converts seconds from a recording's start to an absolute log time in nanoseconds.
pub(crate) fn log_time_at(start_ns: u64, seconds: f64) -> u64 {
    let offset = (seconds.max(0.0) * 1e9).round();
    start_ns.saturating_add(offset as u64)
}
