//! The linear probe: L2-regularised logistic regression on normalised embeddings
//! (each embedding scaled to unit length, then standardised per dimension with the
//! training set's mean and deviation), fitted with L-BFGS. The regularisation strength
//! C is chosen by validation with a coarse sweep over powers of ten followed by a
//! log-space bisection around the best value, as CLIP's linear-probe evaluation does.
//! With two or more timelines the validation leaves one timeline out at a time and
//! scores how far the detected change lands from the annotation: neighbouring frames
//! of one timeline look alike, so a split inside timelines rewards memorising them.
//! The same validation also chooses what the probe reads: all the features, or one
//! group the encoder declares (the builtin encoder's white share, say) when that
//! group alone detects the held-out changes closer to their annotations. With few
//! training timelines, a fit on every feature also leans on ones that differ from
//! run to run (where the food sits, how the lamp drifts) and lands seconds off.
//! A probe is saved as a small JSON file that names its encoder, crop and training data.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::VisionError;
use super::dataset::TrainingSet;
pub use super::dataset::TrainingSource;
use super::detector::{HeldOutTrace, RuleChoice, choose_rule};
use super::familiarity::Familiarity;
use super::lookback::Lookback;

/// Objective of L2-regularised logistic regression, as scikit-learn defines it:
/// `C * sum_i s_i * log(1 + exp(-y_i (w.x_i + b))) + |w|^2 / 2`, with the intercept
/// not penalised and `s_i` the sample (class) weights.
#[derive(Debug, Clone)]
pub struct LogisticRegression {
    /// Inverse regularisation strength.
    pub c: f64,
    /// Weight classes inversely to their frequency (scikit-learn's `balanced`).
    pub balanced: bool,
    /// Stop when the largest gradient component of the per-sample objective is below this.
    pub tol: f64,
    /// Iteration limit of L-BFGS.
    pub max_iter: usize,
}

/// Weights and intercept of a fitted logistic regression.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// One weight per feature.
    pub weights: DVector<f64>,
    /// The intercept.
    pub bias: f64,
}

impl LinearModel {
    /// The decision values `w.x + b` of the rows of `x`.
    pub fn decision(&self, x: &DMatrix<f64>) -> DVector<f64> {
        let mut z = x * &self.weights;
        z.add_scalar_mut(self.bias);
        z
    }
}

/// Numerically stable `log(1 + exp(-m))`.
fn log1p_exp_neg(m: f64) -> f64 {
    if m > 0.0 {
        (-m).exp().ln_1p()
    } else {
        -m + m.exp().ln_1p()
    }
}

fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

impl LogisticRegression {
    /// A model with scikit-learn's defaults apart from `c`.
    pub fn new(c: f64) -> Self {
        LogisticRegression {
            c,
            balanced: false,
            tol: 1e-6,
            max_iter: 1000,
        }
    }

    /// Per-sample weights: 1, or `n / (2 n_class)` when balanced.
    pub(crate) fn sample_weights(&self, y: &[bool]) -> Vec<f64> {
        if !self.balanced {
            return vec![1.0; y.len()];
        }
        let pos = y.iter().filter(|v| **v).count() as f64;
        let neg = y.len() as f64 - pos;
        let n = y.len() as f64;
        y.iter()
            .map(|&v| {
                let k = if v { pos } else { neg };
                if k > 0.0 { n / (2.0 * k) } else { 0.0 }
            })
            .collect()
    }

    /// Fits on rows of `x` with labels `y`, starting from `warm` when given.
    pub fn fit(&self, x: &DMatrix<f64>, y: &[bool], warm: Option<&LinearModel>) -> LinearModel {
        let (n, d) = x.shape();
        let sw = self.sample_weights(y);
        let sw_sum: f64 = sw.iter().sum::<f64>().max(1e-300);
        // Objective divided by C * sum(sw), so tolerances do not depend on n or C.
        let reg = 1.0 / (self.c * sw_sum);
        let sign: Vec<f64> = y.iter().map(|&v| if v { 1.0 } else { -1.0 }).collect();
        let mut z = DVector::<f64>::zeros(n);
        let mut r = DVector::<f64>::zeros(n);
        let mut eval = |theta: &DVector<f64>, grad: &mut DVector<f64>| -> f64 {
            let w = theta.rows(0, d);
            z.gemv(1.0, x, &w, 0.0);
            let b = theta[d];
            let mut loss = 0.0;
            let mut gb = 0.0;
            for i in 0..n {
                let m = sign[i] * (z[i] + b);
                loss += sw[i] * log1p_exp_neg(m);
                // d loss / d z_i = -y_i * sigmoid(-m) * s_i
                let g = -sign[i] * sigmoid(-m) * sw[i];
                r[i] = g;
                gb += g;
            }
            let mut gw = grad.rows_mut(0, d);
            gw.gemv_tr(1.0 / sw_sum, x, &r, 0.0);
            gw.axpy(reg, &w, 1.0);
            grad[d] = gb / sw_sum;
            loss / sw_sum + 0.5 * reg * w.norm_squared()
        };
        let mut theta = DVector::<f64>::zeros(d + 1);
        if let Some(m) = warm
            && m.weights.len() == d
        {
            theta.rows_mut(0, d).copy_from(&m.weights);
            theta[d] = m.bias;
        }
        let theta = lbfgs(&mut eval, theta, self.tol, self.max_iter);
        LinearModel {
            weights: theta.rows(0, d).into_owned(),
            bias: theta[d],
        }
    }
}

/// Minimises a smooth convex function with limited-memory BFGS (10 pairs) and a
/// backtracking line search satisfying the Armijo condition.
fn lbfgs(
    f: &mut dyn FnMut(&DVector<f64>, &mut DVector<f64>) -> f64,
    mut x: DVector<f64>,
    tol: f64,
    max_iter: usize,
) -> DVector<f64> {
    const M: usize = 10;
    let dim = x.len();
    let mut g = DVector::zeros(dim);
    let mut fx = f(&x, &mut g);
    let mut s_hist: Vec<DVector<f64>> = Vec::with_capacity(M);
    let mut y_hist: Vec<DVector<f64>> = Vec::with_capacity(M);
    let mut rho_hist: Vec<f64> = Vec::with_capacity(M);
    let mut g_new = DVector::zeros(dim);
    for _ in 0..max_iter {
        if g.amax() <= tol {
            break;
        }
        // Two-loop recursion for the search direction.
        let mut q = g.clone();
        let k = s_hist.len();
        let mut alpha = vec![0.0; k];
        for i in (0..k).rev() {
            alpha[i] = rho_hist[i] * s_hist[i].dot(&q);
            q.axpy(-alpha[i], &y_hist[i], 1.0);
        }
        let gamma = if k > 0 {
            s_hist[k - 1].dot(&y_hist[k - 1]) / y_hist[k - 1].norm_squared()
        } else {
            1.0 / g.norm().max(1e-12)
        };
        q *= gamma;
        for i in 0..k {
            let beta = rho_hist[i] * y_hist[i].dot(&q);
            q.axpy(alpha[i] - beta, &s_hist[i], 1.0);
        }
        let mut dir = -q;
        let mut slope = g.dot(&dir);
        if slope >= 0.0 {
            // Not a descent direction (numerical trouble): restart from steepest descent.
            s_hist.clear();
            y_hist.clear();
            rho_hist.clear();
            dir = -g.clone() / g.norm().max(1e-12);
            slope = g.dot(&dir);
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..50 {
            let x_new = &x + &dir * step;
            let f_new = f(&x_new, &mut g_new);
            if f_new.is_finite() && f_new <= fx + 1e-4 * step * slope {
                accepted = Some((x_new, f_new));
                break;
            }
            step *= 0.5;
        }
        let Some((x_new, f_new)) = accepted else {
            break;
        };
        let s = &x_new - &x;
        let yv = &g_new - &g;
        let sy = s.dot(&yv);
        let improvement = fx - f_new;
        x = x_new;
        fx = f_new;
        std::mem::swap(&mut g, &mut g_new);
        if sy > 1e-12 {
            if s_hist.len() == M {
                s_hist.remove(0);
                y_hist.remove(0);
                rho_hist.remove(0);
            }
            s_hist.push(s);
            y_hist.push(yv);
            rho_hist.push(1.0 / sy);
        }
        if improvement.abs() <= f64::EPSILON * 64.0 * fx.abs().max(1.0) && g.amax() <= tol * 100.0 {
            break;
        }
    }
    x
}

/// How to train a probe.
#[derive(Debug, Clone)]
pub struct ProbeOptions {
    /// A fixed C; `None` chooses C on the validation split.
    pub c: Option<f64>,
    /// Weight the classes inversely to their frequency.
    pub balanced: bool,
    /// One validation block out of this many consecutive blocks.
    pub validation_every: usize,
    /// Samples per validation block (consecutive frames of one recording).
    pub block: usize,
    /// With two or more timelines and C chosen by validation, also try each feature
    /// group the encoder declares on its own and keep whichever of these or all the
    /// features detects the held-out changes best.
    pub select_features: bool,
    /// Seconds back each frame is compared with (see [`super::lookback`]); `None`
    /// reads the embedding alone. It takes effect where the training set is built
    /// ([`super::training::fit_probe`]), since the set pairs the frames.
    pub lookback_s: Option<f64>,
    /// Share of training frames that a frame must look as familiar as to vote on the
    /// change (see [`super::familiarity`]); `None` lets every frame vote.
    pub familiar_share: Option<f64>,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        ProbeOptions {
            c: None,
            balanced: true,
            validation_every: 5,
            block: 20,
            select_features: true,
            lookback_s: Some(super::lookback::DEFAULT_LOOKBACK_S),
            familiar_share: Some(super::familiarity::DEFAULT_FAMILIAR_SHARE),
        }
    }
}

/// Figures about a probe's fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeMetrics {
    /// Samples the final probe was fitted on.
    pub samples: usize,
    /// Of which labelled post-change.
    pub positives: usize,
    /// Accuracy on the training samples.
    pub train_accuracy: f64,
    /// Accuracy on the validation split with the chosen C (None with a fixed C).
    pub validation_accuracy: Option<f64>,
    /// Mean log-loss on the validation split.
    pub validation_log_loss: Option<f64>,
    /// The decision rule chosen on held-out timelines and how it scored (absent with
    /// one timeline, and in probes trained before rules were chosen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out_rule: Option<RuleChoice>,
}

/// A trained probe: normalisation, weights and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// File format marker.
    pub format: String,
    /// The state whose change the probe detects, e.g. `butter-melting`.
    pub state: String,
    /// Identity of the encoder the embeddings came from.
    pub encoder: String,
    /// The encoder specification to reopen it (`builtin`, `clip:PATH`).
    pub encoder_spec: String,
    /// Crop kind (`content` or `entire`).
    pub crop: super::CropKind,
    /// The camera topic, when recordings have several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topic: Option<String>,
    /// The gazing area given explicitly (`--gaze`); `None` when each recording
    /// declared its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gaze: Option<super::GazingArea>,
    /// Seconds around each annotation left out of training.
    #[serde(default)]
    pub margin: f64,
    /// The ingredient whose state this is (`butter`), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ingredient: Option<String>,
    /// The vessel the training recordings filmed (`frying-pan`), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vessel: Option<String>,
    /// How the change is declared from the probe's probabilities when it runs live.
    #[serde(default)]
    pub detector: super::DetectorConfig,
    /// Recordings and annotations it was trained on.
    pub training: Vec<TrainingSource>,
    /// The chosen inverse regularisation strength.
    pub c: f64,
    /// Whether classes were balanced.
    pub balanced: bool,
    /// Whether each embedding is scaled to unit length before standardising; a probe
    /// that reads one feature group of its encoder reads the values as they are.
    #[serde(default = "default_normalise")]
    pub normalise: bool,
    /// Seconds back each frame is compared with: the probe reads the embedding and
    /// then its change since the frame that many seconds earlier (see
    /// [`super::lookback`]). `None`: the embedding alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lookback_s: Option<f64>,
    /// What the frames it was trained on look like: a frame unlike them does not
    /// vote on the change. `None` (and in probes written before): every frame votes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub familiarity: Option<Familiarity>,
    /// Per-dimension mean of what the probe reads (after L2 normalisation when
    /// `normalise`).
    pub mean: Vec<f32>,
    /// Per-dimension reciprocal deviation (after L2 normalisation when `normalise`).
    pub inv_std: Vec<f32>,
    /// Weights on standardised features.
    pub weights: Vec<f64>,
    /// The intercept.
    pub bias: f64,
    /// Fit figures.
    pub metrics: ProbeMetrics,
}

/// Format marker of probe files.
pub(crate) const PROBE_FORMAT: &str = "souschef-probe-1";

/// A feature group chosen by validation: its columns, and the raw embeddings'
/// standardised matrix, mean and reciprocal deviation.
type GroupFit = (Vec<usize>, DMatrix<f64>, Vec<f32>, Vec<f32>);

fn default_normalise() -> bool {
    true
}

/// Per-dimension mean and reciprocal deviation of `rows` (0 for a constant dimension).
pub(super) fn standardisation<R: AsRef<[f32]>>(rows: &[R], d: usize) -> (Vec<f32>, Vec<f32>) {
    let n = rows.len().max(1) as f64;
    let mut mean = vec![0f64; d];
    for e in rows {
        for (m, v) in mean.iter_mut().zip(e.as_ref()) {
            *m += *v as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0f64; d];
    for e in rows {
        for ((s, v), m) in var.iter_mut().zip(e.as_ref()).zip(&mean) {
            *s += (*v as f64 - m).powi(2);
        }
    }
    let inv_std = var
        .iter()
        .map(|s| {
            let sd = (s / n).sqrt();
            if sd > 1e-8 { (1.0 / sd) as f32 } else { 0.0 }
        })
        .collect();
    (mean.iter().map(|m| *m as f32).collect(), inv_std)
}

/// What a probe reads of a frame: its embedding (scaled to unit length when
/// `normalise`), followed, for a probe that looks back, by the change from the earlier
/// embedding (scaled the same way).
fn probe_input(embedding: &[f32], earlier: Option<&[f32]>, normalise: bool) -> Vec<f32> {
    let scale = |v: &[f32]| {
        if normalise {
            l2_normalise(v)
        } else {
            v.to_vec()
        }
    };
    let now = scale(embedding);
    match earlier {
        None => now,
        Some(earlier) => {
            let change: Vec<f32> = now.iter().zip(scale(earlier)).map(|(a, b)| a - b).collect();
            let mut input = now;
            input.extend(change);
            input
        }
    }
}

/// Standardises the change half of a looking-back probe's input in the units of the
/// values it is the change of, around no change: feature j's change is divided by
/// feature j's spread, not by its own. A value that barely moves over ten seconds
/// has a tiny spread of change; scaled by that, a little pixel noise reads as a large
/// change. Measured on the simulator's egg (seed 97, trained on JPEG recordings): fed
/// the same scenes as raw frames, the probe scaled by the changes' own spread
/// declared 13.6 s early, scaled this way 8.8 s early; through JPEG both were 1.6 s
/// early. On the independent renderer's cameras it did no worse (mean error over
/// butter, water and egg, content area).
fn scale_changes_as_values(mean: &mut [f32], inv_std: &mut [f32], dim: usize) {
    for j in dim..mean.len().min(2 * dim) {
        mean[j] = 0.0;
        inv_std[j] = inv_std[j - dim];
    }
}

/// Scales an embedding to unit length.
pub(crate) fn l2_normalise(v: &[f32]) -> Vec<f32> {
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if n > 0.0 {
        v.iter().map(|x| x / n).collect()
    } else {
        v.to_vec()
    }
}

/// What a probe is for, given when training it.
#[derive(Debug, Clone)]
pub struct ProbeMeta {
    /// The state name.
    pub state: String,
    /// Encoder identity.
    pub encoder: String,
    /// Encoder specification.
    pub encoder_spec: String,
    /// Crop kind.
    pub crop: super::CropKind,
    /// Camera topic.
    pub topic: Option<String>,
    /// Explicit gazing area.
    pub gaze: Option<super::GazingArea>,
    /// Margin left out around each annotation, seconds.
    pub margin: f64,
}

fn accuracy(model: &LinearModel, x: &DMatrix<f64>, y: &[bool]) -> f64 {
    let z = model.decision(x);
    let right = z.iter().zip(y).filter(|(z, y)| (**z > 0.0) == **y).count();
    right as f64 / y.len().max(1) as f64
}

fn log_loss(model: &LinearModel, x: &DMatrix<f64>, y: &[bool]) -> f64 {
    let z = model.decision(x);
    let total: f64 = z
        .iter()
        .zip(y)
        .map(|(z, y)| log1p_exp_neg(if *y { *z } else { -*z }))
        .sum();
    total / y.len().max(1) as f64
}

fn rows_to_matrix(rows: &[&[f32]], mean: &[f32], inv_std: &[f32]) -> DMatrix<f64> {
    let d = mean.len();
    DMatrix::from_fn(rows.len(), d, |i, j| {
        ((rows[i][j] - mean[j]) * inv_std[j]) as f64
    })
}

impl Probe {
    /// Trains a probe on a training set, choosing C by validation unless fixed.
    pub fn train(
        set: &TrainingSet,
        meta: ProbeMeta,
        options: &ProbeOptions,
    ) -> Result<Probe, VisionError> {
        let positives = set.labels.iter().filter(|v| **v).count();
        if positives == 0 || positives == set.labels.len() {
            return Err(VisionError::Training(format!(
                "need frames both before and after the change; got {} before and {positives} after",
                set.labels.len() - positives
            )));
        }
        if set.lookback_s.is_some() && set.earlier.len() != set.len() {
            return Err(VisionError::Training(format!(
                "{} samples but {} earlier frames to compare them with",
                set.len(),
                set.earlier.len()
            )));
        }
        let inputs = |normalise: bool| -> Vec<Vec<f32>> {
            (0..set.len())
                .map(|i| {
                    let earlier = set.lookback_s.map(|_| set.earlier[i].as_slice());
                    probe_input(&set.embeddings[i], earlier, normalise)
                })
                .collect()
        };
        let normalised = inputs(true);
        // Each sample's time from its timeline's change, for the familiarity's stages.
        let from_change: Vec<f64> = (0..set.len())
            .map(|i| set.times[i] - set.sources[set.group[i]].annotation)
            .collect();
        // Values read per frame: the embedding's, and as many again for its change.
        let d = normalised.first().map_or(set.dim, Vec::len);
        let n = normalised.len();
        let (mut mean_f, mut inv_std) = standardisation(&normalised, d);
        if set.lookback_s.is_some() {
            scale_changes_as_values(&mut mean_f, &mut inv_std, set.dim);
        }
        let all_rows: Vec<&[f32]> = normalised.iter().map(|e| e.as_slice()).collect();
        let x_all = rows_to_matrix(&all_rows, &mean_f, &inv_std);

        let mut lr = LogisticRegression::new(1.0);
        lr.balanced = options.balanced;
        // The features the probe reads: all, or the encoder's group that validation
        // prefers (only with timelines to hold out in turn, and C to choose).
        // The chosen group: its columns, and the raw embeddings' standardisation.
        let mut columns: Option<GroupFit> = None;
        let (c, val_acc, val_loss) = match options.c {
            Some(c) => (c, None, None),
            None if set.sources.len() >= 2 => {
                let (mut best, mut best_cols) = (choose_c_by_timeline(&lr, &x_all, set), None);
                let groups = if options.select_features {
                    super::encoder::feature_groups(&meta.encoder, set.dim)
                } else {
                    Vec::new()
                };
                // A group is read as it is, not scaled by the whole embedding's
                // length: that length moves with every other feature (where the food
                // sits, the burner's glow), which the group is chosen to be free of.
                let raw_inputs = if groups.is_empty() {
                    Vec::new()
                } else {
                    inputs(false)
                };
                let raw_rows: Vec<&[f32]> = raw_inputs.iter().map(|e| e.as_slice()).collect();
                let raw = (!groups.is_empty()).then(|| {
                    let (mut m, mut s) = standardisation(&raw_inputs, d);
                    if set.lookback_s.is_some() {
                        scale_changes_as_values(&mut m, &mut s, set.dim);
                    }
                    (rows_to_matrix(&raw_rows, &m, &s), m, s)
                });
                for group in groups {
                    let Some((x_raw, _, _)) = &raw else { break };
                    // A group reads its features and, looking back, their change.
                    let cols: Vec<usize> = group
                        .clone()
                        .chain(
                            group
                                .filter(|_| set.lookback_s.is_some())
                                .map(|j| j + set.dim),
                        )
                        .collect();
                    let x = x_raw.select_columns(&cols);
                    let found = choose_c_by_timeline(&lr, &x, set);
                    if found.3 < best.3 - 1e-9 {
                        best = found;
                        best_cols = Some(cols);
                    }
                }
                if let (Some(cols), Some((x_raw, m, s))) = (best_cols, raw) {
                    columns = Some((cols, x_raw, m, s));
                }
                let (c, acc, loss, _) = best;
                (c, Some(acc), Some(loss))
            }
            None => {
                let (train_idx, val_idx) =
                    set.validation_split(options.block, options.validation_every);
                let pick = |idx: &[usize]| -> (DMatrix<f64>, Vec<bool>) {
                    let rows: Vec<&[f32]> = idx.iter().map(|&i| normalised[i].as_slice()).collect();
                    (
                        rows_to_matrix(&rows, &mean_f, &inv_std),
                        idx.iter().map(|&i| set.labels[i]).collect(),
                    )
                };
                let (xt, yt) = pick(&train_idx);
                let (xv, yv) = pick(&val_idx);
                let (c, acc, loss) = choose_c(&lr, &xt, &yt, &xv, &yv);
                (c, Some(acc), Some(loss))
            }
        };
        lr.c = c;
        // How the change is declared live: chosen on the same held-out timelines
        // when there are some, else the paper's rule.
        let held_out_rule = (set.sources.len() >= 2)
            .then(|| {
                let x = match &columns {
                    None => x_all.clone(),
                    Some((cols, x_raw, _, _)) => x_raw.select_columns(cols),
                };
                let gate = |train: &[usize], val: &[usize]| {
                    familiar_flags(
                        &normalised,
                        &from_change,
                        train,
                        val,
                        options.familiar_share,
                    )
                };
                choose_rule(&held_out_traces(&lr, &x, set, &gate))
            })
            .flatten();
        let (model, mean_f, inv_std, normalise, x_all) = match columns {
            None => (
                lr.fit(&x_all, &set.labels, None),
                mean_f,
                inv_std,
                true,
                x_all,
            ),
            Some((cols, x_raw, raw_mean, raw_inv_std)) => {
                // Unread features get weight 0 and are not even standardised, so the
                // probe's decision is the fit on its group alone.
                let fitted = lr.fit(&x_raw.select_columns(&cols), &set.labels, None);
                let mut weights = DVector::<f64>::zeros(d);
                let mut kept = vec![0f32; d];
                for (k, &j) in cols.iter().enumerate() {
                    weights[j] = fitted.weights[k];
                    kept[j] = raw_inv_std[j];
                }
                let model = LinearModel {
                    weights,
                    bias: fitted.bias,
                };
                (model, raw_mean, kept, false, x_raw)
            }
        };
        let train_accuracy = accuracy(&model, &x_all, &set.labels);
        let familiarity = options.familiar_share.and_then(|share| {
            let rows: Vec<&[f32]> = normalised.iter().map(|r| r.as_slice()).collect();
            Familiarity::fit(&rows, &from_change, share)
        });
        Ok(Probe {
            format: PROBE_FORMAT.into(),
            state: meta.state,
            encoder: meta.encoder,
            encoder_spec: meta.encoder_spec,
            crop: meta.crop,
            topic: meta.topic,
            gaze: meta.gaze,
            margin: meta.margin,
            ingredient: None,
            vessel: None,
            detector: held_out_rule.map_or_else(super::DetectorConfig::default, |r| r.config),
            training: set.sources.clone(),
            lookback_s: set.lookback_s,
            familiarity,
            c,
            balanced: options.balanced,
            normalise,
            mean: mean_f,
            inv_std,
            weights: model.weights.iter().copied().collect(),
            bias: model.bias,
            metrics: ProbeMetrics {
                samples: n,
                positives,
                train_accuracy,
                validation_accuracy: val_acc,
                validation_log_loss: val_loss,
                held_out_rule,
            },
        })
    }

    /// The length of the longest training timeline in seconds. Probes written before
    /// lengths were recorded stand in twice the annotation (the simulator films about
    /// twice the time of the change); `None` without training timelines.
    pub(crate) fn longest_training_timeline(&self) -> Option<f64> {
        self.training
            .iter()
            .map(|s| s.duration.unwrap_or(2.0 * s.annotation))
            .reduce(f64::max)
    }

    /// The embedding length the probe expects.
    pub fn dim(&self) -> usize {
        if self.lookback_s.is_some() {
            self.weights.len() / 2
        } else {
            self.weights.len()
        }
    }

    /// The window that finds each frame's earlier embedding for this probe.
    pub fn lookback(&self) -> Lookback {
        Lookback::new(self.lookback_s)
    }

    /// p(post-change) for one frame's embedding, with the embedding `lookback_s`
    /// earlier that [`Probe::lookback`] gave for it (unread by a probe that does not
    /// look back).
    pub fn probability(&self, embedding: &[f32], earlier: &[f32]) -> Result<f64, VisionError> {
        self.assess(embedding, earlier).map(|(p, _)| p)
    }

    /// p(post-change) as [`Probe::probability`], and whether the frame looks like the
    /// frames the probe was trained on (always, for a probe without a familiarity).
    pub fn assess(&self, embedding: &[f32], earlier: &[f32]) -> Result<(f64, bool), VisionError> {
        for (what, values) in [("embedding", embedding), ("earlier embedding", earlier)] {
            if values.len() != self.dim() {
                return Err(VisionError::Mismatch(format!(
                    "probe for {} expects {} values, {what} has {}",
                    self.encoder,
                    self.dim(),
                    values.len()
                )));
            }
        }
        let input = probe_input(embedding, self.lookback_s.map(|_| earlier), self.normalise);
        let mut z = self.bias;
        for (((v, m), s), w) in input
            .iter()
            .zip(&self.mean)
            .zip(&self.inv_std)
            .zip(&self.weights)
        {
            z += ((v - m) * s) as f64 * w;
        }
        let familiar = match &self.familiarity {
            None => true,
            // The familiarity measures the input as L2-normalised, whatever the
            // weights read.
            Some(gate) if self.normalise => gate.familiar(&input),
            Some(gate) => gate.familiar(&probe_input(
                embedding,
                self.lookback_s.map(|_| earlier),
                true,
            )),
        };
        Ok((sigmoid(z), familiar))
    }

    /// Writes the probe as JSON, atomically.
    pub fn save(&self, path: &Path) -> Result<(), VisionError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| VisionError::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        crate::session::fs::write_atomic(path, text.as_bytes())
            .map_err(|e| VisionError::io(path, e))
    }

    /// Reads a probe file, checking that its parts agree in length.
    pub fn load(path: &Path) -> Result<Probe, VisionError> {
        let text = std::fs::read_to_string(path).map_err(|e| VisionError::io(path, e))?;
        let probe: Probe = serde_json::from_str(&text).map_err(|e| VisionError::Format {
            path: path.to_path_buf(),
            reason: format!("not a probe file: {e}"),
        })?;
        if probe.format != PROBE_FORMAT {
            return Err(VisionError::Format {
                path: path.to_path_buf(),
                reason: format!("format `{}`, expected `{PROBE_FORMAT}`", probe.format),
            });
        }
        if let Some(seconds) = probe.lookback_s
            && !(seconds.is_finite() && seconds > 0.0 && probe.weights.len().is_multiple_of(2))
        {
            return Err(VisionError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "lookback_s {seconds} needs a positive number of seconds and two values per embedding value"
                ),
            });
        }
        let width = probe.weights.len();
        if probe.mean.len() != width || probe.inv_std.len() != width {
            return Err(VisionError::Format {
                path: path.to_path_buf(),
                reason: "mean, inv_std and weights differ in length".into(),
            });
        }
        if let Some(gate) = &probe.familiarity
            && !gate.is_consistent(width)
        {
            return Err(VisionError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "familiarity: its parts differ in length, or name a column past the probe's {width}, or its limit or share is not a number in range"
                ),
            });
        }
        probe.detector.validate().map_err(|e| VisionError::Format {
            path: path.to_path_buf(),
            reason: format!("detector: {e}"),
        })?;
        Ok(probe)
    }
}

/// One held-out timeline of the leave-one-timeline-out validation.
struct Fold {
    xt: DMatrix<f64>,
    yt: Vec<bool>,
    xv: DMatrix<f64>,
    yv: Vec<bool>,
    times: Vec<f64>,
    annotation: f64,
    warm: Option<LinearModel>,
    /// The sample indices of the fold's training and held-out frames.
    train: Vec<usize>,
    val: Vec<usize>,
}

/// Seconds between the first held-out frame the model puts past the change (the
/// paper's first-frame rule at p = 0.5) and the annotation; a change never declared
/// costs the time from the annotation to the end of the timeline.
fn detection_error(model: &LinearModel, fold: &Fold) -> f64 {
    let z = model.decision(&fold.xv);
    match z.iter().position(|v| *v >= 0.0) {
        Some(i) => (fold.times[i] - fold.annotation).abs(),
        None => (fold.times.last().copied().unwrap_or(0.0) - fold.annotation).abs(),
    }
}

/// One fold per timeline that leaves it out, when the rest still has both classes.
fn timeline_folds(x_all: &DMatrix<f64>, set: &TrainingSet) -> Vec<Fold> {
    let pick = |idx: &[usize]| -> (DMatrix<f64>, Vec<bool>) {
        (
            x_all.select_rows(idx),
            idx.iter().map(|&i| set.labels[i]).collect(),
        )
    };
    (0..set.sources.len())
        .filter_map(|g| {
            let val: Vec<usize> = (0..set.len()).filter(|&i| set.group[i] == g).collect();
            let train: Vec<usize> = (0..set.len()).filter(|&i| set.group[i] != g).collect();
            let (xt, yt) = pick(&train);
            let usable = yt.iter().any(|v| *v) && yt.iter().any(|v| !*v) && !val.is_empty();
            usable.then(|| {
                let (xv, yv) = pick(&val);
                Fold {
                    xt,
                    yt,
                    xv,
                    yv,
                    times: val.iter().map(|&i| set.times[i]).collect(),
                    annotation: set.sources[g].annotation,
                    warm: None,
                    train,
                    val,
                }
            })
        })
        .collect()
}

/// Whether each of the `val` frames looks like the `train` frames (see
/// [`super::familiarity`]); empty (all vote) without a share or a fit.
fn familiar_flags(
    inputs: &[Vec<f32>],
    from_change: &[f64],
    train: &[usize],
    val: &[usize],
    share: Option<f64>,
) -> Vec<bool> {
    let rows: Vec<&[f32]> = train.iter().map(|&i| inputs[i].as_slice()).collect();
    let times: Vec<f64> = train.iter().map(|&i| from_change[i]).collect();
    share
        .and_then(|share| Familiarity::fit(&rows, &times, share))
        .map_or_else(Vec::new, |gate| {
            val.iter().map(|&i| gate.familiar(&inputs[i])).collect()
        })
}

/// Which of a fold's held-out samples look like its training samples, given the
/// sample indices of both.
type FoldFamiliarity<'a> = dyn Fn(&[usize], &[usize]) -> Vec<bool> + 'a;

/// The probability traces of each timeline under a fit on the others, at `lr`'s C,
/// with which of its frames look like the others' (`gate` of the fold's training and
/// held-out sample indices).
fn held_out_traces(
    lr: &LogisticRegression,
    x: &DMatrix<f64>,
    set: &TrainingSet,
    gate: &FoldFamiliarity<'_>,
) -> Vec<HeldOutTrace> {
    timeline_folds(x, set)
        .into_iter()
        .map(|fold| {
            let familiar = gate(&fold.train, &fold.val);
            let model = lr.fit(&fold.xt, &fold.yt, None);
            let z = model.decision(&fold.xv);
            HeldOutTrace {
                trace: fold
                    .times
                    .iter()
                    .zip(z.iter())
                    .map(|(t, v)| (*t, sigmoid(*v)))
                    .collect(),
                annotation: fold.annotation,
                familiar,
            }
        })
        .collect()
}

/// Chooses C by leaving each timeline out in turn: the score of a C is the mean
/// distance between the detected and the annotated change on the held-out timelines,
/// ties going to the lower held-out log-loss. Returns C with the mean held-out
/// accuracy, log-loss and detection error (seconds).
fn choose_c_by_timeline(
    base: &LogisticRegression,
    x_all: &DMatrix<f64>,
    set: &TrainingSet,
) -> (f64, f64, f64, f64) {
    let mut folds = timeline_folds(x_all, set);
    let mut lr = base.clone();
    lr.tol = 1e-5;
    lr.max_iter = 300;
    // (mean |detection error|, mean log-loss, mean accuracy)
    let mut score = |log_c: f64| -> (f64, f64, f64) {
        lr.c = 10f64.powf(log_c);
        let mut total = (0.0, 0.0, 0.0);
        for fold in folds.iter_mut() {
            let model = lr.fit(&fold.xt, &fold.yt, fold.warm.as_ref());
            total.0 += detection_error(&model, fold);
            total.1 += log_loss(&model, &fold.xv, &fold.yv);
            total.2 += accuracy(&model, &fold.xv, &fold.yv);
            fold.warm = Some(model);
        }
        let n = folds.len().max(1) as f64;
        (total.0 / n, total.1 / n, total.2 / n)
    };
    let better = |a: (f64, f64, f64), b: (f64, f64, f64)| {
        a.0 < b.0 - 1e-9 || (a.0 <= b.0 + 1e-9 && a.1 < b.1)
    };
    let mut best = (0.0, (f64::INFINITY, f64::INFINITY, 0.0));
    for k in -4..=4 {
        let s = score(k as f64);
        if better(s, best.1) {
            best = (k as f64, s);
        }
    }
    let mut delta = 0.5;
    for _ in 0..2 {
        for cand in [best.0 - delta, best.0 + delta] {
            if !(-4.0..=4.0).contains(&cand) {
                continue;
            }
            let s = score(cand);
            if better(s, best.1) {
                best = (cand, s);
            }
        }
        delta /= 2.0;
    }
    (10f64.powf(best.0), best.1.2, best.1.1, best.1.0)
}

/// Sweeps C over powers of ten from 1e-6 to 1e6, then bisects in log space around the
/// best; returns C with its validation accuracy and log-loss. Ties in accuracy go to
/// the lower log-loss.
fn choose_c(
    base: &LogisticRegression,
    xt: &DMatrix<f64>,
    yt: &[bool],
    xv: &DMatrix<f64>,
    yv: &[bool],
) -> (f64, f64, f64) {
    let mut lr = base.clone();
    lr.tol = 1e-5;
    lr.max_iter = 300;
    let mut warm: Option<LinearModel> = None;
    let mut score = |log_c: f64, warm: &mut Option<LinearModel>| -> (f64, f64) {
        lr.c = 10f64.powf(log_c);
        let model = lr.fit(xt, yt, warm.as_ref());
        let s = (accuracy(&model, xv, yv), log_loss(&model, xv, yv));
        *warm = Some(model);
        s
    };
    let better =
        |a: (f64, f64), b: (f64, f64)| a.0 > b.0 + 1e-12 || (a.0 >= b.0 - 1e-12 && a.1 < b.1);
    let mut best = (0.0, (f64::NEG_INFINITY, f64::INFINITY));
    for k in -6..=6 {
        let s = score(k as f64, &mut warm);
        if better(s, best.1) {
            best = (k as f64, s);
        }
    }
    let mut delta = 0.5;
    for _ in 0..3 {
        for cand in [best.0 - delta, best.0 + delta] {
            if !(-6.0..=6.0).contains(&cand) {
                continue;
            }
            let s = score(cand, &mut warm);
            if better(s, best.1) {
                best = (cand, s);
            }
        }
        delta /= 2.0;
    }
    (10f64.powf(best.0), best.1.0, best.1.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::LabelledTimeline;
    use crate::vision::familiarity::DEFAULT_FAMILIAR_SHARE;
    use rand::{Rng, SeedableRng};

    fn blobs(n: usize, d: usize, sep: f64, seed: u64) -> (DMatrix<f64>, Vec<bool>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let y: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
        let x = DMatrix::from_fn(n, d, |i, j| {
            let shift = if y[i] && j < 3 { sep } else { 0.0 };
            rng.random_range(-1.0..1.0) + shift
        });
        (x, y)
    }

    #[test]
    fn gradient_is_zero_at_the_fit() {
        let (x, y) = blobs(300, 5, 1.0, 1);
        let lr = LogisticRegression::new(0.7);
        let m = lr.fit(&x, &y, None);
        // Check stationarity with a finite-difference probe of the objective.
        let obj = |w: &DVector<f64>, b: f64| {
            let z = x.clone() * w;
            let loss: f64 = z
                .iter()
                .zip(&y)
                .map(|(z, y)| log1p_exp_neg(if *y { z + b } else { -(z + b) }))
                .sum();
            0.7 * loss + 0.5 * w.norm_squared()
        };
        let f0 = obj(&m.weights, m.bias);
        for j in 0..5 {
            let mut w = m.weights.clone();
            w[j] += 1e-3;
            assert!(obj(&w, m.bias) >= f0 - 1e-9);
            w[j] -= 2e-3;
            assert!(obj(&w, m.bias) >= f0 - 1e-9);
        }
        assert!(obj(&m.weights, m.bias + 1e-3) >= f0 - 1e-9);
        assert!(accuracy(&m, &x, &y) > 0.8);
    }

    #[test]
    fn balanced_weights_favour_the_rare_class() {
        let lr = LogisticRegression {
            balanced: true,
            ..LogisticRegression::new(1.0)
        };
        let w = lr.sample_weights(&[true, false, false, false]);
        assert_eq!(w, vec![2.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0]);
    }

    #[test]
    fn stronger_regularisation_shrinks_weights() {
        let (x, y) = blobs(200, 4, 1.5, 2);
        let small = LogisticRegression::new(1e-3).fit(&x, &y, None);
        let large = LogisticRegression::new(10.0).fit(&x, &y, None);
        assert!(small.weights.norm() < large.weights.norm());
    }

    /// Frame times every 0.2 s from 0 to 6 s after the change at `annotation`.
    fn frame_times(annotation: f64) -> Vec<f64> {
        let frames = ((annotation + 6.0) / 0.2) as usize;
        (0..frames).map(|i| i as f64 * 0.2).collect()
    }

    /// A timeline whose one feature steps up by 1 at `annotation`, from a level of its
    /// own (its look), with a little noise; it ends 6 s after the step. The second
    /// value is a constant large enough that scaling to unit length keeps the first
    /// about linear.
    fn stepped(level: f32, annotation: f64, seed: u64) -> LabelledTimeline {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let times = frame_times(annotation);
        let embeddings = times
            .iter()
            .map(|&t| {
                let step = if t >= annotation { 1.0 } else { 0.0 };
                vec![level + step + rng.random_range(-0.05..0.05), 10.0]
            })
            .collect();
        LabelledTimeline {
            name: format!("level {level}"),
            times,
            embeddings,
            annotation,
        }
    }

    fn meta() -> ProbeMeta {
        ProbeMeta {
            state: "stepped".into(),
            encoder: "test".into(),
            encoder_spec: "test".into(),
            crop: super::super::CropKind::Content,
            topic: None,
            gaze: None,
            margin: 0.0,
        }
    }

    /// Where a probe declares the change on `timeline` with the paper's rule.
    fn declared(probe: &Probe, timeline: &LabelledTimeline) -> Option<f64> {
        let embedded = super::super::cache::CachedEmbeddings {
            times: timeline.times.clone(),
            embeddings: timeline.embeddings.clone(),
        };
        let config = super::super::DetectorConfig::default();
        let row =
            super::super::eval::evaluate(probe, "t", "", &embedded, timeline.annotation, config)
                .unwrap();
        row.estimate
    }

    #[test]
    fn a_probe_that_looks_back_finds_a_change_whatever_level_it_starts_from() {
        // Each timeline's look shifts the feature more than the change does, so how
        // the frame looks says little; how it changed says when.
        let training = [
            stepped(0.0, 20.0, 1),
            stepped(2.0, 30.0, 2),
            stepped(-2.0, 25.0, 3),
        ];
        let unseen = stepped(1.2, 35.0, 4);
        let fit = |lookback_s: Option<f64>| {
            let mut set = TrainingSet::new(2).looking_back(lookback_s);
            for t in &training {
                set.add(t, 0.0).unwrap();
            }
            Probe::train(&set, meta(), &ProbeOptions::default()).unwrap()
        };
        let looking = fit(Some(5.0));
        assert_eq!(looking.lookback_s, Some(5.0));
        assert_eq!(looking.dim(), 2);
        assert_eq!(looking.weights.len(), 4);
        let at = declared(&looking, &unseen).expect("the change is declared");
        assert!((at - 35.0).abs() <= 0.5, "declared at {at}");
        // Reading the look alone puts the unseen timeline's change far off.
        let alone = fit(None);
        assert_eq!(alone.dim(), 2);
        let off = declared(&alone, &unseen).map_or(f64::INFINITY, |t| (t - 35.0).abs());
        assert!(off > 5.0, "declared {off} s off");
    }

    /// A timeline of a food feature stepping up by 1 at `annotation` with two texture
    /// features near 0; with `arm`, the frames of that span show an arm instead: the
    /// food feature high and the texture features far from anything trained on.
    fn with_texture(annotation: f64, seed: u64, arm: Option<(f64, f64)>) -> LabelledTimeline {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let times = frame_times(annotation);
        let embeddings = times
            .iter()
            .map(|&t| {
                let mut noise = || rng.random_range(-0.05..0.05);
                match arm {
                    Some((from, until)) if (from..until).contains(&t) => {
                        vec![1.5 + noise(), 5.0 + noise(), -4.0 + noise(), 10.0]
                    }
                    _ => {
                        let step = if t >= annotation { 1.0 } else { 0.0 };
                        vec![step + noise(), noise(), noise(), 10.0]
                    }
                }
            })
            .collect();
        LabelledTimeline {
            name: format!("seed {seed}"),
            times,
            embeddings,
            annotation,
        }
    }

    #[test]
    fn frames_unlike_the_training_frames_do_not_declare_the_change() {
        let mut set = TrainingSet::new(4);
        for (i, annotation) in [20.0, 30.0, 25.0].into_iter().enumerate() {
            set.add(&with_texture(annotation, i as u64, None), 0.0)
                .unwrap();
        }
        let probe = Probe::train(&set, meta(), &ProbeOptions::default()).unwrap();
        let gate = probe.familiarity.as_ref().expect("a familiarity is fitted");
        assert_eq!(gate.share, DEFAULT_FAMILIAR_SHARE);
        let armed = with_texture(35.0, 7, Some((12.0, 14.0)));
        let at = declared(&probe, &armed).expect("the change is declared");
        assert!((at - 35.0).abs() <= 0.5, "declared at {at}");
        // The same probe letting every frame vote takes the arm for the change.
        let credulous = Probe {
            familiarity: None,
            ..probe.clone()
        };
        let at = declared(&credulous, &armed).expect("the arm is declared");
        assert!((12.0..14.0).contains(&at), "declared at {at}");
        // Trained not to judge, a probe has no familiarity to save.
        let options = ProbeOptions {
            familiar_share: None,
            ..ProbeOptions::default()
        };
        assert!(
            Probe::train(&set, meta(), &options)
                .unwrap()
                .familiarity
                .is_none()
        );
    }

    #[test]
    fn a_probe_that_looks_back_round_trips_and_rejects_a_torn_file() {
        let mut set = TrainingSet::new(2).looking_back(Some(5.0));
        for (i, level) in [0.0, 2.0].into_iter().enumerate() {
            set.add(&stepped(level, 20.0, i as u64), 0.0).unwrap();
        }
        let probe = Probe::train(&set, meta(), &ProbeOptions::default()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        probe.save(&path).unwrap();
        let loaded = Probe::load(&path).unwrap();
        assert_eq!(loaded.lookback_s, Some(5.0));
        let drift = loaded
            .weights
            .iter()
            .zip(&probe.weights)
            .map(|(a, b)| (a - b).abs());
        assert!(drift.fold(0.0, f64::max) < 1e-12);
        // The probe reads the change: the same frame after a different earlier one
        // reads differently, and a frame and its earlier one must both have the
        // embedding's length.
        let still = loaded.probability(&[1.0, 10.0], &[1.0, 10.0]).unwrap();
        let stepped_up = loaded.probability(&[1.0, 10.0], &[0.0, 10.0]).unwrap();
        assert!(stepped_up > still, "{stepped_up} vs {still}");
        assert!(probe.probability(&[1.0, 1.0], &[1.0]).is_err());
        let mut torn = probe.clone();
        torn.weights.pop();
        torn.mean.pop();
        torn.inv_std.pop();
        torn.save(&path).unwrap();
        let err = Probe::load(&path).unwrap_err().to_string();
        assert!(err.contains("lookback_s"), "{err}");
        // Its familiarity comes back as it was, and a torn one is named.
        assert!(probe.familiarity.is_some());
        assert_eq!(loaded.familiarity, probe.familiarity);
        let mut torn = probe.clone();
        if let Some(gate) = torn.familiarity.as_mut() {
            gate.stages[1].centre.pop();
        }
        torn.save(&path).unwrap();
        let err = Probe::load(&path).unwrap_err().to_string();
        assert!(err.contains("familiarity"), "{err}");
    }
}
