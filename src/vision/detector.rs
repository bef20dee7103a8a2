//! The streaming change detector: fed p(post-change) frame by frame, it declares the
//! change by a decision rule — the first frame at or above the threshold (the paper's
//! rule), or k of the last n frames at or above it — never before a minimum time has
//! elapsed since the first frame. It keeps the whole confidence trace.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::VisionError;

/// How the detector decides that the change has happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "rule")]
pub enum DecisionRule {
    /// The first frame whose probability reaches the threshold.
    FirstAbove,
    /// `k` of the last `n` frames reach the threshold; the change time is the newest
    /// frame's time.
    KOfN {
        /// Frames that must reach the threshold.
        k: usize,
        /// Window length in frames.
        n: usize,
    },
}

/// Detector settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectorConfig {
    /// Probability at or above which a frame counts as post-change.
    pub threshold: f64,
    /// The decision rule.
    pub rule: DecisionRule,
    /// Seconds after the first frame before any decision.
    pub min_elapsed: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            threshold: 0.5,
            rule: DecisionRule::FirstAbove,
            min_elapsed: 0.0,
        }
    }
}

impl DetectorConfig {
    /// Checks the threshold and rule parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        if !(0.0..=1.0).contains(&self.threshold) {
            return Err(VisionError::Input(format!(
                "threshold {} must lie between 0 and 1",
                self.threshold
            )));
        }
        if let DecisionRule::KOfN { k, n } = self.rule
            && (k == 0 || n == 0 || k > n)
        {
            return Err(VisionError::Input(format!(
                "decision rule {k} of {n}: need 1 <= k <= n"
            )));
        }
        if self.min_elapsed.is_nan() || self.min_elapsed < 0.0 {
            return Err(VisionError::Input(format!(
                "minimum elapsed time {} must be 0 or more seconds",
                self.min_elapsed
            )));
        }
        Ok(())
    }
}

/// A confidence trace: `(time, p(post-change))` per frame.
pub type Trace = Vec<(f64, f64)>;

/// A declared change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Time of the deciding frame, seconds.
    pub time: f64,
    /// Index of that frame in the trace.
    pub frame: usize,
    /// Its probability.
    pub probability: f64,
}

/// The streaming detector.
#[derive(Debug, Clone)]
pub struct Detector {
    config: DetectorConfig,
    trace: Vec<(f64, f64)>,
    window: VecDeque<bool>,
    detection: Option<Detection>,
}

impl Detector {
    /// A detector with the given settings.
    pub fn new(config: DetectorConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Detector {
            config,
            trace: Vec::new(),
            window: VecDeque::new(),
            detection: None,
        })
    }

    /// Feeds one frame's time and probability; returns the detection on the frame that
    /// triggers it (and only then). Frames keep being traced afterwards.
    pub fn push(&mut self, time: f64, probability: f64) -> Option<Detection> {
        let frame = self.trace.len();
        self.trace.push((time, probability));
        let above = probability >= self.config.threshold;
        let n = match self.config.rule {
            DecisionRule::FirstAbove => 1,
            DecisionRule::KOfN { n, .. } => n,
        };
        self.window.push_back(above);
        while self.window.len() > n {
            self.window.pop_front();
        }
        if self.detection.is_some() {
            return None;
        }
        let start = self.trace[0].0;
        if time - start < self.config.min_elapsed {
            return None;
        }
        let fired = match self.config.rule {
            DecisionRule::FirstAbove => above,
            DecisionRule::KOfN { k, .. } => self.window.iter().filter(|v| **v).count() >= k,
        };
        if fired {
            let d = Detection {
                time,
                frame,
                probability,
            };
            self.detection = Some(d);
            return Some(d);
        }
        None
    }

    /// The detection so far.
    pub fn detection(&self) -> Option<Detection> {
        self.detection
    }

    /// Every `(time, probability)` fed so far.
    pub fn trace(&self) -> &[(f64, f64)] {
        &self.trace
    }

    /// Runs a whole trace through a fresh detector; returns the detection and the trace.
    pub fn run(
        config: DetectorConfig,
        samples: impl IntoIterator<Item = (f64, f64)>,
    ) -> Result<(Option<Detection>, Trace), VisionError> {
        let mut d = Detector::new(config)?;
        for (t, p) in samples {
            d.push(t, p);
        }
        Ok((d.detection, d.trace))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(ps: &[f64]) -> Vec<(f64, f64)> {
        ps.iter()
            .enumerate()
            .map(|(i, p)| (i as f64 * 0.1, *p))
            .collect()
    }

    #[test]
    fn first_above_fires_on_the_first_frame_at_threshold() {
        let (d, tr) = Detector::run(
            DetectorConfig::default(),
            trace(&[0.1, 0.49, 0.5, 0.2, 0.9]),
        )
        .unwrap();
        let d = d.unwrap();
        assert_eq!(d.frame, 2);
        assert!((d.time - 0.2).abs() < 1e-12);
        assert_eq!(tr.len(), 5);
    }

    #[test]
    fn k_of_n_ignores_isolated_spikes() {
        let config = DetectorConfig {
            rule: DecisionRule::KOfN { k: 3, n: 4 },
            ..DetectorConfig::default()
        };
        let (d, _) =
            Detector::run(config, trace(&[0.9, 0.1, 0.1, 0.9, 0.8, 0.1, 0.7, 0.2])).unwrap();
        assert_eq!(d.unwrap().frame, 6);
        let (none, _) = Detector::run(config, trace(&[0.9, 0.1, 0.9, 0.1, 0.9, 0.1])).unwrap();
        assert!(none.is_none());
    }

    #[test]
    fn minimum_elapsed_time_delays_the_decision() {
        let config = DetectorConfig {
            min_elapsed: 0.35,
            ..DetectorConfig::default()
        };
        let (d, _) = Detector::run(config, trace(&[0.9, 0.9, 0.9, 0.9, 0.9])).unwrap();
        assert_eq!(d.unwrap().frame, 4);
    }

    #[test]
    fn push_reports_once_and_keeps_tracing() {
        let mut det = Detector::new(DetectorConfig::default()).unwrap();
        assert!(det.push(0.0, 0.7).is_some());
        assert!(det.push(0.1, 0.8).is_none());
        assert_eq!(det.trace().len(), 2);
        assert_eq!(det.detection().unwrap().frame, 0);
    }

    #[test]
    fn bad_settings_are_rejected() {
        let bad_k = DetectorConfig {
            rule: DecisionRule::KOfN { k: 5, n: 3 },
            ..DetectorConfig::default()
        };
        assert!(Detector::new(bad_k).is_err());
        let bad_t = DetectorConfig {
            threshold: 1.5,
            ..DetectorConfig::default()
        };
        assert!(Detector::new(bad_t).is_err());
    }
}
