//! Recordings of watched views, their tails, their labels and the simulator's ground truth.

use chrono::Utc;

use crate::app::effect::Report;
use crate::app::executor::JournalWriteError;
use crate::robot::sim::CAMERA_BACKLOG;
use crate::robot::{CameraFrame, FrameImage, Robot};
use crate::robot::{TrueChange, ViewInfo};
use crate::session::image::CompressedFormat;
use crate::session::journal::Event;
use crate::session::labels::{InvalidLabel, Label, LabelError, LabelSet, LabelSource};
use crate::session::recording::{RecordingOptions, RecordingWriter};

use super::{
    Driver, LEFT_ALONE_HORIZON, RECORDING_TAIL_MAX_S, RECORDING_TAIL_S, TRUE_CHANGE_EVENT,
    clock_now,
};

/// Why a state change could not be labelled in a recording of the session.
#[derive(Debug, thiserror::Error)]
pub enum MarkError {
    /// No step was watched, so there is no recording to put the mark in.
    #[error("no recording to label: marks label the recording of a watched step")]
    NoRecording,
    /// The recording has started but holds no frame to time the mark by.
    #[error("the recording has no frame yet: mark again in a moment")]
    NoFrameYet,
    /// `labels.toml` could not be read or written.
    #[error(transparent)]
    Labels(#[from] LabelError),
    /// The label has an impossible value (a state name with a space, say).
    #[error(transparent)]
    Invalid(#[from] InvalidLabel),
    /// The simulator's true change could not be journalled before it is labelled.
    #[error(transparent)]
    Journal(#[from] JournalWriteError),
    /// The thread that drives the robot and films its views has ended.
    #[error("the robot driver is not running")]
    DriverGone,
    /// The driver thread did not answer in time.
    #[error("the robot driver did not answer")]
    DriverSilent,
}

/// The recording made while a probe watches a view.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct OpenRecording {
    /// Relative to the session directory (`recordings/....mcap`).
    pub(super) name: String,
    pub(super) topic: String,
    pub(super) state: String,
    /// What is watched: the ingredient and the vessel it cooks in.
    pub(super) ingredient: String,
    pub(super) vessel: String,
    /// Clock time (s) and stamp (ns) of its first frame.
    pub(super) start: Option<(f64, u64)>,
    /// Stamp (ns) of its last frame.
    pub(super) end_ns: u64,
}

impl OpenRecording {
    /// The true change among `changes` of what this recording watches, from its first
    /// frame on; `None` before the first frame.
    fn truth_in<'c>(&self, changes: &'c [TrueChange]) -> Option<&'c TrueChange> {
        let (_, start_ns) = self.start?;
        changes.iter().find(|c| {
            c.ingredient == self.ingredient
                && c.vessel == self.vessel
                && c.stamp.as_nanos() as u64 >= start_ns
        })
    }
}

/// A recording that goes on after its watch ended, until `until` (clock seconds).
pub(super) struct Tail {
    pub(super) view: String,
    pub(super) writer: RecordingWriter,
    pub(super) open: OpenRecording,
    /// The stamp (ns) of the last frame to film: frames arrive behind the clock when
    /// the driver is loaded, so the tail ends by the frames' time, not the clock's.
    pub(super) until_ns: u64,
    /// Clock time (s) at which the tail ends anyway, should frames stop coming.
    pub(super) deadline: f64,
}

/// A frame as recorded: compressed images as the robot sent them, pixels as JPEG.
pub(super) fn compressed(image: &FrameImage) -> Option<(CompressedFormat, Vec<u8>)> {
    match image {
        FrameImage::Jpeg(bytes) => Some((CompressedFormat::Jpeg, bytes.as_ref().clone())),
        FrameImage::Png(bytes) => Some((CompressedFormat::Png, bytes.as_ref().clone())),
        // The bytes the recogniser read.
        FrameImage::Rendered(rendered) => rendered
            .jpeg()
            .ok()
            .map(|bytes| (CompressedFormat::Jpeg, bytes.to_vec())),
        FrameImage::Rgb(rgb) => crate::robot::encode_jpeg(rgb, 85)
            .ok()
            .map(|jpeg| (CompressedFormat::Jpeg, jpeg)),
    }
}

impl Driver {
    pub(super) fn open_recording(
        &self,
        view: &ViewInfo,
        state: &str,
        ingredient: &str,
    ) -> Option<(RecordingWriter, OpenRecording)> {
        let dir = self
            .setup
            .session_dir
            .join(crate::session::directory::RECORDINGS_DIR);
        let stamp = Utc::now().format("%Y%m%dT%H%M%S");
        let name = format!("recordings/{stamp}-{state}.mcap");
        let created = std::fs::create_dir_all(&dir)
            .map_err(|e| e.to_string())
            .and_then(|()| {
                RecordingWriter::create(
                    self.setup.session_dir.join(&name),
                    RecordingOptions::default(),
                )
                .map_err(|e| e.to_string())
            });
        match created {
            Ok(writer) => Some((
                writer,
                OpenRecording {
                    name,
                    topic: view.topic.clone(),
                    state: state.to_string(),
                    ingredient: ingredient.to_string(),
                    vessel: view.vessel.clone(),
                    start: None,
                    end_ns: 0,
                },
            )),
            Err(reason) => {
                self.report(Report::Log {
                    error: true,
                    text: format!("not recording the watched view: {reason}"),
                });
                None
            }
        }
    }

    /// Ends the watch; its recording goes on for [`RECORDING_TAIL_S`] seconds.
    pub(super) fn end_watch(&mut self) {
        self.finish_tail();
        let Some(watching) = self.watching.take() else {
            return;
        };
        if let Some((writer, open)) = watching.recording {
            let length = self.tail_length(&open);
            let until_ns = open.end_ns + (length * 1e9) as u64;
            // Frames lag the clock by at most the simulator's camera backlog; a robot's
            // by its link's delay, which this also covers.
            let slack = CAMERA_BACKLOG.as_secs_f64() + 1.0;
            let deadline = clock_now(&self.setup.clock).as_secs_f64() + length + slack;
            self.tail = Some(Tail {
                view: watching.view,
                writer,
                open,
                until_ns,
                deadline,
            });
        }
    }

    /// How long (s of frame time) an ended watch's recording goes on after its last
    /// frame: [`RECORDING_TAIL_S`], or, when the simulator says the watched change
    /// comes later than that frame (the detection was early), until a second past it,
    /// up to [`RECORDING_TAIL_MAX_S`], so that the recording holds the change its label
    /// marks.
    pub(super) fn tail_length(&self, open: &OpenRecording) -> f64 {
        // The change may have happened in the kitchen already but not yet in the
        // frames recorded, when they lag behind it.
        let stamp =
            |changes: Vec<TrueChange>| open.truth_in(&changes).map(|c| c.stamp.as_nanos() as u64);
        let truth = stamp(self.true_changes()).or_else(|| stamp(self.true_changes_left_alone()));
        match truth {
            Some(stamp_ns) if stamp_ns > open.end_ns => {
                let ahead = (stamp_ns - open.end_ns) as f64 / 1e9 + 1.0;
                ahead.clamp(RECORDING_TAIL_S, RECORDING_TAIL_MAX_S)
            }
            _ => RECORDING_TAIL_S,
        }
    }

    /// Completes the recording of an ended watch.
    pub(super) fn finish_tail(&mut self) {
        if let Some(tail) = self.tail.take() {
            self.finish_recording(tail.writer, tail.open);
        }
    }

    /// Ends the watch and completes its recording (and an ended watch's) now.
    pub(super) fn close_recording(&mut self) {
        self.finish_tail();
        let Some(watching) = self.watching.take() else {
            return;
        };
        if let Some((writer, open)) = watching.recording {
            self.finish_recording(writer, open);
        }
    }

    /// Completes a recording with the labels marked in it.
    pub(super) fn finish_recording(&mut self, mut writer: RecordingWriter, open: OpenRecording) {
        let labels_path = self
            .setup
            .session_dir
            .join(crate::session::directory::LABELS_FILE);
        let changes = self.true_changes();
        match self.label_true_change(&open, &labels_path, &changes, false) {
            Ok(true) => {}
            // The change is still to come: its truth is journalled once it happens.
            Ok(false) => self.awaiting_truth.push(open.clone()),
            Err(error) => self.report(Report::Log {
                error: true,
                text: error.to_string(),
            }),
        }
        if let Ok(labels) = LabelSet::load(&labels_path) {
            let mine: Vec<Label> = labels
                .for_recording(&open.name)
                .into_iter()
                .cloned()
                .collect();
            if let Err(e) = writer.set_labels(&mine) {
                self.report(Report::Log {
                    error: true,
                    text: e.to_string(),
                });
            }
        }
        match writer.finish() {
            Ok(path) => self.report(Report::Log {
                error: false,
                text: format!("recorded {}", path.display()),
            }),
            Err(e) => self.report(Report::Log {
                error: true,
                text: e.to_string(),
            }),
        }
        self.last_recording = Some(open);
    }

    /// Journals the simulator's ground truth of the watched change among `changes`
    /// (`left_alone`: as the kitchen left as it is would make it happen), and labels
    /// the recording with it when it lies within the recorded frames, unless the
    /// operator labelled that state in it. A truth outside the frames labels nothing:
    /// a label must point at a frame of its recording, or training learns the wrong
    /// side of the change. False when `changes` hold no such change.
    pub(super) fn label_true_change(
        &self,
        open: &OpenRecording,
        labels_path: &std::path::Path,
        changes: &[TrueChange],
        left_alone: bool,
    ) -> Result<bool, MarkError> {
        let (Some(_), Some((_, start_ns))) = (self.runner.as_ref(), open.start) else {
            return Ok(true);
        };
        let Some(truth) = open.truth_in(changes) else {
            return Ok(false);
        };
        let stamp_ns = truth.stamp.as_nanos() as u64;
        let recorded = stamp_ns <= open.end_ns;
        self.setup.journal.append(Event::Other {
            name: TRUE_CHANGE_EVENT.to_string(),
            payload: serde_json::json!({
                "recording": open.name,
                "state": open.state,
                "stamp_ns": stamp_ns,
                "at_s": (stamp_ns - start_ns) as f64 / 1e9,
                "recorded": recorded,
                "left_alone": left_alone,
            }),
        })?;
        if !recorded {
            return Ok(true);
        }
        let mut labels = LabelSet::load(labels_path)?;
        if labels
            .for_recording(&open.name)
            .iter()
            .any(|l| l.state == open.state)
        {
            return Ok(true);
        }
        labels.add(Label {
            recording: open.name.clone(),
            topic: open.topic.clone(),
            state: open.state.clone(),
            at_s: (stamp_ns - start_ns) as f64 / 1e9,
            stamp_ns,
            source: LabelSource::Simulator,
            created_at: Utc::now(),
        })?;
        labels.save(labels_path)?;
        Ok(true)
    }

    /// The robot's true changes so far (none for a real robot).
    pub(super) fn true_changes(&self) -> Vec<TrueChange> {
        self.runner
            .as_ref()
            .and_then(|r| r.robot.ground_truth())
            .map(|truth| truth.true_changes())
            .unwrap_or_default()
    }

    /// Labels the recordings still waiting for their true change, once it happened.
    pub(super) fn label_awaited_truths(&mut self) {
        if self.awaiting_truth.is_empty() {
            return;
        }
        let changes = self.true_changes();
        self.label_awaited_from(&changes, false);
    }

    /// The kitchen is left as it is (the session quits, another kitchen replaces
    /// it): a change still to come goes on without anyone watching, as an egg in a
    /// pan off the burner goes on setting, so the recordings waiting for it keep the
    /// label of when the simulator says it happens.
    pub(super) fn label_awaited_left_alone(&mut self) {
        if self.awaiting_truth.is_empty() {
            return;
        }
        let changes = self.true_changes_left_alone();
        self.label_awaited_from(&changes, true);
        self.awaiting_truth.clear();
    }

    /// The robot's true changes so far and to come if left as it is now.
    pub(super) fn true_changes_left_alone(&self) -> Vec<TrueChange> {
        self.runner
            .as_ref()
            .and_then(|r| r.robot.ground_truth())
            .map(|truth| truth.true_changes_left_alone(LEFT_ALONE_HORIZON))
            .unwrap_or_default()
    }

    pub(super) fn label_awaited_from(&mut self, changes: &[TrueChange], left_alone: bool) {
        let labels_path = self
            .setup
            .session_dir
            .join(crate::session::directory::LABELS_FILE);
        let waiting = std::mem::take(&mut self.awaiting_truth);
        for open in waiting {
            match self.label_true_change(&open, &labels_path, changes, left_alone) {
                Ok(true) => {}
                Ok(false) => self.awaiting_truth.push(open),
                Err(error) => self.report(Report::Log {
                    error: true,
                    text: error.to_string(),
                }),
            }
        }
    }

    /// Films an ended watch's view until its tail is over.
    pub(super) fn tail_frame(&mut self, frame: &CameraFrame) {
        let Some(tail) = self.tail.as_mut() else {
            return;
        };
        // The frames decide, not the clock: after the driver stalled, the frames it
        // gets at once still reach the tail's end. The deadline (checked on each poll,
        // after the frames) is for a camera that stopped.
        if frame.view != tail.view {
            return;
        }
        let stamp_ns = frame.stamp.as_nanos() as u64;
        if stamp_ns > tail.until_ns {
            return self.finish_tail();
        }
        tail.open.end_ns = tail.open.end_ns.max(stamp_ns);
        if let Some((format, bytes)) = compressed(&frame.image)
            && let Err(e) = tail.writer.write_image(
                &tail.open.topic,
                stamp_ns as i64,
                &frame.view,
                format,
                &bytes,
            )
        {
            self.report(Report::Log {
                error: true,
                text: format!("recording stopped: {e}"),
            });
            self.finish_tail();
        }
    }

    /// Records a camera frame where a recording is open; true when it is of the
    /// watched view, to be recognised.
    pub(super) fn record_frame(&mut self, frame: &CameraFrame) -> bool {
        let now = clock_now(&self.setup.clock).as_secs_f64();
        self.tail_frame(frame);
        let Some(watching) = self.watching.as_mut() else {
            return false;
        };
        if frame.view != watching.view {
            return false;
        }
        watching.feed.saw(frame);
        let stamp_ns = frame.stamp.as_nanos() as u64;
        if let Some((writer, open)) = watching.recording.as_mut() {
            if open.start.is_none() {
                open.start = Some((now, stamp_ns));
            }
            open.end_ns = open.end_ns.max(stamp_ns);
            if let Some((format, bytes)) = compressed(&frame.image)
                && let Err(e) =
                    writer.write_image(&open.topic, stamp_ns as i64, &frame.view, format, &bytes)
            {
                self.reports.report(Report::Log {
                    error: true,
                    text: format!("recording stopped: {e}"),
                });
                watching.recording = None;
            }
        }
        true
    }

    pub(super) fn mark(&self, at: f64) -> Result<String, MarkError> {
        let open = self
            .watching
            .as_ref()
            .and_then(|w| w.recording.as_ref().map(|(_, open)| open))
            .or(self.tail.as_ref().map(|t| &t.open))
            .or(self.last_recording.as_ref())
            .ok_or(MarkError::NoRecording)?;
        let (start_t, start_ns) = open.start.ok_or(MarkError::NoFrameYet)?;
        // The operator sees the latest frame: when recognition lags the clock, the
        // change is at that frame, not later.
        let latest_s = open.end_ns.saturating_sub(start_ns) as f64 / 1e9;
        let at_s = (at - start_t).clamp(0.0, latest_s.max(0.0));
        let labels_path = self
            .setup
            .session_dir
            .join(crate::session::directory::LABELS_FILE);
        let mut labels = LabelSet::load(&labels_path)?;
        labels.add(Label {
            recording: open.name.clone(),
            topic: open.topic.clone(),
            state: open.state.clone(),
            at_s,
            stamp_ns: start_ns + (at_s * 1e9) as u64,
            source: LabelSource::Operator,
            created_at: Utc::now(),
        })?;
        labels.save(&labels_path)?;
        Ok(format!(
            "labelled {} at {at_s:.1} s in {}",
            open.state, open.name
        ))
    }
}
