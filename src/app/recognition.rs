//! The session's trained recognisers as the executor and the robot driver use them:
//! which (ingredient, state) pairs a probe recognises, and a live watch of a vessel's
//! camera with that probe. Probes that cannot be used are listed, so the console can
//! say why a state will be confirmed by the operator instead.

use std::time::Duration;

use super::execution::{Reading, Recognition, Watch};
use super::executor::Recognisers;
use crate::robot::{CameraFrame, ViewInfo};
use crate::session::Session;
use crate::vision::live::{LiveOptions, LiveRecogniser, ProbeIndex, trained_probes};

/// The recognisers of one session directory.
pub struct SessionRecognition {
    session: Session,
    index: ProbeIndex,
    options: LiveOptions,
}

impl SessionRecognition {
    /// The trained probes named by `dir/session.toml`.
    pub fn open(dir: &std::path::Path) -> Result<Self, String> {
        let session = Session::open(dir).map_err(|e| e.to_string())?;
        let index = trained_probes(&session);
        Ok(SessionRecognition {
            session,
            index,
            options: LiveOptions::default(),
        })
    }

    /// The (ingredient, state) pairs a probe recognises.
    pub fn pairs(&self) -> Vec<(String, String)> {
        self.index
            .pairs()
            .into_iter()
            .map(|(i, s)| (i.to_string(), s.to_string()))
            .collect()
    }

    /// `[probes]` entries that cannot be used, each with its reason.
    pub fn unusable(&self) -> &[String] {
        &self.index.unusable
    }
}

impl Recognisers for SessionRecognition {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        self.index
            .find(ingredient, state)
            .map(|probe| (probe.state.clone(), probe.timeout))
    }
}

impl Recognition for SessionRecognition {
    fn watch(&self, probe: &str, view: &ViewInfo) -> Result<Box<dyn Watch>, String> {
        let live = LiveRecogniser::open(&self.session, probe, Some(&view.vessel), &self.options)
            .map_err(|e| e.to_string())?;
        Ok(Box::new(LiveWatch { live }))
    }
}

/// A live recogniser seen as the driver's watch.
struct LiveWatch {
    live: LiveRecogniser,
}

impl Watch for LiveWatch {
    fn encoder(&self) -> String {
        self.live.probe().encoder.clone()
    }

    fn threshold(&self) -> f64 {
        self.live.config().threshold
    }

    fn push(&mut self, frame: &CameraFrame) -> Result<Reading, String> {
        let reading = self.live.push_camera(frame).map_err(|e| e.to_string())?;
        Ok(Reading {
            probability: reading.probability,
            changed: reading.detection.is_some(),
            crop: Some(reading.crop),
        })
    }
}
