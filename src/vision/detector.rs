//! The streaming change detector: fed p(post-change) frame by frame, it declares the
//! change by a decision rule — the first frame at or above the threshold (the paper's
//! rule), or k of the last n frames at or above it — never before a minimum time has
//! elapsed since the first frame. A frame unlike any the probe was trained on (see
//! [`super::familiarity`]) is traced but does not vote. It keeps the whole confidence
//! trace.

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
pub(crate) type Trace = Vec<(f64, f64)>;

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
    /// Per traced frame: whether it voted (it looked like the training frames).
    voted: Vec<bool>,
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
            voted: Vec::new(),
            window: VecDeque::new(),
            detection: None,
        })
    }

    /// Traces a frame that does not look like the frames the probe was trained on (an
    /// arm or steam over the food): it neither counts towards the rule nor pushes a
    /// frame out of the k-of-n window, so the window holds the last n frames that did.
    pub fn push_unfamiliar(&mut self, time: f64, probability: f64) {
        self.trace.push((time, probability));
        self.voted.push(false);
    }

    /// Feeds a frame with whether it looked familiar: [`Detector::push`] when it did,
    /// [`Detector::push_unfamiliar`] when not.
    pub fn push_assessed(
        &mut self,
        time: f64,
        probability: f64,
        familiar: bool,
    ) -> Option<Detection> {
        if familiar {
            self.push(time, probability)
        } else {
            self.push_unfamiliar(time, probability);
            None
        }
    }

    /// Feeds one frame's time and probability; returns the detection on the frame that
    /// triggers it (and only then). Frames keep being traced afterwards.
    pub fn push(&mut self, time: f64, probability: f64) -> Option<Detection> {
        let frame = self.trace.len();
        self.trace.push((time, probability));
        self.voted.push(true);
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

    /// Per traced frame, whether it voted: false for a frame unlike the training
    /// frames.
    pub fn voted(&self) -> &[bool] {
        &self.voted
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

/// A probability trace of a timeline the probe was not fitted on, with the annotated
/// change time, for choosing a decision rule.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOutTrace {
    /// `(time, p(post-change))` per frame, seconds from the recording's start.
    pub trace: Trace,
    /// The annotated change, seconds from the recording's start.
    pub annotation: f64,
    /// Per frame, whether it looked like the frames of the fit (see
    /// [`super::familiarity`]); empty when every frame counts.
    pub familiar: Vec<bool>,
}

impl HeldOutTrace {
    /// Seconds between the change `config` declares on this trace and the annotation;
    /// a change never declared costs the time from the annotation to the trace's end.
    pub fn error(&self, config: DetectorConfig) -> f64 {
        let mut detector = Detector {
            config,
            trace: Vec::with_capacity(self.trace.len()),
            voted: Vec::with_capacity(self.trace.len()),
            window: VecDeque::new(),
            detection: None,
        };
        for (i, &(t, p)) in self.trace.iter().enumerate() {
            let familiar = self.familiar.get(i).copied().unwrap_or(true);
            if let Some(d) = detector.push_assessed(t, p, familiar) {
                return (d.time - self.annotation).abs();
            }
        }
        let end = self.trace.last().map_or(self.annotation, |(t, _)| *t);
        (end - self.annotation).abs()
    }
}

/// The decision rule chosen on held-out traces, with what it and the paper's rule
/// (the first frame at p = 0.5) scored on them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RuleChoice {
    /// Threshold and rule chosen; `min_elapsed` is 0.
    pub config: DetectorConfig,
    /// Mean |detected - annotated| of the chosen rule over the traces, seconds.
    pub mean_error_s: f64,
    /// The same for the paper's rule.
    pub paper_rule_error_s: f64,
    /// How many held-out traces the choice was made on.
    pub traces: usize,
}

/// Thresholds the choice tries.
const CANDIDATE_THRESHOLDS: [f64; 7] = [0.5, 0.4, 0.6, 0.3, 0.7, 0.8, 0.9];
/// k-of-n windows the choice tries, as seconds of frames. A food's change persists
/// while an arm passing or a burst of steam lifts p(post-change) for a moment, at any
/// time; a few held-out timelines rarely show such a moment before their change, so
/// validation alone would keep a rule that one frame fires. Every candidate therefore
/// asks for the change to last: on the independent renderer, the edges of a passing
/// arm lifted p for 0.2 s to 0.5 s and a steam burst for about 1 s.
const CANDIDATE_SPANS_S: [f64; 5] = [0.6, 1.0, 1.5, 2.0, 3.0];
/// Share of a window's frames that must reach the threshold.
const WINDOW_HIT_SHARE: f64 = 0.75;
/// Frame interval assumed when the traces have too few frames to tell theirs.
const DEFAULT_FRAME_INTERVAL_S: f64 = 0.1;
/// A rule replaces a simpler one only when it is better by more than this (seconds)
/// and by more than [`RULE_GAIN_SHARE`] of the simpler one's error: held-out traces
/// are few, and a small gain is noise. Measured: a 0.08 s gain on six butter traces
/// (threshold 0.8 over 0.5) put unseen seeds 0.14 s further off on average.
const RULE_GAIN_S: f64 = 0.25;
/// See [`RULE_GAIN_S`].
const RULE_GAIN_SHARE: f64 = 0.2;

/// The median time between consecutive frames over all traces.
fn frame_interval(traces: &[HeldOutTrace]) -> f64 {
    let mut gaps: Vec<f64> = traces
        .iter()
        .flat_map(|t| t.trace.windows(2).map(|w| w[1].0 - w[0].0))
        .filter(|g| g.is_finite() && *g > 0.0)
        .collect();
    if gaps.is_empty() {
        return DEFAULT_FRAME_INTERVAL_S;
    }
    gaps.sort_unstable_by(f64::total_cmp);
    gaps[gaps.len() / 2]
}

/// The k-of-n window lasting about `span` seconds at `interval` seconds a frame.
fn window_for(span: f64, interval: f64) -> DecisionRule {
    let n = ((span / interval).round() as usize).max(2);
    let k = ((WINDOW_HIT_SHARE * n as f64).ceil() as usize).clamp(1, n);
    DecisionRule::KOfN { k, n }
}

/// Chooses the threshold and k-of-n window that land closest to the annotations of
/// held-out traces (mean absolute error), trying shorter windows first, so that a
/// longer one must earn its latency. `None` without traces.
pub(crate) fn choose_rule(traces: &[HeldOutTrace]) -> Option<RuleChoice> {
    if traces.is_empty() {
        return None;
    }
    let score = |config: DetectorConfig| {
        traces.iter().map(|t| t.error(config)).sum::<f64>() / traces.len() as f64
    };
    let paper_error = score(DetectorConfig::default());
    let interval = frame_interval(traces);
    let mut best: Option<(DetectorConfig, f64)> = None;
    for span in CANDIDATE_SPANS_S {
        let rule = window_for(span, interval);
        for threshold in CANDIDATE_THRESHOLDS {
            let config = DetectorConfig {
                threshold,
                rule,
                min_elapsed: 0.0,
            };
            let error = score(config);
            let better = match best {
                None => true,
                Some((_, b)) => error < b - RULE_GAIN_S.max(RULE_GAIN_SHARE * b),
            };
            if better {
                best = Some((config, error));
            }
        }
    }
    let (config, mean_error_s) = best?;
    Some(RuleChoice {
        config,
        mean_error_s,
        paper_rule_error_s: paper_error,
        traces: traces.len(),
    })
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
    fn unfamiliar_frames_are_traced_but_neither_vote_nor_leave_the_window() {
        let config = DetectorConfig {
            rule: DecisionRule::KOfN { k: 2, n: 3 },
            ..DetectorConfig::default()
        };
        let mut det = Detector::new(config).unwrap();
        // An arm passes: confident frames that are not the food do not declare.
        for (i, p) in [0.1, 0.95, 0.97, 0.99, 0.1].into_iter().enumerate() {
            let familiar = !(1..=3).contains(&i);
            assert!(det.push_assessed(i as f64, p, familiar).is_none());
        }
        assert_eq!(det.trace().len(), 5);
        assert_eq!(det.voted(), [true, false, false, false, true]);
        // The arm's frames left no votes in the window: it takes two familiar frames
        // above the threshold, as if the arm had not passed.
        assert!(det.push_assessed(5.0, 0.1, true).is_none());
        assert!(det.push_assessed(6.0, 0.9, true).is_none());
        assert_eq!(det.push_assessed(7.0, 0.9, true).map(|d| d.frame), Some(7));
        let held = HeldOutTrace {
            trace: trace(&[0.1, 0.95, 0.97, 0.1, 0.9, 0.9]),
            annotation: 0.4,
            familiar: vec![true, false, false, true, true, true],
        };
        assert!((held.error(config) - 0.1).abs() < 1e-9);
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

    fn held_out(ps: &[f64], annotation: f64) -> HeldOutTrace {
        HeldOutTrace {
            familiar: Vec::new(),
            trace: trace(ps),
            annotation,
        }
    }

    #[test]
    fn the_shortest_window_is_kept_when_nothing_beats_it_clearly() {
        let rise = |at: usize| {
            (0..20)
                .map(|i| if i < at { 0.1 } else { 0.9 })
                .collect::<Vec<_>>()
        };
        let traces = [held_out(&rise(3), 0.3), held_out(&rise(2), 0.2)];
        let choice = choose_rule(&traces).unwrap();
        // 0.6 s at 10 frames/s: 5 of 6 frames, so the change is declared 0.4 s late.
        assert_eq!(choice.config.rule, DecisionRule::KOfN { k: 5, n: 6 });
        assert_eq!(choice.config.threshold, 0.5);
        assert!((choice.mean_error_s - 0.4).abs() < 1e-9, "{choice:?}");
        assert!(choice.paper_rule_error_s < 1e-9);
        assert_eq!(choice.traces, 2);
    }

    #[test]
    fn a_passing_occlusion_never_declares_the_change() {
        // p lifted for 0.4 s at 2.0 s, as the edges of a passing arm do, the change at 4 s.
        let mut ps = vec![0.05; 60];
        for p in &mut ps[20..24] {
            *p = 0.95;
        }
        for p in ps.iter_mut().skip(40) {
            *p = 0.9;
        }
        let traces = [held_out(&ps, 4.0), held_out(&ps, 4.0)];
        let choice = choose_rule(&traces).unwrap();
        assert!((choice.paper_rule_error_s - 2.0).abs() < 1e-9);
        let (d, _) = Detector::run(choice.config, trace(&ps)).unwrap();
        assert!(d.unwrap().time >= 4.0, "{choice:?}");
    }

    #[test]
    fn a_window_is_chosen_when_spikes_fire_early_on_held_out_traces() {
        // An occlusion spike at frame 2, the true change at frame 10 (1.0 s).
        let mut ps = vec![0.05; 20];
        ps[2] = 0.9;
        for p in ps.iter_mut().skip(10) {
            *p = 0.95;
        }
        let traces = [held_out(&ps, 1.0), held_out(&ps, 1.0)];
        let choice = choose_rule(&traces).unwrap();
        assert!((choice.paper_rule_error_s - 0.8).abs() < 1e-9);
        assert!(matches!(choice.config.rule, DecisionRule::KOfN { .. }));
        // The shortest window asks for 5 frames of 6 at 10 frames/s: 0.4 s of latency.
        assert!(choice.mean_error_s < 0.45, "{choice:?}");
    }

    #[test]
    fn a_never_declared_change_costs_the_rest_of_the_trace() {
        let t = held_out(&[0.1, 0.1, 0.1, 0.1], 0.1);
        assert!((t.error(DetectorConfig::default()) - 0.2).abs() < 1e-9);
        assert!(choose_rule(&[]).is_none());
    }
}
