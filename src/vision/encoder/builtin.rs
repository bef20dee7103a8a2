//! The built-in encoder: colour and texture statistics that need no model file and that
//! a change of camera leaves alone, so that a probe trained on one kitchen's look reads
//! another's.
//!
//! The crop is box-averaged to a small working grid of linear-light pixels; each pixel
//! is described by its log intensity and two log-opponent chromaticities (red-green and
//! blue-yellow). Every statistic is taken relative to the crop itself: log intensity
//! minus the crop's mean (an exposure gain or a lamp's drift adds a constant to log
//! intensity), chromaticity minus the crop's mean (a white balance multiplies each
//! channel, which adds a constant per channel in log space). What remains is how light,
//! colour and texture are distributed over the food: how much of it is well above the
//! crop's lightness (a setting egg white), how spread its colours are and whether the
//! light parts are the yellow ones (a butter block against its pool), and gradient
//! energy at three scales (bubbles, a churning surface, a smooth melted pool). The
//! statistics are pooled over the whole crop, and over a coarse 3x3 grid of which only
//! the smallest, largest and spread of each cell statistic are kept: which cell holds
//! the yolk or the slab depends on where the food was put, and a probe that learns
//! that from three timelines is lost on a fourth. Last, the crop's mean log intensity
//! and chromaticity relative to the whole frame's: a camera's gain and white balance
//! apply to the whole frame, so these keep what the crop-relative statistics cannot,
//! whether the food as a whole became lighter (an egg white turning opaque) while its
//! texture went from even to patchy and back to even.
//!
//! Resolution and JPEG quality matter little because the working grid is coarse (a
//! 160x120 frame's gazing area still fills it) and the finest gradient is taken after
//! averaging away JPEG's 8-pixel blocks on large crops.

use std::sync::OnceLock;

use super::{CropView, Encoder, VisionError};

/// Side of the working grid the crop is averaged down to.
const WORK: usize = 32;
/// Source pixels sampled per working pixel along each axis, at most.
const SAMPLES_PER_CELL: usize = 4;
/// Side of the spatial pooling grid.
const GRID: usize = 3;
/// Added to linear light before taking logarithms, so that the noise of a dark pan
/// does not become large log differences.
const LOG_FLOOR: f32 = 0.01;
/// Pixels darker than this share of the crop's mean intensity have no reliable
/// chromaticity (their channels are mostly noise) and are left out of colour statistics.
const LIT_SHARE: f32 = 0.25;

/// Quantiles of relative log intensity.
const LIGHT_QUANTILES: [f32; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];
/// Bins of relative log intensity over `-LIGHT_RANGE..LIGHT_RANGE`.
const LIGHT_BINS: usize = 8;
const LIGHT_RANGE: f32 = 2.0;
/// Quantiles of relative chromaticity.
const CHROMA_QUANTILES: [f32; 3] = [0.1, 0.5, 0.9];
/// Gradient scales: the working grid averaged by 1, 2 and 4 pixels each way.
const SCALES: [usize; 3] = [1, 2, 4];
/// Gradient magnitudes of log intensity whose exceeding share is counted.
const EDGE_LEVELS: [f32; 2] = [0.15, 0.4];
/// Chromaticity distances from the crop's mean whose exceeding share is counted.
const CHROMA_LEVELS: [f32; 2] = [0.15, 0.4];

const LIGHTNESS_DIM: usize = 1 + LIGHT_QUANTILES.len() + LIGHT_BINS;
const TEXTURE_DIM: usize = SCALES.len() * (3 + EDGE_LEVELS.len());
const COLOUR_DIM: usize = 2 + 2 * CHROMA_QUANTILES.len() + 2 + CHROMA_LEVELS.len() + 4;
/// Statistics per grid cell, and the summaries kept of each across the cells.
const CELL_STATS: usize = 4;
const CELL_SUMMARIES: usize = 3;
const GRID_DIM: usize = CELL_STATS * CELL_SUMMARIES;
const FRAME_DIM: usize = 3;

/// Number of values in a builtin embedding.
pub const BUILTIN_DIM: usize = LIGHTNESS_DIM + TEXTURE_DIM + COLOUR_DIM + GRID_DIM + FRAME_DIM;

/// The feature groups a probe may read instead of the whole embedding (see
/// [`super::feature_groups`]): the global lightness and texture statistics, which
/// ignore colour altogether (a vessel or a lamp of another colour), and all the global
/// statistics, which ignore where in the crop things are (a shifted camera, food placed
/// elsewhere). Validation on held-out timelines picks among these and the whole.
pub(crate) fn feature_groups() -> Vec<std::ops::Range<usize>> {
    vec![
        0..LIGHTNESS_DIM + TEXTURE_DIM,
        0..LIGHTNESS_DIM + TEXTURE_DIM + COLOUR_DIM,
    ]
}

/// Look-invariant colour and texture statistics of a crop; a few tens of µs a crop.
#[derive(Debug, Default, Clone)]
pub struct BuiltinEncoder;

impl BuiltinEncoder {
    /// The identity stored with its probes and cached embeddings.
    pub const IDENTITY: &'static str = "builtin-v6";

    /// The encoder (it has no parameters).
    pub fn new() -> Self {
        BuiltinEncoder
    }

    /// Embeds one crop.
    pub fn embed(&self, crop: &CropView<'_>) -> Vec<f32> {
        let work = WorkImage::from_crop(crop);
        let mut out = Vec::with_capacity(BUILTIN_DIM);
        lightness(&work, &mut out);
        texture(&work, &mut out);
        colour(&work, &mut out);
        grid(&work, &mut out);
        relative_to_frame(&work, crop, &mut out);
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
    /// The working grid's side: a crop at least that large still fills it, each working
    /// pixel the mean of the source pixels it covers.
    fn crop_side_needed(&self) -> Option<u32> {
        Some(WORK as u32)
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

/// One working pixel: log intensity, log-opponent chromaticities, linear intensity.
#[derive(Debug, Clone, Copy, Default)]
struct Pixel {
    light: f32,
    red_green: f32,
    blue_yellow: f32,
    intensity: f32,
}

impl Pixel {
    fn from_linear(r: f32, g: f32, b: f32) -> Self {
        let (lr, lg, lb) = (
            (r + LOG_FLOOR).ln(),
            (g + LOG_FLOOR).ln(),
            (b + LOG_FLOOR).ln(),
        );
        let intensity = (r + g + b) / 3.0;
        Pixel {
            light: (intensity + LOG_FLOOR).ln(),
            red_green: lr - lg,
            blue_yellow: lb - 0.5 * (lr + lg),
            intensity,
        }
    }
}

/// The crop averaged down to at most `WORK x WORK` pixels, made relative to the crop:
/// `light` minus the crop's mean log intensity, chromaticities minus the mean over its
/// lit pixels. Pixels with no unmasked source pixel are invalid.
struct WorkImage {
    px: Vec<Pixel>,
    /// What was subtracted: the crop's mean log intensity and mean chromaticities.
    offset: [f32; 3],
    valid: Vec<bool>,
    /// Whether a pixel is lit enough for its chromaticity to mean something.
    lit: Vec<bool>,
    w: usize,
    h: usize,
}

impl WorkImage {
    fn from_crop(crop: &CropView<'_>) -> Self {
        let (cw, ch) = (crop.width() as usize, crop.height() as usize);
        let w = cw.clamp(1, WORK);
        let h = ch.clamp(1, WORK);
        let step_x = (cw / (w * SAMPLES_PER_CELL)).max(1);
        let step_y = (ch / (h * SAMPLES_PER_CELL)).max(1);
        let lut = srgb_to_linear();
        let mut sums = vec![[0f32; 4]; w * h];
        let masked = crop.is_masked();
        for y in (0..ch).step_by(step_y) {
            let oy = y * h / ch;
            let row = crop.row(y as u32);
            for x in (0..cw).step_by(step_x) {
                if masked && !crop.inside(x as u32, y as u32) {
                    continue;
                }
                let i = x * 3;
                let cell = &mut sums[oy * w + x * w / cw];
                cell[0] += lut[row[i] as usize];
                cell[1] += lut[row[i + 1] as usize];
                cell[2] += lut[row[i + 2] as usize];
                cell[3] += 1.0;
            }
        }
        let mut px = vec![Pixel::default(); w * h];
        let mut valid = vec![false; w * h];
        for (i, s) in sums.iter().enumerate() {
            if s[3] > 0.0 {
                px[i] = Pixel::from_linear(s[0] / s[3], s[1] / s[3], s[2] / s[3]);
                valid[i] = true;
            }
        }
        let count = valid.iter().filter(|v| **v).count().max(1) as f32;
        let valid_px = || px.iter().zip(&valid).filter(|(_, v)| **v).map(|(p, _)| p);
        let mean_light = valid_px().map(|p| p.light).sum::<f32>() / count;
        let mean_intensity = valid_px().map(|p| p.intensity).sum::<f32>() / count;
        let lit: Vec<bool> = px
            .iter()
            .zip(&valid)
            .map(|(p, v)| *v && p.intensity >= LIT_SHARE * mean_intensity)
            .collect();
        let lit_count = lit.iter().filter(|v| **v).count().max(1) as f32;
        let (mut rg, mut by) = (0f32, 0f32);
        for (p, l) in px.iter().zip(&lit) {
            if *l {
                rg += p.red_green;
                by += p.blue_yellow;
            }
        }
        let (rg, by) = (rg / lit_count, by / lit_count);
        for p in &mut px {
            p.light -= mean_light;
            p.red_green -= rg;
            p.blue_yellow -= by;
        }
        WorkImage {
            px,
            offset: [mean_light, rg, by],
            valid,
            lit,
            w,
            h,
        }
    }

    fn valid_pixels(&self) -> impl Iterator<Item = &Pixel> + '_ {
        self.px
            .iter()
            .zip(&self.valid)
            .filter(|(_, v)| **v)
            .map(|(p, _)| p)
    }

    fn lit_pixels(&self) -> impl Iterator<Item = &Pixel> + '_ {
        self.px
            .iter()
            .zip(&self.lit)
            .filter(|(_, v)| **v)
            .map(|(p, _)| p)
    }

    /// The image averaged by `factor x factor` blocks (a block is valid when all of its
    /// pixels are).
    fn coarsened(&self, factor: usize) -> (Vec<Pixel>, Vec<bool>, usize, usize) {
        if factor == 1 {
            return (self.px.clone(), self.valid.clone(), self.w, self.h);
        }
        let (w, h) = ((self.w / factor).max(1), (self.h / factor).max(1));
        let mut px = vec![Pixel::default(); w * h];
        let mut valid = vec![true; w * h];
        for by in 0..h {
            for bx in 0..w {
                let mut sum = Pixel::default();
                let mut n = 0f32;
                for y in by * factor..((by + 1) * factor).min(self.h) {
                    for x in bx * factor..((bx + 1) * factor).min(self.w) {
                        let i = y * self.w + x;
                        if !self.valid[i] {
                            valid[by * w + bx] = false;
                        }
                        let p = self.px[i];
                        sum.light += p.light;
                        sum.red_green += p.red_green;
                        sum.blue_yellow += p.blue_yellow;
                        n += 1.0;
                    }
                }
                let n = n.max(1.0);
                px[by * w + bx] = Pixel {
                    light: sum.light / n,
                    red_green: sum.red_green / n,
                    blue_yellow: sum.blue_yellow / n,
                    intensity: 0.0,
                };
            }
        }
        (px, valid, w, h)
    }
}

/// Mean and standard deviation of samples.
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

/// The values at the given quantiles (nearest rank); zeros when there are none.
fn quantiles(mut values: Vec<f32>, qs: &[f32], out: &mut Vec<f32>) {
    values.sort_unstable_by(f32::total_cmp);
    for &q in qs {
        let v = if values.is_empty() {
            0.0
        } else {
            values[((values.len() - 1) as f32 * q).round() as usize]
        };
        out.push(v);
    }
}

/// The bin of `v` among `bins` equal bins over `lo..hi`, values outside going to the
/// nearest end bin.
fn bin(v: f32, lo: f32, hi: f32, bins: usize) -> usize {
    // The cast truncates, which is the floor for non-negative values, and saturates
    // negative and NaN values to bin 0, as flooring then clamping would.
    (((v - lo) / (hi - lo) * bins as f32) as usize).min(bins - 1)
}

/// Relative log intensity: spread, quantiles and histogram. A white area growing on a
/// dark pan moves the upper quantiles and the upper bins in proportion to its share.
fn lightness(work: &WorkImage, out: &mut Vec<f32>) {
    let mut m = Moments::default();
    let mut hist = [0f32; LIGHT_BINS];
    let values: Vec<f32> = work.valid_pixels().map(|p| p.light).collect();
    for &v in &values {
        m.add(v);
        hist[bin(v, -LIGHT_RANGE, LIGHT_RANGE, LIGHT_BINS)] += 1.0;
    }
    let n = m.n.max(1.0);
    out.push(m.std());
    quantiles(values, &LIGHT_QUANTILES, out);
    out.extend(hist.iter().map(|v| v / n));
}

/// Gradient statistics of log intensity at each scale: mean magnitude, the shares
/// above two levels, mean Laplacian magnitude, and mean chromaticity gradient. Log
/// intensity makes them independent of exposure; the coarser scales see bubbles and
/// ripples that JPEG and a small frame blur at the finest.
fn texture(work: &WorkImage, out: &mut Vec<f32>) {
    for factor in SCALES {
        let (px, valid, w, h) = work.coarsened(factor);
        let ok = |x: usize, y: usize| valid[y * w + x];
        let mut mag = Moments::default();
        let mut lap = Moments::default();
        let mut chroma = Moments::default();
        let mut above = [0f32; EDGE_LEVELS.len()];
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                if !(ok(x, y) && ok(x - 1, y) && ok(x + 1, y) && ok(x, y - 1) && ok(x, y + 1)) {
                    continue;
                }
                let at = |x: usize, y: usize| px[y * w + x];
                let (c, l, r, u, d) = (
                    at(x, y),
                    at(x - 1, y),
                    at(x + 1, y),
                    at(x, y - 1),
                    at(x, y + 1),
                );
                let gx = 0.5 * (r.light - l.light);
                let gy = 0.5 * (d.light - u.light);
                let g = gx.hypot(gy);
                mag.add(g);
                for (share, level) in above.iter_mut().zip(EDGE_LEVELS) {
                    *share += (g > level) as u8 as f32;
                }
                lap.add((l.light + r.light + u.light + d.light - 4.0 * c.light).abs());
                let cg = 0.5
                    * ((r.red_green - l.red_green).hypot(d.red_green - u.red_green)
                        + (r.blue_yellow - l.blue_yellow).hypot(d.blue_yellow - u.blue_yellow));
                chroma.add(cg);
            }
        }
        let n = mag.n.max(1.0);
        out.extend([mag.mean(), lap.mean(), chroma.mean()]);
        out.extend(above.iter().map(|v| v / n));
    }
}

/// Relative chromaticity of the lit pixels: spread and quantiles of each opponent
/// axis, how chromaticity goes with lightness (is the light part the yellow part?),
/// the shares far from the crop's mean colour, and the mean colour of the lightest and
/// of the darkest quarter.
fn colour(work: &WorkImage, out: &mut Vec<f32>) {
    let lit: Vec<Pixel> = work.lit_pixels().copied().collect();
    let mut rg = Moments::default();
    let mut by = Moments::default();
    let (mut cov_rg, mut cov_by) = (0f32, 0f32);
    let mut far = [0f32; CHROMA_LEVELS.len()];
    for p in &lit {
        rg.add(p.red_green);
        by.add(p.blue_yellow);
        cov_rg += p.light * p.red_green;
        cov_by += p.light * p.blue_yellow;
        let d = p.red_green.hypot(p.blue_yellow);
        for (share, level) in far.iter_mut().zip(CHROMA_LEVELS) {
            *share += (d > level) as u8 as f32;
        }
    }
    let n = rg.n.max(1.0);
    out.extend([rg.std(), by.std()]);
    quantiles(
        lit.iter().map(|p| p.red_green).collect(),
        &CHROMA_QUANTILES,
        out,
    );
    quantiles(
        lit.iter().map(|p| p.blue_yellow).collect(),
        &CHROMA_QUANTILES,
        out,
    );
    out.extend([cov_rg / n, cov_by / n]);
    out.extend(far.iter().map(|v| v / n));
    let mut by_light = lit;
    by_light.sort_unstable_by(|a, b| a.light.total_cmp(&b.light));
    let quarter = (by_light.len() / 4).max(1).min(by_light.len());
    let mean_of = |ps: &[Pixel]| {
        let k = ps.len().max(1) as f32;
        (
            ps.iter().map(|p| p.red_green).sum::<f32>() / k,
            ps.iter().map(|p| p.blue_yellow).sum::<f32>() / k,
        )
    };
    let dark = mean_of(&by_light[..quarter]);
    let light = mean_of(&by_light[by_light.len() - quarter..]);
    out.extend([light.0, light.1, dark.0, dark.1]);
}

/// Per cell of a 3x3 grid, mean relative log intensity, mean relative chromaticity (lit
/// pixels) and mean gradient magnitude; of each, its smallest and largest value over
/// the cells and its spread, which say how uneven the food is but not where.
fn grid(work: &WorkImage, out: &mut Vec<f32>) {
    let mut cells = [[Moments::default(); CELL_STATS]; GRID * GRID];
    let (w, h) = (work.w, work.h);
    for y in 0..h {
        let gy = y * GRID / h;
        for x in 0..w {
            let i = y * w + x;
            if !work.valid[i] {
                continue;
            }
            let cell = &mut cells[gy * GRID + x * GRID / w];
            let p = work.px[i];
            cell[0].add(p.light);
            if work.lit[i] {
                cell[1].add(p.red_green);
                cell[2].add(p.blue_yellow);
            }
            if x + 1 < w && y + 1 < h && work.valid[i + 1] && work.valid[i + w] {
                let gx = work.px[i + 1].light - p.light;
                let gy = work.px[i + w].light - p.light;
                cell[3].add(gx.hypot(gy));
            }
        }
    }
    let occupied: Vec<&[Moments; CELL_STATS]> = cells.iter().filter(|c| c[0].n > 0.0).collect();
    for k in 0..CELL_STATS {
        let mut across = Moments::default();
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for cell in &occupied {
            let v = cell[k].mean();
            across.add(v);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if occupied.is_empty() {
            (lo, hi) = (0.0, 0.0);
        }
        out.extend([lo, hi, across.std()]);
    }
}

/// The crop's mean log intensity and chromaticities minus the whole frame's, which a
/// camera's gain and white balance leave alone (both scale the whole frame).
fn relative_to_frame(work: &WorkImage, crop: &CropView<'_>, out: &mut Vec<f32>) {
    let frame = WorkImage::from_crop(&CropView::whole(crop.frame()));
    out.extend(work.offset.iter().zip(frame.offset).map(|(c, f)| c - f));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::{CropKind, GazingArea};
    use image::RgbImage;

    /// A dark pan with a light disc of `radius` and a yellow square: the kind of
    /// scene whose change the encoder must see.
    fn scene(size: (u32, u32), radius: f32, shift: (f32, f32)) -> RgbImage {
        let (w, h) = size;
        let s = w as f32 / 100.0;
        RgbImage::from_fn(w, h, |x, y| {
            let (fx, fy) = (x as f32 / s - shift.0, y as f32 / s - shift.1);
            let (dx, dy) = (fx - 50.0, fy - 0.5 * h as f32 / s);
            let c = if (fx - 60.0).abs() < 6.0 && (fy - 30.0).abs() < 6.0 {
                [0.98, 0.7, 0.15]
            } else if dx.hypot(dy) < radius {
                [0.92, 0.91, 0.87]
            } else {
                // A little texture on the pan, as a real one has.
                let t = 0.02 * ((fx * 0.9).sin() + (fy * 1.3).cos());
                [0.18 + t, 0.18 + t, 0.2 + t]
            };
            image::Rgb(c.map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8))
        })
    }

    /// The same image through another camera: per-channel gains on linear light (white
    /// balance and exposure) and JPEG at `quality`.
    fn through_camera(img: &RgbImage, gains: [f32; 3], quality: u8) -> RgbImage {
        let lut = srgb_to_linear();
        let encode = |v: f32| {
            let c = if v <= 0.003_130_8 {
                v * 12.92
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            };
            (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
        };
        let mut out = img.clone();
        for px in out.pixels_mut() {
            for k in 0..3 {
                px.0[k] = encode(lut[px.0[k] as usize] * gains[k]);
            }
        }
        let mut jpeg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, quality)
            .encode_image(&out)
            .unwrap();
        image::load_from_memory(&jpeg).unwrap().to_rgb8()
    }

    /// Distance between two embeddings over `range`, in units of how far `far` is from
    /// `base`: below 1 means the two are closer than the food change makes them.
    fn relative(a: &[f32], b: &[f32], base: &[f32], far: &[f32]) -> f32 {
        let d = |x: &[f32], y: &[f32]| {
            x.iter()
                .zip(y)
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f32>()
                .sqrt()
        };
        d(a, b) / d(base, far).max(1e-9)
    }

    #[test]
    fn embeddings_are_finite_and_of_the_declared_size() {
        let enc = BuiltinEncoder::new();
        for img in [
            scene((100, 75), 20.0, (0.0, 0.0)),
            RgbImage::new(5, 3),
            RgbImage::from_pixel(40, 40, image::Rgb([255, 255, 255])),
        ] {
            let f = enc.embed(&CropView::whole(&img));
            assert_eq!(f.len(), BUILTIN_DIM);
            assert!(f.iter().all(|v| v.is_finite()), "{f:?}");
        }
    }

    #[test]
    fn another_camera_moves_the_embedding_less_than_the_food_does() {
        let enc = BuiltinEncoder::new();
        let embed = |img: &RgbImage| enc.embed(&CropView::whole(img));
        let raw = embed(&scene((160, 120), 12.0, (0.0, 0.0)));
        let set = embed(&scene((160, 120), 28.0, (0.0, 0.0)));
        // A bluish, darker camera with heavy JPEG; a warm, brighter one; a larger frame;
        // a camera shifted by a few pixels.
        let looks = [
            embed(&through_camera(
                &scene((160, 120), 12.0, (0.0, 0.0)),
                [0.6, 0.7, 0.9],
                40,
            )),
            embed(&through_camera(
                &scene((160, 120), 12.0, (0.0, 0.0)),
                [1.3, 1.1, 0.8],
                90,
            )),
            embed(&scene((480, 360), 12.0, (0.0, 0.0))),
            embed(&scene((160, 120), 12.0, (3.0, -2.0))),
        ];
        for (k, look) in looks.iter().enumerate() {
            for group in feature_groups() {
                let r = relative(
                    &raw[group.clone()],
                    &look[group.clone()],
                    &raw[group.clone()],
                    &set[group.clone()],
                );
                assert!(r < 0.35, "look {k}, features {group:?}: {r}");
            }
        }
    }

    #[test]
    fn a_larger_white_area_raises_the_upper_lightness_quantiles() {
        let enc = BuiltinEncoder::new();
        let small = enc.embed(&CropView::whole(&scene((100, 75), 10.0, (0.0, 0.0))));
        let large = enc.embed(&CropView::whole(&scene((100, 75), 30.0, (0.0, 0.0))));
        // Quantile 75 %: on the pan while the disc is small, on the white when large.
        let q75 = 1 + 3;
        assert!(
            large[q75] > small[q75] + 0.3,
            "{} {}",
            small[q75],
            large[q75]
        );
    }

    #[test]
    fn texture_sees_bubbles_at_the_coarser_scales() {
        let enc = BuiltinEncoder::new();
        let calm = RgbImage::from_pixel(96, 96, image::Rgb([90, 110, 125]));
        let bubbly = RgbImage::from_fn(96, 96, |x, y| {
            let (cx, cy) = ((x % 16) as f32 - 8.0, (y % 16) as f32 - 8.0);
            if (cx.hypot(cy) - 5.0).abs() < 1.5 {
                image::Rgb([235, 240, 245])
            } else {
                image::Rgb([90, 110, 125])
            }
        });
        let fc = enc.embed(&CropView::whole(&calm));
        let fb = enc.embed(&CropView::whole(&bubbly));
        for s in 0..SCALES.len() {
            let mag = LIGHTNESS_DIM + s * (3 + EDGE_LEVELS.len());
            assert!(
                fc[mag] < 1e-4 && fb[mag] > 0.05,
                "scale {s}: {} {}",
                fc[mag],
                fb[mag]
            );
        }
    }

    #[test]
    fn colour_statistics_see_a_yellow_area_whatever_the_white_balance() {
        let enc = BuiltinEncoder::new();
        let half = |yellow: bool| {
            RgbImage::from_fn(80, 80, |x, _| {
                if x < 40 && yellow {
                    image::Rgb([240, 190, 60])
                } else {
                    image::Rgb([200, 200, 200])
                }
            })
        };
        let spread = LIGHTNESS_DIM + TEXTURE_DIM + 1;
        for gains in [[1.0, 1.0, 1.0], [0.7, 0.9, 1.3]] {
            let grey = enc.embed(&CropView::whole(&through_camera(&half(false), gains, 95)));
            let yellow = enc.embed(&CropView::whole(&through_camera(&half(true), gains, 95)));
            assert!(grey[spread] < 0.02, "{gains:?}: {}", grey[spread]);
            assert!(yellow[spread] > 0.3, "{gains:?}: {}", yellow[spread]);
        }
    }

    #[test]
    fn where_the_food_lies_moves_the_grid_summaries_less_than_the_food_does() {
        let enc = BuiltinEncoder::new();
        let grid = LIGHTNESS_DIM + TEXTURE_DIM + COLOUR_DIM;
        let summaries = grid..grid + GRID_DIM;
        let embed = |radius: f32, shift: (f32, f32)| {
            enc.embed(&CropView::whole(&scene((150, 150), radius, shift)))[summaries.clone()]
                .to_vec()
        };
        let here = embed(12.0, (-10.0, -10.0));
        let there = embed(12.0, (10.0, 10.0));
        let grown = embed(28.0, (-10.0, -10.0));
        let r = relative(&here, &there, &here, &grown);
        assert!(r < 0.35, "{r}");
    }

    #[test]
    fn a_crop_lighter_than_its_frame_says_so_whatever_the_exposure() {
        let enc = BuiltinEncoder::new();
        let frame_rel = LIGHTNESS_DIM + TEXTURE_DIM + COLOUR_DIM + GRID_DIM;
        let area = GazingArea {
            kind: CropKind::Content,
            rect: [40, 40, 80, 80],
            mask: None,
        };
        let frame = |food: u8| {
            RgbImage::from_fn(120, 120, |x, y| {
                if (40..80).contains(&x) && (40..80).contains(&y) {
                    image::Rgb([food, food, food])
                } else {
                    image::Rgb([60, 60, 60])
                }
            })
        };
        for gains in [[1.0, 1.0, 1.0], [0.5, 0.6, 0.7]] {
            let raw = enc.embed(&area.view(&through_camera(&frame(40), gains, 95)).unwrap());
            let set = enc.embed(&area.view(&through_camera(&frame(220), gains, 95)).unwrap());
            assert!(
                raw[frame_rel] < 0.0 && set[frame_rel] > 0.5,
                "{gains:?}: {} {}",
                raw[frame_rel],
                set[frame_rel]
            );
        }
    }

    #[test]
    fn feature_groups_lie_inside_the_embedding() {
        for group in feature_groups() {
            assert!(group.start < group.end && group.end <= BUILTIN_DIM);
        }
    }

    #[test]
    fn bins_by_truncation_match_flooring() {
        for v in [-3.0f32, -2.0, -0.01, 0.0, 0.3, 1.99, 2.0, 5.0, f32::NAN] {
            let floored = if v.is_nan() {
                0
            } else {
                (((v + 2.0) / 4.0 * 8.0).floor().max(0.0) as usize).min(7)
            };
            assert_eq!(bin(v, -2.0, 2.0, 8), floored, "{v}");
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
        // Half red, half blue would spread the colours; the red half alone has none.
        let spread = LIGHTNESS_DIM + TEXTURE_DIM;
        for k in 0..2 {
            assert!(
                (masked[spread + k] - plain[spread + k]).abs() < 1e-3,
                "colour spread {k}: {} {}",
                masked[spread + k],
                plain[spread + k]
            );
        }
    }
}
