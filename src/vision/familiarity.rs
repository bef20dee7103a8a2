//! Whether a frame looks like the frames a probe was trained on. An arm passing over
//! the pan, a spatula or a burst of steam fills the gazing area with something that
//! is neither the food before its change nor after it, and a linear probe still gives
//! it a probability, often a high one. Such a frame should not vote on the change.
//!
//! The training frames are split into stages of the change by their time from it
//! ([`STAGE_EDGES_S`]: long before, shortly before, just before, just after, shortly
//! after, long after), and each stage is summarised by the median and the scaled
//! median absolute deviation of every standardised input column. A frame's distance
//! to a stage is the median over columns of its squared robust z-score: the median,
//! so that one feature far off (a brighter lamp) does not make a frame strange, but a
//! frame unlike the stage in most features is. A frame is familiar when its distance
//! to the nearest stage is within the distance that [`DEFAULT_FAMILIAR_SHARE`] of the
//! training frames stay within.
//!
//! Why stages, not the two classes: food in the middle of its change looks like
//! neither the food before nor the food long after, and with two classes those frames
//! were set aside, so that the simulator's butter was declared 1.7 s late on average
//! instead of 0.5 s.
//!
//! Measured with `bench/recognition_table.py --within` on the independent renderer's
//! cameras: each camera's probes train on its timelines 1-3 and are evaluated on the
//! rest; probes look back; mean |declared - true| in s, content / entire area, three
//! training timelines, every frame counted -> unfamiliar frames set aside:
//! - five cameras: butter 1.58 / 4.27 -> 1.52 / 3.24, water 4.83 / 11.19 -> 0.57 /
//!   0.87, egg 4.45 / 7.26 -> 4.83 / 4.47;
//! - two more cameras, held out of every choice here: butter 3.92 / 0.85 -> 4.17 /
//!   2.04, water 21.37 / 39.41 -> 0.61 / 21.20, egg 17.01 / 9.33 -> 5.76 / 5.26.
//!
//! These were measured with the decision window counted in frames. With the window in
//! seconds ([`super::detector::DecisionRule::Sustained`]) the same runs give the same
//! figures but the egg's: 4.83 / 5.30 on the five cameras, 5.82 / 5.07 on the two others
//! (these cameras film at 4 or 5 frames/s, where 0.6 s rounded to two frames of 0.25 s
//! before and is now held for three).
//!
//! On the simulator (trained on 12 seeds, 11 others held out, probes reading the look
//! alone): butter 0.49 -> 0.57, water 0.32 -> 0.38, egg 1.53 -> 1.48. Across the
//! simulator's randomized looks (trained on three looks, evaluated on four others):
//! butter 7.42 / 3.88 -> 11.67 / 4.37, water 42.31 / 69.96 -> 32.81 / 64.16, egg
//! 16.75 / 33.20 -> 16.75 / 30.20. A look never trained on stays far off either way.
//!
//! The share and the stages' edges were chosen in offline fits on the five cameras
//! and the simulator, never on the two held-out ones: a share of 0.95 let more passing
//! arms through (water on the five cameras, content: 1.2 s against 0.5 s), and 0.8 set
//! aside the change itself.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Share of training frames a familiar frame must be as close as.
pub const DEFAULT_FAMILIAR_SHARE: f64 = 0.9;

/// Where the stages of a change meet, in seconds from it on either side.
pub const STAGE_EDGES_S: [f64; 2] = [3.0, 10.0];

/// Fewest training frames a stage is summarised from; a stage with fewer (a short
/// timeline) is left out.
const MIN_STAGE_FRAMES: usize = 10;

/// The smallest spread a column is measured in, in standard deviations: a column
/// that one class holds constant would otherwise make any change in it infinitely
/// strange.
const MIN_SPREAD: f32 = 1e-3;

/// Scale from the median absolute deviation to a normal distribution's deviation.
const MAD_TO_SD: f32 = 1.4826;

/// What familiar frames look like, in the probe input's standardised columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Familiarity {
    /// The input columns measured (those that vary over the training frames).
    pub columns: Vec<usize>,
    /// Per measured column: the training frames' mean of the probe input.
    pub mean: Vec<f32>,
    /// Per measured column: the reciprocal of the training frames' deviation.
    pub inv_std: Vec<f32>,
    /// How the food looks at each stage of its change.
    pub stages: Vec<StageLook>,
    /// The largest distance (see the module) of a familiar frame.
    pub limit: f64,
    /// The share of training frames within `limit`.
    pub share: f64,
}

/// How the training frames of one stage of the change look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageLook {
    /// Where the stage begins, in seconds from the change (negative: before it);
    /// `None`: from the timeline's start.
    pub from_s: Option<f64>,
    /// Where it ends (exclusive); `None`: to the timeline's end.
    pub until_s: Option<f64>,
    /// Per measured column: the median of the standardised value.
    pub centre: Vec<f32>,
    /// The same: the scaled median absolute deviation.
    pub spread: Vec<f32>,
}

/// The stages' bounds, in seconds from the change, in order.
fn stage_bounds() -> Vec<(Option<f64>, Option<f64>)> {
    let mut cuts: Vec<f64> = STAGE_EDGES_S.iter().rev().map(|e| -e).collect();
    cuts.push(0.0);
    cuts.extend(STAGE_EDGES_S);
    let mut bounds = Vec::with_capacity(cuts.len() + 1);
    let mut from = None;
    for cut in cuts {
        bounds.push((from, Some(cut)));
        from = Some(cut);
    }
    bounds.push((from, None));
    bounds
}

fn median(values: &mut [f32]) -> f32 {
    values.sort_unstable_by(f32::total_cmp);
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

impl Familiarity {
    /// Fits what familiar frames look like to `inputs` (the probe input of each
    /// training frame) with each frame's time from its timeline's change. `None` when
    /// no stage has enough frames, no column varies, or `share` is not within (0, 1].
    pub fn fit(inputs: &[&[f32]], from_change_s: &[f64], share: f64) -> Option<Familiarity> {
        let width = inputs.first()?.len();
        if !(share > 0.0 && share <= 1.0)
            || inputs.iter().any(|r| r.len() != width)
            || from_change_s.len() != inputs.len()
        {
            return None;
        }
        // Only the columns that vary are measured.
        let (all_mean, all_inv_std) = super::probe::standardisation(inputs, width);
        let columns: Vec<usize> = (0..width).filter(|&j| all_inv_std[j] > 0.0).collect();
        let mean: Vec<f32> = columns.iter().map(|&j| all_mean[j]).collect();
        let inv_std: Vec<f32> = columns.iter().map(|&j| all_inv_std[j]).collect();
        if columns.is_empty() {
            return None;
        }
        let standardised = DMatrix::from_fn(inputs.len(), columns.len(), |i, k| {
            (inputs[i][columns[k]] - mean[k]) * inv_std[k]
        });
        let within = |t: f64, (from, until): (Option<f64>, Option<f64>)| {
            from.is_none_or(|f| t >= f) && until.is_none_or(|u| t < u)
        };
        let mut stages = Vec::new();
        for bounds in stage_bounds() {
            let rows: Vec<usize> = (0..inputs.len())
                .filter(|&i| within(from_change_s[i], bounds))
                .collect();
            if rows.len() < MIN_STAGE_FRAMES {
                continue;
            }
            let mut centre = Vec::with_capacity(columns.len());
            let mut spread = Vec::with_capacity(columns.len());
            for k in 0..columns.len() {
                let mut v: Vec<f32> = rows.iter().map(|&i| standardised[(i, k)]).collect();
                let c = median(&mut v);
                let mut dev: Vec<f32> = v.iter().map(|x| (x - c).abs()).collect();
                centre.push(c);
                spread.push(median(&mut dev) * MAD_TO_SD + MIN_SPREAD);
            }
            stages.push(StageLook {
                from_s: bounds.0,
                until_s: bounds.1,
                centre,
                spread,
            });
        }
        if stages.is_empty() {
            return None;
        }
        let mut gate = Familiarity {
            columns,
            mean,
            inv_std,
            stages,
            limit: f64::INFINITY,
            share,
        };
        let mut distances: Vec<f64> = inputs.iter().map(|r| gate.distance(r)).collect();
        distances.sort_unstable_by(f64::total_cmp);
        let at = ((share * distances.len() as f64).ceil() as usize).clamp(1, distances.len());
        gate.limit = distances[at - 1];
        Some(gate)
    }

    /// The frame's distance to the nearest stage: the median over measured columns
    /// of the squared robust z-score. `input` is the probe input (see the probe). NaN
    /// when the input is short or holds NaN.
    pub fn distance(&self, input: &[f32]) -> f64 {
        let mut scratch = Vec::with_capacity(self.columns.len());
        let mut nearest = f64::INFINITY;
        for stage in &self.stages {
            scratch.clear();
            for (k, &j) in self.columns.iter().enumerate() {
                let z =
                    (input.get(j).copied().unwrap_or(f32::NAN) - self.mean[k]) * self.inv_std[k];
                let r = (z - stage.centre[k]) / stage.spread[k];
                scratch.push(r * r);
            }
            if scratch.iter().any(|v| v.is_nan()) {
                return f64::NAN;
            }
            nearest = nearest.min(median(&mut scratch) as f64);
        }
        nearest
    }

    /// Whether the frame looks like the training frames; a frame whose distance
    /// cannot be measured (NaN) is not.
    pub fn familiar(&self, input: &[f32]) -> bool {
        self.distance(input) <= self.limit
    }

    /// Whether the parts agree in length and the limit is a number.
    pub(crate) fn is_consistent(&self, width: usize) -> bool {
        let m = self.columns.len();
        m > 0
            && self.columns.iter().all(|&j| j < width)
            && self.mean.len() == m
            && self.inv_std.len() == m
            && !self.stages.is_empty()
            && self.stages.iter().all(|s| {
                s.centre.len() == m && s.spread.len() == m && s.spread.iter().all(|v| *v > 0.0)
            })
            && !self.limit.is_nan()
            && self.share > 0.0
            && self.share <= 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 40 s of frames at 5 Hz in 6 columns, changing from 0 to 1 over the 2 s after
    /// the change at 20 s, with a little jitter; each with its time from the change.
    fn frames() -> (Vec<Vec<f32>>, Vec<f64>) {
        let mut rows = Vec::new();
        let mut from_change = Vec::new();
        for i in 0..200 {
            let t = i as f64 * 0.2 - 20.0;
            let jitter = ((i * 37 % 17) as f32 - 8.0) * 0.01;
            let level = (t / 2.0).clamp(0.0, 1.0) as f32;
            rows.push(
                (0..6)
                    .map(|j| level + jitter * (j as f32 + 1.0) * 0.3)
                    .collect(),
            );
            from_change.push(t);
        }
        (rows, from_change)
    }

    #[test]
    fn a_frame_unlike_both_classes_is_unfamiliar_and_one_like_either_is_familiar() {
        let (rows, from_change) = frames();
        let refs: Vec<&[f32]> = rows.iter().map(|r| r.as_slice()).collect();
        let gate = Familiarity::fit(&refs, &from_change, 0.9).unwrap();
        assert!(gate.is_consistent(6));
        assert_eq!(gate.stages.len(), 6);
        assert_eq!(gate.stages[0].from_s, None);
        assert_eq!(gate.stages[3].from_s, Some(0.0));
        assert_eq!(gate.stages[5].until_s, None);
        let within = refs.iter().filter(|r| gate.familiar(r)).count();
        assert!((180..=200).contains(&within), "{within} of 200 within");
        assert!(gate.familiar(&[0.0; 6]));
        assert!(gate.familiar(&[1.0; 6]));
        // An arm over the pan: most features far from both the food's looks.
        assert!(!gate.familiar(&[3.0, 3.0, -2.0, 3.0, 3.0, 0.0]));
        // The food halfway through its change looks like the frames just after it.
        assert!(gate.familiar(&[0.5; 6]));
        // Below anything the food ever was, in every feature, is not a look it has.
        assert!(!gate.familiar(&[-0.5; 6]));
        // One feature off alone does not make a frame strange.
        assert!(gate.familiar(&[0.0, 0.0, 0.0, 0.0, 0.0, 5.0]));
        assert!(!gate.familiar(&[f32::NAN; 6]));
    }

    #[test]
    fn nothing_to_fit_gives_no_gate() {
        let (rows, from_change) = frames();
        let refs: Vec<&[f32]> = rows.iter().map(|r| r.as_slice()).collect();
        assert!(Familiarity::fit(&refs, &from_change, 0.0).is_none());
        assert!(Familiarity::fit(&refs, &from_change[1..], 0.9).is_none());
        // Five frames a stage is too few to say how a stage looks.
        let spread_out: Vec<f64> = (0..30)
            .map(|i| [-14.0, -5.0, -1.0, 1.0, 5.0, 14.0][i / 5])
            .collect();
        let few: Vec<&[f32]> = refs[..30].to_vec();
        assert!(Familiarity::fit(&few, &spread_out, 0.9).is_none());
        let flat = vec![[0.5f32; 3]; 40];
        let flat: Vec<&[f32]> = flat.iter().map(|r| r.as_slice()).collect();
        assert!(Familiarity::fit(&flat, &from_change[..40], 0.9).is_none());
    }
}
