//! ROS 2 image messages in CDR: the byte layout of `sensor_msgs/msg/CompressedImage`,
//! `sensor_msgs/msg/Image` and `foxglove_msgs/msg/CompressedImage`, and the `ros2msg`
//! schema texts that name them in an MCAP file.
//!
//! The codec is written by hand for these few fixed types: it borrows the image bytes from
//! the chunk buffer instead of copying them through serde, and its errors say at which
//! byte of the message a field went wrong.

/// Schema name of a compressed camera frame.
pub(crate) const COMPRESSED_IMAGE: &str = "sensor_msgs/msg/CompressedImage";
/// Schema name of an uncompressed camera frame.
pub(crate) const RAW_IMAGE: &str = "sensor_msgs/msg/Image";
/// Schema name of Foxglove's ROS 2 compressed frame (different field order).
pub(crate) const FOXGLOVE_COMPRESSED_IMAGE: &str = "foxglove_msgs/msg/CompressedImage";

const SEPARATOR: &str =
    "================================================================================";

const HEADER_DEFINITION: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEFINITION: &str = "int32 sec\nuint32 nanosec\n";

/// The `ros2msg` schema text of `sensor_msgs/msg/CompressedImage`, dependencies included.
pub(crate) fn compressed_image_schema() -> String {
    with_dependencies("std_msgs/Header header\nstring format\nuint8[] data\n")
}

/// The `ros2msg` schema text of `sensor_msgs/msg/Image`, dependencies included.
pub(crate) fn raw_image_schema() -> String {
    with_dependencies(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n\
         uint8 is_bigendian\nuint32 step\nuint8[] data\n",
    )
}

fn with_dependencies(main: &str) -> String {
    format!(
        "{main}{SEPARATOR}\nMSG: std_msgs/Header\n{HEADER_DEFINITION}{SEPARATOR}\n\
         MSG: builtin_interfaces/Time\n{TIME_DEFINITION}"
    )
}

/// A malformed CDR message: what was being read and at which byte of the message.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub(crate) enum CdrError {
    /// The message is shorter than its fields say.
    #[error("CDR message ends at byte {len} while reading {field} at byte {at}")]
    Truncated {
        /// Field being read.
        field: &'static str,
        /// Byte offset in the message (encapsulation header included).
        at: usize,
        /// Length of the message.
        len: usize,
    },
    /// The encapsulation header names a representation this codec does not read.
    #[error("unsupported CDR encapsulation {0:#06x} (expected plain CDR, little or big endian)")]
    Encapsulation(u16),
    /// A string field is not valid UTF-8.
    #[error("{field} at byte {at} is not valid UTF-8")]
    NotUtf8 {
        /// Field being read.
        field: &'static str,
        /// Byte offset in the message.
        at: usize,
    },
    /// A value does not fit the message type.
    #[error("{0}")]
    OutOfRange(String),
}

/// A `builtin_interfaces/Time` stamp and a frame id: the ROS 2 `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header<'a> {
    /// Acquisition time in nanoseconds since the Unix epoch.
    pub stamp_ns: i64,
    /// Coordinate frame of the camera.
    pub frame_id: &'a str,
}

/// A decoded `sensor_msgs/msg/CompressedImage` (or Foxglove's equivalent), borrowing its data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct CompressedImageRef<'a> {
    /// Stamp and frame.
    pub header: Header<'a>,
    /// The free-text format field (`jpeg`, `png`, `bgr8; jpeg compressed bgr8`, ...).
    pub format: &'a str,
    /// The encoded picture.
    pub data: &'a [u8],
}

/// A decoded `sensor_msgs/msg/Image`, borrowing its pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct RawImageRef<'a> {
    /// Stamp and frame.
    pub header: Header<'a>,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding name (`rgb8`, `bgr8`, ...).
    pub encoding: &'a str,
    /// Whether multi-byte pixels are big endian.
    pub is_bigendian: bool,
    /// Bytes per row, padding included.
    pub step: u32,
    /// `step * height` bytes of pixels.
    pub data: &'a [u8],
}

/// Splits a stamp in nanoseconds into `builtin_interfaces/Time` seconds and nanoseconds.
pub(crate) fn split_stamp(stamp_ns: i64) -> Result<(i32, u32), CdrError> {
    let sec = stamp_ns.div_euclid(1_000_000_000);
    let nanosec = stamp_ns.rem_euclid(1_000_000_000) as u32;
    let sec = i32::try_from(sec).map_err(|_| {
        CdrError::OutOfRange(format!(
            "stamp {stamp_ns} ns does not fit builtin_interfaces/Time (int32 seconds)"
        ))
    })?;
    Ok((sec, nanosec))
}

/// Joins `builtin_interfaces/Time` seconds and nanoseconds into nanoseconds.
pub(crate) fn join_stamp(sec: i32, nanosec: u32) -> i64 {
    i64::from(sec) * 1_000_000_000 + i64::from(nanosec)
}

/// Reads CDR fields from one message; alignment counts from the byte after the
/// encapsulation header.
struct CdrReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    little_endian: bool,
}

const ENCAPSULATION_LEN: usize = 4;

impl<'a> CdrReader<'a> {
    fn new(bytes: &'a [u8]) -> Result<Self, CdrError> {
        if bytes.len() < ENCAPSULATION_LEN {
            return Err(CdrError::Truncated {
                field: "the encapsulation header",
                at: 0,
                len: bytes.len(),
            });
        }
        let kind = u16::from_be_bytes([bytes[0], bytes[1]]);
        // 0/1 are XCDR1 big/little endian; 6/7 are XCDR2 plain, whose layout is the same
        // for types without 8-byte members.
        let little_endian = match kind {
            0x0000 | 0x0006 => false,
            0x0001 | 0x0007 => true,
            other => return Err(CdrError::Encapsulation(other)),
        };
        Ok(Self {
            bytes,
            pos: ENCAPSULATION_LEN,
            little_endian,
        })
    }

    fn align(&mut self, n: usize) {
        let body = self.pos - ENCAPSULATION_LEN;
        self.pos += (n - body % n) % n;
    }

    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], CdrError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len());
        match end {
            Some(end) => {
                let slice = &self.bytes[self.pos..end];
                self.pos = end;
                Ok(slice)
            }
            None => Err(CdrError::Truncated {
                field,
                at: self.pos.min(self.bytes.len()),
                len: self.bytes.len(),
            }),
        }
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        self.align(4);
        let b = self.take(4, field)?;
        let b = [b[0], b[1], b[2], b[3]];
        Ok(if self.little_endian {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn i32(&mut self, field: &'static str) -> Result<i32, CdrError> {
        Ok(self.u32(field)? as i32)
    }

    fn u8(&mut self, field: &'static str) -> Result<u8, CdrError> {
        Ok(self.take(1, field)?[0])
    }

    fn string(&mut self, field: &'static str) -> Result<&'a str, CdrError> {
        let len = self.u32(field)? as usize;
        let at = self.pos;
        let raw = self.take(len, field)?;
        // The length counts the terminating NUL; some writers send 0 for an empty string.
        let text = match raw.split_last() {
            Some((0, text)) => text,
            _ => raw,
        };
        std::str::from_utf8(text).map_err(|_| CdrError::NotUtf8 { field, at })
    }

    fn byte_sequence(&mut self, field: &'static str) -> Result<&'a [u8], CdrError> {
        let len = self.u32(field)? as usize;
        self.take(len, field)
    }

    fn time(&mut self) -> Result<i64, CdrError> {
        let sec = self.i32("header.stamp.sec")?;
        let nanosec = self.u32("header.stamp.nanosec")?;
        Ok(join_stamp(sec, nanosec))
    }

    fn header(&mut self) -> Result<Header<'a>, CdrError> {
        let stamp_ns = self.time()?;
        let frame_id = self.string("header.frame_id")?;
        Ok(Header { stamp_ns, frame_id })
    }
}

/// Writes little-endian CDR with its encapsulation header.
struct CdrWriter {
    bytes: Vec<u8>,
}

impl CdrWriter {
    fn new(capacity: usize) -> Self {
        let mut bytes = Vec::with_capacity(capacity + 64);
        bytes.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
        Self { bytes }
    }

    fn align(&mut self, n: usize) {
        let body = self.bytes.len() - ENCAPSULATION_LEN;
        let pad = (n - body % n) % n;
        self.bytes.extend(std::iter::repeat_n(0u8, pad));
    }

    fn u32(&mut self, value: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&value.to_le_bytes());
    }

    fn length(&mut self, len: usize, field: &str) -> Result<(), CdrError> {
        let len = u32::try_from(len)
            .map_err(|_| CdrError::OutOfRange(format!("{field} is longer than 4 GiB")))?;
        self.u32(len);
        Ok(())
    }

    fn string(&mut self, text: &str, field: &str) -> Result<(), CdrError> {
        self.length(text.len() + 1, field)?;
        self.bytes.extend_from_slice(text.as_bytes());
        self.bytes.push(0);
        Ok(())
    }

    fn byte_sequence(&mut self, data: &[u8], field: &str) -> Result<(), CdrError> {
        self.length(data.len(), field)?;
        self.bytes.extend_from_slice(data);
        Ok(())
    }

    fn header(&mut self, stamp_ns: i64, frame_id: &str) -> Result<(), CdrError> {
        let (sec, nanosec) = split_stamp(stamp_ns)?;
        self.u32(sec as u32);
        self.u32(nanosec);
        self.string(frame_id, "header.frame_id")
    }
}

/// Serialises a `sensor_msgs/msg/CompressedImage` as little-endian CDR.
pub(crate) fn encode_compressed_image(
    stamp_ns: i64,
    frame_id: &str,
    format: &str,
    data: &[u8],
) -> Result<Vec<u8>, CdrError> {
    let mut w = CdrWriter::new(data.len() + frame_id.len() + format.len());
    w.header(stamp_ns, frame_id)?;
    w.string(format, "format")?;
    w.byte_sequence(data, "data")?;
    Ok(w.bytes)
}

/// Serialises a `sensor_msgs/msg/Image` as little-endian CDR.
pub(crate) fn encode_raw_image(image: &RawImageRef<'_>) -> Result<Vec<u8>, CdrError> {
    let mut w = CdrWriter::new(image.data.len() + image.header.frame_id.len());
    w.header(image.header.stamp_ns, image.header.frame_id)?;
    w.u32(image.height);
    w.u32(image.width);
    w.string(image.encoding, "encoding")?;
    w.bytes.push(u8::from(image.is_bigendian));
    w.u32(image.step);
    w.byte_sequence(image.data, "data")?;
    Ok(w.bytes)
}

/// Decodes a `sensor_msgs/msg/CompressedImage`.
pub(crate) fn decode_compressed_image(bytes: &[u8]) -> Result<CompressedImageRef<'_>, CdrError> {
    let mut r = CdrReader::new(bytes)?;
    let header = r.header()?;
    let format = r.string("format")?;
    let data = r.byte_sequence("data")?;
    Ok(CompressedImageRef {
        header,
        format,
        data,
    })
}

/// Decodes a `foxglove_msgs/msg/CompressedImage` (stamp, frame id, data, then format).
pub(crate) fn decode_foxglove_compressed_image(
    bytes: &[u8],
) -> Result<CompressedImageRef<'_>, CdrError> {
    let mut r = CdrReader::new(bytes)?;
    let header = r.header()?;
    let data = r.byte_sequence("data")?;
    let format = r.string("format")?;
    Ok(CompressedImageRef {
        header,
        format,
        data,
    })
}

/// Decodes a `sensor_msgs/msg/Image`.
pub(crate) fn decode_raw_image(bytes: &[u8]) -> Result<RawImageRef<'_>, CdrError> {
    let mut r = CdrReader::new(bytes)?;
    let header = r.header()?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let encoding = r.string("encoding")?;
    let is_bigendian = r.u8("is_bigendian")? != 0;
    let step = r.u32("step")?;
    let data = r.byte_sequence("data")?;
    Ok(RawImageRef {
        header,
        height,
        width,
        encoding,
        is_bigendian,
        step,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compressed_image_layout_matches_ros2() {
        let frame = "camera_color_optical_frame";
        let bytes = encode_compressed_image(
            1_700_000_000_000_000_000,
            frame,
            "jpeg",
            &[0xff, 0xd8, 0xff],
        )
        .unwrap();
        assert_eq!(&bytes[0..4], &[0, 1, 0, 0]);
        assert_eq!(&bytes[4..8], &1_700_000_000i32.to_le_bytes());
        assert_eq!(&bytes[8..12], &0u32.to_le_bytes());
        assert_eq!(&bytes[12..16], &27u32.to_le_bytes());
        assert_eq!(&bytes[16..42], frame.as_bytes());
        assert_eq!(bytes[42], 0);
        // One padding byte brings the format length to CDR offset 40 (file offset 44).
        assert_eq!(&bytes[44..48], &5u32.to_le_bytes());
        assert_eq!(&bytes[48..53], b"jpeg\0");
        assert_eq!(&bytes[56..60], &3u32.to_le_bytes());
        assert_eq!(&bytes[60..], &[0xff, 0xd8, 0xff]);
        let back = decode_compressed_image(&bytes).unwrap();
        assert_eq!(back.header.stamp_ns, 1_700_000_000_000_000_000);
        assert_eq!(back.header.frame_id, frame);
        assert_eq!(back.format, "jpeg");
        assert_eq!(back.data, &[0xff, 0xd8, 0xff]);
    }

    #[test]
    fn raw_image_round_trips_with_padding() {
        let pixels = vec![7u8; 2 * 8];
        let image = RawImageRef {
            header: Header {
                stamp_ns: 12_500_000_001,
                frame_id: "cam",
            },
            height: 2,
            width: 2,
            encoding: "rgb8",
            is_bigendian: false,
            step: 8,
            data: &pixels,
        };
        let bytes = encode_raw_image(&image).unwrap();
        assert_eq!(decode_raw_image(&bytes).unwrap(), image);
    }

    #[test]
    fn truncated_message_says_which_field() {
        let bytes = encode_compressed_image(0, "cam", "png", &[1, 2, 3, 4]).unwrap();
        let err = decode_compressed_image(&bytes[..bytes.len() - 2]).unwrap_err();
        assert!(
            matches!(err, CdrError::Truncated { field: "data", .. }),
            "{err}"
        );
        let err = decode_compressed_image(&bytes[..2]).unwrap_err();
        assert!(err.to_string().contains("encapsulation"), "{err}");
    }

    #[test]
    fn negative_stamps_split_into_time() {
        assert_eq!(split_stamp(-1).unwrap(), (-1, 999_999_999));
        assert_eq!(join_stamp(-1, 999_999_999), -1);
        assert!(split_stamp(i64::MAX).is_err());
    }

    #[test]
    fn big_endian_messages_decode() {
        let mut bytes = vec![0, 0, 0, 0];
        bytes.extend_from_slice(&5i32.to_be_bytes());
        bytes.extend_from_slice(&6u32.to_be_bytes());
        bytes.extend_from_slice(&2u32.to_be_bytes());
        bytes.extend_from_slice(b"a\0\0\0");
        bytes.extend_from_slice(&4u32.to_be_bytes());
        bytes.extend_from_slice(b"png\0");
        bytes.extend_from_slice(&1u32.to_be_bytes());
        bytes.push(9);
        let image = decode_compressed_image(&bytes).unwrap();
        assert_eq!(image.header.stamp_ns, 5_000_000_006);
        assert_eq!(image.header.frame_id, "a");
        assert_eq!(image.format, "png");
        assert_eq!(image.data, &[9]);
    }
}
