//! Recordings: writing, reading, seeking, damaged files, labels metadata, and conformance
//! with the Python MCAP packages in both directions.

use crate::session_common;

use std::collections::BTreeMap;
use std::path::Path;

use souschef::session::image::{CompressedFormat, EncodedImage, RawEncoding};
use souschef::session::labels::{Label, LabelSource};
use souschef::session::recording::{
    ChunkCompression, RecordingOptions, RecordingReader, RecordingWriter, rewrite_labels,
};

const TOPIC: &str = "/camera/color/image_raw/compressed";
const T0: i64 = 1_700_000_000_000_000_000;

/// Writes `n` frames at 10 Hz; even frames JPEG, odd frames PNG.
fn write_recording(path: &Path, n: usize, options: RecordingOptions) -> Vec<Vec<u8>> {
    let mut writer = RecordingWriter::create(path, options).unwrap();
    let mut frames = Vec::new();
    for i in 0..n {
        let (format, bytes) = if i % 2 == 0 {
            (
                CompressedFormat::Jpeg,
                session_common::jpeg(32, 24, i as u8),
            )
        } else {
            (CompressedFormat::Png, session_common::png(32, 24, i as u8))
        };
        writer
            .write_image(TOPIC, T0 + i as i64 * 100_000_000, "cam", format, &bytes)
            .unwrap();
        frames.push(bytes);
    }
    writer.finish().unwrap();
    frames
}

fn small_chunks() -> RecordingOptions {
    RecordingOptions {
        compression: ChunkCompression::Zstd,
        chunk_size: 4096,
    }
}

#[test]
fn written_frames_read_back_in_order_with_their_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    let frames = write_recording(&path, 30, small_chunks());
    assert!(!dir.path().join("take.mcap.partial").exists());
    let reader = RecordingReader::open(&path).unwrap();
    assert!(reader.warnings().is_empty(), "{:?}", reader.warnings());
    assert!(reader.written_by_souschef());
    assert_eq!(reader.profile(), "ros2");
    let topics = reader.topics();
    assert_eq!(topics.len(), 1);
    assert_eq!(topics[0].name, TOPIC);
    assert_eq!(topics[0].schema, "sensor_msgs/msg/CompressedImage");
    assert_eq!(topics[0].schema_encoding, "ros2msg");
    assert_eq!(topics[0].message_encoding, "cdr");
    assert_eq!(topics[0].message_count, 30);
    assert_eq!(topics[0].start_ns, Some(T0 as u64));
    assert_eq!(topics[0].end_ns, Some(T0 as u64 + 29 * 100_000_000));
    let read: Vec<_> = reader
        .frames(TOPIC, ..)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(read.len(), 30);
    for (i, frame) in read.iter().enumerate() {
        assert_eq!(frame.stamp_ns, T0 + i as i64 * 100_000_000);
        assert_eq!(frame.log_time_ns, frame.stamp_ns as u64);
        assert_eq!(frame.frame_id, "cam");
        let expected_format = if i % 2 == 0 {
            CompressedFormat::Jpeg
        } else {
            CompressedFormat::Png
        };
        assert_eq!(
            frame.image,
            EncodedImage::Compressed {
                format: expected_format,
                data: frames[i].clone()
            }
        );
        let rgb = frame.decode().unwrap();
        assert_eq!((rgb.width(), rgb.height()), (32, 24));
    }
}

#[test]
fn windows_and_seeks_find_the_right_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    write_recording(&path, 50, small_chunks());
    let reader = RecordingReader::open(&path).unwrap();
    let t = |i: u64| T0 as u64 + i * 100_000_000;
    // [1.2 s, 1.5 s) holds frames 12, 13, 14.
    let window: Vec<u64> = reader
        .frames(TOPIC, t(12)..t(15))
        .unwrap()
        .map(|f| f.unwrap().log_time_ns)
        .collect();
    assert_eq!(window, vec![t(12), t(13), t(14)]);
    let inclusive = reader.frames(TOPIC, t(12)..=t(15)).unwrap().count();
    assert_eq!(inclusive, 4);
    // Between frames, a seek shows the last frame logged before.
    let at = reader.frame_at(TOPIC, t(33) + 50_000_000).unwrap().unwrap();
    assert_eq!(at.log_time_ns, t(33));
    let at = reader.frame_at(TOPIC, t(40)).unwrap().unwrap();
    assert_eq!(at.log_time_ns, t(40));
    let before_start = reader.frame_at(TOPIC, 0).unwrap().unwrap();
    assert_eq!(before_start.log_time_ns, t(0));
    let after_end = reader.frame_at(TOPIC, u64::MAX).unwrap().unwrap();
    assert_eq!(after_end.log_time_ns, t(49));
    let times = reader.frame_times(TOPIC).unwrap();
    assert_eq!(times.len(), 50);
    assert!(times.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn lz4_and_raw_images_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("raw.mcap");
    let options = RecordingOptions {
        compression: ChunkCompression::Lz4,
        chunk_size: 2048,
    };
    let mut writer = RecordingWriter::create(&path, options).unwrap();
    let pixels: Vec<u8> = (0..4 * 3 * 3).map(|i| i as u8).collect();
    for i in 0..5 {
        writer
            .write_raw_image("/raw", T0 + i, "cam", RawEncoding::Bgr8, 4, 3, &pixels)
            .unwrap();
    }
    let err = writer
        .write_raw_image("/raw", T0, "cam", RawEncoding::Bgr8, 4, 3, &pixels[..5])
        .unwrap_err();
    assert!(err.to_string().contains("needs 36 bytes, got 5"), "{err}");
    let err = writer
        .write_image("/raw", T0, "cam", CompressedFormat::Jpeg, &[0xff])
        .unwrap_err();
    assert!(err.to_string().contains("already carries"), "{err}");
    writer.finish().unwrap();
    let reader = RecordingReader::open(&path).unwrap();
    let frames: Vec<_> = reader
        .frames("/raw", ..)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(frames.len(), 5);
    let rgb = frames[0].decode().unwrap();
    assert_eq!(rgb.get_pixel(0, 0).0, [2, 1, 0]);
    assert_eq!(rgb.get_pixel(3, 2).0, [35, 34, 33]);
}

#[test]
fn truncated_files_read_up_to_the_damage() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    write_recording(&path, 40, small_chunks());
    let bytes = std::fs::read(&path).unwrap();
    let mut previous = 0;
    for fraction in [0.15, 0.4, 0.7, 0.95, 0.999] {
        let cut = (bytes.len() as f64 * fraction) as usize;
        let cut_path = dir.path().join(format!("cut-{cut}.mcap"));
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let reader = RecordingReader::open(&cut_path).unwrap();
        assert!(!reader.warnings().is_empty(), "cut at {cut}: no warning");
        let warning = reader
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect::<Vec<_>>()
            .join("; ");
        assert!(warning.contains("at byte"), "{warning}");
        let frames: Vec<_> = match reader.frames(TOPIC, ..) {
            Ok(frames) => frames.map(Result::unwrap).collect(),
            Err(_) => Vec::new(),
        };
        assert!(frames.len() <= 40);
        assert!(
            frames.len() >= previous,
            "cutting later must not lose frames"
        );
        // Whatever was read is a prefix of the recording.
        for (i, frame) in frames.iter().enumerate() {
            assert_eq!(frame.stamp_ns, T0 + i as i64 * 100_000_000);
        }
        previous = frames.len();
    }
    assert!(
        previous >= 30,
        "a file cut in its summary keeps most frames, got {previous}"
    );
    // A file cut inside its magic bytes is not an MCAP file.
    std::fs::write(dir.path().join("tiny.mcap"), &bytes[..5]).unwrap();
    let err = RecordingReader::open(dir.path().join("tiny.mcap")).unwrap_err();
    assert!(err.to_string().contains("not an MCAP file"), "{err}");
}

#[test]
fn a_bad_chunk_crc_skips_that_chunk_only() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    let options = RecordingOptions {
        compression: ChunkCompression::None,
        chunk_size: 4096,
    };
    let frames = write_recording(&path, 20, options);
    let mut bytes = std::fs::read(&path).unwrap();
    // Corrupt one byte inside the data of the third frame (uncompressed chunks hold the
    // frame bytes verbatim).
    let needle = &frames[2][40..72];
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .unwrap();
    bytes[at + 3] ^= 0xff;
    std::fs::write(&path, &bytes).unwrap();
    let reader = RecordingReader::open(&path).unwrap();
    let results: Vec<_> = reader.frames(TOPIC, ..).unwrap().collect();
    let errors: Vec<String> = results
        .iter()
        .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
        .collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("CRC"), "{}", errors[0]);
    assert!(errors[0].contains("chunk at byte"), "{}", errors[0]);
    let good = results.iter().filter(|r| r.is_ok()).count();
    assert!(good > 0 && good < 20, "{good} good frames");
    assert!(!reader.verify().is_empty());
    // The same damage found by a record-by-record scan when the summary is gone too.
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() - 30]).unwrap();
    let reader = RecordingReader::open(&cut).unwrap();
    let warnings = reader
        .warnings()
        .iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>();
    assert!(warnings.iter().any(|w| w.contains("CRC")), "{warnings:?}");
    assert_eq!(
        reader
            .frames(TOPIC, ..)
            .unwrap()
            .filter(|r| r.is_ok())
            .count(),
        good
    );
}

#[test]
fn unsupported_and_unknown_topics_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mixed.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut writer = mcap::Writer::new(file).unwrap();
    let schema = writer
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        .unwrap();
    let channel = writer
        .add_channel(schema, "/chatter", "cdr", &BTreeMap::new())
        .unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 0,
        log_time: 5,
        publish_time: 5,
    };
    writer
        .write_to_known_channel(&header, &[0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0])
        .unwrap();
    writer.finish().unwrap();
    drop(writer);
    let reader = RecordingReader::open(&path).unwrap();
    let topics = reader.topics();
    assert_eq!(topics[0].message_count, 1);
    assert!(!topics[0].is_image);
    let err = reader.frames("/chatter", ..).err().unwrap();
    assert!(
        err.to_string().contains("schema `std_msgs/msg/String`"),
        "{err}"
    );
    let err = reader.frame_at("/nope", 0).unwrap_err();
    assert!(
        err.to_string()
            .contains("no topic `/nope` (topics: /chatter)"),
        "{err}"
    );
}

fn label(state: &str, at_s: f64) -> Label {
    Label {
        recording: "take.mcap".into(),
        topic: TOPIC.into(),
        state: state.into(),
        at_s,
        stamp_ns: T0 as u64 + (at_s * 1e9) as u64,
        source: LabelSource::Operator,
        created_at: chrono::DateTime::parse_from_rfc3339("2026-03-04T05:06:07Z")
            .unwrap()
            .with_timezone(&chrono::Utc),
    }
}

#[test]
fn labels_are_mirrored_and_rewritten_in_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    let mut writer = RecordingWriter::create(&path, small_chunks()).unwrap();
    for i in 0..10 {
        let bytes = session_common::jpeg(16, 16, i);
        writer
            .write_image(
                TOPIC,
                T0 + i64::from(i) * 100_000_000,
                "cam",
                CompressedFormat::Jpeg,
                &bytes,
            )
            .unwrap();
    }
    writer.set_labels(&[label("melted-butter", 0.4)]).unwrap();
    writer.finish().unwrap();
    let reader = RecordingReader::open(&path).unwrap();
    assert_eq!(reader.labels().unwrap(), vec![label("melted-butter", 0.4)]);
    drop(reader);
    let labels = vec![label("melted-butter", 0.4), label("cooked-egg", 0.8)];
    rewrite_labels(&path, &labels).unwrap();
    let reader = RecordingReader::open(&path).unwrap();
    assert!(reader.warnings().is_empty());
    assert_eq!(reader.labels().unwrap(), labels);
    assert_eq!(reader.frames(TOPIC, ..).unwrap().count(), 10);
    assert!(!dir.path().join("take.mcap.partial").exists());
}

#[test]
fn bags_written_by_mcap_ros2_read_here() {
    if !session_common::python_peer() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foreign.mcap");
    let expected = session_common::run_script(&["write-mcap-ros2", path.to_str().unwrap()]);
    check_foreign_bag(&path, &expected);
    // The foreign file is not souschef's: labels are not written into it.
    let err = rewrite_labels(&path, &[]).unwrap_err();
    assert!(err.to_string().contains("not souschef"), "{err}");
}

#[test]
fn bags_written_by_rosbags_read_here() {
    if !session_common::python_peer() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let expected = session_common::run_script(&["write-rosbags", bag.to_str().unwrap()]);
    let file = std::fs::read_dir(&bag)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .expect("rosbags writes an .mcap file");
    check_foreign_bag(&file, &expected);
}

fn check_foreign_bag(path: &Path, expected: &serde_json::Value) {
    let reader = RecordingReader::open(path).unwrap();
    assert!(reader.warnings().is_empty(), "{:?}", reader.warnings());
    let expected = expected.as_array().unwrap();
    for topic in [TOPIC, "/camera/color/image_raw"] {
        let wanted: Vec<&serde_json::Value> =
            expected.iter().filter(|e| e["topic"] == topic).collect();
        if wanted.is_empty() {
            continue;
        }
        let info = reader
            .topics()
            .into_iter()
            .find(|t| t.name == topic)
            .unwrap();
        assert_eq!(info.message_count, wanted.len() as u64, "{topic}");
        let frames: Vec<_> = reader
            .frames(topic, ..)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(frames.len(), wanted.len(), "{topic}");
        for (frame, want) in frames.iter().zip(wanted) {
            let stamp =
                want["sec"].as_i64().unwrap() * 1_000_000_000 + want["nanosec"].as_i64().unwrap();
            assert_eq!(frame.stamp_ns, stamp);
            assert_eq!(frame.log_time_ns, want["log_time"].as_u64().unwrap());
            assert_eq!(frame.frame_id, want["frame_id"].as_str().unwrap());
            match &frame.image {
                EncodedImage::Compressed { format, data } => {
                    assert_eq!(*format, CompressedFormat::Jpeg);
                    assert_eq!(data.len() as u64, want["data_len"].as_u64().unwrap());
                    assert_eq!(
                        session_common::sha256(data),
                        want["data_sha256"].as_str().unwrap()
                    );
                }
                EncodedImage::Raw {
                    encoding,
                    width,
                    height,
                    step,
                    data,
                } => {
                    assert_eq!(encoding.as_str(), want["encoding"].as_str().unwrap());
                    assert_eq!(u64::from(*width), want["width"].as_u64().unwrap());
                    assert_eq!(u64::from(*height), want["height"].as_u64().unwrap());
                    assert_eq!(u64::from(*step), want["step"].as_u64().unwrap());
                    assert_eq!(
                        session_common::sha256(data),
                        want["data_sha256"].as_str().unwrap()
                    );
                    assert_eq!(frame.decode().unwrap().dimensions(), (*width, *height));
                }
            }
        }
    }
    let middle = reader.frame_times(TOPIC).unwrap()[12];
    assert_eq!(
        reader
            .frame_at(TOPIC, middle + 1)
            .unwrap()
            .unwrap()
            .log_time_ns,
        middle
    );
}

#[test]
fn recordings_written_here_read_in_mcap_ros2() {
    if !session_common::python_peer() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    let mut writer = RecordingWriter::create(&path, small_chunks()).unwrap();
    let mut written = Vec::new();
    for i in 0..12u8 {
        let bytes = session_common::jpeg(24, 16, i);
        let stamp = T0 + i64::from(i) * 100_000_000 + 17;
        writer
            .write_image_logged(
                TOPIC,
                stamp as u64 + 3_000,
                stamp,
                "camera_color_optical_frame",
                CompressedFormat::Jpeg,
                &bytes,
            )
            .unwrap();
        written.push((stamp, bytes));
    }
    let pixels: Vec<u8> = (0..6 * 2 * 4).map(|i| i as u8).collect();
    writer
        .write_raw_image("/raw", T0, "raw", RawEncoding::Bgra8, 6, 2, &pixels)
        .unwrap();
    let labels = vec![label("melted-butter", 0.5)];
    writer.set_labels(&labels).unwrap();
    writer.finish().unwrap();

    let seen = session_common::run_script(&["read", path.to_str().unwrap()]);
    assert_eq!(seen["profile"], "ros2");
    assert!(seen["library"].as_str().unwrap().starts_with("souschef"));
    assert!(
        seen["chunks"].as_u64().unwrap() > 1,
        "several chunks: {}",
        seen["chunks"]
    );
    assert_eq!(seen["compressions"], serde_json::json!(["zstd"]));
    let messages = seen["messages"].as_array().unwrap();
    let compressed: Vec<_> = messages.iter().filter(|m| m["topic"] == TOPIC).collect();
    assert_eq!(compressed.len(), written.len());
    for (message, (stamp, bytes)) in compressed.iter().zip(&written) {
        assert_eq!(message["schema"], "sensor_msgs/msg/CompressedImage");
        let got =
            message["sec"].as_i64().unwrap() * 1_000_000_000 + message["nanosec"].as_i64().unwrap();
        assert_eq!(got, *stamp);
        assert_eq!(message["log_time"].as_u64().unwrap(), *stamp as u64 + 3_000);
        assert_eq!(message["frame_id"], "camera_color_optical_frame");
        assert_eq!(message["format"], "jpeg");
        assert_eq!(message["data_len"].as_u64().unwrap(), bytes.len() as u64);
        assert_eq!(
            message["data_sha256"].as_str().unwrap(),
            session_common::sha256(bytes)
        );
    }
    let raw: Vec<_> = messages.iter().filter(|m| m["topic"] == "/raw").collect();
    assert_eq!(raw.len(), 1);
    assert_eq!(raw[0]["encoding"], "bgra8");
    assert_eq!(raw[0]["width"], 6);
    assert_eq!(raw[0]["step"], 24);
    assert_eq!(
        raw[0]["data_sha256"].as_str().unwrap(),
        session_common::sha256(&pixels)
    );
    let mirrored = seen["metadata"]["souschef.labels"]["labels"]
        .as_str()
        .unwrap();
    let back: Vec<Label> = serde_json::from_str(mirrored).unwrap();
    assert_eq!(back, labels);
}

/// Protobuf bytes of a `foxglove.CompressedImage`, field by field.
fn foxglove_protobuf(seconds: u64, nanos: u64, frame_id: &str, data: &[u8]) -> Vec<u8> {
    fn varint(out: &mut Vec<u8>, mut v: u64) {
        while v >= 0x80 {
            out.push((v as u8) | 0x80);
            v >>= 7;
        }
        out.push(v as u8);
    }
    fn bytes(out: &mut Vec<u8>, number: u64, value: &[u8]) {
        varint(out, (number << 3) | 2);
        varint(out, value.len() as u64);
        out.extend_from_slice(value);
    }
    let mut timestamp = Vec::new();
    varint(&mut timestamp, 1 << 3);
    varint(&mut timestamp, seconds);
    varint(&mut timestamp, 2 << 3);
    varint(&mut timestamp, nanos);
    let mut out = Vec::new();
    bytes(&mut out, 1, &timestamp);
    bytes(&mut out, 2, data);
    bytes(&mut out, 3, b"jpeg");
    bytes(&mut out, 4, frame_id.as_bytes());
    out
}

#[test]
fn foxglove_compressed_images_read_in_protobuf_and_json() {
    use base64::Engine;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foxglove.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut writer = mcap::Writer::new(file).unwrap();
    let proto = writer
        .add_schema("foxglove.CompressedImage", "protobuf", b"descriptor")
        .unwrap();
    let json = writer
        .add_schema("foxglove.CompressedImage", "jsonschema", b"{}")
        .unwrap();
    let proto_channel = writer
        .add_channel(proto, "/fg/proto", "protobuf", &BTreeMap::new())
        .unwrap();
    let json_channel = writer
        .add_channel(json, "/fg/json", "json", &BTreeMap::new())
        .unwrap();
    let jpeg = session_common::jpeg(20, 10, 3);
    for i in 0..3u64 {
        let header = |channel_id| mcap::records::MessageHeader {
            channel_id,
            sequence: i as u32,
            log_time: 1_000 + i,
            publish_time: 1_000 + i,
        };
        let body = foxglove_protobuf(1_700_000_000 + i, 5, "fg", &jpeg);
        writer
            .write_to_known_channel(&header(proto_channel), &body)
            .unwrap();
        let body = serde_json::json!({
            "timestamp": {"sec": 1_700_000_000 + i, "nsec": 5},
            "frame_id": "fg",
            "format": "jpeg",
            "data": base64::engine::general_purpose::STANDARD.encode(&jpeg),
        });
        writer
            .write_to_known_channel(&header(json_channel), body.to_string().as_bytes())
            .unwrap();
    }
    writer.finish().unwrap();
    drop(writer);
    let reader = RecordingReader::open(&path).unwrap();
    for topic in ["/fg/proto", "/fg/json"] {
        let frames: Vec<_> = reader
            .frames(topic, ..)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(frames.len(), 3, "{topic}");
        for (i, frame) in frames.iter().enumerate() {
            assert_eq!(
                frame.stamp_ns,
                (1_700_000_000 + i as i64) * 1_000_000_000 + 5
            );
            assert_eq!(frame.frame_id, "fg");
            assert_eq!(
                frame.image,
                EncodedImage::Compressed {
                    format: CompressedFormat::Jpeg,
                    data: jpeg.clone()
                }
            );
        }
    }
}
