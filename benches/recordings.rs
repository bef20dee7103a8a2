//! Recording speed on one core, on a 10-minute, 10 Hz recording of 640x480 JPEG frames
//! written with souschef's default options (zstd, 1 MiB chunks):
//! - reading and decoding frames in order (goal: 200 frames/s or more);
//! - seeking to a time and getting the frame shown there (goal: under 10 ms), with the
//!   chunk cache cold, as when the labelling screen jumps across the timeline;
//! - opening the recording (summary and message indexes).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use image::RgbImage;
use image::codecs::jpeg::JpegEncoder;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use souschef::session::image::CompressedFormat;
use souschef::session::recording::{RecordingOptions, RecordingReader, RecordingWriter};

const TOPIC: &str = "/camera/color/image_raw/compressed";
const FRAMES: u64 = 10 * 60 * 10;
const PERIOD_NS: u64 = 100_000_000;
const T0: u64 = 1_700_000_000_000_000_000;
const DISTINCT: usize = 12;

/// A camera-like 640x480 picture: a lit pan with food blobs and sensor noise.
fn picture(seed: u64) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let blobs: Vec<(f32, f32, f32, [f32; 3])> = (0..40)
        .map(|_| {
            let colour = [
                rng.random_range(120.0..255.0),
                rng.random_range(80.0..230.0),
                rng.random_range(20.0..120.0),
            ];
            (
                rng.random_range(160.0..480.0),
                rng.random_range(100.0..380.0),
                rng.random_range(6.0..30.0),
                colour,
            )
        })
        .collect();
    let noise: Vec<f32> = (0..640 * 480)
        .map(|_| rng.random_range(-5.0..5.0))
        .collect();
    let image = RgbImage::from_fn(640, 480, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        let d = ((fx - 320.0).powi(2) + (fy - 240.0).powi(2)).sqrt();
        let mut px = if d < 200.0 {
            [60.0, 60.0, 65.0]
        } else {
            [170.0 - fy * 0.1, 150.0, 130.0]
        };
        for (bx, by, r, colour) in &blobs {
            if (fx - bx).powi(2) + (fy - by).powi(2) < r * r {
                px = *colour;
            }
        }
        let n = noise[(y * 640 + x) as usize];
        image::Rgb(px.map(|c| (c + n).clamp(0.0, 255.0) as u8))
    });
    let mut out = Vec::new();
    JpegEncoder::new_with_quality(&mut out, 85)
        .encode_image(&image)
        .expect("encode");
    out
}

fn write_recording(path: &Path) {
    let pictures: Vec<Vec<u8>> = (0..DISTINCT as u64).map(picture).collect();
    let mut writer = RecordingWriter::create(path, RecordingOptions::default()).expect("create");
    for i in 0..FRAMES {
        let stamp = (T0 + i * PERIOD_NS) as i64;
        let jpeg = &pictures[i as usize % DISTINCT];
        writer
            .write_image(
                TOPIC,
                stamp,
                "camera_color_optical_frame",
                CompressedFormat::Jpeg,
                jpeg,
            )
            .expect("write");
    }
    writer.finish().expect("finish");
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("ten-minutes.mcap");
    write_recording(&path);
    let reader = RecordingReader::open(&path).expect("open");
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "recording: {} frames, {:.1} MB, {} topic(s)",
        reader.message_count(),
        size as f64 / 1e6,
        reader.topics().len()
    );

    let mut group = c.benchmark_group("recording_640x480_jpeg");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(8));
    const BATCH: u64 = 100;
    group.throughput(Throughput::Elements(BATCH));
    let mut start = 0u64;
    group.bench_function("read_and_decode_100_frames", |b| {
        b.iter(|| {
            let from = T0 + start * PERIOD_NS;
            start = (start + BATCH) % (FRAMES - BATCH);
            for frame in reader
                .frames(TOPIC, from..from + BATCH * PERIOD_NS)
                .expect("topic")
            {
                let rgb = frame.expect("frame").decode().expect("decode");
                black_box(rgb);
            }
        })
    });
    group.bench_function("read_100_frames_without_decoding", |b| {
        b.iter(|| {
            let from = T0 + start * PERIOD_NS;
            start = (start + BATCH) % (FRAMES - BATCH);
            for frame in reader
                .frames(TOPIC, from..from + BATCH * PERIOD_NS)
                .expect("topic")
            {
                black_box(frame.expect("frame"));
            }
        })
    });
    group.finish();

    let mut group = c.benchmark_group("recording_seek_10min_10hz");
    group.sample_size(50);
    group.measurement_time(Duration::from_secs(6));
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // The reader's chunk cache holds 4 of the file's chunks: random times across 10
    // minutes miss it almost always, so each seek reads and decompresses a chunk.
    group.bench_function("seek_random_time", |b| {
        b.iter(|| {
            let at = T0 + rng.random_range(0..FRAMES * PERIOD_NS);
            black_box(reader.frame_at(TOPIC, at).expect("seek").expect("frame"))
        })
    });
    group.bench_function("seek_random_time_and_decode", |b| {
        b.iter(|| {
            let at = T0 + rng.random_range(0..FRAMES * PERIOD_NS);
            let frame = reader.frame_at(TOPIC, at).expect("seek").expect("frame");
            black_box(frame.decode().expect("decode"))
        })
    });
    group.bench_function("open_recording", |b| {
        b.iter(|| black_box(RecordingReader::open(&path).expect("open")))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
