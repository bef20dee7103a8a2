//! State-change labels: "in this recording, on this topic, the food reached this state at
//! this time". They train and evaluate the recognisers. A session keeps them in
//! `labels.toml`, rewritten atomically on every change; recordings souschef writes carry a
//! copy in a metadata record.

use std::path::{Path, PathBuf};

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

/// Who made a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LabelSource {
    /// An operator pressed a key while watching the recording.
    Operator,
    /// Read from another annotation file.
    Imported,
    /// Ground truth of the simulated kitchen.
    Simulator,
}

impl std::fmt::Display for LabelSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LabelSource::Operator => "operator",
            LabelSource::Imported => "imported",
            LabelSource::Simulator => "simulator",
        })
    }
}

/// One state change seen in a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Label {
    /// The recording, as a path relative to the session directory
    /// (`recordings/take-1.mcap`) or a bare file name.
    pub recording: String,
    /// Camera topic the change is seen on.
    pub topic: String,
    /// The state reached (a PDDL state name such as `melted-butter`).
    pub state: String,
    /// Seconds from the recording's first message.
    pub at_s: f64,
    /// The same instant as an absolute log time (ns since the Unix epoch).
    pub stamp_ns: u64,
    /// Who made the label.
    pub source: LabelSource,
    /// When the label was made.
    pub created_at: DateTime<Utc>,
}

/// A label whose field holds an impossible value, refused before it reaches a file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("label.{field}: {reason}")]
pub struct InvalidLabel {
    /// Field name, as in `labels.toml`.
    pub field: &'static str,
    /// What is wrong with its value.
    pub reason: String,
}

impl InvalidLabel {
    fn new(field: &'static str, reason: impl Into<String>) -> Self {
        InvalidLabel {
            field,
            reason: reason.into(),
        }
    }
}

/// A problem with a labels file.
#[derive(Debug, thiserror::Error)]
pub enum LabelError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, or a field has the wrong type.
    #[error("{path}: {message}")]
    Syntax {
        /// File concerned.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A label's field holds an impossible value.
    #[error("{path}: label[{index}].{field}: {reason}")]
    Field {
        /// File concerned.
        path: PathBuf,
        /// Position of the label in the file (from 0).
        index: usize,
        /// Field name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LabelsFile {
    #[serde(default, rename = "label")]
    labels: Vec<Label>,
}

/// The labels of a session.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelSet {
    labels: Vec<Label>,
}

impl LabelSet {
    /// Reads `labels.toml`; a missing file is an empty set.
    pub fn load(path: &Path) -> Result<Self, LabelError> {
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(Self::default()),
            Err(source) => {
                return Err(LabelError::Io {
                    path: path.to_path_buf(),
                    source,
                });
            }
        };
        Self::parse(&text, path)
    }

    /// Parses the text of a labels file; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, LabelError> {
        let file: LabelsFile = toml::from_str(text).map_err(|err| LabelError::Syntax {
            path: path.to_path_buf(),
            message: err.to_string().trim_end().to_string(),
        })?;
        for (index, label) in file.labels.iter().enumerate() {
            validate(label).map_err(|InvalidLabel { field, reason }| LabelError::Field {
                path: path.to_path_buf(),
                index,
                field,
                reason,
            })?;
        }
        Ok(Self {
            labels: file.labels,
        })
    }

    /// Writes the set to `path` atomically (synced before this returns).
    pub fn save(&self, path: &Path) -> Result<(), LabelError> {
        let text = self.to_toml().map_err(|error| LabelError::Syntax {
            path: path.to_path_buf(),
            message: error.to_string(),
        })?;
        super::fs::write_atomic(path, text.as_bytes()).map_err(|source| LabelError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The TOML text of the set.
    pub(crate) fn to_toml(&self) -> Result<String, toml::ser::Error> {
        let file = LabelsFile {
            labels: self.labels.clone(),
        };
        let body = toml::to_string(&file)?;
        Ok(format!(
            "# State-change labels: one per state that changes in a recording.\n{body}"
        ))
    }

    /// Adds a label, replacing the one for the same recording, topic and state, which is
    /// returned. Refuses impossible values, naming the field.
    pub fn add(&mut self, label: Label) -> Result<Option<Label>, InvalidLabel> {
        validate(&label)?;
        let existing = self.labels.iter().position(|l| {
            l.recording == label.recording && l.topic == label.topic && l.state == label.state
        });
        Ok(match existing {
            Some(i) => Some(std::mem::replace(&mut self.labels[i], label)),
            None => {
                self.labels.push(label);
                None
            }
        })
    }

    /// Removes the labels of `state` in `recording` (on `topic`, if given); returns them.
    pub fn remove(&mut self, recording: &str, state: &str, topic: Option<&str>) -> Vec<Label> {
        let (removed, kept) = std::mem::take(&mut self.labels).into_iter().partition(|l| {
            l.recording == recording && l.state == state && topic.is_none_or(|t| l.topic == t)
        });
        self.labels = kept;
        removed
    }

    /// Every label, in the order they were added.
    pub fn labels(&self) -> &[Label] {
        &self.labels
    }

    /// The labels of one recording, ordered by time.
    pub fn for_recording(&self, recording: &str) -> Vec<&Label> {
        let mut out: Vec<&Label> = self
            .labels
            .iter()
            .filter(|l| l.recording == recording)
            .collect();
        out.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        out
    }

    /// Number of labels.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
}

fn validate(label: &Label) -> Result<(), InvalidLabel> {
    if label.recording.trim().is_empty() {
        return Err(InvalidLabel::new("recording", "must name a recording"));
    }
    if label.topic.trim().is_empty() {
        return Err(InvalidLabel::new("topic", "must name a topic"));
    }
    if label.state.trim().is_empty() || label.state.chars().any(char::is_whitespace) {
        return Err(InvalidLabel::new(
            "state",
            format!("`{}` is not a state name", label.state),
        ));
    }
    if !label.at_s.is_finite() || label.at_s < 0.0 {
        return Err(InvalidLabel::new(
            "at_s",
            format!("{} is not a time from the start", label.at_s),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn label(state: &str, at_s: f64) -> Label {
        Label {
            recording: "recordings/take-1.mcap".into(),
            topic: "/camera/image/compressed".into(),
            state: state.into(),
            at_s,
            stamp_ns: 1_700_000_000_000_000_000 + (at_s * 1e9) as u64,
            source: LabelSource::Operator,
            created_at: DateTime::parse_from_rfc3339("2026-01-02T03:04:05Z")
                .unwrap()
                .with_timezone(&Utc),
        }
    }

    #[test]
    fn save_and_load_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("labels.toml");
        let mut set = LabelSet::default();
        set.add(label("melted-butter", 12.5)).unwrap();
        set.add(label("cooked-egg", 80.0)).unwrap();
        set.save(&path).unwrap();
        let back = LabelSet::load(&path).unwrap();
        assert_eq!(back, set);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("[[label]]") && text.contains("source = \"operator\""),
            "{text}"
        );
    }

    #[test]
    fn adding_the_same_state_replaces_it() {
        let mut set = LabelSet::default();
        assert!(set.add(label("melted-butter", 12.5)).unwrap().is_none());
        let old = set.add(label("melted-butter", 14.0)).unwrap().unwrap();
        assert_eq!(old.at_s, 12.5);
        assert_eq!(set.len(), 1);
        assert_eq!(set.labels()[0].at_s, 14.0);
        assert_eq!(
            set.remove("recordings/take-1.mcap", "melted-butter", None)
                .len(),
            1
        );
        assert!(set.is_empty());
    }

    #[test]
    fn bad_values_name_the_field() {
        let mut set = LabelSet::default();
        assert_eq!(
            set.add(label("melted-butter", -1.0)).unwrap_err().field,
            "at_s"
        );
        let text = "[[label]]\nrecording = \"a.mcap\"\ntopic = \"/c\"\nstate = \"x y\"\nat_s = 1.0\n\
                    stamp_ns = 1\nsource = \"operator\"\ncreated_at = \"2026-01-02T03:04:05Z\"\n";
        let err = LabelSet::parse(text, Path::new("labels.toml")).unwrap_err();
        assert_eq!(
            err.to_string(),
            "labels.toml: label[0].state: `x y` is not a state name"
        );
        let err =
            LabelSet::parse("[[label]]\nrecording = 3\n", Path::new("labels.toml")).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn missing_file_is_empty() {
        let dir = tempfile::tempdir().unwrap();
        assert!(
            LabelSet::load(&dir.path().join("labels.toml"))
                .unwrap()
                .is_empty()
        );
    }
}
