//! CLIP's image preprocessing, reproduced exactly: resize the short side to the model's
//! input size with bicubic filtering (the antialiased, fixed-point bicubic of the Python
//! imaging library that CLIP's own pipeline calls), centre crop (offsets rounded half to
//! even, as torchvision does), RGB scaled to [0, 1], then CLIP's mean and standard
//! deviation per channel. The output is planar (channel, row, column) `f32`.

use crate::vision::CropView;

/// CLIP's per-channel mean (RGB).
pub(crate) const CLIP_MEAN: [f32; 3] = [0.481_454_66, 0.457_827_5, 0.408_210_73];
/// CLIP's per-channel standard deviation (RGB), with the digits CLIP publishes.
#[allow(clippy::excessive_precision)]
pub(crate) const CLIP_STD: [f32; 3] = [0.268_629_54, 0.261_302_58, 0.275_777_1];

/// Fixed-point precision of the resampling coefficients (8-bit images).
const PRECISION_BITS: u32 = 32 - 8 - 2;

fn bicubic(x: f64) -> f64 {
    const A: f64 = -0.5;
    let x = x.abs();
    if x < 1.0 {
        ((A + 2.0) * x - (A + 3.0)) * x * x + 1.0
    } else if x < 2.0 {
        (((x - 5.0) * x + 8.0) * x - 4.0) * A
    } else {
        0.0
    }
}

/// The source span and fixed-point weights of one output sample.
struct Taps {
    start: usize,
    weights: Vec<i32>,
}

/// Coefficients to resample `in_size` samples to `out_size`, for the output indices
/// in `wanted` only.
fn coefficients(in_size: usize, out_size: usize, wanted: std::ops::Range<usize>) -> Vec<Taps> {
    let scale = in_size as f64 / out_size as f64;
    let filter_scale = scale.max(1.0);
    let support = 2.0 * filter_scale;
    wanted
        .map(|xx| {
            let center = (xx as f64 + 0.5) * scale;
            let inv = 1.0 / filter_scale;
            let xmin = ((center - support + 0.5) as i64).max(0) as usize;
            let xmax = ((center + support + 0.5) as i64).min(in_size as i64) as usize;
            let raw: Vec<f64> = (xmin..xmax)
                .map(|x| bicubic((x as f64 - center + 0.5) * inv))
                .collect();
            let total: f64 = raw.iter().sum();
            let one = (1u32 << PRECISION_BITS) as f64;
            let weights = raw
                .iter()
                .map(|w| {
                    let w = if total != 0.0 { w / total } else { *w };
                    if w < 0.0 {
                        (-0.5 + w * one) as i32
                    } else {
                        (0.5 + w * one) as i32
                    }
                })
                .collect();
            Taps {
                start: xmin,
                weights,
            }
        })
        .collect()
}

/// The accumulated sample back to 8 bits. Accumulators are 32-bit as in the imaging
/// library: the weights sum to `1 << PRECISION_BITS` and their magnitudes to less
/// than twice that, so 255 times them stays below `i32::MAX`.
fn clip8(acc: i32) -> u8 {
    let v = acc >> PRECISION_BITS;
    v.clamp(0, 255) as u8
}

/// Output size when the short side of `(w, h)` becomes `short` (the long side is
/// truncated, as torchvision and Hugging Face compute it).
pub(crate) fn resized_size(w: u32, h: u32, short: u32) -> (u32, u32) {
    if w <= h {
        (short, ((short as u64 * h as u64) / w as u64) as u32)
    } else {
        (((short as u64 * w as u64) / h as u64) as u32, short)
    }
}

/// Offset of a centred crop of `crop` out of `size`, rounded half to even.
pub(crate) fn centre_offset(size: u32, crop: u32) -> u32 {
    let d = size.saturating_sub(crop);
    let half = d / 2;
    if d.is_multiple_of(2) || half.is_multiple_of(2) {
        half
    } else {
        half + 1
    }
}

/// The resized and centre-cropped crop as packed RGB bytes (`out_w * out_h * 3`).
/// Masked-out pixels count as black.
pub fn resize_and_crop(crop: &CropView<'_>, out_w: u32, out_h: u32) -> Vec<u8> {
    let (sw, sh) = (crop.width() as usize, crop.height() as usize);
    let (rw, rh) = resized_size(crop.width(), crop.height(), out_w.min(out_h));
    let (rw, rh) = (rw.max(out_w) as usize, rh.max(out_h) as usize);
    let left = centre_offset(rw as u32, out_w) as usize;
    let top = centre_offset(rh as u32, out_h) as usize;
    let (ow, oh) = (out_w as usize, out_h as usize);

    // Which source rows the vertical pass needs, so the horizontal pass skips the rest.
    let vertical = (rh != sh).then(|| coefficients(sh, rh, top..top + oh));
    let (row_first, row_last) = match &vertical {
        Some(taps) => {
            let first = taps.iter().map(|t| t.start).min().unwrap_or(0);
            let last = taps
                .iter()
                .map(|t| t.start + t.weights.len())
                .max()
                .unwrap_or(0);
            (first, last)
        }
        None => (top, top + oh),
    };

    // Horizontal pass into 8-bit rows (as the imaging library does between passes).
    let rows = row_last - row_first;
    let mut temp = vec![0u8; rows * ow * 3];
    let read = |x: usize, y: usize| -> [u8; 3] {
        if crop.inside(x as u32, y as u32) {
            crop.pixel(x as u32, y as u32)
        } else {
            [0, 0, 0]
        }
    };
    if rw != sw {
        let taps = coefficients(sw, rw, left..left + ow);
        let half = 1i32 << (PRECISION_BITS - 1);
        for (r, y) in (row_first..row_last).enumerate() {
            let src = crop.row(y as u32);
            let masked = crop.is_masked();
            for (ox, tap) in taps.iter().enumerate() {
                let mut acc = [half; 3];
                for (k, &w) in tap.weights.iter().enumerate() {
                    let x = tap.start + k;
                    let px = if masked {
                        read(x, y)
                    } else {
                        [src[x * 3], src[x * 3 + 1], src[x * 3 + 2]]
                    };
                    for c in 0..3 {
                        acc[c] += px[c] as i32 * w;
                    }
                }
                let o = (r * ow + ox) * 3;
                for c in 0..3 {
                    temp[o + c] = clip8(acc[c]);
                }
            }
        }
    } else {
        for (r, y) in (row_first..row_last).enumerate() {
            for ox in 0..ow {
                let px = read(left + ox, y);
                temp[(r * ow + ox) * 3..(r * ow + ox) * 3 + 3].copy_from_slice(&px);
            }
        }
    }

    // Vertical pass.
    match vertical {
        Some(taps) => {
            let half = 1i32 << (PRECISION_BITS - 1);
            let mut out = vec![0u8; ow * oh * 3];
            for (oy, tap) in taps.iter().enumerate() {
                for ox in 0..ow {
                    let mut acc = [half; 3];
                    for (k, &w) in tap.weights.iter().enumerate() {
                        let r = tap.start + k - row_first;
                        let i = (r * ow + ox) * 3;
                        for c in 0..3 {
                            acc[c] += temp[i + c] as i32 * w;
                        }
                    }
                    let o = (oy * ow + ox) * 3;
                    for c in 0..3 {
                        out[o + c] = clip8(acc[c]);
                    }
                }
            }
            out
        }
        None => temp,
    }
}

/// Writes CLIP's normalised planar input for one crop into `out` (`3 * out_w * out_h`).
pub fn clip_preprocess_into(crop: &CropView<'_>, out_w: u32, out_h: u32, out: &mut [f32]) {
    let rgb = resize_and_crop(crop, out_w, out_h);
    let plane = (out_w * out_h) as usize;
    for c in 0..3 {
        let scale = 1.0 / (255.0 * CLIP_STD[c]);
        let offset = CLIP_MEAN[c] / CLIP_STD[c];
        let dst = &mut out[c * plane..(c + 1) * plane];
        for (d, px) in dst.iter_mut().zip(rgb.chunks_exact(3)) {
            *d = px[c] as f32 * scale - offset;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::RgbImage;

    #[test]
    fn sizes_and_offsets_follow_torchvision() {
        assert_eq!(resized_size(640, 480, 224), (298, 224));
        assert_eq!(resized_size(270, 180, 224), (336, 224));
        assert_eq!(resized_size(100, 300, 224), (224, 672));
        // (298 - 224) / 2 = 37; (225 - 224) / 2 = 0.5 -> 0; (227 - 224) / 2 = 1.5 -> 2.
        assert_eq!(centre_offset(298, 224), 37);
        assert_eq!(centre_offset(225, 224), 0);
        assert_eq!(centre_offset(227, 224), 2);
    }

    #[test]
    fn same_size_is_a_plain_crop_and_constant_stays_constant() {
        let img = RgbImage::from_fn(4, 4, |x, y| image::Rgb([(x * 10) as u8, (y * 10) as u8, 7]));
        let out = resize_and_crop(&CropView::whole(&img), 4, 4);
        assert_eq!(&out[..6], &[0, 0, 7, 10, 0, 7]);
        let flat = RgbImage::from_pixel(37, 23, image::Rgb([200, 100, 50]));
        let out = resize_and_crop(&CropView::whole(&flat), 8, 8);
        assert!(out.chunks(3).all(|p| p == [200, 100, 50]));
    }

    #[test]
    fn normalisation_uses_clip_constants() {
        let img = RgbImage::from_pixel(2, 2, image::Rgb([255, 0, 128]));
        let mut out = vec![0f32; 12];
        clip_preprocess_into(&CropView::whole(&img), 2, 2, &mut out);
        assert!((out[0] - (1.0 - CLIP_MEAN[0]) / CLIP_STD[0]).abs() < 1e-5);
        assert!((out[4] - (0.0 - CLIP_MEAN[1]) / CLIP_STD[1]).abs() < 1e-5);
        assert!((out[8] - (128.0 / 255.0 - CLIP_MEAN[2]) / CLIP_STD[2]).abs() < 1e-5);
    }
}
