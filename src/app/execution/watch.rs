//! Recognisers watching a vessel's view, and the driver's watch of the running action.

use std::sync::Arc;
use std::time::{Duration, Instant};

use image::RgbImage;

use crate::app::effect::Report;
use crate::app::executor::{Input, Phase, Recognisers};
use crate::app::screen_feed::ScreenFeed;
use crate::robot::{ActionId, ViewInfo};
use crate::robot::{CameraFrame, Robot};
use crate::session::SessionError;
use crate::vision::VisionError;

use super::{Driver, Watching, clock_now};

/// One recognition result of a [`Watch`].
#[derive(Debug, Clone)]
pub struct Reading {
    /// p(post-change) of the frame.
    pub probability: f64,
    /// True on the frame at which the detector declares the change.
    pub changed: bool,
    /// Whether the frame looked like those the probe was trained on; one that did
    /// not (an arm or steam over the food) did not count towards the change.
    pub familiar: bool,
    /// The gazing-area crop the encoder saw, for the screen.
    pub crop: Option<RgbImage>,
}

/// Why the session's recognisers cannot watch a view, read their probes again, or
/// recognise frames.
#[derive(Debug, thiserror::Error)]
pub enum RecognitionError {
    /// The session directory cannot be read (again).
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The probe cannot be opened, or frames cannot be recognised.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// The session names no recogniser of that name.
    #[error("no recogniser named {probe}")]
    NoProbe { probe: String },
    /// A retrained probe cannot watch; the running watch keeps its old probe.
    #[error("the retrained probe cannot watch, keeping the old one: {0}")]
    Retrained(#[source] VisionError),
}

/// A trained recogniser watching one vessel view.
pub trait Watch: Send {
    /// The encoder in use, as the screen names it.
    fn encoder(&self) -> String;
    /// The probability above which a frame counts as post-change.
    fn threshold(&self) -> f64;
    /// Recognises frames of the watched view that arrived together, oldest first:
    /// one reading each, in order. On an error the watch is as it was before.
    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, RecognitionError>;
    /// Frames the encoder takes in one run.
    fn max_batch(&self) -> usize;
    /// Frames a second it has recognised, from the time its work took; `None` before
    /// the first.
    fn frames_per_second(&self) -> Option<f64>;
}

/// Seconds of recognition work a backlog of frames may cost: beyond it the oldest
/// frames of the backlog are recorded but not recognised.
pub(super) const BACKLOG_BUDGET_S: f64 = 0.5;

/// How many of `arrived` frames of the watched view to recognise, the newest ones: all
/// of them while the recogniser keeps up. A recogniser slower than the camera (CLIP on
/// a small machine, a fast camera) would otherwise fall further behind with every
/// frame, and declare a change that happened long ago; so a backlog is cut to what it
/// takes in [`BACKLOG_BUDGET_S`] at its measured `rate` (at least one batch of
/// `batch`), and the decision never lags the camera by much more than that.
pub(super) fn frames_to_recognise(arrived: usize, rate: Option<f64>, batch: usize) -> usize {
    let Some(rate) = rate.filter(|r| r.is_finite() && *r > 0.0) else {
        return arrived;
    };
    let budget = ((rate * BACKLOG_BUDGET_S) as usize).max(batch).max(1);
    arrived.min(budget)
}

/// The session's recognisers: which states have a trained probe, and a live watch on a
/// view for one of them.
pub trait Recognition: Recognisers + Send + Sync {
    /// Starts watching `view` with `probe`.
    fn watch(&self, probe: &str, view: &ViewInfo) -> Result<Box<dyn Watch>, RecognitionError>;

    /// The session's probes changed on disk (one was retrained): read them again, and
    /// let running watches go on with the new probe.
    fn reload(&self) -> Result<(), RecognitionError> {
        Ok(())
    }
}

/// No trained recogniser: the operator confirms every visual state.
pub struct NoRecognition;

impl Recognisers for NoRecognition {
    fn probe_for(&self, _ingredient: &str, _state: &str) -> Option<(String, Duration)> {
        None
    }
}

impl Recognition for NoRecognition {
    fn watch(&self, probe: &str, _view: &ViewInfo) -> Result<Box<dyn Watch>, RecognitionError> {
        Err(RecognitionError::NoProbe {
            probe: probe.to_string(),
        })
    }
}

/// Adapts [`Recognition`] to the executor's object-safe recogniser bound.
pub(super) struct RecognisersOf(pub(super) Arc<dyn Recognition>);

impl Recognisers for RecognisersOf {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        self.0.probe_for(ingredient, state)
    }
}

impl Driver {
    pub(super) fn watch(&mut self, id: ActionId, probe: &str) {
        self.close_recording();
        let Some(action) = self.running_action() else {
            return;
        };
        let state = action.target_state().unwrap_or("").to_string();
        let vessel = action.vessel().unwrap_or_default();
        let Some(view) = self
            .runner
            .as_ref()
            .and_then(|r| r.robot.views().into_iter().find(|v| v.vessel == vessel))
        else {
            return self.cannot_watch(&state, &format!("no camera films {vessel}"));
        };
        let watch = match self.setup.recognition.watch(probe, &view) {
            Ok(watch) => watch,
            Err(reason) => return self.cannot_watch(&state, &reason),
        };
        self.report(Report::Watching {
            target: action.clone(),
            encoder: watch.encoder(),
            probe: Some(probe.to_string()),
            threshold: watch.threshold(),
        });
        let ingredient = action.ingredient().unwrap_or("").to_string();
        let recording = self.open_recording(&view, &state, &ingredient);
        self.watching = Some(Watching {
            id,
            view: view.name.clone(),
            watch,
            recording,
            frames: 0,
            told_skipping: false,
            started: Instant::now(),
            feed: ScreenFeed::new(&view.name, view.content.or(view.entire)),
        });
    }

    /// The probe cannot run: the operator decides, told plainly why.
    pub(super) fn cannot_watch(&mut self, state: &str, reason: &dyn std::fmt::Display) {
        self.show_by_eye();
        self.report(Report::NeedsConfirmation {
            target: state.to_string(),
            reason: format!("the recogniser cannot watch: {reason}"),
        });
    }

    /// Sends the running action's vessel view to the screen, for the operator who is
    /// asked whether the food is ready: a question by eye needs the picture.
    pub(super) fn show_by_eye(&mut self) {
        let Some(action) = self.running_action() else {
            return;
        };
        let vessel = action.vessel().unwrap_or_default();
        let view = self
            .runner
            .as_ref()
            .and_then(|r| r.robot.views().into_iter().find(|v| v.vessel == vessel));
        self.eye = view.map(|v| ScreenFeed::new(&v.name, v.entire.or(v.content)));
    }

    /// Recognises the watched view's frames that arrived together, oldest first,
    /// skipping the oldest when recognition has fallen behind the camera.
    pub(super) fn recognise(&mut self, frames: &[&CameraFrame]) {
        let now = clock_now(&self.setup.clock).as_secs_f64();
        let Some(watching) = self.watching.as_mut() else {
            return;
        };
        if frames.is_empty() {
            return;
        }
        let rate = watching.watch.frames_per_second();
        let arrived = frames.len();
        let keep = frames_to_recognise(arrived, rate, watching.watch.max_batch());
        let frames = &frames[arrived - keep..];
        if keep < arrived && !watching.told_skipping {
            watching.told_skipping = true;
            self.reports.report(Report::Log {
                error: false,
                text: format!(
                    "recognition ({:.1} frames/s) is slower than the camera: it reads the newest frames and records all",
                    rate.unwrap_or(0.0)
                ),
            });
        }
        let read: Vec<(&CameraFrame, Reading)> = match watching.watch.push_batch(frames) {
            Ok(readings) => frames.iter().copied().zip(readings).collect(),
            // A failed batch left the watch as it was: each frame is tried alone, so
            // a frame that cannot be read costs only itself, up to the one that
            // declares the change.
            Err(_) if frames.len() > 1 => {
                let mut read = Vec::new();
                for &frame in frames {
                    match watching.watch.push_batch(&[frame]) {
                        Ok(mut one) => {
                            if let Some(reading) = one.pop() {
                                let changed = reading.changed;
                                read.push((frame, reading));
                                if changed {
                                    break;
                                }
                            }
                        }
                        Err(e) => self.reports.report(Report::Log {
                            error: true,
                            text: e.to_string(),
                        }),
                    }
                }
                read
            }
            Err(e) => {
                self.reports.report(Report::Log {
                    error: true,
                    text: e.to_string(),
                });
                return;
            }
        };
        // Each reading is placed at its own frame's time, counted back from the newest
        // frame that arrived, which is now: a batch read together is still a curve,
        // and the change is declared at the frame that showed it.
        let newest = frames.last().map_or(Duration::ZERO, |f| f.stamp);
        let frame_time =
            |frame: &CameraFrame| now - newest.saturating_sub(frame.stamp).as_secs_f64();
        let shown = read
            .iter()
            .position(|(_, reading)| reading.changed)
            .unwrap_or(read.len().saturating_sub(1));
        for (position, (frame, reading)) in read.into_iter().enumerate() {
            let Some(watching) = self.watching.as_mut() else {
                return;
            };
            watching.frames += 1;
            let fps = watching.frames as f64 / watching.started.elapsed().as_secs_f64().max(1e-3);
            let t = frame_time(frame);
            self.reports.report(Report::Confidence {
                t,
                p: reading.probability,
                familiar: reading.familiar,
                fps,
                camera_fps: watching.feed.camera_fps(),
            });
            // The newest reading's crop (or the declaring one's) is what the eye needs.
            if position == shown
                && let Some(crop) = &reading.crop
                && let Some(picture) = watching.feed.offer_crop(crop)
            {
                self.reports.report(Report::Crop(picture));
            }
            if reading.changed {
                let Some(runner) = self.runner.as_ref() else {
                    return;
                };
                let probe = match runner.executor.phase() {
                    Phase::Running {
                        wait: crate::app::executor::Wait::Detector { probe, .. },
                        ..
                    } => probe.clone(),
                    _ => return,
                };
                self.report(Report::ChangeDetected { t });
                self.input(Input::ChangeDetected {
                    probe,
                    probability: reading.probability,
                    log_time_ns: Some(frame.stamp.as_nanos() as u64),
                });
                return;
            }
        }
    }
}
