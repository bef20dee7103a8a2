//! Measuring the recogniser's speed end to end: JPEG bytes in, p(post-change) and the
//! detector's decision out, with the encoder's share timed separately.

use std::time::{Duration, Instant};

use image::RgbImage;
use rand::{Rng, SeedableRng};

use super::detector::{Detector, DetectorConfig};
use super::frame::{AreaFrame, decode_batch_for_area};
use super::probe::{PROBE_FORMAT, ProbeMetrics};
use super::{CropKind, Encoder, GazingArea, Probe, VisionError};

/// Timings of one benchmark run.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// Frames processed.
    pub frames: usize,
    /// Wall time of the whole loop.
    pub total: Duration,
    /// Time spent decoding JPEG.
    pub decode: Duration,
    /// Time spent in `Encoder::encode` (preprocessing and model).
    pub encode: Duration,
    /// Time spent inside the model itself, for encoders that run one.
    pub model: Option<Duration>,
    /// Time spent in the probe and the detector.
    pub decide: Duration,
}

impl BenchReport {
    /// Frames per second end to end.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.total.as_secs_f64().max(1e-12)
    }

    /// Frames per second of the encoder alone.
    pub fn encoder_fps(&self) -> f64 {
        self.frames as f64 / self.encode.as_secs_f64().max(1e-12)
    }

    /// Frames per second of the model alone (no preprocessing), for encoders that run
    /// one: the figure to hold against the runtime's own timing of the same model.
    pub(crate) fn model_fps(&self) -> Option<f64> {
        self.model
            .map(|m| self.frames as f64 / m.as_secs_f64().max(1e-12))
    }

    /// A few lines for a terminal.
    pub fn describe(&self, encoder: &str) -> String {
        let per = |d: Duration| d.as_secs_f64() * 1e3 / self.frames.max(1) as f64;
        let mut text = format!(
            "encoder {encoder}: {} frames in {:.2} s\n  end to end (JPEG bytes -> p(post-change) -> decision): {:.1} frames/s\n  encoder alone: {:.1} frames/s",
            self.frames,
            self.total.as_secs_f64(),
            self.fps(),
            self.encoder_fps(),
        );
        if let (Some(model), Some(fps)) = (self.model, self.model_fps()) {
            text.push_str(&format!(
                "\n  model alone (the runtime's run, inputs ready): {fps:.1} frames/s\n  per frame: decode {:.2} ms, preprocess {:.2} ms, model {:.2} ms, probe+detector {:.3} ms",
                per(self.decode),
                per(self.encode.saturating_sub(model)),
                per(model),
                per(self.decide)
            ));
        } else {
            text.push_str(&format!(
                "\n  per frame: decode {:.2} ms, encode {:.2} ms, probe+detector {:.3} ms",
                per(self.decode),
                per(self.encode),
                per(self.decide)
            ));
        }
        text
    }
}

/// Synthetic camera frames encoded as JPEG: a warm pan-like disc whose colour drifts,
/// with noise, so that decoding and encoding do real work.
pub fn synthetic_jpegs(
    count: usize,
    width: u32,
    height: u32,
    seed: u64,
) -> Result<Vec<Vec<u8>>, VisionError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count.clamp(1, 64))
        .map(|k| {
            let drift = k as f32 / 64.0;
            let (cx, cy, r) = (width as f32 / 2.0, height as f32 / 2.0, height as f32 * 0.4);
            let img = RgbImage::from_fn(width, height, |x, y| {
                let d = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt();
                let n: f32 = rng.random_range(-12.0..12.0);
                let base = if d < r {
                    [
                        230.0 - 40.0 * drift,
                        190.0 + 20.0 * drift,
                        60.0 + 120.0 * drift,
                    ]
                } else {
                    [60.0, 60.0, 66.0]
                };
                image::Rgb(base.map(|v| (v + n).clamp(0.0, 255.0) as u8))
            });
            let mut bytes = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 90)
                .encode_image(&img)
                .map_err(|e| VisionError::Decode {
                    what: "synthetic frame".into(),
                    source: e,
                })?;
            Ok(bytes)
        })
        .collect()
}

/// A probe with random weights of the encoder's size: the cost of a real one.
pub(crate) fn random_probe(dim: usize, encoder: &str) -> Probe {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(dim as u64);
    Probe {
        format: PROBE_FORMAT.into(),
        state: "benchmark".into(),
        encoder: encoder.into(),
        encoder_spec: encoder.into(),
        crop: CropKind::Content,
        topic: None,
        gaze: None,
        margin: 0.0,
        ingredient: None,
        vessel: None,
        detector: crate::vision::DetectorConfig::default(),
        training: Vec::new(),
        // Looking back, as trained probes do, so that the benchmark pays for it.
        lookback_s: Some(crate::vision::lookback::DEFAULT_LOOKBACK_S),
        // And judging each frame's familiarity, which trained probes do too.
        familiarity: Some(crate::vision::familiarity::Familiarity {
            columns: (0..2 * dim).collect(),
            mean: vec![0.0; 2 * dim],
            inv_std: vec![1.0; 2 * dim],
            // As many stages as a trained probe has.
            stages: (0..2 * crate::vision::familiarity::STAGE_EDGES_S.len() + 2)
                .map(|stage| crate::vision::familiarity::StageLook {
                    from_s: None,
                    until_s: None,
                    centre: vec![stage as f32; 2 * dim],
                    spread: vec![1.0; 2 * dim],
                })
                .collect(),
            limit: f64::INFINITY,
            share: 1.0,
        }),
        c: 1.0,
        balanced: false,
        normalise: true,
        mean: vec![0.0; 2 * dim],
        inv_std: vec![1.0; 2 * dim],
        weights: (0..2 * dim).map(|_| rng.random_range(-1.0..1.0)).collect(),
        bias: 0.0,
        metrics: ProbeMetrics {
            samples: 0,
            positives: 0,
            train_accuracy: 0.0,
            validation_accuracy: None,
            validation_log_loss: None,
            held_out_rule: None,
        },
    }
}

/// Runs `frames` frames (cycling through `jpegs`) through decode, crop, encode in
/// batches of `batch`, probe and detector.
pub fn run(
    encoder: &mut dyn Encoder,
    jpegs: &[Vec<u8>],
    area: Option<&GazingArea>,
    frames: usize,
    batch: usize,
) -> Result<BenchReport, VisionError> {
    let probe = random_probe(encoder.dim(), encoder.identity());
    let mut detector = Detector::new(DetectorConfig {
        threshold: 1.0,
        ..DetectorConfig::default()
    })?;
    let mut lookback = probe.lookback();
    let batch = batch.max(1);
    let model_before = encoder.model_time();
    let (mut decode, mut encode, mut decide) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let start = Instant::now();
    let mut done = 0;
    let need = encoder.crop_side_needed();
    let mut images: Vec<AreaFrame> = Vec::with_capacity(batch);
    while done < frames {
        let n = batch.min(frames - done);
        images.clear();
        let t = Instant::now();
        let jobs: Vec<(&[u8], String)> = (0..n)
            .map(|k| {
                let index = (done + k) % jpegs.len();
                (jpegs[index].as_slice(), format!("benchmark frame {index}"))
            })
            .collect();
        images.extend(decode_batch_for_area(&jobs, area, need)?);
        decode += t.elapsed();
        let t = Instant::now();
        let views = images
            .iter()
            .map(AreaFrame::view)
            .collect::<Result<Vec<_>, _>>()?;
        let embeddings = encoder.encode(&views)?;
        encode += t.elapsed();
        let t = Instant::now();
        for (k, e) in embeddings.iter().enumerate() {
            let time = (done + k) as f64 * 0.1;
            let earlier = lookback.push(time, e);
            let (p, familiar) = probe.assess(e, earlier)?;
            detector.push_assessed(time, p, familiar);
        }
        decide += t.elapsed();
        done += n;
    }
    Ok(BenchReport {
        frames,
        total: start.elapsed(),
        decode,
        encode,
        model: encoder
            .model_time()
            .zip(model_before)
            .map(|(after, before)| after.saturating_sub(before)),
        decide,
    })
}
