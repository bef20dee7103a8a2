//! Frames: a timestamp and an RGB image, decoded from JPEG, PNG or raw pixels, and
//! timelines of frames read from a directory of image files.

use std::path::{Path, PathBuf};

use image::RgbImage;

use super::VisionError;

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
