//! Foxglove's `foxglove.CompressedImage`, as Foxglove's SDKs write it into MCAP: protobuf
//! (`timestamp = 1`, `data = 2`, `format = 3`, `frame_id = 4`) or JSON (`timestamp` as
//! `{sec, nsec}`, `data` in base64). Only what a camera frame needs is read; other fields
//! are skipped.

use base64::Engine;

/// A decoded `foxglove.CompressedImage`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FoxgloveImage {
    /// `timestamp` in nanoseconds since the Unix epoch.
    pub stamp_ns: i64,
    /// `frame_id`.
    pub frame_id: String,
    /// `format` (`jpeg`, `png`, ...).
    pub format: String,
    /// The encoded picture.
    pub data: Vec<u8>,
}

/// Why a message is not a `foxglove.CompressedImage` souschef can read; byte positions
/// count from the start of the (sub)message being read.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FoxgloveError {
    #[error("protobuf varint cut short at byte {at}")]
    VarintCutShort { at: usize },
    #[error("protobuf varint too long at byte {at}")]
    VarintTooLong { at: usize },
    #[error("protobuf field {number} cut short")]
    FieldCutShort { number: u64 },
    #[error("protobuf field {number} runs past the message")]
    FieldPastEnd { number: u64 },
    #[error("protobuf wire type {wire} is not supported")]
    WireType { wire: u64 },
    #[error("{field} is not UTF-8")]
    NotUtf8 { field: &'static str },
    #[error("timestamp out of range")]
    TimestampOutOfRange,
    /// The JSON form does not parse, or lacks `data`.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error("data is not base64: {0}")]
    Base64(#[source] base64::DecodeError),
}

/// Reads one protobuf varint.
fn varint(bytes: &[u8], pos: &mut usize) -> Result<u64, FoxgloveError> {
    let mut value = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *bytes
            .get(*pos)
            .ok_or(FoxgloveError::VarintCutShort { at: *pos })?;
        *pos += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Ok(value);
        }
    }
    Err(FoxgloveError::VarintTooLong { at: *pos })
}

/// Splits a protobuf message into (field number, wire type, varint value or bytes).
fn fields(bytes: &[u8]) -> Result<Vec<(u64, Field<'_>)>, FoxgloveError> {
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        let key = varint(bytes, &mut pos)?;
        let (number, wire) = (key >> 3, key & 7);
        let field = match wire {
            0 => Field::Varint(varint(bytes, &mut pos)?),
            1 | 5 => {
                let len = if wire == 1 { 8 } else { 4 };
                pos += len;
                if pos > bytes.len() {
                    return Err(FoxgloveError::FieldCutShort { number });
                }
                Field::Fixed
            }
            2 => {
                // A length beyond usize runs past any message in memory too.
                let end = usize::try_from(varint(bytes, &mut pos)?)
                    .ok()
                    .and_then(|len| pos.checked_add(len))
                    .filter(|&end| end <= bytes.len())
                    .ok_or(FoxgloveError::FieldPastEnd { number })?;
                let slice = &bytes[pos..end];
                pos = end;
                Field::Bytes(slice)
            }
            wire => return Err(FoxgloveError::WireType { wire }),
        };
        out.push((number, field));
    }
    Ok(out)
}

enum Field<'a> {
    Varint(u64),
    Fixed,
    Bytes(&'a [u8]),
}

/// Decodes a protobuf `foxglove.CompressedImage`.
pub(crate) fn decode_protobuf(bytes: &[u8]) -> Result<FoxgloveImage, FoxgloveError> {
    let mut image = FoxgloveImage {
        stamp_ns: 0,
        frame_id: String::new(),
        format: String::new(),
        data: Vec::new(),
    };
    let text = |b: &[u8], field: &'static str| {
        String::from_utf8(b.to_vec()).map_err(|_| FoxgloveError::NotUtf8 { field })
    };
    for (number, field) in fields(bytes)? {
        match (number, field) {
            (1, Field::Bytes(timestamp)) => {
                let (mut seconds, mut nanos) = (0i64, 0i64);
                for (n, f) in fields(timestamp)? {
                    match (n, f) {
                        (1, Field::Varint(v)) => seconds = v as i64,
                        (2, Field::Varint(v)) => nanos = i64::from(v as i32),
                        _ => {}
                    }
                }
                image.stamp_ns = seconds
                    .checked_mul(1_000_000_000)
                    .and_then(|s| s.checked_add(nanos))
                    .ok_or(FoxgloveError::TimestampOutOfRange)?;
            }
            (2, Field::Bytes(data)) => image.data = data.to_vec(),
            (3, Field::Bytes(format)) => image.format = text(format, "format")?,
            (4, Field::Bytes(frame_id)) => image.frame_id = text(frame_id, "frame_id")?,
            _ => {}
        }
    }
    Ok(image)
}

#[derive(serde::Deserialize)]
struct JsonTime {
    #[serde(default)]
    sec: i64,
    #[serde(default)]
    nsec: i64,
}

#[derive(serde::Deserialize)]
struct JsonImage {
    timestamp: Option<JsonTime>,
    #[serde(default)]
    frame_id: String,
    #[serde(default)]
    format: String,
    data: String,
}

/// Decodes a JSON `foxglove.CompressedImage`.
pub(crate) fn decode_json(bytes: &[u8]) -> Result<FoxgloveImage, FoxgloveError> {
    let image: JsonImage = serde_json::from_slice(bytes)?;
    let data = base64::engine::general_purpose::STANDARD
        .decode(image.data.as_bytes())
        .map_err(FoxgloveError::Base64)?;
    let stamp_ns = image
        .timestamp
        .map_or(Some(0), |t| {
            t.sec.checked_mul(1_000_000_000)?.checked_add(t.nsec)
        })
        .ok_or(FoxgloveError::TimestampOutOfRange)?;
    Ok(FoxgloveImage {
        stamp_ns,
        frame_id: image.frame_id,
        format: image.format,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Protobuf bytes for a CompressedImage, built field by field.
    fn protobuf_image(
        seconds: u64,
        nanos: u64,
        frame_id: &str,
        format: &str,
        data: &[u8],
    ) -> Vec<u8> {
        fn put_varint(out: &mut Vec<u8>, mut v: u64) {
            while v >= 0x80 {
                out.push((v as u8) | 0x80);
                v >>= 7;
            }
            out.push(v as u8);
        }
        fn put_bytes(out: &mut Vec<u8>, number: u64, bytes: &[u8]) {
            put_varint(out, number << 3 | 2);
            put_varint(out, bytes.len() as u64);
            out.extend_from_slice(bytes);
        }
        let mut timestamp = Vec::new();
        put_varint(&mut timestamp, 1 << 3);
        put_varint(&mut timestamp, seconds);
        put_varint(&mut timestamp, 2 << 3);
        put_varint(&mut timestamp, nanos);
        let mut out = Vec::new();
        put_bytes(&mut out, 1, &timestamp);
        put_bytes(&mut out, 4, frame_id.as_bytes());
        put_bytes(&mut out, 2, data);
        put_bytes(&mut out, 3, format.as_bytes());
        // An unknown varint field (message_id-like) is skipped.
        put_varint(&mut out, 100 << 3);
        put_varint(&mut out, 7);
        out
    }

    #[test]
    fn protobuf_images_decode() {
        let bytes = protobuf_image(1_700_000_000, 250, "cam", "jpeg", &[0xff, 0xd8, 0xff, 1]);
        let image = decode_protobuf(&bytes).unwrap();
        assert_eq!(image.stamp_ns, 1_700_000_000_000_000_250);
        assert_eq!(image.frame_id, "cam");
        assert_eq!(image.format, "jpeg");
        assert_eq!(image.data, vec![0xff, 0xd8, 0xff, 1]);
        // Cut inside the picture's bytes: the error names their field.
        assert!(
            matches!(
                decode_protobuf(&bytes[..bytes.len() - 12]),
                Err(FoxgloveError::FieldPastEnd { number: 2 })
            ),
            "{:?}",
            decode_protobuf(&bytes[..bytes.len() - 12])
        );
    }

    #[test]
    fn json_images_decode() {
        let json = br#"{"timestamp":{"sec":3,"nsec":4},"frame_id":"cam","format":"png","data":"iVBORw=="}"#;
        let image = decode_json(json).unwrap();
        assert_eq!(image.stamp_ns, 3_000_000_004);
        assert_eq!(image.data, vec![0x89, b'P', b'N', b'G']);
        let err = decode_json(br#"{"data":"***"}"#).unwrap_err();
        assert!(matches!(err, FoxgloveError::Base64(_)), "{err}");
        assert!(err.to_string().contains("base64"), "{err}");
    }
}
