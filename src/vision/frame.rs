//! Frames: a timestamp and an RGB image, decoded from JPEG, PNG or raw pixels, and
//! timelines of frames read from a directory of image files.

use std::path::{Path, PathBuf};

use image::RgbImage;

use super::{CropView, GazingArea, VisionError};

/// One camera frame: seconds since the start of its timeline and its pixels.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Seconds since the first frame of the timeline.
    pub time: f64,
    /// The decoded picture.
    pub image: RgbImage,
}

/// Decodes JPEG or PNG bytes (the format is sniffed) into RGB pixels.
pub(crate) fn decode_image(bytes: &[u8], what: &str) -> Result<RgbImage, VisionError> {
    image::load_from_memory(bytes)
        .map(|img| img.into_rgb8())
        .map_err(|source| VisionError::Decode {
            what: what.to_string(),
            source,
        })
}

/// DCT scale factors a JPEG can be decoded at, largest first (1/8, 1/4, 1/2).
const DCT_FACTORS: [u32; 3] = [8, 4, 2];

/// The widest reduced-size output decoded on the calling thread: for wider outputs
/// jpeg-decoder starts worker threads for every frame, which on two cores shared with
/// ONNX Runtime costs more than the smaller inverse DCT saves (a 640x480 frame at 1/2
/// or 1/4 then takes longer than the full-size decode; at 1/8 it takes a fraction).
const SCALED_MAX_WIDTH: u32 = 128;

/// A frame decoded for one gazing area: the picture, at full size or reduced by
/// `factor` in the DCT, and the gazing area mapped into it.
#[derive(Debug, Clone)]
pub struct AreaFrame {
    /// The decoded picture (`factor` times smaller each way than the camera's).
    pub image: RgbImage,
    /// 1 for a full decode, else 2, 4 or 8.
    pub factor: u32,
    /// The gazing area in the decoded picture's pixels.
    pub area: Option<GazingArea>,
}

impl AreaFrame {
    /// The gazing area's crop of the decoded picture (the whole picture without one).
    pub fn view(&self) -> Result<CropView<'_>, VisionError> {
        match &self.area {
            Some(a) => a.view(&self.image),
            None => Ok(CropView::whole(&self.image)),
        }
    }
}

/// The reduction to decode a `width x height` frame at so that the gazing area's crop
/// still has a short side of at least `need` pixels: the largest of 8, 4 and 2 that
/// keeps it (the crop rounded outwards to whole reduced pixels), and whose output is
/// narrow enough to decode on the calling thread; 1 when none does.
pub fn dct_factor(width: u32, height: u32, area: &GazingArea, need: u32) -> u32 {
    let [x0, y0, x1, y1] = area.rect;
    let (x1, y1) = (x1.min(width), y1.min(height));
    if x0 >= x1 || y0 >= y1 || need == 0 {
        return 1;
    }
    DCT_FACTORS
        .into_iter()
        .find(|&f| {
            let short = (x1.div_ceil(f) - x0 / f).min(y1.div_ceil(f) - y0 / f);
            short >= need && width.div_ceil(f) <= SCALED_MAX_WIDTH
        })
        .unwrap_or(1)
}

fn jpeg_error(what: &str, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> VisionError {
    VisionError::Decode {
        what: what.to_string(),
        source: image::ImageError::Decoding(image::error::DecodingError::new(
            image::error::ImageFormatHint::Exact(image::ImageFormat::Jpeg),
            e,
        )),
    }
}

/// Decodes a frame for one gazing area and an encoder whose crops need a short side of
/// `need` pixels: a JPEG whose crop keeps that at 1/8, 1/4 or 1/2 (see [`dct_factor`])
/// is decoded at that reduction in the DCT (each output pixel the mean of its block)
/// and the area mapped into it; anything else is decoded at full size. The whole frame
/// is kept either way (encoders may compare the crop with it).
pub fn decode_for_area(
    bytes: &[u8],
    what: &str,
    area: Option<&GazingArea>,
    need: Option<u32>,
) -> Result<AreaFrame, VisionError> {
    let full = || {
        Ok(AreaFrame {
            image: decode_image(bytes, what)?,
            factor: 1,
            area: area.cloned(),
        })
    };
    let (Some(area), Some(need)) = (area, need) else {
        return full();
    };
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return full();
    }
    let mut decoder = jpeg_decoder::Decoder::new(bytes);
    if decoder.read_info().is_err() {
        // The full decoder names what is wrong.
        return full();
    }
    let Some(info) = decoder.info() else {
        return full();
    };
    let (width, height) = (u32::from(info.width), u32::from(info.height));
    let factor = dct_factor(width, height, area, need);
    if factor == 1 {
        return full();
    }
    let format = info.pixel_format;
    if !matches!(
        format,
        jpeg_decoder::PixelFormat::RGB24 | jpeg_decoder::PixelFormat::L8
    ) {
        return full();
    }
    let (w, h) = (width.div_ceil(factor), height.div_ceil(factor));
    let (sw, sh) = decoder
        .scale(w as u16, h as u16)
        .map_err(|e| jpeg_error(what, e))?;
    if (u32::from(sw), u32::from(sh)) != (w, h) {
        return full();
    }
    let Ok(pixels) = decoder.decode() else {
        // Damaged data: the full decoder decides what it can recover, as for any frame.
        return full();
    };
    let rgb = match format {
        jpeg_decoder::PixelFormat::L8 => pixels.iter().flat_map(|&v| [v, v, v]).collect(),
        _ => pixels,
    };
    let image = RgbImage::from_raw(w, h, rgb).ok_or_else(|| {
        jpeg_error(
            what,
            format!("the decoder gave too few pixels for {w}x{h} at 1/{factor}"),
        )
    })?;
    Ok(AreaFrame {
        image,
        factor,
        area: Some(area.scaled(factor, w, h)),
    })
}

/// The most threads a batch of frames is decoded on.
const MAX_DECODE_THREADS: usize = 4;

/// Decodes a batch of frames for one gazing area, each as [`decode_for_area`] does, in
/// order, spread over the machine's cores: a backlog's frames are independent of one
/// another, and while they decode the encoder has nothing to do. Each job is the
/// frame's bytes and the name an error gives it; the first frame that fails, in order,
/// is the error.
pub fn decode_batch_for_area<B: AsRef<[u8]> + Sync>(
    jobs: &[(B, String)],
    area: Option<&GazingArea>,
    need: Option<u32>,
) -> Result<Vec<AreaFrame>, VisionError> {
    let decode = |chunk: &[(B, String)]| {
        chunk
            .iter()
            .map(|(bytes, what)| decode_for_area(bytes.as_ref(), what, area, need))
            .collect::<Result<Vec<_>, _>>()
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, std::num::NonZeroUsize::get)
        .min(MAX_DECODE_THREADS)
        .min(jobs.len());
    if threads <= 1 {
        return decode(jobs);
    }
    let per = jobs.len().div_ceil(threads);
    let mut chunks = jobs.chunks(per);
    let first = chunks.next().unwrap_or_default();
    std::thread::scope(|scope| {
        let others: Vec<_> = chunks.map(|c| scope.spawn(move || decode(c))).collect();
        let mut frames = decode(first)?;
        for handle in others {
            let decoded = handle.join().map_err(|_| {
                VisionError::Runtime("a frame decoding thread panicked".to_string())
            })?;
            frames.extend(decoded?);
        }
        Ok(frames)
    })
}

/// Raw pixel layouts a camera message can carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawLayout {
    /// 3 bytes per pixel, red first.
    Rgb8,
    /// 3 bytes per pixel, blue first.
    Bgr8,
    /// 4 bytes per pixel, blue first, alpha last.
    Bgra8,
    /// 1 byte per pixel.
    Mono8,
}

/// Builds an RGB image from raw rows of `step` bytes each.
pub fn from_raw(
    layout: RawLayout,
    width: u32,
    height: u32,
    step: usize,
    data: &[u8],
) -> Result<RgbImage, VisionError> {
    let bpp = match layout {
        RawLayout::Rgb8 | RawLayout::Bgr8 => 3,
        RawLayout::Bgra8 => 4,
        RawLayout::Mono8 => 1,
    };
    let row = width as usize * bpp;
    if step < row || data.len() < step * height as usize {
        return Err(VisionError::Format {
            path: PathBuf::from("raw image"),
            reason: format!(
                "{width}x{height} {layout:?} needs {} bytes with step {step}, got {}",
                step * height as usize,
                data.len()
            ),
        });
    }
    let mut out = RgbImage::new(width, height);
    for (y, out_row) in out.rows_mut().enumerate() {
        let src = &data[y * step..y * step + row];
        for (px, chunk) in out_row.zip(src.chunks_exact(bpp)) {
            px.0 = match layout {
                RawLayout::Rgb8 => [chunk[0], chunk[1], chunk[2]],
                RawLayout::Bgr8 | RawLayout::Bgra8 => [chunk[2], chunk[1], chunk[0]],
                RawLayout::Mono8 => [chunk[0]; 3],
            };
        }
    }
    Ok(out)
}

/// Lists the frames of a directory timeline: image files (`.jpg`, `.jpeg`, `.png`) whose
/// name without extension is the frame's time in seconds (`12.300.jpg`), or any names
/// listed with their times in a `times.txt` of `FILE SECONDS` lines. Sorted by time.
pub(crate) fn list_frame_dir(dir: &Path) -> Result<Vec<(f64, PathBuf)>, VisionError> {
    let times = dir.join("times.txt");
    let mut out = Vec::new();
    if times.is_file() {
        let text = std::fs::read_to_string(&times).map_err(|e| VisionError::io(&times, e))?;
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut parts = line.split_whitespace();
            let (Some(file), Some(secs), None) = (parts.next(), parts.next(), parts.next()) else {
                return Err(VisionError::Format {
                    path: times.clone(),
                    reason: format!("line {}: expected `FILE SECONDS`", n + 1),
                });
            };
            let t: f64 = secs.parse().map_err(|_| VisionError::Format {
                path: times.clone(),
                reason: format!("line {}: `{secs}` is not a number of seconds", n + 1),
            })?;
            out.push((t, dir.join(file)));
        }
    } else {
        let entries = std::fs::read_dir(dir).map_err(|e| VisionError::io(dir, e))?;
        for entry in entries {
            let path = entry.map_err(|e| VisionError::io(dir, e))?.path();
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .map(|e| e.to_ascii_lowercase());
            if !matches!(ext.as_deref(), Some("jpg" | "jpeg" | "png")) {
                continue;
            }
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let t: f64 = stem.parse().map_err(|_| VisionError::Format {
                path: path.clone(),
                reason:
                    "frame file names must be their time in seconds (or list them in times.txt)"
                        .into(),
            })?;
            out.push((t, path));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// Reads and decodes every frame of a directory timeline (see [`list_frame_dir`]).
pub fn load_frame_dir(dir: &Path) -> Result<Vec<Frame>, VisionError> {
    list_frame_dir(dir)?
        .into_iter()
        .map(|(time, path)| {
            let bytes = std::fs::read(&path).map_err(|e| VisionError::io(&path, e))?;
            let image = decode_image(&bytes, &path.display().to_string())?;
            Ok(Frame { time, image })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera-like scene: a light disc on a dark pan, smooth shading and mild noise,
    /// as JPEG at quality 90.
    fn scene_jpeg(width: u32, height: u32) -> Vec<u8> {
        let mut state = 1u32;
        let img = RgbImage::from_fn(width, height, |x, y| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let noise = (state >> 24) as f32 / 32.0 - 4.0;
            let (dx, dy) = (
                x as f32 - width as f32 / 2.0,
                y as f32 - height as f32 / 2.0,
            );
            let shade = 20.0 * (x as f32 * 0.01).sin() * (y as f32 * 0.013).cos();
            let base = if dx.hypot(dy) < height as f32 * 0.35 {
                [225.0, 190.0, 90.0]
            } else {
                [60.0, 58.0, 66.0]
            };
            image::Rgb(base.map(|v| (v + shade + noise).clamp(0.0, 255.0) as u8))
        });
        let mut bytes = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 90)
            .encode_image(&img)
            .unwrap();
        bytes
    }

    /// Mean absolute difference per channel of two packed RGB buffers.
    fn mean_abs_diff(a: &[u8], b: &[u8]) -> [f64; 3] {
        assert_eq!(a.len(), b.len());
        let mut sum = [0f64; 3];
        for (p, q) in a.chunks_exact(3).zip(b.chunks_exact(3)) {
            for c in 0..3 {
                sum[c] += (p[c] as f64 - q[c] as f64).abs();
            }
        }
        sum.map(|s| s / (a.len() / 3) as f64)
    }

    #[test]
    fn a_scaled_decode_crop_matches_the_full_decode_resized() {
        use crate::vision::CropKind;
        use crate::vision::encoder::preprocess::resize_and_crop;
        let jpeg = scene_jpeg(1024, 768);
        let area = GazingArea::rect(CropKind::Content, [70, 60, 950, 700]).unwrap();
        // 880x640 keeps a short side of 80 at 1/8, and 1024/8 is narrow enough.
        assert_eq!(dct_factor(1024, 768, &area, 64), 8);
        let scaled = decode_for_area(&jpeg, "scene", Some(&area), Some(64)).unwrap();
        assert_eq!(scaled.factor, 8);
        assert_eq!(scaled.image.dimensions(), (128, 96));
        assert_eq!(scaled.area.as_ref().unwrap().rect, [8, 7, 119, 88]);
        let full = decode_image(&jpeg, "scene").unwrap();
        let a = resize_and_crop(&scaled.view().unwrap(), 64, 64);
        // The same pixels decoded at full size (the area rounded outwards to 8-pixel
        // blocks, as the reduced decode does) and resized to the encoder's input.
        let aligned = GazingArea::rect(CropKind::Content, [64, 56, 952, 704]).unwrap();
        let b = resize_and_crop(&aligned.view(&full).unwrap(), 64, 64);
        // Tolerance: a mean absolute difference of at most 2 of 255 per channel (the
        // reduced decode averages each block before upsampling the colour).
        let mad = mean_abs_diff(&a, &b);
        assert!(mad.iter().all(|&d| d <= 2.0), "aligned: {mad:?}");
        // Against the area as given, up to 7 pixels inside the rounded one each way,
        // the shift at the disc's edge adds a few levels: at most 6 of 255.
        let c = resize_and_crop(&area.view(&full).unwrap(), 64, 64);
        let mad = mean_abs_diff(&a, &c);
        assert!(mad.iter().all(|&d| d <= 6.0), "as given: {mad:?}");
    }

    #[test]
    fn an_area_too_small_to_scale_is_decoded_at_full_size() {
        use crate::vision::CropKind;
        let jpeg = scene_jpeg(640, 480);
        // 60 pixels high: 30 at 1/2, short of the 32 asked for.
        let small = GazingArea::rect(CropKind::Content, [100, 100, 300, 160]).unwrap();
        assert_eq!(dct_factor(640, 480, &small, 32), 1);
        let frame = decode_for_area(&jpeg, "frame", Some(&small), Some(32)).unwrap();
        assert_eq!(frame.factor, 1);
        assert_eq!(frame.image.dimensions(), (640, 480));
        assert_eq!(frame.area.as_ref(), Some(&small));
        assert_eq!(
            frame.image,
            decode_image(&jpeg, "frame").unwrap(),
            "the full path is the plain decode"
        );
        // Large enough at 1/4 and 1/2, but those outputs are too wide for the calling
        // thread; 1/8 keeps too little of the crop.
        let wide = GazingArea::rect(CropKind::Content, [0, 0, 640, 480]).unwrap();
        assert_eq!(dct_factor(640, 480, &wide, 64), 1);
        assert_eq!(dct_factor(640, 480, &wide, 60), 8);
        // No encoder need, or no area: full size.
        let frame = decode_for_area(&jpeg, "frame", Some(&wide), None).unwrap();
        assert_eq!(frame.factor, 1);
        let frame = decode_for_area(&jpeg, "frame", None, Some(32)).unwrap();
        assert_eq!((frame.factor, frame.area), (1, None));
    }

    #[test]
    fn a_batch_decodes_as_its_frames_one_by_one_and_fails_on_the_first_bad_one() {
        let area = GazingArea::rect(crate::vision::CropKind::Content, [40, 30, 600, 450]).unwrap();
        let frames: Vec<Vec<u8>> = [(640, 480), (320, 240), (640, 480), (1024, 768), (64, 48)]
            .into_iter()
            .map(|(w, h)| scene_jpeg(w, h))
            .collect();
        let jobs: Vec<(&[u8], String)> = frames
            .iter()
            .enumerate()
            .map(|(i, f)| (f.as_slice(), format!("frame {i}")))
            .collect();
        for need in [None, Some(32)] {
            let batch = decode_batch_for_area(&jobs, Some(&area), need).unwrap();
            assert_eq!(batch.len(), frames.len());
            for (i, (one, job)) in batch.iter().zip(&jobs).enumerate() {
                let alone = decode_for_area(job.0, &job.1, Some(&area), need).unwrap();
                assert_eq!(one.image, alone.image, "frame {i}");
                assert_eq!((one.factor, &one.area), (alone.factor, &alone.area));
            }
        }
        let none: [(&[u8], String); 0] = [];
        assert!(
            decode_batch_for_area(&none, Some(&area), None)
                .unwrap()
                .is_empty()
        );
        // Frames 1 and 3 damaged: the error names frame 1, wherever each was decoded.
        let mut damaged = jobs.clone();
        damaged[1].0 = &frames[1][..50];
        damaged[3].0 = &frames[3][..50];
        let err = decode_batch_for_area(&damaged, Some(&area), None).unwrap_err();
        assert!(err.to_string().contains("frame 1"), "{err}");
    }

    #[test]
    fn damaged_jpeg_bytes_are_errors_that_name_the_frame() {
        use crate::vision::CropKind;
        let jpeg = scene_jpeg(1024, 768);
        let area = GazingArea::rect(CropKind::Content, [0, 0, 1024, 768]).unwrap();
        for need in [None, Some(32)] {
            // Cut inside the headers: nothing to decode.
            let err = decode_for_area(&jpeg[..100], "pan frame 7", Some(&area), need)
                .expect_err("a JPEG cut in its headers");
            assert!(err.to_string().contains("pan frame 7"), "{err}");
            // Cut in the middle of the picture data: recovered or refused, never a
            // panic, and a refusal names the frame.
            let half = &jpeg[..jpeg.len() / 2];
            if let Err(err) = decode_for_area(half, "pan frame 8", Some(&area), need) {
                assert!(err.to_string().contains("pan frame 8"), "{err}");
            }
            let err = decode_for_area(
                &[0xFF, 0xD8, 0xFF, 0x00, 1, 2],
                "pan frame 9",
                Some(&area),
                need,
            )
            .expect_err("garbage after the start marker");
            assert!(err.to_string().contains("pan frame 9"), "{err}");
        }
    }

    #[test]
    fn raw_layouts_end_up_rgb() {
        let bgra = [3u8, 2, 1, 255, 6, 5, 4, 255, 0, 0];
        let img = from_raw(RawLayout::Bgra8, 2, 1, 10, &bgra).unwrap();
        assert_eq!(img.get_pixel(0, 0).0, [1, 2, 3]);
        assert_eq!(img.get_pixel(1, 0).0, [4, 5, 6]);
        assert!(from_raw(RawLayout::Rgb8, 2, 2, 6, &[0; 11]).is_err());
        let mono = from_raw(RawLayout::Mono8, 1, 1, 1, &[9]).unwrap();
        assert_eq!(mono.get_pixel(0, 0).0, [9, 9, 9]);
    }

    #[test]
    fn directory_timeline_is_sorted_by_time() {
        let dir = tempfile::tempdir().unwrap();
        for t in ["1.5", "0.25", "10"] {
            RgbImage::new(2, 2)
                .save(dir.path().join(format!("{t}.png")))
                .unwrap();
        }
        let frames = load_frame_dir(dir.path()).unwrap();
        let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
        assert_eq!(times, vec![0.25, 1.5, 10.0]);
        std::fs::write(dir.path().join("bad.png"), b"x").unwrap();
        assert!(list_frame_dir(dir.path()).is_err());
    }
}
