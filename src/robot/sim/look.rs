//! Domain randomisation of the simulated camera: a look is everything about a
//! timeline's pictures that is not the food. Worktop and vessel colours, a lamp's
//! colour and its fall-off across the frame, white balance, exposure with a slow drift
//! and flicker, the tone curve, sensor noise, bursts of steam drifting over the view,
//! a camera shifted against the gazing area it was calibrated for, the frame size and
//! the JPEG quality. Probes trained over many looks learn the food's change rather
//! than one renderer's pixels; timelines of looks never trained on measure how well.
//!
//! A look is drawn from its own seed, so a dataset can hold whole looks out.

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Frame sizes a look picks among, from a small webcam's to VGA.
pub(crate) const FRAME_SIZES: [(u32, u32); 5] =
    [(160, 120), (240, 180), (320, 240), (480, 360), (640, 480)];

/// Smooth noise cells across a frame for the steam.
const HAZE_CELLS: usize = 6;

/// One camera and kitchen look.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Look {
    /// The seed the look was drawn from.
    pub seed: u64,
    /// Frame width and height.
    pub size: (u32, u32),
    /// JPEG quality of the recorded frames.
    pub jpeg_quality: u8,
    /// Multiplies the worktop's colour and adds to it (a light stone or wooden top
    /// instead of black glass).
    pub worktop_tint: [f32; 3],
    pub worktop_lift: [f32; 3],
    /// Multiplies the vessel's colour.
    pub vessel_tint: [f32; 3],
    /// Per-channel gains of the lamp and white balance together, on linear light.
    pub white_balance: [f32; 3],
    /// Overall exposure gain.
    pub exposure: f32,
    /// Amplitude and period (s) of the slow exposure drift, and its phase.
    pub drift: (f32, f32, f32),
    /// Amplitude of frame-to-frame flicker (mains lighting, auto-exposure hunting).
    pub flicker: f32,
    /// Light fall-off across the frame: strength and direction (radians).
    pub falloff: (f32, f32),
    /// Tone curve exponent applied to the encoded values.
    pub tone: f32,
    /// Standard deviation of sensor noise, in 8-bit levels.
    pub noise: f32,
    /// The camera's shift against the calibrated gazing area, as shares of the frame.
    pub shift: (f32, f32),
    /// Steam bursts: start time (s), length (s) and opacity.
    pub steam: Vec<(f32, f32, f32)>,
    haze: Vec<f32>,
}

impl Look {
    /// A random look from `seed`, for timelines of up to `horizon_s` seconds.
    pub fn random(seed: u64, horizon_s: f64) -> Look {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x100c_5eed);
        let size = FRAME_SIZES[rng.random_range(0..FRAME_SIZES.len())];
        let uniform3 = |rng: &mut ChaCha8Rng, lo: f32, hi: f32| {
            [
                rng.random_range(lo..hi),
                rng.random_range(lo..hi),
                rng.random_range(lo..hi),
            ]
        };
        let worktop_tint = uniform3(&mut rng, 0.6, 1.6);
        let worktop_lift = {
            let level = rng.random_range(0.0..0.6f32);
            let tint = uniform3(&mut rng, 0.7, 1.1);
            tint.map(|t| t * level)
        };
        let vessel_tint = uniform3(&mut rng, 0.6, 1.5);
        let mut white_balance = uniform3(&mut rng, 0.75, 1.3);
        let mean = white_balance.iter().sum::<f32>() / 3.0;
        white_balance = white_balance.map(|v| v / mean);
        let bursts = rng.random_range(0..4);
        let steam = (0..bursts)
            .map(|_| {
                (
                    rng.random_range(0.0..horizon_s.max(1.0) as f32),
                    rng.random_range(1.0..6.0),
                    rng.random_range(0.15..0.5),
                )
            })
            .collect();
        let haze = (0..(HAZE_CELLS + 1) * (HAZE_CELLS * 3 + 1))
            .map(|_| rng.random::<f32>())
            .collect();
        Look {
            seed,
            size,
            jpeg_quality: rng.random_range(40..=95),
            worktop_tint,
            worktop_lift,
            vessel_tint,
            white_balance,
            exposure: rng.random_range(0.6..1.45),
            drift: (
                rng.random_range(0.0..0.2),
                rng.random_range(15.0..90.0),
                rng.random_range(0.0..std::f32::consts::TAU),
            ),
            flicker: rng.random_range(0.0..0.06),
            falloff: (
                rng.random_range(0.0..0.5),
                rng.random_range(0.0..std::f32::consts::TAU),
            ),
            tone: rng.random_range(0.8..1.25),
            noise: rng.random_range(0.5..6.0),
            shift: (rng.random_range(-0.05..0.05), rng.random_range(-0.05..0.05)),
            steam,
            haze,
        }
    }

    /// A one-line description for recordings' metadata.
    pub fn describe(&self) -> String {
        format!(
            "seed {} {}x{} q{} exposure {:.2} wb {:.2},{:.2},{:.2} noise {:.1} shift {:.3},{:.3} steam bursts {}",
            self.seed,
            self.size.0,
            self.size.1,
            self.jpeg_quality,
            self.exposure,
            self.white_balance[0],
            self.white_balance[1],
            self.white_balance[2],
            self.noise,
            self.shift.0,
            self.shift.1,
            self.steam.len()
        )
    }

    /// Opacity of steam at time `t` (s).
    fn steam_at(&self, t: f32) -> f32 {
        self.steam
            .iter()
            .map(|&(start, length, opacity)| {
                let u = (t - start) / length;
                if (0.0..1.0).contains(&u) {
                    opacity * (u * std::f32::consts::PI).sin()
                } else {
                    0.0
                }
            })
            .fold(0.0, f32::max)
    }

    /// Smooth haze density in 0..1 at `(u, v)` (shares of the frame), scrolled up by
    /// `scroll` frames' heights.
    fn haze_at(&self, u: f32, v: f32) -> f32 {
        let cols = HAZE_CELLS + 1;
        let rows = HAZE_CELLS * 3 + 1;
        let x = u.clamp(0.0, 1.0) * (HAZE_CELLS as f32 - 1e-3);
        let y = v.rem_euclid(3.0) * (HAZE_CELLS as f32 - 1e-3);
        let (x0, y0) = (x as usize, (y as usize).min(rows - 2));
        let (tx, ty) = (x - x0 as f32, y - y0 as f32);
        let at = |c: usize, r: usize| self.haze[r * cols + c];
        let a = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
        let b = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// Applies the camera's part of the look to a rendered frame at time `t` (s): the
    /// shift, fall-off, white balance, exposure, steam, tone curve and noise.
    pub fn apply(&self, frame: &RgbImage, t: f64) -> RgbImage {
        let t = t as f32;
        let (w, h) = frame.dimensions();
        let lut = linear_lut();
        let (amp, period, phase) = self.drift;
        let frame_hash = (t * 1000.0) as u32 ^ (self.seed as u32).wrapping_mul(0x9e37_79b9);
        let flicker = self.flicker * (hash01(frame_hash) - 0.5) * 2.0;
        let gain = self.exposure
            * (1.0 + amp * (std::f32::consts::TAU * t / period + phase).sin())
            * (1.0 + flicker);
        let steam = self.steam_at(t);
        let dx = (self.shift.0 * w as f32).round() as i64;
        let dy = (self.shift.1 * h as f32).round() as i64;
        let (fs, fc) = self.falloff.1.sin_cos();
        let mut noise_state = frame_hash | 1;
        let mut out = RgbImage::new(w, h);
        for (x, y, px) in out.enumerate_pixels_mut() {
            let sx = (x as i64 - dx).clamp(0, w as i64 - 1) as u32;
            let sy = (y as i64 - dy).clamp(0, h as i64 - 1) as u32;
            let src = frame.get_pixel(sx, sy).0;
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            let light = 1.0 + self.falloff.0 * ((u - 0.5) * fc + (v - 0.5) * fs);
            let haze = if steam > 0.0 {
                steam * (self.haze_at(u, v + t * 0.05) * 1.4 - 0.2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            for k in 0..3 {
                let mut c = lut[src[k] as usize] * self.white_balance[k] * gain * light;
                c = c * (1.0 - haze) + 0.8 * haze;
                let encoded = encode_srgb(c).powf(self.tone);
                noise_state ^= noise_state << 13;
                noise_state ^= noise_state >> 17;
                noise_state ^= noise_state << 5;
                let n = ((noise_state & 0xffff) as f32 / 65535.0
                    + ((noise_state >> 16) & 0xffff) as f32 / 65535.0
                    - 1.0)
                    * self.noise
                    * 1.22;
                px.0[k] = (encoded * 255.0 + n).round().clamp(0.0, 255.0) as u8;
            }
        }
        out
    }
}

fn linear_lut() -> &'static [f32; 256] {
    static LUT: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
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

fn encode_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn hash01(mut x: u32) -> f32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    (x & 0xff_ffff) as f32 / 16_777_216.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looks_are_reproducible_and_differ_by_seed() {
        assert_eq!(Look::random(7, 100.0), Look::random(7, 100.0));
        let sizes: std::collections::BTreeSet<_> =
            (0..40).map(|s| Look::random(s, 100.0).size).collect();
        assert!(sizes.len() >= 4, "{sizes:?}");
        let qualities: Vec<u8> = (0..40)
            .map(|s| Look::random(s, 100.0).jpeg_quality)
            .collect();
        assert!(qualities.iter().all(|q| (40..=95).contains(q)));
    }

    #[test]
    fn white_balance_and_exposure_change_the_pixels() {
        let frame = RgbImage::from_pixel(32, 24, image::Rgb([128, 128, 128]));
        let mut look = Look::random(3, 100.0);
        look.steam.clear();
        look.noise = 0.0;
        look.flicker = 0.0;
        look.drift.0 = 0.0;
        look.falloff.0 = 0.0;
        look.tone = 1.0;
        look.white_balance = [1.2, 1.0, 0.8];
        look.exposure = 1.0;
        let px = look.apply(&frame, 0.0).get_pixel(10, 10).0;
        assert!(
            px[0] > 135 && px[2] < 120 && (px[1] as i32 - 128).abs() <= 1,
            "{px:?}"
        );
    }

    #[test]
    fn steam_lightens_the_frame_only_during_a_burst() {
        let frame = RgbImage::from_pixel(32, 24, image::Rgb([40, 40, 40]));
        let mut look = Look::random(5, 100.0);
        look.noise = 0.0;
        look.flicker = 0.0;
        look.steam = vec![(10.0, 4.0, 0.5)];
        let mean = |img: &RgbImage| img.pixels().map(|p| p.0[1] as f32).sum::<f32>() / 768.0;
        let before = mean(&look.apply(&frame, 5.0));
        let during = mean(&look.apply(&frame, 12.0));
        assert!(during > before + 5.0, "{before} {during}");
    }
}
