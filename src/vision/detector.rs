//! The streaming change detector: fed p(post-change) frame by frame, it declares the
//! change by a decision rule — the first frame at or above the threshold (the paper's
//! rule), p at or above it for most of the last few seconds, or k of the last n frames
//! — never before a minimum time has elapsed since the first frame. A frame unlike any
//! the probe was trained on (see [`super::familiarity`]) is traced but does not vote.
//! It keeps the whole confidence trace.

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
    /// frame's time. Counted in frames, its latency depends on the camera's rate: a
    /// window chosen at 10 frames/s waits twice as long at 5.
    KOfN {
        /// Frames that must reach the threshold.
        k: usize,
        /// Window length in frames.
        n: usize,
    },
    /// p reached the threshold for `share` of the last `span_s` seconds of frames that
    /// voted; the change time is the newest frame's time. Each frame stands for the
    /// time since the frame before it, at most half the span, so the rule waits as
    /// long at any camera rate and a frame that arrives after a stall cannot decide
    /// alone.
    Sustained {
        /// Seconds the window covers.
        span_s: f64,
        /// Share of the window's time that p must be at or above the threshold.
        share: f64,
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
        match self.rule {
            DecisionRule::KOfN { k, n } if k == 0 || n == 0 || k > n => {
                return Err(VisionError::Input(format!(
                    "decision rule {k} of {n}: need 1 <= k <= n"
                )));
            }
            DecisionRule::Sustained { span_s, share }
                if !(span_s.is_finite() && span_s > 0.0 && share > 0.0 && share <= 1.0) =>
            {
                return Err(VisionError::Input(format!(
                    "decision rule {share} of {span_s} s: need a span of more than 0 \
                     seconds and a share above 0 and at most 1"
                )));
            }
            _ => {}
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

/// A voting frame in the decision window.
#[derive(Debug, Clone, Copy)]
struct Vote {
    /// Seconds the frame stands for (see [`DecisionRule::Sustained`]).
    seconds: f64,
    /// Whether its probability reached the threshold.
    above: bool,
}

/// Slack on the sustained rule's time sums: frame stamps are floating point, and ten
/// frames 0.1 s apart must fill a 1 s window.
const TIME_SLACK_S: f64 = 1e-6;

/// The streaming detector.
#[derive(Debug, Clone)]
pub struct Detector {
    config: DetectorConfig,
    trace: Vec<(f64, f64)>,
    /// Per traced frame: whether it voted (it looked like the training frames).
    voted: Vec<bool>,
    window: VecDeque<Vote>,
    detection: Option<Detection>,
}

impl Detector {
    /// A detector with the given settings.
    pub fn new(config: DetectorConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self::unchecked(config))
    }

    fn unchecked(config: DetectorConfig) -> Self {
        Detector {
            config,
            trace: Vec::new(),
            voted: Vec::new(),
            window: VecDeque::new(),
            detection: None,
        }
    }

    /// Traces a frame that does not look like the frames the probe was trained on (an
    /// arm or steam over the food): it neither counts towards the rule nor pushes a
    /// frame out of the window, so the window holds the last frames that did (and, for
    /// a window in seconds, only the time they stood for).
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
        // The time since the frame before, voted or not: the time an unfamiliar frame
        // stood for is left out of the window.
        let since_previous = self
            .trace
            .last()
            .map_or(0.0, |(previous, _)| (time - previous).max(0.0));
        self.trace.push((time, probability));
        self.voted.push(true);
        let above = probability >= self.config.threshold;
        self.window.push_back(Vote {
            seconds: match self.config.rule {
                DecisionRule::Sustained { span_s, .. } => since_previous.min(span_s / 2.0),
                _ => 0.0,
            },
            above,
        });
        self.trim_window();
        if self.detection.is_some() {
            return None;
        }
        let start = self.trace[0].0;
        if time - start < self.config.min_elapsed {
            return None;
        }
        let fired = match self.config.rule {
            DecisionRule::FirstAbove => above,
            DecisionRule::KOfN { k, .. } => self.window.iter().filter(|v| v.above).count() >= k,
            DecisionRule::Sustained { span_s, share } => {
                let above_s: f64 = self
                    .window
                    .iter()
                    .filter(|v| v.above)
                    .map(|v| v.seconds)
                    .sum();
                above_s >= share * span_s - TIME_SLACK_S
            }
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

    /// Drops the votes that fell out of the rule's window: beyond the last n frames,
    /// or beyond the frames that already cover the span without them.
    fn trim_window(&mut self) {
        match self.config.rule {
            DecisionRule::FirstAbove => {
                while self.window.len() > 1 {
                    self.window.pop_front();
                }
            }
            DecisionRule::KOfN { n, .. } => {
                while self.window.len() > n {
                    self.window.pop_front();
                }
            }
            DecisionRule::Sustained { span_s, .. } => {
                let mut covered: f64 = self.window.iter().map(|v| v.seconds).sum();
                while let Some(oldest) = self.window.front() {
                    if covered - oldest.seconds < span_s - TIME_SLACK_S {
                        break;
                    }
                    covered -= oldest.seconds;
                    self.window.pop_front();
                }
            }
        }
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
        let mut detector = Detector::unchecked(config);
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
/// Windows the choice tries, in seconds. A food's change persists while an arm passing
/// or a burst of steam lifts p(post-change) for a moment, at any time; a few held-out
/// timelines rarely show such a moment before their change, so validation alone would
/// keep a rule that one frame fires. Every candidate therefore asks for the change to
/// last: on the independent renderer, the edges of a passing arm lifted p for 0.2 s to
/// 0.5 s and a steam burst for about 1 s. The windows are kept in seconds, not frames,
/// so that a camera at another rate than the training recordings waits as long: a
/// window of frames chosen at 10 frames/s declared a melt 2.3 s late at 5.
const CANDIDATE_SPANS_S: [f64; 5] = [0.6, 1.0, 1.5, 2.0, 3.0];
/// Share of a window's time that p must reach the threshold for, in the windows the
/// choice tries and in one set by hand without a share.
pub const DEFAULT_SUSTAINED_SHARE: f64 = 0.75;
/// A rule replaces a simpler one only when it is better by more than this (seconds)
/// and by more than [`RULE_GAIN_SHARE`] of the simpler one's error: held-out traces
/// are few, and a small gain is noise. Measured: a 0.08 s gain on six butter traces
/// (threshold 0.8 over 0.5) put unseen seeds 0.14 s further off on average.
const RULE_GAIN_S: f64 = 0.25;
/// See [`RULE_GAIN_S`].
const RULE_GAIN_SHARE: f64 = 0.2;

/// Chooses the threshold and sustained window that land closest to the annotations of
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
    let mut best: Option<(DetectorConfig, f64)> = None;
    for span_s in CANDIDATE_SPANS_S {
        let rule = DecisionRule::Sustained {
            span_s,
            share: DEFAULT_SUSTAINED_SHARE,
        };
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

    fn sustained(span_s: f64) -> DetectorConfig {
        DetectorConfig {
            rule: DecisionRule::Sustained {
                span_s,
                share: 0.75,
            },
            ..DetectorConfig::default()
        }
    }

    /// A step from 0.1 to 0.9 at `change` seconds, filmed at `fps`.
    fn step_at(change: f64, fps: f64, seconds: f64) -> Vec<(f64, f64)> {
        (0..(seconds * fps) as usize)
            .map(|i| {
                let t = i as f64 / fps;
                (t, if t >= change { 0.9 } else { 0.1 })
            })
            .collect()
    }

    #[test]
    fn a_sustained_window_waits_as_long_at_any_camera_rate() {
        let config = sustained(1.0);
        let mut latencies = Vec::new();
        for fps in [4.0, 5.0, 10.0, 15.0, 30.0] {
            let (d, _) = Detector::run(config, step_at(5.0, fps, 20.0)).unwrap();
            latencies.push(d.unwrap().time - 5.0);
        }
        // 0.75 s of the last 1 s above: the first frame after the change stands for
        // the interval before it, so 0.75 s after the change less at most a frame.
        for (latency, fps) in latencies.iter().zip([4.0, 5.0, 10.0, 15.0, 30.0]) {
            assert!(
                (0.75 - 1.0 / fps - 1e-9..=0.75 + 1e-9).contains(latency),
                "{fps} frames/s: {latency} s"
            );
        }
        // The same window counted in frames at 10 frames/s waits twice as long at 5.
        let frames = DetectorConfig {
            rule: DecisionRule::KOfN { k: 8, n: 10 },
            ..DetectorConfig::default()
        };
        let at = |fps| {
            Detector::run(frames, step_at(5.0, fps, 20.0))
                .unwrap()
                .0
                .unwrap()
                .time
                - 5.0
        };
        assert!(at(5.0) > 1.5 * at(10.0));
    }

    #[test]
    fn a_frame_after_a_stall_does_not_decide_alone() {
        let config = sustained(1.0);
        let mut det = Detector::new(config).unwrap();
        for i in 0..10 {
            assert!(det.push(i as f64 * 0.1, 0.1).is_none());
        }
        // Five seconds without a frame, then one above the threshold: it stands for
        // half the window at most, and the next frame 0.1 s later does not fill it.
        assert!(det.push(5.9, 0.95).is_none());
        assert!(det.push(6.0, 0.95).is_none());
        assert!(det.push(6.1, 0.95).is_none());
        assert_eq!(det.push(6.2, 0.95).map(|d| d.frame), Some(13));
    }

    #[test]
    fn a_sustained_window_leaves_out_the_time_of_unfamiliar_frames() {
        let config = sustained(1.0);
        let mut det = Detector::new(config).unwrap();
        let mut t = 0.0;
        let mut feed = |det: &mut Detector, p: f64, familiar: bool| {
            t += 0.1;
            det.push_assessed(t, p, familiar)
        };
        for _ in 0..5 {
            assert!(feed(&mut det, 0.9, true).is_none());
        }
        // An arm for 2 s: it neither fills the window nor pushes the frames above out.
        for _ in 0..20 {
            assert!(feed(&mut det, 0.99, false).is_none());
        }
        // The frames before the arm stood for 0.4 s (the first for none); each familiar
        // frame after it stands for 0.1 s, so the fourth fills 0.75 s of the window.
        for _ in 0..3 {
            assert!(feed(&mut det, 0.9, true).is_none());
        }
        assert_eq!(feed(&mut det, 0.9, true).map(|d| d.frame), Some(28));
    }

    #[test]
    fn bad_settings_are_rejected() {
        for (span_s, share) in [(0.0, 0.75), (f64::NAN, 0.75), (1.0, 0.0), (1.0, 1.5)] {
            let config = DetectorConfig {
                rule: DecisionRule::Sustained { span_s, share },
                ..DetectorConfig::default()
            };
            assert!(Detector::new(config).is_err(), "{span_s} s, {share}");
        }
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
        // p above for 0.45 s of 0.6 s: five frames at 10 frames/s, 0.4 s after the first.
        assert_eq!(
            choice.config.rule,
            DecisionRule::Sustained {
                span_s: 0.6,
                share: 0.75
            }
        );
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
        assert!(matches!(choice.config.rule, DecisionRule::Sustained { .. }));
        // The shortest window asks for 0.45 s of 0.6 s: 0.4 s of latency at 10 frames/s.
        assert!(choice.mean_error_s < 0.45, "{choice:?}");
    }

    #[test]
    fn a_never_declared_change_costs_the_rest_of_the_trace() {
        let t = held_out(&[0.1, 0.1, 0.1, 0.1], 0.1);
        assert!((t.error(DetectorConfig::default()) - 0.2).abs() < 1e-9);
        assert!(choose_rule(&[]).is_none());
    }
}
