//! Synthetic camera timelines of one state change, for training and evaluating the
//! recognisers: a vessel set up just before the change (butter in a pan, water in a
//! pot, an egg in a buttered pan), its burner lit, filmed at a fixed rate, with the
//! true time of the change from the physics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::look::Look;
use super::physics::{AMBIENT_C, Change, Level, Physics, VesselKind};
use super::render::{Renderer, Surfaces};
use super::{DEFAULT_EPOCH, view_topic};
use crate::robot::{PixelRect, ViewInfo};
use crate::session::image::CompressedFormat;
use crate::session::labels::{Label, LabelSource};
use crate::session::recording::{RecordingError, RecordingOptions, RecordingWriter};

/// Name of the metadata record that describes a simulated timeline.
pub(crate) const SIM_METADATA: &str = "souschef.sim";
/// JPEG quality of recorded frames, and of the frames the simulated robot streams.
pub(crate) const JPEG_QUALITY: u8 = 90;

/// Longest timeline (s); a change must happen before it.
pub(crate) const MAX_DURATION_S: f64 = 1800.0;

/// What to record.
#[derive(Debug, Clone)]
pub struct TimelineSpec {
    pub change: Change,
    pub seed: u64,
    pub heat: Level,
    pub fps: f64,
    /// Length in seconds; by default about twice the time of the change.
    pub duration: Option<f64>,
    pub width: u32,
    pub height: u32,
    /// A randomised look (its frame size replaces `width` and `height`); `None`
    /// renders the simulator's own look.
    pub look: Option<u64>,
}

/// Why a timeline cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum TimelineError {
    #[error("--fps must be a positive number of frames per second, not {0}")]
    BadFps(f64),
    #[error("--duration must be a positive number of seconds up to {MAX_DURATION_S}, not {0}")]
    BadDuration(f64),
    #[error(
        "{change} happens at {at:.1} s, after the end of the {duration:.1} s recording; give a longer --duration"
    )]
    ChangeAfterEnd {
        change: &'static str,
        at: f64,
        duration: f64,
    },
    #[error("{change} does not happen within {MAX_DURATION_S} s at {heat} heat")]
    NoChange {
        change: &'static str,
        heat: &'static str,
    },
    #[error("cannot encode frame {index} as JPEG: {reason}")]
    Encode { index: usize, reason: String },
    #[error(transparent)]
    Recording(#[from] RecordingError),
    #[error("{path}: the file name is not valid UTF-8")]
    BadPath { path: PathBuf },
}

/// The PDDL state a change reaches, as its labels name it.
pub(crate) fn label_state(change: Change) -> &'static str {
    match change {
        Change::ButterMelting => "melted-butter",
        Change::WaterBoiling => "boiled-water",
        Change::EggCooking => "cooked-egg",
        Change::BroccoliBoiling => "boiled-broccoli",
        Change::BroccoliSauteing => "sauteed-broccoli",
    }
}

/// A planned timeline: its length, its view and the true time of the change.
#[derive(Debug, Clone)]
pub struct Timeline {
    pub spec: TimelineSpec,
    /// Length in seconds.
    pub duration: f64,
    /// Seconds from the first frame to the change.
    pub change_at: f64,
    pub view: ViewInfo,
    /// ROS stamp of the first frame.
    pub epoch: Duration,
    vessel: VesselKind,
    initial: Physics,
    look: Option<Look>,
}

impl Timeline {
    /// Sets the scene up and finds when the change happens.
    pub fn plan(spec: TimelineSpec) -> Result<Timeline, TimelineError> {
        if !(spec.fps.is_finite() && spec.fps > 0.0 && spec.fps <= 1000.0) {
            return Err(TimelineError::BadFps(spec.fps));
        }
        if let Some(d) = spec.duration
            && !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S)
        {
            return Err(TimelineError::BadDuration(d));
        }
        let (vessel, initial) = scene(spec.change, spec.heat, spec.seed);
        let mut probe = initial.clone();
        let mut change_at = None;
        let mut t = 0.0;
        while t < MAX_DURATION_S && change_at.is_none() {
            t += 1.0;
            probe.advance_to(Duration::from_secs_f64(t));
            change_at = probe
                .crossings()
                .iter()
                .find(|c| c.change == spec.change)
                .map(|c| c.at.as_secs_f64());
        }
        let Some(change_at) = change_at else {
            return Err(TimelineError::NoChange {
                change: spec.change.name(),
                heat: spec.heat.name(),
            });
        };
        let duration = match spec.duration {
            Some(d) => d,
            None => (change_at * 2.0)
                .max(change_at + 20.0)
                .ceil()
                .min(MAX_DURATION_S),
        };
        if change_at >= duration {
            return Err(TimelineError::ChangeAfterEnd {
                change: spec.change.name(),
                at: change_at,
                duration,
            });
        }
        let name = match vessel {
            VesselKind::FryingPan => "pan",
            VesselKind::Pot => "pot",
        };
        let mut spec = spec;
        let look = spec.look.map(|seed| Look::random(seed, duration));
        if let Some(look) = &look {
            (spec.width, spec.height) = look.size;
        }
        let renderer = Renderer::new(vessel, spec.width, spec.height, spec.seed);
        let view = ViewInfo {
            name: name.to_string(),
            vessel: vessel.name().to_string(),
            topic: view_topic(name),
            width: spec.width,
            height: spec.height,
            content: Some(renderer.content_rect()),
            entire: Some(renderer.entire_rect()),
        };
        Ok(Timeline {
            spec,
            duration,
            change_at,
            view,
            epoch: DEFAULT_EPOCH,
            vessel,
            initial,
            look,
        })
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        (self.duration * self.spec.fps).floor() as usize
    }

    /// The ground-truth label of this timeline for a recording at `recording`.
    pub fn label(&self, recording: &str) -> Label {
        let at = Duration::from_secs_f64(self.change_at);
        Label {
            recording: recording.to_string(),
            topic: self.view.topic.clone(),
            state: label_state(self.spec.change).to_string(),
            at_s: self.change_at,
            stamp_ns: (self.epoch + at).as_nanos() as u64,
            source: LabelSource::Simulator,
            created_at: chrono::Utc::now(),
        }
    }

    /// Writes the timeline as a recording of JPEG frames with its ground-truth label
    /// (and a metadata record describing the run: state, seed, heat, gazing areas); the
    /// file appears at `path` only when complete. Returns the label.
    pub fn record(&self, path: &Path) -> Result<Label, TimelineError> {
        let name =
            path.file_name()
                .and_then(|n| n.to_str())
                .ok_or_else(|| TimelineError::BadPath {
                    path: path.to_path_buf(),
                })?;
        let label = self.label(name);
        let mut writer = RecordingWriter::create(path, RecordingOptions::default())?;
        let frame_id = format!("{}_camera", self.view.name);
        for frame in self.jpeg_frames() {
            let (t, jpeg) = frame?;
            let stamp = (self.epoch + t).as_nanos() as i64;
            writer.write_image(
                &self.view.topic,
                stamp,
                &frame_id,
                CompressedFormat::Jpeg,
                &jpeg,
            )?;
        }
        writer.set_labels(std::slice::from_ref(&label))?;
        writer.set_metadata(SIM_METADATA, self.metadata());
        writer.finish()?;
        Ok(label)
    }

    fn metadata(&self) -> BTreeMap<String, String> {
        let rect = |r: Option<PixelRect>| {
            r.map_or_else(String::new, |r| {
                format!("{},{},{},{}", r.x0, r.y0, r.x1, r.y1)
            })
        };
        let mut map = BTreeMap::from([
            ("state".to_string(), self.spec.change.name().to_string()),
            ("seed".to_string(), self.spec.seed.to_string()),
            ("heat".to_string(), self.spec.heat.name().to_string()),
            ("fps".to_string(), self.spec.fps.to_string()),
            ("duration_s".to_string(), format!("{:.3}", self.duration)),
            ("change_at_s".to_string(), format!("{:.3}", self.change_at)),
            ("view".to_string(), self.view.name.clone()),
            ("vessel".to_string(), self.view.vessel.clone()),
            ("gaze_content".to_string(), rect(self.view.content)),
            ("gaze_entire".to_string(), rect(self.view.entire)),
        ]);
        if let Some(look) = &self.look {
            map.insert("look".to_string(), look.describe());
        }
        map
    }

    /// The frames in order as they are recorded, and as the simulated robot streams
    /// them: JPEG at the look's quality (90 without a look), each with its time from
    /// the start.
    pub fn jpeg_frames(
        &self,
    ) -> impl Iterator<Item = Result<(Duration, Vec<u8>), TimelineError>> + '_ {
        let quality = self.look.as_ref().map_or(JPEG_QUALITY, |l| l.jpeg_quality);
        self.frames().enumerate().map(move |(index, (t, image))| {
            crate::robot::encode_jpeg(&image, quality)
                .map(|jpeg| (t, jpeg))
                .map_err(|err| TimelineError::Encode {
                    index,
                    reason: err.to_string(),
                })
        })
    }

    /// The frames in order, each with its time from the start.
    pub fn frames(&self) -> impl Iterator<Item = (Duration, RgbImage)> + '_ {
        let mut physics = self.initial.clone();
        let mut renderer = Renderer::new(
            self.vessel,
            self.spec.width,
            self.spec.height,
            self.spec.seed,
        );
        if let Some(look) = &self.look {
            renderer.set_surfaces(Surfaces {
                worktop_tint: look.worktop_tint,
                worktop_lift: look.worktop_lift,
                vessel_tint: look.vessel_tint,
            });
        }
        (0..self.frame_count()).map(move |i| {
            let t = Duration::from_secs_f64(i as f64 / self.spec.fps);
            physics.advance_to(t);
            let mut image = RgbImage::new(self.spec.width, self.spec.height);
            renderer.render(physics.vessel(self.vessel), t.as_secs_f64(), &mut image);
            match &self.look {
                Some(look) => (t, look.apply(&image, t.as_secs_f64())),
                None => (t, image),
            }
        })
    }
}

/// The pan as a recipe that fries in butter leaves it for the next ingredient: butter
/// put in the cold pan, the burner lit at `heat`, the butter heated until it melted,
/// then the few seconds the robot takes to bring the next ingredient (drawn from the
/// seed). The physics clock restarts there, so the timeline begins as the ingredient
/// goes in, on a pan still heating up as it would in the kitchen.
fn buttered_as_in_the_kitchen(physics: &mut Physics, heat: Level, seed: u64) {
    physics.add(VesselKind::FryingPan, "butter");
    physics.set_burner(VesselKind::FryingPan, Some(heat));
    let mut t = 0.0;
    while t < MAX_DURATION_S && physics.crossings().is_empty() {
        t += 0.5;
        physics.advance_to(Duration::from_secs_f64(t));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xe99);
    t += rng.random_range(6.0..20.0);
    physics.advance_to(Duration::from_secs_f64(t));
    physics.restart_clock();
}

/// The cooktop just before the change, with the burner lit at `heat`.
fn scene(change: Change, heat: Level, seed: u64) -> (VesselKind, Physics) {
    let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(seed));
    let preheated = |physics: &mut Physics| {
        physics.set_burner(VesselKind::FryingPan, Some(heat));
        let target = match heat {
            Level::Low => 104.0,
            Level::Middle => 172.0,
            Level::High => 262.0,
        };
        physics.pan.temp_c = AMBIENT_C + (target - AMBIENT_C) * 0.85;
        physics.add(VesselKind::FryingPan, "butter");
        if let Some(butter) = physics.pan.contents.last_mut() {
            butter.progress = 1.0;
        }
    };
    let vessel = match change {
        Change::ButterMelting => {
            physics.add(VesselKind::FryingPan, "butter");
            VesselKind::FryingPan
        }
        Change::WaterBoiling => {
            physics.add(VesselKind::Pot, "water");
            VesselKind::Pot
        }
        Change::EggCooking => {
            buttered_as_in_the_kitchen(&mut physics, heat, seed);
            physics.add(VesselKind::FryingPan, "egg");
            VesselKind::FryingPan
        }
        Change::BroccoliBoiling => {
            physics.add(VesselKind::Pot, "water");
            physics.pot.temp_c = 100.0;
            physics.add(VesselKind::Pot, "broccoli");
            VesselKind::Pot
        }
        Change::BroccoliSauteing => {
            preheated(&mut physics);
            physics.add(VesselKind::FryingPan, "broccoli");
            if let Some(broccoli) = physics.pan.contents.last_mut() {
                broccoli.progress = 0.9;
            }
            VesselKind::FryingPan
        }
    };
    physics.set_burner(vessel, Some(heat));
    (vessel, physics)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(change: Change, seed: u64) -> TimelineSpec {
        TimelineSpec {
            change,
            seed,
            heat: Level::Middle,
            fps: 2.0,
            duration: None,
            width: 160,
            height: 120,
            look: None,
        }
    }

    #[test]
    fn each_state_changes_within_its_timeline_and_seeds_differ() {
        for change in [
            Change::ButterMelting,
            Change::WaterBoiling,
            Change::EggCooking,
        ] {
            let a = Timeline::plan(spec(change, 1)).unwrap();
            let b = Timeline::plan(spec(change, 2)).unwrap();
            assert!(
                a.change_at > 10.0 && a.change_at < a.duration,
                "{change:?} at {}",
                a.change_at
            );
            assert!(
                (a.change_at - b.change_at).abs() > 0.05,
                "{change:?}: seeds vary"
            );
            assert_eq!(a.frame_count(), (a.duration * 2.0) as usize);
        }
    }

    #[test]
    fn a_short_duration_that_misses_the_change_is_refused() {
        let mut s = spec(Change::WaterBoiling, 1);
        s.duration = Some(5.0);
        assert!(matches!(
            Timeline::plan(s),
            Err(TimelineError::ChangeAfterEnd { .. })
        ));
        let mut s = spec(Change::WaterBoiling, 1);
        s.fps = 0.0;
        assert!(matches!(Timeline::plan(s), Err(TimelineError::BadFps(_))));
    }

    #[test]
    fn a_recorded_timeline_reads_back_with_its_label() {
        use crate::session::recording::RecordingReader;
        let dir = tempfile::tempdir().unwrap();
        let mut s = spec(Change::ButterMelting, 4);
        s.heat = Level::High;
        s.fps = 1.0;
        let timeline = Timeline::plan(s).unwrap();
        let path = dir.path().join("butter.mcap");
        let label = timeline.record(&path).unwrap();
        let reader = RecordingReader::open(&path).unwrap();
        assert_eq!(reader.message_count(), timeline.frame_count() as u64);
        let labels = reader.labels().unwrap();
        assert_eq!(labels.len(), 1);
        assert_eq!(labels[0].state, "melted-butter");
        assert_eq!(labels[0].topic, "/kitchen/pan/image/compressed");
        assert!((labels[0].at_s - timeline.change_at).abs() < 1e-9);
        assert_eq!(labels[0].stamp_ns, label.stamp_ns);
        assert_eq!(reader.start_ns(), Some(DEFAULT_EPOCH.as_nanos() as u64));
        let sim = reader
            .metadata()
            .iter()
            .find(|m| m.name == SIM_METADATA)
            .unwrap();
        assert_eq!(sim.metadata.get("heat").map(String::as_str), Some("high"));
    }

    #[test]
    fn frames_come_at_the_frame_rate() {
        let mut s = spec(Change::ButterMelting, 3);
        s.duration = Some(60.0);
        let timeline = Timeline::plan(s).unwrap();
        let frames: Vec<_> = timeline.frames().take(3).collect();
        assert_eq!(frames[1].0, Duration::from_millis(500));
        assert_eq!((frames[0].1.width(), frames[0].1.height()), (160, 120));
    }
}
