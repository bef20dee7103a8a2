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

/// The source rows `first..last` of the crop as packed RGB bytes, masked-out pixels
/// black: the mask is tested once per source pixel, not once per filter tap.
fn masked_rows(crop: &CropView<'_>, first: usize, last: usize) -> Vec<u8> {
    let w = crop.width() as usize;
    let mut rows = Vec::with_capacity((last - first) * w * 3);
    for y in first..last {
        let src = crop.row(y as u32);
        for (x, px) in src.chunks_exact(3).enumerate() {
            if crop.inside(x as u32, y as u32) {
                rows.extend_from_slice(px);
            } else {
                rows.extend_from_slice(&[0, 0, 0]);
            }
        }
    }
    rows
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
    let masked = crop
        .is_masked()
        .then(|| masked_rows(crop, row_first, row_last));
    let source_row = |y: usize| -> &[u8] {
        match &masked {
            Some(rows) => &rows[(y - row_first) * sw * 3..][..sw * 3],
            None => crop.row(y as u32),
        }
    };

    // Horizontal pass into 8-bit rows (as the imaging library does between passes).
    let rows = row_last - row_first;
    let line = ow * 3;
    let mut temp = vec![0u8; rows * line];
    let half = 1i32 << (PRECISION_BITS - 1);
    if rw != sw {
        let taps = coefficients(sw, rw, left..left + ow);
        for (dst, y) in temp.chunks_exact_mut(line).zip(row_first..row_last) {
            let src = source_row(y);
            for (out, tap) in dst.chunks_exact_mut(3).zip(&taps) {
                let span = &src[tap.start * 3..(tap.start + tap.weights.len()) * 3];
                let mut acc = [half; 3];
                for (px, &w) in span.chunks_exact(3).zip(&tap.weights) {
                    acc[0] += i32::from(px[0]) * w;
                    acc[1] += i32::from(px[1]) * w;
                    acc[2] += i32::from(px[2]) * w;
                }
                out[0] = clip8(acc[0]);
                out[1] = clip8(acc[1]);
                out[2] = clip8(acc[2]);
            }
        }
    } else {
        for (dst, y) in temp.chunks_exact_mut(line).zip(row_first..row_last) {
            dst.copy_from_slice(&source_row(y)[left * 3..left * 3 + line]);
        }
    }

    // Vertical pass, a whole output row at a time: each tap adds one temporary row,
    // contiguous, which the compiler vectorises.
    match vertical {
        Some(taps) => {
            let mut out = vec![0u8; oh * line];
            let mut acc = vec![0i32; line];
            for (dst, tap) in out.chunks_exact_mut(line).zip(&taps) {
                acc.fill(half);
                for (k, &w) in tap.weights.iter().enumerate() {
                    let r = tap.start + k - row_first;
                    let src = &temp[r * line..(r + 1) * line];
                    for (a, &v) in acc.iter_mut().zip(src) {
                        *a += i32::from(v) * w;
                    }
                }
                for (d, &a) in dst.iter_mut().zip(&acc) {
                    *d = clip8(a);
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
    // Each 8-bit value's normalised float, computed as the per-pixel expression would,
    // so a table look-up gives the same bits.
    let table: [[f32; 256]; 3] = std::array::from_fn(|c| {
        let scale = 1.0 / (255.0 * CLIP_STD[c]);
        let offset = CLIP_MEAN[c] / CLIP_STD[c];
        std::array::from_fn(|v| v as f32 * scale - offset)
    });
    let (r, rest) = out[..3 * plane].split_at_mut(plane);
    let (g, b) = rest.split_at_mut(plane);
    for (i, px) in rgb.chunks_exact(3).enumerate() {
        r[i] = table[0][usize::from(px[0])];
        g[i] = table[1][usize::from(px[1])];
        b[i] = table[2][usize::from(px[2])];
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
    fn a_masked_crop_resizes_as_its_copy_with_the_outside_black() {
        use crate::vision::{CropKind, GazingArea};
        let img = RgbImage::from_fn(120, 90, |x, y| {
            image::Rgb([(x * 2) as u8, (y * 3) as u8, ((x * y) % 251) as u8])
        });
        let area = GazingArea {
            mask: Some(vec![
                [20.0, 10.0],
                [100.0, 18.0],
                [85.0, 80.0],
                [25.0, 70.0],
            ]),
            ..GazingArea::rect(CropKind::Content, [15, 8, 105, 84]).unwrap()
        };
        let masked = area.view(&img).unwrap();
        let copy = masked.to_image();
        assert!(
            copy.pixels().any(|p| p.0 == [0, 0, 0]),
            "the mask cuts corners"
        );
        // Up (90 -> 224 wide), down and equal sizes, and a side left unresized.
        for (w, h) in [(224, 224), (32, 32), (90, 76), (90, 40)] {
            assert_eq!(
                resize_and_crop(&masked, w, h),
                resize_and_crop(&CropView::whole(&copy), w, h),
                "{w}x{h}"
            );
        }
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
