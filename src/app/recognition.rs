//! The session's trained recognisers as the executor and the robot driver use them:
//! which (ingredient, state) pairs a probe recognises, and a live watch of a vessel's
//! camera with that probe. Probes that cannot be used are listed, so the console can
//! say why a state will be confirmed by the operator instead. A retrained probe is read
//! again on [`Recognition::reload`] and running watches switch to it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use std::time::Duration;

use super::execution::{Reading, Recognition, RecognitionError, Watch};
use super::executor::Recognisers;
use crate::robot::{CameraFrame, ViewInfo};
use crate::session::Session;
use crate::vision::VisionError;
use crate::vision::live::{LiveOptions, LiveRecogniser, ProbeIndex, trained_probes};

/// The session and its probes as last read from disk.
struct Loaded {
    session: Session,
    index: ProbeIndex,
}

/// What the recognition and its watches share: the loaded probes, and a generation
/// counter that a reload bumps so that running watches switch to the new probes.
struct Shared {
    loaded: RwLock<Loaded>,
    generation: AtomicU64,
    options: LiveOptions,
}

impl Shared {
    fn read(&self) -> std::sync::RwLockReadGuard<'_, Loaded> {
        self.loaded
            .read()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// The recognisers of one session directory.
pub struct SessionRecognition {
    shared: Arc<Shared>,
}

impl SessionRecognition {
    /// The trained probes named by `dir/session.toml`.
    pub fn open(dir: &std::path::Path) -> Result<Self, RecognitionError> {
        let session = Session::open(dir)?;
        let index = trained_probes(&session);
        Ok(SessionRecognition {
            shared: Arc::new(Shared {
                loaded: RwLock::new(Loaded { session, index }),
                generation: AtomicU64::new(0),
                options: LiveOptions::default(),
            }),
        })
    }

    /// The (ingredient, state) pairs a probe recognises.
    pub fn pairs(&self) -> Vec<(String, String)> {
        self.shared
            .read()
            .index
            .pairs()
            .into_iter()
            .map(|(i, s)| (i.to_string(), s.to_string()))
            .collect()
    }

    /// `[probes]` entries that cannot be used, each with its reason.
    pub fn unusable(&self) -> Vec<String> {
        self.shared.read().index.unusable.clone()
    }

    /// How many times the probes were read again since opening.
    pub fn generation(&self) -> u64 {
        self.shared.generation.load(Ordering::SeqCst)
    }
}

impl Recognisers for SessionRecognition {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        self.shared
            .read()
            .index
            .find(ingredient, state)
            .map(|probe| (probe.state.clone(), probe.timeout))
    }
}

impl Recognition for SessionRecognition {
    fn watch(&self, probe: &str, view: &ViewInfo) -> Result<Box<dyn Watch>, RecognitionError> {
        let generation = self.shared.generation.load(Ordering::SeqCst);
        let live = open_live(&self.shared, probe, &view.vessel)?;
        Ok(Box::new(LiveWatch {
            live,
            probe: probe.to_string(),
            vessel: view.vessel.clone(),
            shared: Arc::clone(&self.shared),
            generation,
        }))
    }

    fn reload(&self) -> Result<(), RecognitionError> {
        let dir = self.shared.read().session.dir().to_path_buf();
        let session = Session::open(&dir)?;
        let index = trained_probes(&session);
        {
            let mut loaded = self
                .shared
                .loaded
                .write()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            *loaded = Loaded { session, index };
        }
        self.shared.generation.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }
}

fn open_live(shared: &Shared, probe: &str, vessel: &str) -> Result<LiveRecogniser, VisionError> {
    let loaded = shared.read();
    LiveRecogniser::open(&loaded.session, probe, Some(vessel), &shared.options)
}

/// A live recogniser seen as the driver's watch; after a reload it goes on with the
/// new probe from the next frame.
struct LiveWatch {
    live: LiveRecogniser,
    probe: String,
    vessel: String,
    shared: Arc<Shared>,
    generation: u64,
}

impl LiveWatch {
    /// Switches to the probes read by the latest reload, if any. A probe that cannot
    /// be opened leaves the running one in place.
    fn follow_reload(&mut self) -> Result<(), RecognitionError> {
        let now = self.shared.generation.load(Ordering::SeqCst);
        if now == self.generation {
            return Ok(());
        }
        self.generation = now;
        self.live = open_live(&self.shared, &self.probe, &self.vessel)
            .map_err(RecognitionError::Retrained)?;
        Ok(())
    }
}

impl Watch for LiveWatch {
    fn encoder(&self) -> String {
        self.live.probe().encoder.clone()
    }

    fn threshold(&self) -> f64 {
        self.live.config().threshold
    }

    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, RecognitionError> {
        self.follow_reload()?;
        let readings = self.live.push_cameras(frames)?;
        Ok(readings
            .into_iter()
            .map(|reading| Reading {
                probability: reading.probability,
                changed: reading.detection.is_some(),
                familiar: reading.familiar,
                crop: Some(reading.crop),
            })
            .collect())
    }

    fn max_batch(&self) -> usize {
        self.live.max_batch()
    }

    fn frames_per_second(&self) -> Option<f64> {
        self.live.stats().frames_per_second
    }
}
