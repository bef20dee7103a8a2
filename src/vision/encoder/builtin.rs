//! The built-in encoder: hand-made features that need no model file. The crop is
//! reduced to a small working grid by box averaging, converted to Oklab (a perceptual
//! colour space), and described by per-cell colour statistics on a 4x4 spatial grid,
//! colour histograms, gradient and texture statistics of the lightness, and statistics
//! that a change of illumination leaves alone: lightness relative to the crop's mean
//! and chromaticity (Oklab a and b over lightness). A uniform gain on the light scales
//! Oklab's L, a and b alike, so these describe the food, not the lamp. Last, the share
//! of the crop that is light, and the share that is opaque white, counted pixel by
//! pixel: a food that turns opaque (an egg white setting) moves these in proportion
//! to the area changed, wherever it sits in the crop.

use std::sync::OnceLock;

use super::{CropView, Encoder, VisionError};

/// Side of the working grid the crop is averaged down to.
const WORK: usize = 48;
/// Side of the spatial grid of colour statistics.
const GRID: usize = 4;
/// Source pixels sampled per working pixel along each axis, at most.
const SAMPLES_PER_CELL: u32 = 2;

const L_BINS: usize = 8;
const AB_BINS: usize = 6;
const CHROMA_BINS: usize = 6;
const HUE_BINS: usize = 8;
const ORIENT_BINS: usize = 8;
const REL_BINS: usize = 10;
/// Quantiles of relative lightness.
const REL_QUANTILES: [f32; 5] = [0.1, 0.25, 0.5, 0.75, 0.9];

/// Number of values in a builtin embedding.
pub const BUILTIN_DIM: usize = GRID * GRID * 4
    + 7
    + L_BINS
    + 2 * AB_BINS
    + CHROMA_BINS
    + HUE_BINS
    + 3
    + ORIENT_BINS
    + 6
    + REL_BINS
    + REL_QUANTILES.len()
    + 6
    + LIGHT_RAMPS.len()
    + 2;

/// Oklab lightness ramps `(from, to)` whose mean over the crop is the share of light
/// pixels: each pixel counts 0 below `from`, 1 above `to`, linearly between. They end
/// below the lightness of a white food under a dimmer lamp, so that lighting drift
/// hardly moves them while a white area growing does.
const LIGHT_RAMPS: [(f32, f32); 3] = [(0.5, 0.65), (0.55, 0.75), (0.65, 0.85)];

/// The feature groups a probe may read on their own (see
/// [`super::feature_groups`]): the warm white share alone. It measures an area
/// directly, pixel by pixel, so it needs no other feature to say how much of a food
/// turned opaque; the descriptive groups (grid, colour, texture) mean little alone and
/// follow where the food sits and how the lamp drifts. The cool white share is left
/// out: it is what a steel arm adds.
pub fn feature_groups() -> Vec<std::ops::Range<usize>> {
    std::iter::once(BUILTIN_DIM - 2..BUILTIN_DIM - 1).collect()
}

/// Colour, histogram, gradient and texture statistics of a crop; about 30 µs a crop.
#[derive(Debug, Default, Clone)]
pub struct BuiltinEncoder;

impl BuiltinEncoder {
    /// The identity stored with its probes and cached embeddings.
    pub const IDENTITY: &'static str = "builtin-v4";

    /// The encoder (it has no parameters).
    pub fn new() -> Self {
        BuiltinEncoder
    }

    /// Embeds one crop.
    pub fn embed(&self, crop: &CropView<'_>) -> Vec<f32> {
        let work = WorkImage::from_crop(crop);
        let mut out = Vec::with_capacity(BUILTIN_DIM);
        grid_colour(&work, &mut out);
        global_colour(&work, &mut out);
        histograms(&work, &mut out);
        gradients_and_texture(&work, &mut out);
        illumination_invariant(&work, &mut out);
        light_shares(&work, &mut out);
        white_shares(crop, &mut out);
        debug_assert_eq!(out.len(), BUILTIN_DIM);
        out
    }
}

impl Encoder for BuiltinEncoder {
    fn identity(&self) -> &str {
        Self::IDENTITY
    }
    fn dim(&self) -> usize {
        BUILTIN_DIM
    }
    fn max_batch(&self) -> usize {
        64
    }
    fn encode(&mut self, crops: &[CropView<'_>]) -> Result<Vec<Vec<f32>>, VisionError> {
        Ok(crops.iter().map(|c| self.embed(c)).collect())
    }
}

/// sRGB byte to linear light.
fn srgb_to_linear() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| {
        let mut lut = [0f32; 256];
        for (i, v) in lut.iter_mut().enumerate() {
            let c = i as f32 / 255.0;
            *v = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            };
        }
        lut
    })
}

/// Linear sRGB to Oklab (Björn Ottosson's matrices).
fn oklab(r: f32, g: f32, b: f32) -> [f32; 3] {
    let l = 0.412_221_46 * r + 0.536_332_55 * g + 0.051_445_995 * b;
    let m = 0.211_903_5 * r + 0.680_699_5 * g + 0.107_396_96 * b;
    let s = 0.088_302_46 * r + 0.281_718_85 * g + 0.629_978_7 * b;
    let (l, m, s) = (l.cbrt(), m.cbrt(), s.cbrt());
    [
        0.210_454_26 * l + 0.793_617_8 * m - 0.004_072_047 * s,
        1.977_998_5 * l - 2.428_592_2 * m + 0.450_593_7 * s,
        0.025_904_037 * l + 0.782_771_77 * m - 0.808_675_77 * s,
    ]
}

/// The crop averaged down to `WORK x WORK` Oklab pixels; pixels with no unmasked
/// source pixel are marked invalid.
struct WorkImage {
    lab: Vec<[f32; 3]>,
    /// Oklab chroma `hypot(a, b)` of each pixel, computed once for every feature.
    chroma: Vec<f32>,
    valid: Vec<bool>,
    w: usize,
    h: usize,
}

impl WorkImage {
    fn from_crop(crop: &CropView<'_>) -> Self {
        let (cw, ch) = (crop.width() as usize, crop.height() as usize);
        let w = cw.min(WORK);
        let h = ch.min(WORK);
        let step_x = ((cw / (w * SAMPLES_PER_CELL as usize)).max(1)) as u32;
        let step_y = ((ch / (h * SAMPLES_PER_CELL as usize)).max(1)) as u32;
        let mut sums = vec![[0u32; 4]; w * h];
        let col_of: Vec<usize> = (0..cw).map(|x| x * w / cw).collect();
        let masked = crop.is_masked();
        let mut y = 0u32;
        while (y as usize) < ch {
            let oy = y as usize * h / ch;
            let row = crop.row(y);
            let out_row = &mut sums[oy * w..(oy + 1) * w];
            let mut x = 0u32;
            while (x as usize) < cw {
                if !masked || crop.inside(x, y) {
                    let i = x as usize * 3;
                    let cell = &mut out_row[col_of[x as usize]];
                    cell[0] += row[i] as u32;
                    cell[1] += row[i + 1] as u32;
                    cell[2] += row[i + 2] as u32;
                    cell[3] += 1;
                }
                x += step_x;
            }
            y += step_y;
        }
        let lut = srgb_to_linear();
        let mut lab = vec![[0f32; 3]; w * h];
        let mut chroma = vec![0f32; w * h];
        let mut valid = vec![false; w * h];
        for (i, s) in sums.iter().enumerate() {
            if s[3] == 0 {
                continue;
            }
            let n = s[3];
            let byte = |v: u32| ((v + n / 2) / n).min(255) as usize;
            lab[i] = oklab(lut[byte(s[0])], lut[byte(s[1])], lut[byte(s[2])]);
            chroma[i] = lab[i][1].hypot(lab[i][2]);
            valid[i] = true;
        }
        WorkImage {
            lab,
            chroma,
            valid,
            w,
            h,
        }
    }

    /// Oklab and chroma of each valid pixel, in row order.
    fn valid_pixels(&self) -> impl Iterator<Item = (&[f32; 3], f32)> + '_ {
        self.lab
            .iter()
            .zip(self.chroma.iter().copied())
            .zip(&self.valid)
            .filter(|(_, v)| **v)
            .map(|(p, _)| p)
    }
}

/// Mean and standard deviation of weighted samples.
#[derive(Default, Clone, Copy)]
struct Moments {
    n: f32,
    sum: f32,
    sum_sq: f32,
}

impl Moments {
    fn add(&mut self, v: f32) {
        self.n += 1.0;
        self.sum += v;
        self.sum_sq += v * v;
    }
    fn mean(&self) -> f32 {
        if self.n > 0.0 { self.sum / self.n } else { 0.0 }
    }
    fn std(&self) -> f32 {
        if self.n > 0.0 {
            let m = self.mean();
            (self.sum_sq / self.n - m * m).max(0.0).sqrt()
        } else {
            0.0
        }
    }
}

fn grid_colour(work: &WorkImage, out: &mut Vec<f32>) {
    let mut cells = [[Moments::default(); 4]; GRID * GRID];
    for y in 0..work.h {
        let gy = y * GRID / work.h;
        for x in 0..work.w {
            let i = y * work.w + x;
            if !work.valid[i] {
                continue;
            }
            let gx = x * GRID / work.w;
            let [l, a, b] = work.lab[i];
            let cell = &mut cells[gy * GRID + gx];
            cell[0].add(l);
            cell[1].add(a);
            cell[2].add(b);
        }
    }
    for cell in &cells {
        out.extend([
            cell[0].mean(),
            cell[1].mean(),
            cell[2].mean(),
            cell[0].std(),
        ]);
    }
}

fn global_colour(work: &WorkImage, out: &mut Vec<f32>) {
    let mut m = [Moments::default(); 4];
    for (lab, c) in work.valid_pixels() {
        m[0].add(lab[0]);
        m[1].add(lab[1]);
        m[2].add(lab[2]);
        m[3].add(c);
    }
    out.extend([
        m[0].mean(),
        m[1].mean(),
        m[2].mean(),
        m[0].std(),
        m[1].std(),
        m[2].std(),
        m[3].mean(),
    ]);
}

/// The bin of `v` among `bins` equal bins over `lo..hi`, values outside going to the
/// nearest end bin.
fn bin(v: f32, lo: f32, hi: f32, bins: usize) -> usize {
    // The cast truncates, which is the floor for the non-negative values, and
    // saturates negative and NaN values to bin 0, as flooring then clamping would.
    (((v - lo) / (hi - lo) * bins as f32) as usize).min(bins - 1)
}

/// Relative margin around a bin boundary inside which [`hue_bin`] and
/// [`orientation_bin`] leave the decision to `atan2`. Away from it, comparisons give
/// the bin that `atan2`, whose error is below 1e-6 rad, gives too.
const ANGLE_MARGIN: f32 = 1e-4;

/// The hue bin of Oklab `(a, b)` among [`HUE_BINS`] bins of 45 degrees over
/// `-pi..pi`: `bin(atan2(b, a), -pi, pi, 8)` exactly, found by comparing `a` and `b`
/// (two thirds of the encoder's time went to `atan2` and its kin).
fn hue_bin(a: f32, b: f32) -> usize {
    let (x, y) = (a.abs(), b.abs());
    let (lo, hi) = (x.min(y), x.max(y));
    let clear = lo > ANGLE_MARGIN * hi && (x - y).abs() > ANGLE_MARGIN * (x + y);
    if !clear {
        return bin(
            b.atan2(a),
            -std::f32::consts::PI,
            std::f32::consts::PI,
            HUE_BINS,
        );
    }
    // Octants counter-clockwise from -pi: which half-plane, which quadrant, and which
    // side of the diagonal.
    let steep = y > x;
    match (a > 0.0, b > 0.0) {
        (false, false) => steep as usize,
        (true, false) => 3 - steep as usize,
        (true, true) => 4 + steep as usize,
        (false, true) => 7 - steep as usize,
    }
}

/// `tan(pi/8)` and `tan(3pi/8)`: the slopes between orientation bins of 22.5 degrees.
const TAN_PI_8: f32 = 0.414_213_57;
const TAN_3PI_8: f32 = 2.414_213_6;

/// The orientation bin of a gradient `(gx, gy)` among [`ORIENT_BINS`] bins over
/// `0..pi` (a direction and its opposite are one orientation):
/// `bin(atan2(gy, gx) mod pi, 0, pi, 8)` exactly, found by comparing slopes.
fn orientation_bin(gx: f32, gy: f32) -> usize {
    let (x, y) = (gx.abs(), gy.abs());
    let (lo, hi) = (x.min(y), x.max(y));
    let clear = lo > ANGLE_MARGIN * hi
        && [TAN_PI_8, 1.0, TAN_3PI_8]
            .iter()
            .all(|t| (y - t * x).abs() > ANGLE_MARGIN * (x + y));
    if !clear {
        let theta = gy.atan2(gx).rem_euclid(std::f32::consts::PI);
        return bin(theta, 0.0, std::f32::consts::PI, ORIENT_BINS);
    }
    // The bin of the angle `atan(y / x)` in the first quadrant; a gradient pointing
    // into the second or fourth quadrant mirrors it about the vertical.
    let first = (y > TAN_PI_8 * x) as usize + (y > x) as usize + (y > TAN_3PI_8 * x) as usize;
    if (gx > 0.0) == (gy > 0.0) {
        first
    } else {
        ORIENT_BINS - 1 - first
    }
}

fn histograms(work: &WorkImage, out: &mut Vec<f32>) {
    let mut l_hist = [0f32; L_BINS];
    let mut a_hist = [0f32; AB_BINS];
    let mut b_hist = [0f32; AB_BINS];
    let mut c_hist = [0f32; CHROMA_BINS];
    let mut h_hist = [0f32; HUE_BINS];
    let mut n = 0f32;
    let mut chroma_total = 0f32;
    for (lab, c) in work.valid_pixels() {
        let [l, a, b] = *lab;
        n += 1.0;
        l_hist[bin(l, 0.0, 1.0, L_BINS)] += 1.0;
        a_hist[bin(a, -0.2, 0.2, AB_BINS)] += 1.0;
        b_hist[bin(b, -0.2, 0.2, AB_BINS)] += 1.0;
        c_hist[bin(c, 0.0, 0.3, CHROMA_BINS)] += 1.0;
        h_hist[hue_bin(a, b)] += c;
        chroma_total += c;
    }
    let n = n.max(1.0);
    let chroma_total = chroma_total.max(1e-6);
    out.extend(l_hist.iter().map(|v| v / n));
    out.extend(a_hist.iter().map(|v| v / n));
    out.extend(b_hist.iter().map(|v| v / n));
    out.extend(c_hist.iter().map(|v| v / n));
    out.extend(h_hist.iter().map(|v| v / chroma_total));
}

fn gradients_and_texture(work: &WorkImage, out: &mut Vec<f32>) {
    let (w, h) = (work.w, work.h);
    let l = |x: usize, y: usize| work.lab[y * w + x][0];
    let ok = |x: usize, y: usize| work.valid[y * w + x];
    let mut mag = Moments::default();
    let mut orient = [0f32; ORIENT_BINS];
    let mut lap = Moments::default();
    let mut strong = [0f32; 2];
    let mut bright = Moments::default();
    let mut local_std = Moments::default();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            if !(ok(x, y) && ok(x - 1, y) && ok(x + 1, y) && ok(x, y - 1) && ok(x, y + 1)) {
                continue;
            }
            let gx = 0.5 * (l(x + 1, y) - l(x - 1, y));
            let gy = 0.5 * (l(x, y + 1) - l(x, y - 1));
            let m = gx.hypot(gy);
            mag.add(m);
            // A flat spot has no orientation, and adding its zero weight changes nothing.
            if m > 0.0 {
                orient[orientation_bin(gx, gy)] += m;
            }
            lap.add((l(x + 1, y) + l(x - 1, y) + l(x, y + 1) + l(x, y - 1) - 4.0 * l(x, y)).abs());
            strong[0] += (m > 0.02) as u8 as f32;
            strong[1] += (m > 0.08) as u8 as f32;
            let c = l(x, y);
            bright.add(c);
            let mut s = Moments::default();
            for v in [c, l(x + 1, y), l(x - 1, y), l(x, y + 1), l(x, y - 1)] {
                s.add(v);
            }
            local_std.add(s.std());
        }
    }
    let total = mag.sum.max(1e-6);
    let n = mag.n.max(1.0);
    out.extend([mag.mean(), mag.std(), lap.mean()]);
    out.extend(orient.iter().map(|v| v / total));
    let highlights = work
        .lab
        .iter()
        .zip(&work.valid)
        .filter(|(lab, v)| **v && lab[0] > 0.9)
        .count() as f32;
    let valid = work.valid.iter().filter(|v| **v).count().max(1) as f32;
    out.extend([
        strong[0] / n,
        strong[1] / n,
        local_std.mean(),
        local_std.std(),
        highlights / valid,
        bright.std(),
    ]);
}

/// Lightness relative to the crop's mean (histogram over 0.25..2.75 and quantiles),
/// and chromaticity `a/L`, `b/L`: mean over the crop and over its most chromatic tenth
/// (a yolk, a browned edge), with that tenth's mean relative lightness.
fn illumination_invariant(work: &WorkImage, out: &mut Vec<f32>) {
    let pixels: Vec<[f32; 3]> = work
        .lab
        .iter()
        .zip(&work.valid)
        .filter(|(_, v)| **v)
        .map(|(lab, _)| *lab)
        .collect();
    let n = pixels.len().max(1) as f32;
    let mean_l = (pixels.iter().map(|p| p[0]).sum::<f32>() / n).max(1e-4);
    let mut rel: Vec<f32> = pixels.iter().map(|p| p[0] / mean_l).collect();
    let mut hist = [0f32; REL_BINS];
    for r in &rel {
        hist[bin(*r, 0.25, 2.75, REL_BINS)] += 1.0;
    }
    out.extend(hist.iter().map(|v| v / n));
    // Quantiles by selection rather than a full sort: under `total_cmp` the k-th
    // smallest value is one bit pattern, so this gives what sorting gave.
    // The quantiles' ranks never decrease, so each selection runs on what lies above
    // the previous one.
    let mut rest: &mut [f32] = &mut rel;
    let mut below = 0;
    let mut last: Option<(usize, f32)> = None;
    for q in REL_QUANTILES {
        let i = ((pixels.len() as f32 - 1.0) * q).round().max(0.0) as usize;
        let value = match last {
            Some((j, v)) if j == i => v,
            _ if i - below < rest.len() => {
                let (_, nth, above) =
                    std::mem::take(&mut rest).select_nth_unstable_by(i - below, f32::total_cmp);
                let v = *nth;
                rest = above;
                below = i + 1;
                v
            }
            _ => 0.0,
        };
        last = Some((i, value));
        out.push(value);
    }
    let chromaticity = |p: &[f32; 3]| {
        let l = p[0].max(1e-3);
        (p[1] / l, p[2] / l)
    };
    let mut all = (0f32, 0f32);
    let mut ranked: Vec<(f32, f32, f32, f32, usize)> = pixels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (a, b) = chromaticity(p);
            all.0 += a;
            all.1 += b;
            (a.hypot(b), a, b, p[0] / mean_l, i)
        })
        .collect();
    // The most chromatic tenth, most chromatic first and in pixel order among equals:
    // the order a stable sort by chroma gave, so the sums below add the same values in
    // the same order. Selecting it first spares sorting the other nine tenths.
    let most_chromatic_first = |x: &(f32, f32, f32, f32, usize),
                                y: &(f32, f32, f32, f32, usize)| {
        y.0.total_cmp(&x.0).then(x.4.cmp(&y.4))
    };
    let k = (ranked.len() / 10).max(1).min(ranked.len());
    if k > 0 && k < ranked.len() {
        ranked.select_nth_unstable_by(k - 1, most_chromatic_first);
    }
    let top = &mut ranked[..k];
    top.sort_unstable_by(most_chromatic_first);
    let k = top.len().max(1) as f32;
    let (ta, tb, tl) = top
        .iter()
        .fold((0f32, 0f32, 0f32), |s, p| (s.0 + p.1, s.1 + p.2, s.2 + p.3));
    out.extend([all.0 / n, all.1 / n, ta / k, tb / k, tl / k]);
    out.push(top.iter().map(|p| p.0).sum::<f32>() / k);
}

fn ramp(v: f32, from: f32, to: f32) -> f32 {
    ((v - from) / (to - from)).clamp(0.0, 1.0)
}

/// The share of light pixels at a few lightness levels.
fn light_shares(work: &WorkImage, out: &mut Vec<f32>) {
    let mut light = [0f32; LIGHT_RAMPS.len()];
    let mut n = 0f32;
    for (lab, _) in work.valid_pixels() {
        n += 1.0;
        for (share, (from, to)) in light.iter_mut().zip(LIGHT_RAMPS) {
            *share += ramp(lab[0], from, to);
        }
    }
    let n = n.max(1.0);
    out.extend(light.iter().map(|v| v / n));
}

/// The share of the crop that is opaque white (every channel bright, little chroma),
/// warm or neutral white separately from cool white (a steel arm is bluish grey).
///
/// Counted on the crop's own pixels (every other one each way), not on the averaged
/// work image: averaging mixes a white front with the clear or golden pixels next to
/// it into a light, tinted colour that a ramp would count in part, so the share would
/// depend on how the front falls on the cells. Per pixel, a yolk, a butter pool seen
/// through clear egg white, a glossy highlight on it, a pale block of butter all keep
/// one channel well below white and count nothing, so the share is the opaque area
/// itself: the set part of an egg white, whatever the lamp does within +-10 %.
fn white_shares(crop: &CropView<'_>, out: &mut Vec<f32>) {
    let lut = whiteness_lut();
    let masked = crop.is_masked();
    let (mut warm, mut cool, mut n) = (0f32, 0f32, 0u32);
    for y in (0..crop.height()).step_by(WHITE_STEP) {
        let row = crop.row(y);
        for (x, px) in row.chunks_exact(3).enumerate().step_by(WHITE_STEP) {
            if masked && !crop.inside(x as u32, y) {
                continue;
            }
            n += 1;
            let (r, g, b) = (px[0], px[1], px[2]);
            let lo = r.min(g).min(b);
            let hi = r.max(g).max(b);
            let w = lut[lo as usize][(hi - lo).min(WHITE_SPREAD_MAX) as usize];
            if w > 0.0 {
                if r as i32 >= b as i32 - 4 {
                    warm += w;
                } else {
                    cool += w;
                }
            }
        }
    }
    let n = n.max(1) as f32;
    out.push(warm / n);
    out.push(cool / n);
}

/// Pixels sampled each way by [`white_shares`].
const WHITE_STEP: usize = 2;
/// Channel spreads at or above this count as coloured, not white.
const WHITE_SPREAD_MAX: u8 = 70;

/// Whiteness of a pixel by its darkest channel and its channel spread: 0 below 160 or
/// from a spread of 70, 1 from 200 with a spread of 40 or less, linear between. An
/// opaque egg white is about 225 in its darkest (blue) channel under the default lamp
/// and above 200 under a 10 % dimmer one.
fn whiteness_lut() -> &'static Vec<[f32; WHITE_SPREAD_MAX as usize + 1]> {
    static LUT: OnceLock<Vec<[f32; WHITE_SPREAD_MAX as usize + 1]>> = OnceLock::new();
    LUT.get_or_init(|| {
        (0..256)
            .map(|lo| {
                let mut row = [0f32; WHITE_SPREAD_MAX as usize + 1];
                for (spread, v) in row.iter_mut().enumerate() {
                    *v = ramp(lo as f32, 160.0, 200.0) * (1.0 - ramp(spread as f32, 40.0, 70.0));
                }
                row
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::{CropKind, GazingArea};
    use image::RgbImage;

    #[test]
    fn oklab_of_white_and_black() {
        let white = oklab(1.0, 1.0, 1.0);
        assert!((white[0] - 1.0).abs() < 1e-3 && white[1].abs() < 1e-3 && white[2].abs() < 1e-3);
        let black = oklab(0.0, 0.0, 0.0);
        assert!(black[0].abs() < 1e-6);
    }

    #[test]
    fn features_separate_colours_and_textures() {
        let enc = BuiltinEncoder::new();
        let yellow = RgbImage::from_pixel(120, 90, image::Rgb([240, 200, 40]));
        let white = RgbImage::from_pixel(120, 90, image::Rgb([245, 245, 240]));
        let stripes = RgbImage::from_fn(120, 90, |x, _| {
            if (x / 3) % 2 == 0 {
                image::Rgb([0, 0, 0])
            } else {
                image::Rgb([255, 255, 255])
            }
        });
        let fy = enc.embed(&CropView::whole(&yellow));
        let fw = enc.embed(&CropView::whole(&white));
        let fs = enc.embed(&CropView::whole(&stripes));
        assert_eq!(fy.len(), BUILTIN_DIM);
        assert!(fy.iter().all(|v| v.is_finite()));
        // Yellow has strongly positive Oklab b; white does not.
        assert!(fy[GRID * GRID * 4 + 2] > 0.1 && fw[GRID * GRID * 4 + 2].abs() < 0.02);
        // Flat images have no gradient; stripes do.
        let grad = GRID * GRID * 4 + 7 + L_BINS + 2 * AB_BINS + CHROMA_BINS + HUE_BINS;
        assert!(fy[grad] < 1e-4 && fs[grad] > 0.05);
    }

    #[test]
    fn illumination_invariant_features_ignore_a_dimmer_lamp_but_see_the_food() {
        let enc = BuiltinEncoder::new();
        let scene = |gain: f32, yolk: [f32; 3]| {
            RgbImage::from_fn(96, 96, |x, y| {
                let (dx, dy) = (x as f32 - 48.0, y as f32 - 48.0);
                let c = if dx.hypot(dy) < 12.0 {
                    yolk
                } else if dx.hypot(dy) < 30.0 {
                    [0.9, 0.9, 0.85]
                } else {
                    [0.25, 0.25, 0.27]
                };
                // The gain applies to linear light, as a dimmer lamp would.
                image::Rgb(c.map(|v| ((v.powf(2.2) * gain).powf(1.0 / 2.2) * 255.0) as u8))
            })
        };
        let end = BUILTIN_DIM - (LIGHT_RAMPS.len() + 2);
        let start = end - (REL_BINS + REL_QUANTILES.len() + 6);
        let bright = enc.embed(&CropView::whole(&scene(1.0, [0.98, 0.6, 0.08])));
        let dim = enc.embed(&CropView::whole(&scene(0.8, [0.98, 0.6, 0.08])));
        let paler = enc.embed(&CropView::whole(&scene(1.0, [0.99, 0.75, 0.4])));
        let dist = |a: &[f32], b: &[f32]| {
            a[start..end]
                .iter()
                .zip(&b[start..end])
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f32::max)
        };
        // Oklab's mean lightness moves with the lamp; the invariant part hardly does.
        assert!((bright[GRID * GRID * 4] - dim[GRID * GRID * 4]).abs() > 0.03);
        assert!(dist(&bright, &dim) < 0.02, "{}", dist(&bright, &dim));
        assert!(dist(&bright, &paler) > 0.05, "{}", dist(&bright, &paler));
    }

    #[test]
    fn light_and_white_shares_follow_the_area_that_turned_white() {
        let enc = BuiltinEncoder::new();
        // Left part: egg-white; right part: a dark pan; a yolk-coloured square too.
        let scene = |white_cols: u32| {
            RgbImage::from_fn(100, 100, |x, y| {
                if x >= 80 && y < 20 {
                    image::Rgb([250, 153, 20])
                } else if x < white_cols {
                    image::Rgb([240, 236, 226])
                } else {
                    image::Rgb([60, 60, 64])
                }
            })
        };
        let shares = |cols: u32| {
            let f = enc.embed(&CropView::whole(&scene(cols)));
            f[BUILTIN_DIM - 5..].to_vec()
        };
        let (quarter, half) = (shares(25), shares(50));
        // Warm white (the last but one) is the white area's share; the yolk is not white.
        assert!((quarter[3] - 0.25).abs() < 0.03, "{quarter:?}");
        assert!((half[3] - 0.5).abs() < 0.03, "{half:?}");
        assert!(half[4] < 0.01, "no cool white: {half:?}");
        // The yolk is light, so the lightest ramp counts it as well.
        assert!(half[0] > half[3] + 0.02, "{half:?}");
    }

    #[test]
    fn the_only_feature_group_is_the_warm_white_share() {
        let groups = feature_groups();
        assert_eq!(groups.len(), 1);
        assert_eq!(groups[0], BUILTIN_DIM - 2..BUILTIN_DIM - 1);
    }

    #[test]
    fn white_share_ignores_a_highlight_and_a_pale_yellow() {
        let enc = BuiltinEncoder::new();
        // A glossy highlight on clear egg white over butter, a pale butter block, a
        // yolk, and opaque white under a 10 % dimmer lamp.
        let scene = RgbImage::from_fn(100, 100, |x, _| match x / 25 {
            0 => image::Rgb([200, 180, 140]),
            1 => image::Rgb([250, 230, 148]),
            2 => image::Rgb([250, 153, 20]),
            _ => image::Rgb([217, 216, 206]),
        });
        let f = enc.embed(&CropView::whole(&scene));
        let warm = f[BUILTIN_DIM - 2];
        assert!((warm - 0.25).abs() < 0.03, "warm white share {warm}");
    }

    fn hue_bin_by_atan2(a: f32, b: f32) -> usize {
        bin(
            b.atan2(a),
            -std::f32::consts::PI,
            std::f32::consts::PI,
            HUE_BINS,
        )
    }

    fn orientation_bin_by_atan2(gx: f32, gy: f32) -> usize {
        let theta = gy.atan2(gx).rem_euclid(std::f32::consts::PI);
        bin(theta, 0.0, std::f32::consts::PI, ORIENT_BINS)
    }

    /// Vectors on every bin boundary, just off it on each side, and on the axes.
    fn boundary_vectors() -> Vec<(f32, f32)> {
        let mut out = Vec::new();
        for k in 0..32 {
            let angle = k as f64 * std::f64::consts::PI / 16.0;
            for off in [0.0, 1e-7, -1e-7, 1e-5, -1e-5, 2e-4, -2e-4, 1e-2] {
                for r in [1e-3f64, 0.05, 1.0, 7.0] {
                    let (s, c) = (angle + off).sin_cos();
                    out.push(((r * c) as f32, (r * s) as f32));
                }
            }
        }
        for v in [0.0f32, -0.0, 1e-30, -1e-30, 0.3, -0.3] {
            for w in [0.0f32, -0.0, 0.3, -0.3, 1e-30, -1e-30] {
                out.push((v, w));
            }
        }
        out.push((0.3, 0.3));
        out.push((-0.3, 0.3));
        out.push((f32::NAN, 0.1));
        out
    }

    #[test]
    fn angle_bins_match_atan2_on_their_boundaries() {
        for (x, y) in boundary_vectors() {
            assert_eq!(hue_bin(x, y), hue_bin_by_atan2(x, y), "hue of ({x}, {y})");
            assert_eq!(
                orientation_bin(x, y),
                orientation_bin_by_atan2(x, y),
                "orientation of ({x}, {y})"
            );
        }
    }

    proptest::proptest! {
        #[test]
        fn angle_bins_match_atan2(x in -1.0f32..1.0, y in -1.0f32..1.0, scale_exp in -12i32..4) {
            let (x, y) = (x * 2f32.powi(scale_exp), y * 2f32.powi(scale_exp));
            proptest::prop_assert_eq!(hue_bin(x, y), hue_bin_by_atan2(x, y));
            proptest::prop_assert_eq!(orientation_bin(x, y), orientation_bin_by_atan2(x, y));
        }

        #[test]
        fn bins_by_truncation_match_flooring(v in proptest::num::f32::ANY) {
            let floored = (((v - -0.2) / 0.4 * 6.0).floor().max(0.0) as usize).min(5);
            proptest::prop_assert_eq!(bin(v, -0.2, 0.2, 6), floored);
        }
    }

    #[test]
    fn mask_excludes_pixels() {
        let enc = BuiltinEncoder::new();
        let img = RgbImage::from_fn(100, 100, |x, _| {
            if x < 50 {
                image::Rgb([255, 0, 0])
            } else {
                image::Rgb([0, 0, 255])
            }
        });
        let left_half = GazingArea {
            kind: CropKind::Content,
            rect: [0, 0, 100, 100],
            mask: Some(vec![[0.0, 0.0], [50.0, 0.0], [50.0, 100.0], [0.0, 100.0]]),
        };
        let red = RgbImage::from_pixel(50, 100, image::Rgb([255, 0, 0]));
        let masked = enc.embed(&left_half.view(&img).unwrap());
        let plain = enc.embed(&CropView::whole(&red));
        let g = GRID * GRID * 4;
        for k in 0..3 {
            assert!(
                (masked[g + k] - plain[g + k]).abs() < 1e-3,
                "global mean {k}"
            );
        }
    }
}
