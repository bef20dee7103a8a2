//! A baseline encoder of ten plain colour and texture statistics of the crop's sRGB
//! bytes, with no normalisation of any kind. It is what the builtin encoder is measured
//! against: a probe that does no better than this has learnt nothing a histogram
//! would not.

use super::{CropView, Encoder, VisionError};

/// Number of values in a colour-statistics embedding.
pub(crate) const COLOUR_STATS_DIM: usize = 10;

/// Mean and spread of each channel, mean brightness and saturation, the share of
/// bright pixels, and mean gradient magnitude.
#[derive(Debug, Default, Clone)]
pub(crate) struct ColourStatsEncoder;

impl ColourStatsEncoder {
    /// The identity stored with its probes and cached embeddings.
    pub const IDENTITY: &'static str = "colour-stats-v1";

    /// Embeds one crop: every other pixel each way, inside the mask.
    pub fn embed(&self, crop: &CropView<'_>) -> Vec<f32> {
        let masked = crop.is_masked();
        let (w, h) = (crop.width(), crop.height());
        let mut sum = [0f64; 3];
        let mut sum_sq = [0f64; 3];
        let (mut sat, mut bright, mut grad, mut n, mut grad_n) = (0f64, 0f64, 0f64, 0f64, 0f64);
        for y in (0..h).step_by(2) {
            let row = crop.row(y);
            for x in (0..w).step_by(2) {
                if masked && !crop.inside(x, y) {
                    continue;
                }
                let i = x as usize * 3;
                let c = [row[i], row[i + 1], row[i + 2]].map(|v| v as f64 / 255.0);
                for k in 0..3 {
                    sum[k] += c[k];
                    sum_sq[k] += c[k] * c[k];
                }
                let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
                sat += if hi > 0.0 { (hi - lo) / hi } else { 0.0 };
                let v = (c[0] + c[1] + c[2]) / 3.0;
                bright += (v > 0.8) as u8 as f64;
                n += 1.0;
                if x + 2 < w && y + 2 < h {
                    let next = |j: usize, r: &[u8]| {
                        (r[j] as f64 + r[j + 1] as f64 + r[j + 2] as f64) / 765.0
                    };
                    let gx = next(i + 6, row) - v;
                    let gy = next(i, crop.row(y + 2)) - v;
                    grad += gx.hypot(gy);
                    grad_n += 1.0;
                }
            }
        }
        let n = n.max(1.0);
        let mean = sum.map(|s| s / n);
        let mut out = Vec::with_capacity(COLOUR_STATS_DIM);
        out.extend(mean.map(|m| m as f32));
        for k in 0..3 {
            out.push((sum_sq[k] / n - mean[k] * mean[k]).max(0.0).sqrt() as f32);
        }
        out.push(((mean[0] + mean[1] + mean[2]) / 3.0) as f32);
        out.push((sat / n) as f32);
        out.push((bright / n) as f32);
        out.push((grad / grad_n.max(1.0)) as f32);
        out
    }
}

impl Encoder for ColourStatsEncoder {
    fn identity(&self) -> &str {
        Self::IDENTITY
    }
    fn dim(&self) -> usize {
        COLOUR_STATS_DIM
    }
    fn max_batch(&self) -> usize {
        64
    }
    fn encode(&mut self, crops: &[CropView<'_>]) -> Result<Vec<Vec<f32>>, VisionError> {
        Ok(crops.iter().map(|c| self.embed(c)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::RgbImage;

    #[test]
    fn statistics_of_a_flat_colour() {
        let img = RgbImage::from_pixel(40, 30, image::Rgb([255, 0, 0]));
        let f = ColourStatsEncoder.embed(&CropView::whole(&img));
        assert_eq!(f.len(), COLOUR_STATS_DIM);
        assert!((f[0] - 1.0).abs() < 1e-6 && f[1].abs() < 1e-6 && f[3].abs() < 1e-6);
        // Fully saturated, not bright, no gradient.
        assert!((f[7] - 1.0).abs() < 1e-6 && f[8] == 0.0 && f[9] == 0.0);
    }
}
