//! Live recognition for the executor: one trained probe watching one vessel's camera,
//! frame by frame. A [`LiveRecogniser`] is opened from a session (its `[probes]` entry
//! for the state, the `[[view]]` of the vessel and that view's gazing area of the
//! probe's crop kind) and turns each frame into a [`Reading`]: the frame time,
//! p(post-change), the detection on the frame that declares it, and the gazing-area
//! crop for display. It also says how long to wait before asking the operator (three
//! times the longest training timeline) and how many frames a second it keeps up with.
//! [`trained_probes`] lists, for a session, which (ingredient, state) pairs it can
//! recognise.

use std::borrow::Cow;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use image::RgbImage;

use super::detector::{DecisionRule, Detection, Detector, DetectorConfig};
use super::encoder::{ClipOptions, Encoder, EncoderSpec};
use super::frame::decode_batch_for_area;
use super::lookback::Lookback;
use super::{Frame, GazingArea, Probe, VisionError};
use crate::recipe::function::Kind;
use crate::recipe::sequence::analyse_sequence;
use crate::robot::{CameraFrame, FrameContents};
use crate::session::{Session, ViewConfig};

/// How many times the longest training timeline the executor waits for a change.
pub(crate) const TIMEOUT_FACTOR: f64 = 3.0;

/// Settings that override what the probe file says about declaring the change.
#[derive(Debug, Clone, Default)]
pub struct LiveOptions {
    /// Threshold instead of the probe's.
    pub threshold: Option<f64>,
    /// Decision rule instead of the probe's, e.g. `Sustained { span_s: 1.0, share: 0.75 }`
    /// to debounce.
    pub rule: Option<DecisionRule>,
    /// Seconds from the first frame before any decision, instead of the probe's.
    pub min_elapsed: Option<f64>,
    /// Settings of `clip:` encoders (threads, and the batch a backlog is encoded in).
    pub clip: ClipOptions,
}

/// What one frame told the recogniser.
#[derive(Debug, Clone)]
pub struct Reading {
    /// The frame's time in seconds (as the frame gave it).
    pub time: f64,
    /// p(post-change) of the frame.
    pub probability: f64,
    /// Whether the frame looked like those the probe was trained on; one that did not
    /// (an arm or steam over the food) did not vote on the change.
    pub familiar: bool,
    /// The detection, on the frame that declares it and on no other.
    pub detection: Option<Detection>,
    /// The gazing-area crop of the frame, as the encoder saw it (masked pixels black).
    pub crop: RgbImage,
}

/// How fast the recogniser runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveStats {
    /// Frames pushed so far.
    pub frames: usize,
    /// Frames a second the recogniser can process (crop, encode, probe, detect), from
    /// the mean time a push took; `None` before the first frame.
    pub frames_per_second: Option<f64>,
    /// Frames a second arriving, from the frame times; `None` before the second frame.
    pub input_rate: Option<f64>,
}

/// One probe watching one vessel view, frame by frame.
pub struct LiveRecogniser {
    state: String,
    probe: Probe,
    probe_path: Option<PathBuf>,
    encoder: Box<dyn Encoder>,
    area: GazingArea,
    topic: Option<String>,
    view: Option<String>,
    config: DetectorConfig,
    detector: Detector,
    lookback: Lookback,
    timeout: Duration,
    busy: Duration,
    first_time: Option<f64>,
    last_time: Option<f64>,
}

impl std::fmt::Debug for LiveRecogniser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveRecogniser")
            .field("state", &self.state)
            .field("encoder", &self.probe.encoder)
            .field("area", &self.area)
            .field("view", &self.view)
            .field("config", &self.config)
            .field("timeout", &self.timeout)
            .finish_non_exhaustive()
    }
}

fn no_recogniser(state: &str, reason: impl Into<String>) -> VisionError {
    VisionError::NoRecogniser {
        state: state.to_string(),
        reason: reason.into(),
    }
}

/// The detector settings of a probe with the overrides applied.
fn detector_config(probe: &Probe, options: &LiveOptions) -> Result<DetectorConfig, VisionError> {
    let config = DetectorConfig {
        threshold: options.threshold.unwrap_or(probe.detector.threshold),
        rule: options.rule.unwrap_or(probe.detector.rule),
        min_elapsed: options.min_elapsed.unwrap_or(probe.detector.min_elapsed),
    };
    config.validate()?;
    Ok(config)
}

/// The view a probe watches: the vessel's when given, else the probe's vessel, else the
/// view of the probe's topic, else the only view.
fn choose_view<'a>(
    session: &'a Session,
    state: &str,
    probe: &Probe,
    vessel: Option<&str>,
) -> Result<&'a ViewConfig, VisionError> {
    let views = &session.config.views;
    let names = || {
        let list: Vec<String> = views
            .iter()
            .map(|v| format!("{} ({})", v.name, v.vessel))
            .collect();
        if list.is_empty() {
            "none".to_string()
        } else {
            list.join(", ")
        }
    };
    if let Some(vessel) = vessel.or(probe.vessel.as_deref()) {
        return session.view_of(vessel).ok_or_else(|| {
            no_recogniser(
                state,
                format!(
                    "session.toml has no [[view]] of `{vessel}` (views: {})",
                    names()
                ),
            )
        });
    }
    if let Some(topic) = &probe.topic
        && let Some(view) = views.iter().find(|v| &v.topic == topic)
    {
        return Ok(view);
    }
    match views.as_slice() {
        [one] => Ok(one),
        _ => Err(no_recogniser(
            state,
            format!(
                "the probe names no vessel; say which vessel to watch (views: {})",
                names()
            ),
        )),
    }
}

/// Opens the probe's encoder; a relative `clip:` path is looked up in `base` first.
fn open_encoder(
    probe: &Probe,
    base: Option<&Path>,
    options: &ClipOptions,
) -> Result<Box<dyn Encoder>, VisionError> {
    let mut spec: EncoderSpec = probe.encoder_spec.parse()?;
    if let (EncoderSpec::Clip(path), Some(base)) = (&spec, base) {
        let local = base.join(path);
        if Path::new(path).is_relative() && local.is_file() {
            spec = EncoderSpec::Clip(local.display().to_string());
        }
    }
    let encoder = spec.open(options)?;
    if encoder.identity() != probe.encoder {
        return Err(VisionError::Mismatch(format!(
            "the probe was trained with encoder {}, but {} is now {}",
            probe.encoder,
            probe.encoder_spec,
            encoder.identity()
        )));
    }
    if encoder.dim() != probe.dim() {
        return Err(VisionError::Mismatch(format!(
            "encoder {} gives {} values, the probe expects {}",
            probe.encoder,
            encoder.dim(),
            probe.dim()
        )));
    }
    Ok(encoder)
}

/// Three times the longest training timeline of a probe.
fn timeout_of(state: &str, probe: &Probe) -> Result<Duration, VisionError> {
    let longest = probe.longest_training_timeline().ok_or_else(|| {
        no_recogniser(
            state,
            "the probe lists no training timelines, so there is no time to wait for",
        )
    })?;
    Duration::try_from_secs_f64(TIMEOUT_FACTOR * longest).map_err(|_| {
        no_recogniser(
            state,
            format!("training timeline length {longest} s is not a duration"),
        )
    })
}

impl LiveRecogniser {
    /// Opens the recogniser of `state` (a key of the session's `[probes]`, as the
    /// cooking functions name the state) watching `vessel`'s view; without a vessel,
    /// the view the probe was trained on.
    pub fn open(
        session: &Session,
        state: &str,
        vessel: Option<&str>,
        options: &LiveOptions,
    ) -> Result<Self, VisionError> {
        let Some(relative) = session.config.probes.get(state) else {
            let known: Vec<&str> = session.config.probes.keys().map(String::as_str).collect();
            return Err(no_recogniser(
                state,
                format!(
                    "session.toml [probes] has no entry for it (probes: {})",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            ));
        };
        let path = session.dir().join(relative);
        if !path.is_file() {
            return Err(no_recogniser(
                state,
                format!(
                    "{} is not trained yet (souschef train --session)",
                    path.display()
                ),
            ));
        }
        let probe = Probe::load(&path)?;
        let view = choose_view(session, state, &probe, vessel)?;
        let area = GazingArea::of_view(view, probe.crop)
            .or_else(|| probe.gaze.clone().filter(|g| g.kind == probe.crop))
            .ok_or_else(|| {
                no_recogniser(
                    state,
                    format!(
                        "view `{}` has no `{}` gazing area in session.toml",
                        view.name, probe.crop
                    ),
                )
            })?;
        area.validate()?;
        let encoder = open_encoder(&probe, Some(session.dir()), &options.clip)?;
        let mut live = Self::with_encoder(state, probe, encoder, area, options)?;
        live.probe_path = Some(path);
        live.topic = Some(view.topic.clone());
        live.view = Some(view.name.clone());
        Ok(live)
    }

    fn with_encoder(
        state: &str,
        probe: Probe,
        encoder: Box<dyn Encoder>,
        area: GazingArea,
        options: &LiveOptions,
    ) -> Result<Self, VisionError> {
        let config = detector_config(&probe, options)?;
        let lookback = probe.lookback();
        let timeout = timeout_of(state, &probe)?;
        Ok(LiveRecogniser {
            state: state.to_string(),
            probe,
            probe_path: None,
            encoder,
            area,
            topic: None,
            view: None,
            config,
            detector: Detector::new(config)?,
            lookback,
            timeout,
            busy: Duration::ZERO,
            first_time: None,
            last_time: None,
        })
    }

    /// Recognises one frame.
    pub fn push(&mut self, frame: &Frame) -> Result<Reading, VisionError> {
        self.push_image(frame.time, &frame.image)
    }

    /// Recognises one picture taken at `time` seconds.
    pub(crate) fn push_image(
        &mut self,
        time: f64,
        image: &RgbImage,
    ) -> Result<Reading, VisionError> {
        let area = self.area.clone();
        let readings = self.recognise(&[(time, image, &area)], Instant::now())?;
        only_reading(readings)
    }

    /// Recognises a robot camera frame (decoding JPEG or PNG bytes); its time is the
    /// frame's stamp in seconds.
    pub fn push_camera(&mut self, frame: &CameraFrame) -> Result<Reading, VisionError> {
        let readings = self.push_cameras(std::slice::from_ref(&frame))?;
        only_reading(readings)
    }

    /// Recognises camera frames that arrived together, oldest first, encoding them in
    /// batches of the encoder's size: a backlog is worked off faster than frame by
    /// frame. Each frame's reading is as if it had been pushed alone. A JPEG whose
    /// gazing area is large enough for the encoder at a reduced size is decoded at that
    /// size (see [`super::frame::decode_for_area`]).
    pub fn push_cameras(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, VisionError> {
        let started = Instant::now();
        let need = self.encoder.crop_side_needed();
        // The encoded frames decode together (on several cores); raw ones are read
        // where they lie.
        let jobs: Vec<(&[u8], String)> = frames
            .iter()
            .filter_map(|frame| match frame.image.contents() {
                FrameContents::Encoded(bytes) => Some((
                    bytes,
                    format!("{} frame at {:.3} s", frame.view, frame.stamp.as_secs_f64()),
                )),
                FrameContents::Raw(_) => None,
            })
            .collect();
        let mut decoded_jpegs = decode_batch_for_area(&jobs, Some(&self.area), need)?.into_iter();
        let mut decoded: Vec<(Cow<'_, RgbImage>, GazingArea)> = Vec::with_capacity(frames.len());
        for frame in frames {
            decoded.push(match frame.image.contents() {
                FrameContents::Raw(image) => (Cow::Borrowed(image), self.area.clone()),
                FrameContents::Encoded(_) => {
                    let d = decoded_jpegs.next().ok_or_else(|| {
                        VisionError::Runtime("a decoded frame went missing".to_string())
                    })?;
                    let area = d.area.unwrap_or_else(|| self.area.clone());
                    (Cow::Owned(d.image), area)
                }
            });
        }
        let pictures: Vec<(f64, &RgbImage, &GazingArea)> = frames
            .iter()
            .zip(&decoded)
            .map(|(frame, (image, area))| (frame.stamp.as_secs_f64(), image.as_ref(), area))
            .collect();
        self.recognise(&pictures, started)
    }

    /// Frames the encoder takes in one run.
    pub fn max_batch(&self) -> usize {
        self.encoder.max_batch().max(1)
    }

    /// Crops, encodes (in batches), reads the probe and feeds the detector, in time
    /// order; `started` is when the work on these pictures began (decoding counts).
    fn recognise(
        &mut self,
        pictures: &[(f64, &RgbImage, &GazingArea)],
        started: Instant,
    ) -> Result<Vec<Reading>, VisionError> {
        // Every time is checked before any frame reaches the detector, so a bad frame
        // leaves the recogniser as it was.
        let mut last = self.last_time;
        for &(time, _, _) in pictures {
            if !time.is_finite() {
                return Err(VisionError::Input(format!(
                    "frame time {time} is not a number"
                )));
            }
            if let Some(last) = last
                && time < last
            {
                return Err(VisionError::Input(format!(
                    "frame at {time:.3} s comes before the previous one at {last:.3} s"
                )));
            }
            last = Some(time);
        }
        let views = pictures
            .iter()
            .map(|(_, image, area)| area.view(image))
            .collect::<Result<Vec<_>, _>>()?;
        let mut embeddings = Vec::with_capacity(views.len());
        for chunk in views.chunks(self.max_batch()) {
            let batch = self.encoder.encode(chunk)?;
            if batch.len() != chunk.len() {
                return Err(VisionError::Runtime(format!(
                    "the encoder returned {} embeddings for {} crops",
                    batch.len(),
                    chunk.len()
                )));
            }
            embeddings.extend(batch);
        }
        // The probe reads against a copy of the window: a frame that fails leaves the
        // recogniser as it was (the window is kept only once every frame read).
        let mut lookback = self.lookback.clone();
        let probabilities = pictures
            .iter()
            .zip(&embeddings)
            .map(|(&(time, _, _), e)| {
                let earlier = lookback.push(time, e);
                self.probe.assess(e, earlier)
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.lookback = lookback;
        let mut readings = Vec::with_capacity(pictures.len());
        for ((&(time, _, _), view), (probability, familiar)) in
            pictures.iter().zip(&views).zip(probabilities)
        {
            let detection = self.detector.push_assessed(time, probability, familiar);
            self.first_time.get_or_insert(time);
            self.last_time = Some(time);
            readings.push(Reading {
                time,
                probability,
                familiar,
                detection,
                crop: view.to_image(),
            });
        }
        self.busy += started.elapsed();
        Ok(readings)
    }

    /// Forgets every frame, to watch the same state again from scratch.
    pub fn reset(&mut self) -> Result<(), VisionError> {
        self.detector = Detector::new(self.config)?;
        self.lookback.clear();
        self.busy = Duration::ZERO;
        self.first_time = None;
        self.last_time = None;
        Ok(())
    }

    /// The state watched, as the session's `[probes]` names it.
    pub fn state(&self) -> &str {
        &self.state
    }

    /// The probe.
    pub fn probe(&self) -> &Probe {
        &self.probe
    }

    /// The probe file, when opened from a session.
    pub fn probe_path(&self) -> Option<&Path> {
        self.probe_path.as_deref()
    }

    /// The gazing area cropped from every frame.
    pub fn area(&self) -> &GazingArea {
        &self.area
    }

    /// The camera topic of the view watched, when opened from a session.
    pub fn topic(&self) -> Option<&str> {
        self.topic.as_deref()
    }

    /// The name of the view watched (`pan`), when opened from a session.
    pub fn view(&self) -> Option<&str> {
        self.view.as_deref()
    }

    /// The detector settings in force.
    pub fn config(&self) -> DetectorConfig {
        self.config
    }

    /// How long to wait for the change before asking the operator: three times the
    /// longest training timeline.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// The detection so far.
    pub fn detection(&self) -> Option<Detection> {
        self.detector.detection()
    }

    /// Every `(time, p(post-change))` so far.
    pub fn trace(&self) -> &[(f64, f64)] {
        self.detector.trace()
    }

    /// Seconds from the first frame to the latest.
    pub fn elapsed(&self) -> f64 {
        match (self.first_time, self.last_time) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// How fast frames arrive and how fast they are processed.
    pub fn stats(&self) -> LiveStats {
        let frames = self.detector.trace().len();
        let busy = self.busy.as_secs_f64();
        let span = self.elapsed();
        LiveStats {
            frames,
            frames_per_second: (frames > 0).then(|| frames as f64 / busy.max(1e-9)),
            input_rate: (frames > 1 && span > 0.0).then(|| (frames - 1) as f64 / span),
        }
    }
}

/// The reading of a single pushed picture: [`LiveRecogniser::recognise`] gives one per
/// picture or fails.
fn only_reading(mut readings: Vec<Reading>) -> Result<Reading, VisionError> {
    readings
        .pop()
        .ok_or_else(|| VisionError::Runtime("the recogniser returned no reading".into()))
}

/// A state of an ingredient that a session has a trained probe for.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainedProbe {
    /// The ingredient (`butter`).
    pub ingredient: String,
    /// The state as the cooking functions name it and `[probes]` keys it (`melt`).
    pub state: String,
    /// The state the probe was trained on, as the recordings label it (`melted-butter`).
    pub trained_state: String,
    /// The probe file.
    pub path: PathBuf,
    /// The vessel the probe was trained on, when known.
    pub vessel: Option<String>,
    /// How long to wait for the change before asking the operator.
    pub timeout: Duration,
}

/// The trained probes of a session, and why any `[probes]` entry is unusable.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProbeIndex {
    /// One entry per (ingredient, state) pair.
    pub probes: Vec<TrainedProbe>,
    /// `[probes]` entries that cannot be used, each with the reason (a probe not
    /// trained yet, a malformed file, no known ingredient).
    pub unusable: Vec<String>,
}

impl ProbeIndex {
    /// The probe for `state` of `ingredient`, if trained.
    pub fn find(&self, ingredient: &str, state: &str) -> Option<&TrainedProbe> {
        self.probes
            .iter()
            .find(|p| p.ingredient == ingredient && p.state == state)
    }

    /// The (ingredient, state) pairs with a trained probe.
    pub fn pairs(&self) -> Vec<(&str, &str)> {
        self.probes
            .iter()
            .map(|p| (p.ingredient.as_str(), p.state.as_str()))
            .collect()
    }
}

/// The ingredients of the calls in the session's cooking functions whose target state
/// is `state`.
fn ingredients_in_functions(session: &Session, state: &str) -> BTreeSet<String> {
    let path = session.functions_path();
    let Ok(text) = std::fs::read_to_string(&path) else {
        return BTreeSet::new();
    };
    let report = analyse_sequence(&text, &path.display().to_string(), None);
    let mut found = BTreeSet::new();
    for call in &report.sequence.calls {
        let params = call.function.params();
        let state_at = params.iter().position(|p| p.kind == Kind::State);
        let ingredient_at = params.iter().position(|p| p.kind == Kind::Ingredient);
        if let (Some(s), Some(i)) = (state_at, ingredient_at)
            && call.arg(s) == state
            && !call.arg(i).is_empty()
        {
            found.insert(call.arg(i).to_string());
        }
    }
    found
}

/// Which (ingredient, state) pairs of a session have a trained probe. The ingredient
/// is the one the probe file names, else each ingredient the session's cooking
/// functions bring to that state.
pub fn trained_probes(session: &Session) -> ProbeIndex {
    let mut index = ProbeIndex::default();
    for (state, relative) in &session.config.probes {
        let path = session.dir().join(relative);
        if !path.is_file() {
            index.unusable.push(format!(
                "{state}: {} is not trained yet",
                relative.display()
            ));
            continue;
        }
        let probe = match Probe::load(&path) {
            Ok(p) => p,
            Err(e) => {
                index.unusable.push(format!("{state}: {e}"));
                continue;
            }
        };
        let timeout = match timeout_of(state, &probe) {
            Ok(t) => t,
            Err(e) => {
                index.unusable.push(e.to_string());
                continue;
            }
        };
        let ingredients = match &probe.ingredient {
            Some(i) => BTreeSet::from([i.clone()]),
            None => ingredients_in_functions(session, state),
        };
        if ingredients.is_empty() {
            index.unusable.push(format!(
                "{state}: neither {} nor the cooking functions say whose state it is",
                relative.display()
            ));
        }
        for ingredient in ingredients {
            index.probes.push(TrainedProbe {
                ingredient,
                state: state.clone(),
                trained_state: probe.state.clone(),
                path: path.clone(),
                vessel: probe.vessel.clone(),
                timeout,
            });
        }
    }
    index
}
