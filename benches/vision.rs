//! Recogniser speed, side by side in one run: the builtin encoder, the CLIP ViT-B/32
//! image tower (exact architecture, random weights) in fp32 and dynamically quantised
//! int8 through ort, Python onnxruntime's own time on the same model and threads, and
//! probe training on 3600 cached embeddings. The ceiling line times ViT-B/32's
//! matrix products alone, one operator at a time at Python onnxruntime's best speed:
//! no runtime runs the whole model faster, whatever surrounds it. Each line gives the
//! ratios the recogniser is held to: end to end (JPEG decode, crop, resize and
//! normalise, model, probe and detector) over the encoder alone as time, and for CLIP
//! end to end over Python onnxruntime's model alone (the same .onnx file, intra-op
//! threads and batch) as throughput. The models are
//! generated into the target directory on first use (Python with `onnx` and numpy).
//! Run once, niced: `nice cargo bench --bench vision`. `VISION_BENCH_THREADS` (default
//! 2) sets the intra-op threads, `VISION_BENCH_FRAMES` (default 120) the CLIP frames,
//! `VISION_BENCH_ROUNDS` (default 3) the alternating rounds of each CLIP measurement.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use souschef::vision::bench::{self, BenchReport};
use souschef::vision::dataset::{LabelledTimeline, TrainingSet};
use souschef::vision::encoder::{BuiltinEncoder, ClipEncoder, ClipOptions, Encoder};
use souschef::vision::probe::{Probe, ProbeMeta, ProbeOptions};
use souschef::vision::{CropKind, GazingArea};

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/make_onnx_encoders.py")
}

/// The model `kind` in the target directory, generated if missing.
fn model(kind: &str) -> Option<PathBuf> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let dir = target.join("vision-bench");
    std::fs::create_dir_all(&dir).ok()?;
    let path = dir.join(format!("{kind}.onnx"));
    if !path.exists() {
        eprintln!("generating {} ...", path.display());
        let ok = Command::new("nice")
            .arg("python3")
            .arg(script())
            .arg(kind)
            .arg(&path)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("note: cannot generate {kind} (needs python3 with onnx and numpy)");
            return None;
        }
    }
    Some(path)
}

/// Python onnxruntime's own milliseconds per image.
fn python_ms(model: &Path, threads: usize, batch: usize, runs: usize) -> Option<f64> {
    let out = Command::new("python3")
        .arg(script())
        .arg("bench")
        .arg(model)
        .arg(threads.to_string())
        .arg(batch.to_string())
        .arg(runs.to_string())
        .output()
        .ok()?;
    String::from_utf8(out.stdout).ok()?.trim().parse().ok()
}

/// Milliseconds per image of ViT-B/32's matrix products alone at onnxruntime's best
/// speed: `(fp32, int8)`.
fn ceiling_ms(threads: usize, batch: usize, runs: usize) -> Option<(f64, f64)> {
    let out = Command::new("python3")
        .arg(script())
        .arg("ceiling")
        .arg(threads.to_string())
        .arg(batch.to_string())
        .arg(runs.to_string())
        .output()
        .ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    let mut values = text.split_whitespace().map(|v| v.parse::<f64>().ok());
    Some((values.next()??, values.next()??))
}

/// ort's own milliseconds per image: the model run alone on preprocessed input.
fn ort_ms(enc: &mut ClipEncoder, batch: usize, runs: usize) -> f64 {
    let pixels = vec![0.1f32; batch * 3 * 224 * 224];
    let _ = enc.run_preprocessed(&pixels, batch);
    let start = Instant::now();
    for _ in 0..runs {
        let _ = enc.run_preprocessed(&pixels, batch);
    }
    start.elapsed().as_secs_f64() * 1e3 / (runs * batch) as f64
}

fn line(name: &str, r: &BenchReport) {
    let per = |d: std::time::Duration| d.as_secs_f64() * 1e3 / r.frames.max(1) as f64;
    let split = match r.model {
        Some(model) => format!(
            "decode {:.2} ms, preprocess {:.2} ms, model {:.2} ms per frame",
            per(r.decode),
            per(r.encode.saturating_sub(model)),
            per(model)
        ),
        None => format!(
            "decode {:.2} ms, encode {:.2} ms per frame",
            per(r.decode),
            per(r.encode)
        ),
    };
    println!(
        "{name:<28} end to end {:>8.1} frames/s   encoder {:>8.1} frames/s   ({split})",
        r.fps(),
        r.encoder_fps(),
    );
    println!(
        "{:<28} end to end / encoder alone = {:.2}x of the time (aim <= 1.5)",
        "",
        r.total.as_secs_f64() / r.encode.as_secs_f64().max(1e-12)
    );
}

fn clip(kind: &str, jpegs: &[Vec<u8>], gaze: &GazingArea, threads: usize, frames: usize) {
    let Some(path) = model(kind) else { return };
    let library = std::env::var_os("ORT_DYLIB_PATH").map(PathBuf::from);
    if library.is_none() {
        eprintln!("note: ORT_DYLIB_PATH is not set; skipping {kind}");
        return;
    }
    let batch = 8;
    let options = ClipOptions {
        library,
        intra_threads: threads,
        max_batch: batch,
        spinning: false,
    };
    let mut enc = match ClipEncoder::open(&path, &options) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("note: {kind}: {e}");
            return;
        }
    };
    let _ = bench::run(&mut enc, jpegs, Some(gaze), batch, batch);
    // End to end, ort alone and Python alone take turns, `VISION_BENCH_ROUNDS` times,
    // and each keeps its best round: load from other work on the machine then slows
    // all three alike instead of whichever ran at the time.
    let rounds = env_usize("VISION_BENCH_ROUNDS", 3).max(1);
    let runs = (frames / batch).max(2);
    let mut report: Option<BenchReport> = None;
    let (mut ours, mut python) = (f64::INFINITY, None::<f64>);
    for _ in 0..rounds {
        match bench::run(&mut enc, jpegs, Some(gaze), frames, batch) {
            Ok(r) => {
                if report.as_ref().is_none_or(|best| r.total < best.total) {
                    report = Some(r);
                }
            }
            Err(e) => {
                eprintln!("note: {kind}: {e}");
                return;
            }
        }
        ours = ours.min(ort_ms(&mut enc, batch, runs));
        if let Some(p) = python_ms(&path, threads, batch, runs) {
            python = Some(python.map_or(p, |best: f64| best.min(p)));
        }
    }
    if let Some(r) = &report {
        line(&format!("clip {kind} (batch {batch}, best of {rounds})"), r);
    }
    match python {
        Some(p) => {
            println!(
                "{:<28} model alone: ort {ours:.1} ms/image, Python onnxruntime {p:.1} ms/image ({:+.1}%)",
                "",
                (ours / p - 1.0) * 100.0
            );
            if let Some(r) = &report {
                // Throughput ratio: JPEG bytes to decision against the bare model run of
                // the same file, threads and batch in Python.
                println!(
                    "{:<28} end to end / Python model alone = {:.2}x (aim >= 0.90)",
                    "",
                    r.fps() * p / 1e3
                );
            }
        }
        None => println!(
            "{:<28} model alone: ort {ours:.1} ms/image (Python onnxruntime unavailable)",
            ""
        ),
    }
}

fn probe_training(dim: usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(dim as u64);
    let direction: Vec<f32> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut set = TrainingSet::new(dim);
    for k in 0..3 {
        // Two minutes at 10 Hz, the change in the middle, embeddings drifting along one
        // direction with noise.
        let times: Vec<f64> = (0..1200).map(|i| i as f64 / 10.0).collect();
        let embeddings = times
            .iter()
            .map(|t| {
                let s = ((t - 60.0) / 10.0).tanh() as f32;
                direction
                    .iter()
                    .map(|d| d * s * 0.3 + rng.random_range(-1.0..1.0))
                    .collect()
            })
            .collect();
        let timeline = LabelledTimeline {
            name: format!("t{k}"),
            times,
            embeddings,
            annotation: 60.0,
        };
        let _ = set.add(&timeline, 0.0);
    }
    let meta = ProbeMeta {
        state: "bench".into(),
        encoder: "bench".into(),
        encoder_spec: "builtin".into(),
        crop: CropKind::Content,
        topic: None,
        gaze: None,
        margin: 0.0,
    };
    let start = Instant::now();
    match Probe::train(&set, meta, &ProbeOptions::default()) {
        Ok(p) => println!(
            "probe training, {} x {dim} cached embeddings, C chosen by validation: {:.3} s (C = {:.2e}, validation accuracy {:.3})",
            set.len(),
            start.elapsed().as_secs_f64(),
            p.c,
            p.metrics.validation_accuracy.unwrap_or(f64::NAN)
        ),
        Err(e) => eprintln!("probe training failed: {e}"),
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let threads = env_usize("VISION_BENCH_THREADS", 2);
    let frames = env_usize("VISION_BENCH_FRAMES", 120);
    let jpegs = match bench::synthetic_jpegs(64, 640, 480, 1) {
        Ok(j) => j,
        Err(e) => {
            eprintln!("cannot make frames: {e}");
            return;
        }
    };
    let gaze =
        GazingArea::rect(CropKind::Content, [185, 150, 455, 330]).expect("a valid rectangle");
    println!("640x480 JPEG frames, gazing area {gaze}, {threads} intra-op thread(s)");
    let mut builtin = BuiltinEncoder::new();
    let _ = bench::run(&mut builtin, &jpegs, Some(&gaze), 64, 64);
    match bench::run(&mut builtin, &jpegs, Some(&gaze), 2000, 64) {
        Ok(r) => line(builtin.identity(), &r),
        Err(e) => eprintln!("builtin: {e}"),
    }
    // The simulator's frame size, with a gazing area of the same size in its middle:
    // decoding costs a quarter.
    let small = bench::synthetic_jpegs(64, 320, 240, 1);
    let small_gaze = GazingArea::rect(CropKind::Content, [25, 30, 295, 210]);
    if let (Ok(small), Ok(small_gaze)) = (small, small_gaze) {
        let _ = bench::run(&mut builtin, &small, Some(&small_gaze), 64, 64);
        match bench::run(&mut builtin, &small, Some(&small_gaze), 4000, 64) {
            Ok(r) => line(&format!("{} at 320x240", builtin.identity()), &r),
            Err(e) => eprintln!("builtin: {e}"),
        }
    }
    clip("vit-b32", &jpegs, &gaze, threads, frames);
    clip("vit-b32-int8", &jpegs, &gaze, threads, frames);
    if std::env::var_os("ORT_DYLIB_PATH").is_some() {
        match ceiling_ms(threads, 8, 30) {
            Some((fp32, int8)) => println!(
                "{:<28} ceiling, ViT-B/32's products alone: fp32 {fp32:.1} ms/image ({:.1} frames/s at most), int8 {int8:.1} ms/image ({:.1} frames/s at most)",
                "",
                1e3 / fp32,
                1e3 / int8
            ),
            None => eprintln!("note: the ceiling needs python3 with onnx and onnxruntime"),
        }
    }
    probe_training(souschef::vision::encoder::builtin::BUILTIN_DIM);
    probe_training(512);
}
