//! Camera frames as they come out of a recording: the ROS 2 stamp and frame, and the
//! picture either still encoded (JPEG, PNG) or as raw pixels, decodable to RGB.

use image::RgbImage;

/// How a compressed frame's bytes are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CompressedFormat {
    /// JPEG (JFIF) bytes.
    Jpeg,
    /// PNG bytes.
    Png,
}

impl CompressedFormat {
    /// The value written in `CompressedImage.format`.
    pub fn as_str(self) -> &'static str {
        match self {
            CompressedFormat::Jpeg => "jpeg",
            CompressedFormat::Png => "png",
        }
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            CompressedFormat::Jpeg => "jpg",
            CompressedFormat::Png => "png",
        }
    }

    /// Reads the free-text `format` field (`jpeg`, `bgr8; jpeg compressed bgr8`, ...),
    /// falling back to the data's magic bytes.
    pub fn detect(format: &str, data: &[u8]) -> Option<Self> {
        let lower = format.to_ascii_lowercase();
        if data.starts_with(&[0xff, 0xd8, 0xff]) {
            return Some(CompressedFormat::Jpeg);
        }
        if data.starts_with(&[0x89, b'P', b'N', b'G']) {
            return Some(CompressedFormat::Png);
        }
        if lower.contains("compresseddepth") {
            return None;
        }
        if lower.contains("png") {
            Some(CompressedFormat::Png)
        } else if lower.contains("jpeg") || lower.contains("jpg") || lower.trim().is_empty() {
            Some(CompressedFormat::Jpeg)
        } else {
            None
        }
    }
}

impl std::str::FromStr for CompressedFormat {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        match text.to_ascii_lowercase().as_str() {
            "jpeg" | "jpg" => Ok(CompressedFormat::Jpeg),
            "png" => Ok(CompressedFormat::Png),
            other => Err(format!(
                "unknown image format `{other}` (expected jpeg or png)"
            )),
        }
    }
}

/// Pixel layouts of `sensor_msgs/msg/Image` that souschef decodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawEncoding {
    /// Red, green, blue; one byte each.
    Rgb8,
    /// Blue, green, red; one byte each.
    Bgr8,
    /// Red, green, blue, alpha.
    Rgba8,
    /// Blue, green, red, alpha.
    Bgra8,
    /// One grey byte.
    Mono8,
}

impl RawEncoding {
    /// Parses a `sensor_msgs/image_encodings` name.
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "rgb8" => RawEncoding::Rgb8,
            "bgr8" => RawEncoding::Bgr8,
            "rgba8" => RawEncoding::Rgba8,
            "bgra8" => RawEncoding::Bgra8,
            "mono8" | "8UC1" => RawEncoding::Mono8,
            _ => return None,
        })
    }

    /// The `sensor_msgs/image_encodings` name.
    pub fn as_str(self) -> &'static str {
        match self {
            RawEncoding::Rgb8 => "rgb8",
            RawEncoding::Bgr8 => "bgr8",
            RawEncoding::Rgba8 => "rgba8",
            RawEncoding::Bgra8 => "bgra8",
            RawEncoding::Mono8 => "mono8",
        }
    }

    /// Bytes per pixel.
    pub(crate) fn bytes_per_pixel(self) -> u32 {
        match self {
            RawEncoding::Rgb8 | RawEncoding::Bgr8 => 3,
            RawEncoding::Rgba8 | RawEncoding::Bgra8 => 4,
            RawEncoding::Mono8 => 1,
        }
    }
}

/// The picture of a frame, as stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EncodedImage {
    /// A JPEG or PNG file's bytes.
    Compressed {
        /// Codec of `data`.
        format: CompressedFormat,
        /// The encoded picture.
        data: Vec<u8>,
    },
    /// Uncompressed pixels, row-major from the top-left corner.
    Raw {
        /// Pixel layout.
        encoding: RawEncoding,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes per row (at least `width * bytes_per_pixel`).
        step: u32,
        /// At least `step * height` bytes.
        data: Vec<u8>,
    },
}

/// A frame that cannot be turned into RGB pixels.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The JPEG or PNG decoder refused the bytes.
    #[error("cannot decode {format:?} frame: {source}")]
    Codec {
        /// Codec tried.
        format: CompressedFormat,
        /// Decoder error.
        source: image::ImageError,
    },
    /// A raw frame's sizes contradict its data.
    #[error(
        "raw {encoding} frame {width}x{height} with step {step} needs {needed} bytes, has {actual}"
    )]
    RawSize {
        /// Encoding name.
        encoding: &'static str,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes per row.
        step: u32,
        /// Bytes the sizes require.
        needed: u64,
        /// Bytes present.
        actual: usize,
    },
}

impl EncodedImage {
    /// Decodes the picture into 8-bit RGB.
    pub fn decode(&self) -> Result<RgbImage, ImageError> {
        match self {
            EncodedImage::Compressed { format, data } => {
                let codec = match format {
                    CompressedFormat::Jpeg => image::ImageFormat::Jpeg,
                    CompressedFormat::Png => image::ImageFormat::Png,
                };
                image::load_from_memory_with_format(data, codec)
                    .map(|img| img.into_rgb8())
                    .map_err(|source| ImageError::Codec {
                        format: *format,
                        source,
                    })
            }
            EncodedImage::Raw {
                encoding,
                width,
                height,
                step,
                data,
            } => decode_raw(*encoding, *width, *height, *step, data),
        }
    }
}

fn decode_raw(
    encoding: RawEncoding,
    width: u32,
    height: u32,
    step: u32,
    data: &[u8],
) -> Result<RgbImage, ImageError> {
    let bpp = encoding.bytes_per_pixel();
    let size_error = || ImageError::RawSize {
        encoding: encoding.as_str(),
        width,
        height,
        step,
        needed: u64::from(step) * u64::from(height),
        actual: data.len(),
    };
    if u64::from(step) < u64::from(width) * u64::from(bpp)
        || (data.len() as u64) < u64::from(step) * u64::from(height)
    {
        return Err(size_error());
    }
    let mut out = Vec::with_capacity(width as usize * height as usize * 3);
    let row_len = (width * bpp) as usize;
    for row in data.chunks(step as usize).take(height as usize) {
        let row = &row[..row_len];
        match encoding {
            RawEncoding::Rgb8 => out.extend_from_slice(row),
            RawEncoding::Bgr8 => row
                .chunks_exact(3)
                .for_each(|p| out.extend([p[2], p[1], p[0]])),
            RawEncoding::Rgba8 => row
                .chunks_exact(4)
                .for_each(|p| out.extend([p[0], p[1], p[2]])),
            RawEncoding::Bgra8 => row
                .chunks_exact(4)
                .for_each(|p| out.extend([p[2], p[1], p[0]])),
            RawEncoding::Mono8 => row.iter().for_each(|&g| out.extend([g, g, g])),
        }
    }
    RgbImage::from_raw(width, height, out).ok_or_else(size_error)
}

/// One camera frame read from a recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageMessage {
    /// Topic it was recorded on.
    pub topic: String,
    /// When the recorder logged it (nanoseconds since the Unix epoch); the time axis of
    /// seeks and labels.
    pub log_time_ns: u64,
    /// `header.stamp`: when the camera took it (nanoseconds since the Unix epoch).
    pub stamp_ns: i64,
    /// `header.frame_id`.
    pub frame_id: String,
    /// The picture.
    pub image: EncodedImage,
}

impl ImageMessage {
    /// Decodes the picture into 8-bit RGB.
    pub fn decode(&self) -> Result<RgbImage, ImageError> {
        self.image.decode()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_text_is_matched_loosely() {
        assert_eq!(
            CompressedFormat::detect("bgr8; jpeg compressed bgr8", &[]),
            Some(CompressedFormat::Jpeg)
        );
        assert_eq!(
            CompressedFormat::detect("png", &[]),
            Some(CompressedFormat::Png)
        );
        assert_eq!(
            CompressedFormat::detect("whatever", &[0x89, b'P', b'N', b'G']),
            Some(CompressedFormat::Png)
        );
        assert_eq!(
            CompressedFormat::detect("16UC1; compressedDepth png", &[1]),
            None
        );
        assert_eq!(CompressedFormat::detect("tiff", &[1, 2]), None);
    }

    #[test]
    fn raw_encodings_convert_to_rgb_respecting_step() {
        // 2x1 bgra8 with two padding bytes per row.
        let image = EncodedImage::Raw {
            encoding: RawEncoding::Bgra8,
            width: 2,
            height: 1,
            step: 10,
            data: vec![1, 2, 3, 255, 4, 5, 6, 255, 0, 0],
        };
        let rgb = image.decode().unwrap();
        assert_eq!(rgb.as_raw(), &vec![3, 2, 1, 6, 5, 4]);
        let mono = EncodedImage::Raw {
            encoding: RawEncoding::Mono8,
            width: 1,
            height: 2,
            step: 1,
            data: vec![9, 10],
        };
        assert_eq!(mono.decode().unwrap().as_raw(), &vec![9, 9, 9, 10, 10, 10]);
    }

    #[test]
    fn short_raw_data_is_an_error() {
        let image = EncodedImage::Raw {
            encoding: RawEncoding::Rgb8,
            width: 4,
            height: 4,
            step: 12,
            data: vec![0; 20],
        };
        let err = image.decode().unwrap_err();
        assert!(err.to_string().contains("needs 48 bytes, has 20"), "{err}");
    }

    #[test]
    fn corrupt_jpeg_is_an_error_not_a_panic() {
        let image = EncodedImage::Compressed {
            format: CompressedFormat::Jpeg,
            data: vec![0xff, 0xd8, 0xff, 0x00, 0x12],
        };
        assert!(image.decode().is_err());
    }
}
