//! Labelling a recording: what `souschef label` and the console's labelling screen both
//! call. The label is saved (synced) in the labels file before this returns; for a
//! recording souschef wrote it is then mirrored into the recording's metadata too.

use std::path::{Path, PathBuf};

use super::directory::{LABELS_FILE, RECORDINGS_DIR, SESSION_FILE};
use super::labels::{Label, LabelError, LabelSet, LabelSource};
use super::recording::{self, RecordingError, RecordingReader};

/// A label to add.
#[derive(Debug, Clone)]
pub struct LabelRequest<'a> {
    /// The recording.
    pub recording: &'a Path,
    /// The state reached.
    pub state: &'a str,
    /// Seconds from the recording's first message.
    pub at_s: f64,
    /// Camera topic; by default the recording's only image topic.
    pub topic: Option<&'a str>,
    /// Who makes the label.
    pub source: LabelSource,
    /// Labels file to use instead of the session's (or the one beside the recording).
    pub labels_file: Option<&'a Path>,
}

/// Whether the label also went into the recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mirror {
    /// The recording's labels metadata now holds it.
    Written,
    /// The recording was not written by souschef; it is left untouched.
    NotSouschef,
    /// Rewriting the recording failed; the labels file still holds the label.
    Failed(String),
}

/// What labelling did.
#[derive(Debug, Clone)]
pub struct LabelOutcome {
    /// The label saved.
    pub label: Label,
    /// The label it replaced (same recording, topic and state).
    pub replaced: Option<Label>,
    /// The labels file written.
    pub labels_file: PathBuf,
    /// Whether the recording carries it too.
    pub mirror: Mirror,
}

/// Why a label could not be made.
#[derive(Debug, thiserror::Error)]
pub enum LabellingError {
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The labels file could not be read or written.
    #[error(transparent)]
    Labels(#[from] LabelError),
    /// The request does not fit the recording.
    #[error("{field}: {reason}")]
    Invalid {
        /// The offending argument (`--at`, `--topic`, `--state`).
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// The labels file for a recording and the name labels give the recording: the
/// session's `labels.toml` and `recordings/NAME.mcap` when the recording lies in a
/// session's `recordings/`, otherwise a `labels.toml` beside it and its file name.
pub fn labels_location(recording: &Path) -> (PathBuf, String) {
    let file = recording
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let parent = recording.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(parent) = parent
        && parent.file_name().is_some_and(|n| n == RECORDINGS_DIR)
        && let Some(session) = parent.parent()
        && session.join(SESSION_FILE).is_file()
    {
        return (
            session.join(LABELS_FILE),
            format!("{RECORDINGS_DIR}/{file}"),
        );
    }
    let dir = parent.unwrap_or(Path::new("."));
    (dir.join(LABELS_FILE), file)
}

/// Adds a state-change label to a recording; returns once it is on disk.
pub fn label_recording(request: &LabelRequest<'_>) -> Result<LabelOutcome, LabellingError> {
    let reader = RecordingReader::open(request.recording)?;
    let image_topics: Vec<String> = reader
        .topics()
        .into_iter()
        .filter(|t| t.is_image)
        .map(|t| t.name)
        .collect();
    let topic = match request.topic {
        Some(topic) => {
            if !image_topics.iter().any(|t| t == topic) {
                return Err(LabellingError::Invalid {
                    field: "--topic",
                    reason: format!(
                        "`{topic}` is not an image topic of {} (image topics: {})",
                        request.recording.display(),
                        list(&image_topics)
                    ),
                });
            }
            topic.to_string()
        }
        None => match image_topics.as_slice() {
            [only] => only.clone(),
            _ => {
                return Err(LabellingError::Invalid {
                    field: "--topic",
                    reason: format!(
                        "{} has {} image topics ({}); say which",
                        request.recording.display(),
                        image_topics.len(),
                        list(&image_topics)
                    ),
                });
            }
        },
    };
    let (Some(start), Some(end)) = (reader.start_ns(), reader.end_ns()) else {
        return Err(LabellingError::Invalid {
            field: "--at",
            reason: format!("{} has no messages", request.recording.display()),
        });
    };
    let duration = (end - start) as f64 / 1e9;
    if !request.at_s.is_finite() || request.at_s < 0.0 || request.at_s > duration + 1e-9 {
        return Err(LabellingError::Invalid {
            field: "--at",
            reason: format!(
                "{} s is outside the recording (0 to {duration:.3} s)",
                request.at_s
            ),
        });
    }
    let (default_file, name) = labels_location(request.recording);
    let labels_file = request.labels_file.map_or(default_file, Path::to_path_buf);
    let label = Label {
        recording: name.clone(),
        topic,
        state: request.state.to_string(),
        at_s: request.at_s,
        stamp_ns: recording::log_time_at(start, request.at_s),
        source: request.source,
        created_at: chrono::Utc::now(),
    };
    let mut set = LabelSet::load(&labels_file)?;
    let replaced = set
        .add(label.clone())
        .map_err(|invalid| LabellingError::Invalid {
            field: if invalid.field == "state" {
                "--state"
            } else {
                "--at"
            },
            reason: invalid.reason,
        })?;
    set.save(&labels_file)?;
    let written_by_souschef = reader.written_by_souschef();
    drop(reader);
    let mirror = if written_by_souschef {
        let ours: Vec<Label> = set.for_recording(&name).into_iter().cloned().collect();
        match recording::rewrite_labels(request.recording, &ours) {
            Ok(()) => Mirror::Written,
            Err(err) => Mirror::Failed(err.to_string()),
        }
    } else {
        Mirror::NotSouschef
    };
    Ok(LabelOutcome {
        label,
        replaced,
        labels_file,
        mirror,
    })
}

fn list(items: &[String]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}
