//! Retraining a session's probe from the console: every recording of the session
//! labelled with the state (in `labels.toml`, or listed as a training timeline of the
//! probe in force and still on disk) is embedded with the session's gazing areas and
//! fits a new probe, written atomically over the old one after the old one is kept
//! next to it as `NAME.previous.json`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::session::Session;
use crate::session::directory::EncoderSpecError;
use crate::session::labels::LabelSet;
use crate::vision::EncoderSpec;
use crate::vision::probe::{Probe, ProbeOptions};
use crate::vision::source::RecordingArg;
use crate::vision::training::{
    self, EmbedOptions, Embedder, TrainRequest, Trained, TrainingRecording,
};
use crate::vision::{CropKind, DetectorConfig};

/// Why a probe could not be retrained, in words for the operator.
#[derive(Debug, thiserror::Error)]
pub enum RetrainError {
    /// The session directory or its configuration cannot be read.
    #[error("the session cannot be opened: {0}")]
    Session(String),
    /// `session.toml` names no probe for the state.
    #[error(
        "session.toml [probes] has no entry for `{state}`: add `{state} = \"probes/{state}.json\"` under [probes]"
    )]
    NoProbeEntry {
        /// The state asked for.
        state: String,
    },
    /// `labels.toml` cannot be read.
    #[error("{0}")]
    Labels(String),
    /// No recording of the session is labelled with the state.
    #[error(
        "no recording is labelled `{state}` yet: watch a step, mark the change (m), then retrain"
    )]
    NoRecordings {
        /// The state asked for.
        state: String,
    },
    /// Embedding, fitting or writing failed.
    #[error(transparent)]
    Training(#[from] training::TrainingError),
    /// The probe in force could not be kept aside before it is replaced.
    #[error("cannot keep the previous probe as {path}: {reason}")]
    Backup {
        /// Where the copy was to go.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// A retrained probe on disk.
#[derive(Debug, Clone)]
pub struct Retrained {
    /// The `[probes]` key retrained (the state as the cooking functions name it).
    pub state: String,
    /// The probe file written.
    pub path: PathBuf,
    /// The previous probe, kept aside.
    pub previous: Option<PathBuf>,
    /// The training result.
    pub trained: Trained,
    /// Labelled recordings that could not be used (still being written, missing), each
    /// with its reason.
    pub skipped: Vec<String>,
}

impl Retrained {
    /// One line for the console's log: recordings, frames, validation accuracy.
    pub fn summary(&self) -> String {
        let m = &self.trained.probe.metrics;
        let mut text = format!(
            "retrained `{}` on {} recording(s), {} frames ({} after the change), validation accuracy {}; wrote {}",
            self.state,
            self.trained.recordings,
            m.samples,
            m.positives,
            m.validation_accuracy
                .map_or_else(|| "n/a".to_string(), |a| format!("{a:.3}")),
            self.path.display()
        );
        if let Some(previous) = &self.previous {
            text.push_str(&format!(" (previous kept as {})", previous.display()));
        }
        if !self.skipped.is_empty() {
            text.push_str(&format!("; skipped: {}", self.skipped.join("; ")));
        }
        text
    }
}

/// Where a label's recording is: relative to the session directory, else in its
/// recordings directory.
fn recording_path(session: &Session, name: &str) -> PathBuf {
    let direct = session.dir().join(name);
    if direct.exists() {
        direct
    } else {
        session.recordings_dir().join(name)
    }
}

/// The labelled recordings of `states` in the session, then the training timelines of
/// `previous` that are still on disk and not labelled again.
fn labelled_recordings(
    session: &Session,
    states: &BTreeSet<String>,
    previous: Option<&Probe>,
) -> Result<Vec<TrainingRecording>, RetrainError> {
    let labels = LabelSet::load(&session.labels_path())
        .map_err(|e| RetrainError::Labels(format!("{}: {e}", session.labels_path().display())))?;
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for label in labels.labels() {
        if !states.contains(&label.state) {
            continue;
        }
        let path = recording_path(session, &label.recording);
        if !seen.insert(path.clone()) {
            continue;
        }
        out.push(TrainingRecording {
            recording: RecordingArg {
                path,
                annotation: Some(label.at_s),
            },
            topic: Some(label.topic.clone()),
        });
    }
    for source in previous.map(|p| p.training.as_slice()).unwrap_or_default() {
        let path = recording_path(session, &source.recording);
        if path.exists() && seen.insert(path.clone()) {
            out.push(TrainingRecording {
                recording: RecordingArg {
                    path,
                    annotation: Some(source.annotation),
                },
                topic: previous.and_then(|p| p.topic.clone()),
            });
        }
    }
    Ok(out)
}

/// Retrains the probe that `session.toml` keys `state` under from every recording of
/// the session labelled with it, keeps the previous probe aside and writes the new one
/// atomically. The probe keeps the settings of the previous one (encoder, crop,
/// detector, ingredient); without one, the session's encoder and the content crop.
/// With `use_cache`, embeddings come from and go to the embedding cache.
pub(crate) fn retrain_probe(
    session_dir: &Path,
    state: &str,
    use_cache: bool,
) -> Result<Retrained, RetrainError> {
    let session = Session::open(session_dir).map_err(|e| RetrainError::Session(e.to_string()))?;
    let relative = session
        .config
        .probes
        .get(state)
        .ok_or_else(|| RetrainError::NoProbeEntry {
            state: state.to_string(),
        })?;
    let path = session.dir().join(relative);
    let previous = path.is_file().then(|| Probe::load(&path).ok()).flatten();
    // Recordings label the state as the cooking functions name it (`melt`); recordings
    // made elsewhere may use the probe's own name (`melted-butter`).
    let mut states = BTreeSet::from([state.to_string()]);
    if let Some(p) = &previous {
        states.insert(p.state.clone());
    }
    let candidates = labelled_recordings(&session, &states, previous.as_ref())?;
    let mut skipped = Vec::new();
    let recordings: Vec<TrainingRecording> = candidates
        .into_iter()
        .filter(
            |r| match crate::vision::source::Source::open(&r.recording.path) {
                Ok(_) => true,
                Err(e) => {
                    skipped.push(format!("{}: {e}", r.recording.name()));
                    false
                }
            },
        )
        .collect();
    if recordings.is_empty() {
        return Err(RetrainError::NoRecordings {
            state: state.to_string(),
        });
    }
    let spec_text = previous.as_ref().map_or_else(
        || session.config.encoder.clone(),
        |p| p.encoder_spec.clone(),
    );
    let spec: EncoderSpec = spec_text
        .parse()
        .map_err(|e: EncoderSpecError| training::TrainingError::Input(e.into()))?;
    let options = EmbedOptions {
        session: Some(session.dir().to_path_buf()),
        no_cache: !use_cache,
        ..EmbedOptions::default()
    };
    let mut embedder = Embedder::open(&spec, &options).map_err(training::TrainingError::Input)?;
    let request = TrainRequest {
        state: previous
            .as_ref()
            .map_or_else(|| state.to_string(), |p| p.state.clone()),
        recordings,
        crop: previous.as_ref().map_or(CropKind::Content, |p| p.crop),
        margin: previous.as_ref().map_or(0.0, |p| p.margin),
        options: ProbeOptions {
            balanced: previous.as_ref().is_none_or(|p| p.balanced),
            // How a probe reads frames is part of it, like its crop and margin.
            lookback_s: previous
                .as_ref()
                .map_or(ProbeOptions::default().lookback_s, |p| p.lookback_s),
            familiar_share: previous
                .as_ref()
                .map_or(ProbeOptions::default().familiar_share, |p| {
                    p.familiarity.as_ref().map(|f| f.share)
                }),
            ..ProbeOptions::default()
        },
        // A rule chosen on held-out timelines is chosen again on the new ones, and so
        // is the paper's default; a rule the operator set stays.
        detector: previous
            .as_ref()
            .filter(|p| {
                p.metrics.held_out_rule.is_none() && p.detector != DetectorConfig::default()
            })
            .map(|p| p.detector),
        ingredient: previous.as_ref().and_then(|p| p.ingredient.clone()),
    };
    let mut trained = training::train(&mut embedder, &spec, &request, &mut |_, _, _| {})?;
    if trained.probe.vessel.is_none() {
        trained.probe.vessel = previous.as_ref().and_then(|p| p.vessel.clone());
    }
    let kept = match &previous {
        Some(old) => {
            let backup = path.with_extension("previous.json");
            training::save(old, &backup).map_err(|e| RetrainError::Backup {
                path: backup.clone(),
                reason: error_chain(&e),
            })?;
            Some(backup)
        }
        None => None,
    };
    training::save(&trained.probe, &path)?;
    Ok(Retrained {
        state: state.to_string(),
        path,
        previous: kept,
        trained,
        skipped,
    })
}

/// An error with its causes, joined by `: `.
pub(crate) fn error_chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        text.push_str(&format!(": {cause}"));
        source = cause.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::execution::Recognition;
    use crate::app::executor::Recognisers;
    use crate::app::recognition::SessionRecognition;
    use crate::session::image::CompressedFormat;
    use crate::session::labels::{Label, LabelSource};
    use crate::session::recording::{RecordingOptions, RecordingWriter};

    const TOPIC: &str = "/kitchen/pan/image/compressed";
    const EPOCH_NS: u64 = 1_700_000_000_000_000_000;

    /// The pan camera (320x240): a pale butter block that turns into a yellow pool
    /// over one second around `change_at`.
    fn frame(t: f64, change_at: f64) -> image::RgbImage {
        let melt = ((t - change_at) + 0.5).clamp(0.0, 1.0) as f32;
        image::RgbImage::from_fn(320, 240, |x, y| {
            let (dx, dy) = (x as f32 - 160.0, y as f32 - 120.0);
            let d = (dx * dx + dy * dy).sqrt();
            let block = dx.abs() < 25.0 && dy.abs() < 18.0;
            let solid = if block {
                [245.0, 235.0, 170.0]
            } else {
                [55.0, 55.0, 60.0]
            };
            let pool = if d < 55.0 {
                [235.0, 190.0, 40.0]
            } else {
                [70.0, 60.0, 40.0]
            };
            image::Rgb([0, 1, 2].map(|k| (solid[k] * (1.0 - melt) + pool[k] * melt) as u8))
        })
    }

    /// A 6 s, 10 Hz recording of the pan with its change at `change_at`, labelled `melt`.
    fn record(session: &Path, name: &str, change_at: f64, labels: &mut LabelSet) {
        let relative = format!("recordings/{name}.mcap");
        let mut writer =
            RecordingWriter::create(session.join(&relative), RecordingOptions::default()).unwrap();
        for i in 0..60 {
            let t = i as f64 / 10.0;
            let mut jpeg = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90)
                .encode_image(&frame(t, change_at))
                .unwrap();
            let stamp = EPOCH_NS + (t * 1e9) as u64;
            writer
                .write_image(TOPIC, stamp as i64, "pan", CompressedFormat::Jpeg, &jpeg)
                .unwrap();
        }
        writer.finish().unwrap();
        labels
            .add(Label {
                recording: relative,
                topic: TOPIC.into(),
                state: "melt".into(),
                at_s: change_at,
                stamp_ns: EPOCH_NS + (change_at * 1e9) as u64,
                source: LabelSource::Operator,
                created_at: chrono::Utc::now(),
            })
            .unwrap();
    }

    fn session() -> tempfile::TempDir {
        let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up");
        let dir = tempfile::tempdir().unwrap();
        for file in ["recipe.md", "functions.txt", "session.toml", "labels.toml"] {
            std::fs::copy(bundled.join(file), dir.path().join(file)).unwrap();
        }
        std::fs::create_dir_all(dir.path().join("recordings")).unwrap();
        std::fs::create_dir_all(dir.path().join("probes")).unwrap();
        dir
    }

    #[test]
    fn retraining_fits_the_labelled_recordings_and_the_live_recognition_follows() {
        let dir = session();
        let recognition = SessionRecognition::open(dir.path()).unwrap();
        assert!(recognition.probe_for("butter", "melt").is_none());

        // No recording labelled yet: a clear refusal, nothing written.
        let err = retrain_probe(dir.path(), "melt", false).unwrap_err();
        assert!(matches!(err, RetrainError::NoRecordings { .. }), "{err}");
        assert!(!dir.path().join("probes/melted-butter.json").exists());

        let mut labels = LabelSet::default();
        record(dir.path(), "take-1", 2.5, &mut labels);
        record(dir.path(), "take-2", 3.5, &mut labels);
        labels.save(&dir.path().join("labels.toml")).unwrap();

        let retrained = retrain_probe(dir.path(), "melt", false).unwrap();
        assert_eq!(retrained.path, dir.path().join("probes/melted-butter.json"));
        assert_eq!(retrained.trained.recordings, 2);
        assert!(retrained.previous.is_none());
        let probe = Probe::load(&retrained.path).unwrap();
        assert_eq!(probe.metrics.samples, 120);
        assert_eq!(probe.vessel.as_deref(), Some("frying-pan"));
        assert_eq!(probe.topic.as_deref(), Some(TOPIC));
        let trained_on: Vec<(&str, f64)> = probe
            .training
            .iter()
            .map(|s| (s.recording.as_str(), s.annotation))
            .collect();
        assert_eq!(trained_on.len(), 2, "{trained_on:?}");
        assert!(
            probe.metrics.train_accuracy > 0.9,
            "{:?}",
            probe.metrics.train_accuracy
        );
        let summary = retrained.summary();
        assert!(summary.contains("2 recording(s), 120 frames"), "{summary}");

        // The running recognition reads the new probe once told.
        recognition.reload().unwrap();
        assert_eq!(recognition.generation(), 1);
        assert!(recognition.probe_for("butter", "melt").is_some());

        // Retraining again keeps the probe it replaces.
        let again = retrain_probe(dir.path(), "melt", false).unwrap();
        let previous = again.previous.clone().unwrap();
        assert_eq!(Probe::load(&previous).unwrap().weights, probe.weights);
    }

    #[test]
    fn a_state_without_a_probe_entry_or_with_broken_labels_is_refused_plainly() {
        let dir = session();
        let err = retrain_probe(dir.path(), "boiled-water", false).unwrap_err();
        assert!(
            err.to_string()
                .contains("[probes] has no entry for `boiled-water`")
        );
        std::fs::write(dir.path().join("labels.toml"), "[[label]]\nrecording = 3\n").unwrap();
        let err = retrain_probe(dir.path(), "melt", false).unwrap_err();
        assert!(matches!(err, RetrainError::Labels(_)), "{err}");
        assert!(err.to_string().contains("labels.toml"), "{err}");
    }
}
