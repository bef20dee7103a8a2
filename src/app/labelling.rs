//! The labelling desk: one recording of the session open at a time, its frames decoded
//! on demand, and its state-change labels kept in the session's `labels.toml`, written
//! (atomically) the moment the operator marks or unmarks a change.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use chrono::Utc;
use image::imageops::FilterType;

use super::state::{LabellingView, Picture, TimelineLabel, next_picture_generation};
use crate::session::image::ImageError;
use crate::session::labels::{InvalidLabel, Label, LabelError, LabelSet, LabelSource};
use crate::session::recording::{RecordingError, RecordingReader};

/// The widest frame handed to the screen; larger camera frames are scaled down off the
/// UI thread.
const MAX_FRAME_WIDTH: u32 = 640;

/// Why the labelling desk could not open a recording, show a frame or write a label.
#[derive(Debug, thiserror::Error)]
pub enum DeskError {
    /// No file of that name in the session or its recordings directory.
    #[error("no recording `{name}` in {}", .dir.display())]
    NoSuchRecording {
        /// The name asked for.
        name: String,
        /// The recordings directory.
        dir: PathBuf,
    },
    /// The recordings directory holds no recording.
    #[error("no recordings in {} yet", .dir.display())]
    NoRecordings {
        /// The recordings directory.
        dir: PathBuf,
    },
    /// The recording cannot be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The recording has no camera images to label.
    #[error("{} has no camera topic", .path.display())]
    NoCameraTopic {
        /// The recording.
        path: PathBuf,
    },
    /// `labels.toml` could not be read or written.
    #[error(transparent)]
    Labels(#[from] LabelError),
    /// The label has an impossible value.
    #[error(transparent)]
    Invalid(#[from] InvalidLabel),
    /// A frame could not be decoded.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A request for frames or labels came before any recording was opened.
    #[error("no recording is open")]
    NothingOpen,
    /// The open recording's camera topic has no frames.
    #[error("the recording has no frames")]
    NoFrames,
    /// An earlier request panicked while it held the open recording.
    #[error("the desk is poisoned")]
    Poisoned,
}

struct OpenRecording {
    reader: RecordingReader,
    /// The recording's name in labels: its path relative to the session directory.
    name: String,
    topic: String,
    start_ns: u64,
}

/// One session's recordings and labels.
pub(crate) struct LabellingDesk {
    session_dir: PathBuf,
    open: Mutex<Option<OpenRecording>>,
}

fn recordings_in(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|entry| entry.path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .map(|p| {
            let modified = p
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(std::time::UNIX_EPOCH);
            (modified, p)
        })
        .collect();
    found.sort();
    found.into_iter().map(|(_, p)| p).collect()
}

impl LabellingDesk {
    /// The desk of the session in `session_dir` (recordings in `recordings/`).
    pub fn new(session_dir: &Path) -> Self {
        LabellingDesk {
            session_dir: session_dir.to_path_buf(),
            open: Mutex::new(None),
        }
    }

    fn labels_path(&self) -> PathBuf {
        self.session_dir
            .join(crate::session::directory::LABELS_FILE)
    }

    fn resolve(&self, name: Option<&str>) -> Result<PathBuf, DeskError> {
        let recordings = self
            .session_dir
            .join(crate::session::directory::RECORDINGS_DIR);
        match name {
            Some(name) => {
                let candidates = [
                    PathBuf::from(name),
                    self.session_dir.join(name),
                    recordings.join(name),
                    recordings.join(format!("{name}.mcap")),
                ];
                candidates.into_iter().find(|p| p.is_file()).ok_or_else(|| {
                    DeskError::NoSuchRecording {
                        name: name.to_string(),
                        dir: recordings.clone(),
                    }
                })
            }
            None => recordings_in(&recordings)
                .pop()
                .ok_or(DeskError::NoRecordings { dir: recordings }),
        }
    }

    fn label_name(&self, path: &Path) -> String {
        path.strip_prefix(&self.session_dir)
            .unwrap_or(path)
            .to_string_lossy()
            .into_owned()
    }

    fn load_labels(&self) -> Result<LabelSet, DeskError> {
        let path = self.labels_path();
        if path.exists() {
            Ok(LabelSet::load(&path)?)
        } else {
            Ok(LabelSet::default())
        }
    }

    /// Opens a recording (`None`: the newest in `recordings/`) for labelling.
    pub fn open(&self, name: Option<&str>) -> Result<LabellingView, DeskError> {
        let path = self.resolve(name)?;
        let reader = RecordingReader::open(&path)?;
        let Some(topic) = reader.topics().into_iter().find(|t| t.is_image) else {
            return Err(DeskError::NoCameraTopic { path });
        };
        let start_ns = topic.start_ns.unwrap_or(0);
        let end_ns = topic.end_ns.unwrap_or(start_ns);
        let duration = (end_ns.saturating_sub(start_ns)) as f64 / 1e9;
        let fps = if duration > 0.0 {
            (topic.message_count.saturating_sub(1)) as f64 / duration
        } else {
            10.0
        };
        let label_name = self.label_name(&path);
        let saved = self.load_labels()?;
        let embedded = reader.labels().unwrap_or_default();
        let mut states: Vec<String> = Vec::new();
        for label in saved
            .for_recording(&label_name)
            .into_iter()
            .chain(embedded.iter())
        {
            if !states.contains(&label.state) {
                states.push(label.state.clone());
            }
        }
        if states.is_empty() {
            states.push("state-change".to_string());
        }
        let labels = saved
            .for_recording(&label_name)
            .into_iter()
            .map(|l| TimelineLabel {
                state: l.state.clone(),
                at: l.at_s,
            })
            .collect();
        let view = LabellingView {
            recording: label_name.clone(),
            duration,
            fps,
            cursor: 0.0,
            playing: false,
            speed: 1.0,
            states,
            current_state: 0,
            labels,
            confidence: Vec::new(),
            frame: None,
            frame_at: None,
        };
        let mut open = self.open.lock().map_err(|_| DeskError::Poisoned)?;
        *open = Some(OpenRecording {
            reader,
            name: label_name,
            topic: topic.name,
            start_ns,
        });
        Ok(view)
    }

    /// The frame shown at `at` seconds into the open recording.
    pub fn frame(&self, at: f64) -> Result<Picture, DeskError> {
        let open = self.open.lock().map_err(|_| DeskError::Poisoned)?;
        let recording = open.as_ref().ok_or(DeskError::NothingOpen)?;
        let at_ns = recording.start_ns + (at.max(0.0) * 1e9) as u64;
        let message = recording
            .reader
            .frame_at(&recording.topic, at_ns)?
            .ok_or(DeskError::NoFrames)?;
        let mut rgb = message.decode()?;
        if rgb.width() > MAX_FRAME_WIDTH {
            let height = rgb.height() * MAX_FRAME_WIDTH / rgb.width();
            rgb =
                image::imageops::resize(&rgb, MAX_FRAME_WIDTH, height.max(1), FilterType::Triangle);
        }
        Ok(Picture {
            width: rgb.width(),
            height: rgb.height(),
            rgb: rgb.into_raw(),
            generation: next_picture_generation(),
        })
    }

    /// Writes (or removes) the label of `state` at `at` seconds of the open recording in
    /// `labels.toml`, durably, before returning.
    pub fn write_label(&self, state: &str, at: f64, present: bool) -> Result<String, DeskError> {
        let open = self.open.lock().map_err(|_| DeskError::Poisoned)?;
        let recording = open.as_ref().ok_or(DeskError::NothingOpen)?;
        let mut labels = self.load_labels()?;
        let path = self.labels_path();
        let text = if present {
            let label = Label {
                recording: recording.name.clone(),
                topic: recording.topic.clone(),
                state: state.to_string(),
                at_s: at,
                stamp_ns: recording.start_ns + (at.max(0.0) * 1e9) as u64,
                source: LabelSource::Operator,
                created_at: Utc::now(),
            };
            labels.add(label)?;
            format!("labelled {state} at {at:.2} s in {}", path.display())
        } else {
            labels.remove(&recording.name, state, Some(&recording.topic));
            format!("removed the {state} label from {}", path.display())
        };
        labels.save(&path)?;
        Ok(text)
    }
}
