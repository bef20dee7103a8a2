//! Training a probe from labelled recordings: each recording is embedded with the
//! gazing area of its view, its label for the state splits its frames into before and
//! after the change, and the frames of all recordings fit one probe that carries the
//! metadata the live recogniser needs (state, encoder, crop, vessel, detector).
//!
//! `souschef train` and the console's retrain command both run on this module.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::cache::EmbeddingCache;
use super::dataset::{LabelledTimeline, TrainingSet};
use super::detector::DetectorConfig;
use super::encoder::{ClipOptions, Encoder, EncoderSpec};
use super::probe::{Probe, ProbeMeta, ProbeOptions};
use super::source::{RecordingArg, Source};
use super::{CropKind, GazingArea, VisionError, embed};
use crate::session::Session;

/// Why a probe could not be trained, split by whose fault it is.
#[derive(Debug, thiserror::Error)]
pub enum TrainingError {
    /// The request cannot be carried out as given: the encoder, a gazing area, the
    /// session, or a recording that cannot be read, has no label or no frames.
    #[error("{0}")]
    Input(VisionError),
    /// The data were read but cannot produce a probe (for example only one class).
    #[error("{0}")]
    Fit(VisionError),
    /// The probe was trained but could not be written.
    #[error("writing {path}")]
    Save {
        /// The probe file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: VisionError,
    },
}

impl TrainingError {
    /// True when the request itself is at fault (a usage error rather than a failure).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, TrainingError::Input(_))
    }
}

/// How frames become embeddings: the encoder's settings, the gazing area and topic
/// chosen by hand, the session whose views and recordings to use, and the cache.
#[derive(Debug, Clone)]
pub struct EmbedOptions {
    /// A gazing area `X0,Y0,X1,Y1` given by hand, used instead of any declared one.
    pub gaze: Option<String>,
    /// The camera topic (needed when a recording has several image topics).
    pub topic: Option<String>,
    /// A session directory: gazing areas come from its views, recordings are also
    /// looked for in its recordings/.
    pub session: Option<PathBuf>,
    /// ONNX Runtime intra-op threads for `clip:` encoders.
    pub threads: usize,
    /// Frames per encoder run.
    pub batch: usize,
    /// Embed again instead of using the embedding cache.
    pub no_cache: bool,
}

impl Default for EmbedOptions {
    fn default() -> Self {
        EmbedOptions {
            gaze: None,
            topic: None,
            session: None,
            threads: 1,
            batch: 8,
            no_cache: false,
        }
    }
}

/// Progress of embedding one recording: its name, frames done, frames in all.
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// One recording embedded with one gazing area, with its change time for a state.
#[derive(Debug, Clone)]
pub struct Embedded {
    /// The recording as named by the operator.
    pub name: String,
    /// The vessel filmed, from the session's view or the recording's metadata.
    pub vessel: Option<String>,
    /// Seconds from the first frame at which the state changes.
    pub annotation: f64,
    /// Frame times in seconds.
    pub times: Vec<f64>,
    /// One embedding per frame.
    pub embeddings: Vec<Vec<f32>>,
}

/// An open encoder with its cache and session, ready to embed recordings.
pub struct Embedder {
    /// The image encoder.
    pub encoder: Box<dyn Encoder>,
    cache: Option<EmbeddingCache>,
    session: Option<Session>,
    options: EmbedOptions,
}

impl Embedder {
    /// Opens the encoder of `spec`, the embedding cache and the session of `options`.
    pub fn open(spec: &EncoderSpec, options: &EmbedOptions) -> Result<Self, VisionError> {
        let clip = ClipOptions {
            intra_threads: options.threads,
            max_batch: options.batch,
            ..ClipOptions::default()
        };
        let encoder = spec.open(&clip)?;
        let cache = if options.no_cache {
            None
        } else {
            EmbeddingCache::default_location()
        };
        let session = match &options.session {
            Some(dir) => Some(Session::open(dir).map_err(|e| VisionError::Input(e.to_string()))?),
            None => None,
        };
        Ok(Embedder {
            encoder,
            cache,
            session,
            options: options.clone(),
        })
    }

    /// The options this embedder was opened with.
    pub fn options(&self) -> &EmbedOptions {
        &self.options
    }

    /// The recording's path: as given, else inside the session's recordings directory.
    pub fn locate(&self, arg: &RecordingArg) -> PathBuf {
        if arg.path.exists() {
            return arg.path.clone();
        }
        match &self.session {
            Some(s) if s.recordings_dir().join(&arg.path).exists() => {
                s.recordings_dir().join(&arg.path)
            }
            _ => arg.path.clone(),
        }
    }

    /// The gazing area of `kind` given by hand, if any.
    pub fn explicit_gaze(&self, kind: CropKind) -> Result<Option<GazingArea>, VisionError> {
        self.options
            .gaze
            .as_deref()
            .map(|g| GazingArea::parse_rect(kind, g))
            .transpose()
    }

    /// Embeds a recording with the gazing area of `kind` (`gaze`, else the session's
    /// view of its topic, else the one the recording declares) and finds its label
    /// for `state` (the one given with the recording, else the stored one).
    pub fn embed(
        &mut self,
        arg: &RecordingArg,
        state: &str,
        kind: CropKind,
        gaze: Option<&GazingArea>,
        topic: Option<&str>,
        progress: Progress<'_>,
    ) -> Result<Embedded, VisionError> {
        let source = Source::open(&self.locate(arg))?;
        let topic = source.topic(topic.or(self.options.topic.as_deref()))?;
        let view = self
            .session
            .as_ref()
            .and_then(|s| s.config.views.iter().find(|v| v.topic == topic));
        let annotation = match arg.annotation {
            Some(a) => a,
            None => source.stored_annotation(state, &topic)?.ok_or_else(|| {
                let states = source.labelled_states();
                VisionError::Input(format!(
                    "{}: no label for `{state}` (labelled: {}); give the change time as {}@SECONDS",
                    arg.name(),
                    if states.is_empty() {
                        "none".to_string()
                    } else {
                        states.join(", ")
                    },
                    arg.name()
                ))
            })?,
        };
        let area = match (gaze, view.and_then(|v| GazingArea::of_view(v, kind))) {
            (Some(g), _) => g.clone(),
            (None, Some(from_session)) => from_session,
            (None, None) => source.declared_gaze(kind).ok_or_else(|| {
                VisionError::Input(format!(
                    "{}: the recording declares no `{kind}` gazing area; give --gaze X0,Y0,X1,Y1",
                    arg.name()
                ))
            })?,
        };
        let name = arg.name();
        let total = source.frame_count(&topic)?;
        progress(&name, 0, total);
        let result = embed::embed_source(
            &source,
            &topic,
            Some(&area),
            self.encoder.as_mut(),
            self.cache.as_ref(),
            &mut |done| progress(&name, done, total),
        )?;
        progress(&name, total, total);
        if result.times.is_empty() {
            return Err(VisionError::Input(format!(
                "{name}: no frames on `{topic}`"
            )));
        }
        Ok(Embedded {
            name,
            vessel: view
                .map(|v| v.vessel.clone())
                .or_else(|| source.declared_vessel()),
            annotation,
            times: result.times,
            embeddings: result.embeddings,
        })
    }
}

/// Fits a probe to embedded timelines, leaving `meta.margin` seconds around each
/// change out of training.
pub fn fit_probe(
    timelines: &[Embedded],
    meta: ProbeMeta,
    options: &ProbeOptions,
) -> Result<Probe, VisionError> {
    let dim = timelines
        .first()
        .map_or(0, |t| t.embeddings.first().map_or(0, Vec::len));
    let mut set = TrainingSet::new(dim).looking_back(options.lookback_s);
    for t in timelines {
        set.add(
            &LabelledTimeline {
                name: t.name.clone(),
                times: t.times.clone(),
                embeddings: t.embeddings.clone(),
                annotation: t.annotation,
            },
            meta.margin,
        )?;
    }
    Probe::train(&set, meta, options)
}

/// One recording to train from, with the camera topic to read (`None`: the embedder's
/// topic, or the recording's only image topic).
#[derive(Debug, Clone)]
pub struct TrainingRecording {
    /// The recording and, optionally, its change time.
    pub recording: RecordingArg,
    /// The camera topic its label is on.
    pub topic: Option<String>,
}

impl From<RecordingArg> for TrainingRecording {
    fn from(recording: RecordingArg) -> Self {
        TrainingRecording {
            recording,
            topic: None,
        }
    }
}

/// What to train: the state, its recordings, and the settings stored in the probe.
#[derive(Debug, Clone)]
pub struct TrainRequest {
    /// The state whose change the probe detects, as labelled.
    pub state: String,
    /// The labelled recordings.
    pub recordings: Vec<TrainingRecording>,
    /// The gazing area's kind.
    pub crop: CropKind,
    /// Seconds around each change left out of training.
    pub margin: f64,
    /// Regularisation and class weighting.
    pub options: ProbeOptions,
    /// How the live recogniser decides on the change; `None` chooses the rule on the
    /// timelines held out in turn (the paper's rule with a single timeline).
    pub detector: Option<DetectorConfig>,
    /// The ingredient whose state this is.
    pub ingredient: Option<String>,
}

/// A trained probe and what it was trained from.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The probe, not yet written.
    pub probe: Probe,
    /// How many recordings it was trained on.
    pub recordings: usize,
    /// How long fitting took (embedding not counted).
    pub took: Duration,
}

/// Embeds every recording of `request` and fits its probe. The probe's vessel is the
/// one all recordings film, when they agree.
pub fn train(
    embedder: &mut Embedder,
    spec: &EncoderSpec,
    request: &TrainRequest,
    progress: Progress<'_>,
) -> Result<Trained, TrainingError> {
    let gaze = embedder
        .explicit_gaze(request.crop)
        .map_err(TrainingError::Input)?;
    let mut timelines = Vec::new();
    for r in &request.recordings {
        let t = embedder
            .embed(
                &r.recording,
                &request.state,
                request.crop,
                gaze.as_ref(),
                r.topic.as_deref(),
                progress,
            )
            .map_err(TrainingError::Input)?;
        timelines.push(t);
    }
    let meta = ProbeMeta {
        state: request.state.clone(),
        encoder: embedder.encoder.identity().to_string(),
        encoder_spec: spec.to_string(),
        crop: request.crop,
        topic: embedder
            .options
            .topic
            .clone()
            .or_else(|| common_topic(request)),
        gaze,
        margin: request.margin,
    };
    let started = Instant::now();
    let mut probe = fit_probe(&timelines, meta, &request.options).map_err(TrainingError::Fit)?;
    if let Some(detector) = request.detector {
        probe.detector = detector;
        probe.metrics.held_out_rule = None;
    }
    probe.ingredient = request.ingredient.clone();
    let vessels: BTreeSet<&str> = timelines
        .iter()
        .filter_map(|t| t.vessel.as_deref())
        .collect();
    if vessels.len() == 1 {
        probe.vessel = vessels.first().map(|v| v.to_string());
    }
    Ok(Trained {
        probe,
        recordings: timelines.len(),
        took: started.elapsed(),
    })
}

/// The topic every recording of `request` names, when they all name the same one.
fn common_topic(request: &TrainRequest) -> Option<String> {
    let first = request.recordings.first()?.topic.clone()?;
    request
        .recordings
        .iter()
        .all(|r| r.topic.as_deref() == Some(first.as_str()))
        .then_some(first)
}

/// Writes a probe atomically (temporary file, fsync, rename) as JSON.
pub fn save(probe: &Probe, path: &Path) -> Result<(), TrainingError> {
    probe.save(path).map_err(|source| TrainingError::Save {
        path: path.to_path_buf(),
        source,
    })
}
