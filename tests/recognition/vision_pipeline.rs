//! The recogniser end to end on synthetic MCAP recordings with ground-truth labels and
//! declared gazing areas: probes trained on some timelines detect the change in others,
//! through the library and through `souschef train` / `souschef eval recognize`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use image::RgbImage;
use rand::{Rng, SeedableRng};
use souschef::session::image::CompressedFormat;
use souschef::session::labels::{Label, LabelSource};
use souschef::session::recording::{RecordingOptions, RecordingWriter};
use souschef::vision::dataset::{LabelledTimeline, TrainingSet};
use souschef::vision::detector::DetectorConfig;
use souschef::vision::encoder::BuiltinEncoder;
use souschef::vision::probe::{Probe, ProbeMeta, ProbeOptions};
use souschef::vision::source::Source;
use souschef::vision::{CropKind, embed, eval};

const TOPIC: &str = "/kitchen/pan/image/compressed";
const EPOCH_NS: i64 = 1_700_000_000_000_000_000;
const CONTENT: [u32; 4] = [50, 30, 110, 90];
const ENTIRE: [u32; 4] = [30, 10, 130, 110];

/// A pan seen from above; the butter in it turns from a pale block into a glossy
/// yellow pool over two seconds centred on `change_at`.
fn frame(t: f64, change_at: f64, rng: &mut impl Rng) -> RgbImage {
    let melt = ((t - change_at) / 2.0 + 0.5).clamp(0.0, 1.0) as f32;
    RgbImage::from_fn(160, 120, |x, y| {
        let (dx, dy) = (x as f32 - 80.0, y as f32 - 60.0);
        let d = (dx * dx + dy * dy).sqrt();
        let noise: f32 = rng.random_range(-10.0..10.0);
        let c = if d > 50.0 {
            [90.0, 90.0, 95.0]
        } else if d > 42.0 {
            [40.0, 40.0, 45.0]
        } else {
            let block = dx.abs() < 12.0 && dy.abs() < 9.0;
            let solid = if block {
                [245.0, 235.0, 170.0]
            } else {
                [55.0, 55.0, 60.0]
            };
            let pool = if d < 30.0 {
                [235.0, 190.0, 40.0]
            } else {
                [70.0, 60.0, 40.0]
            };
            [0, 1, 2].map(|k| solid[k] * (1.0 - melt) + pool[k] * melt)
        };
        image::Rgb(c.map(|v| (v + noise).clamp(0.0, 255.0) as u8))
    })
}

/// Writes a 30 s, 10 Hz recording whose change happens at `change_at`.
fn write_recording(path: &Path, seed: u64, change_at: f64, with_label: bool) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut writer = RecordingWriter::create(path, RecordingOptions::default()).unwrap();
    let mut jpeg = Vec::new();
    for i in 0..300 {
        let t = i as f64 / 10.0;
        let img = frame(t, change_at, &mut rng);
        jpeg.clear();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90)
            .encode_image(&img)
            .unwrap();
        let stamp = EPOCH_NS + (t * 1e9) as i64;
        writer
            .write_image(TOPIC, stamp, "pan_camera", CompressedFormat::Jpeg, &jpeg)
            .unwrap();
    }
    if with_label {
        let label = Label {
            recording: path.file_name().unwrap().to_string_lossy().into_owned(),
            topic: TOPIC.into(),
            state: "melted-butter".into(),
            at_s: change_at,
            stamp_ns: (EPOCH_NS + (change_at * 1e9) as i64) as u64,
            source: LabelSource::Simulator,
            created_at: chrono::Utc::now(),
        };
        writer.set_labels(&[label]).unwrap();
    }
    let rect = |r: [u32; 4]| format!("{},{},{},{}", r[0], r[1], r[2], r[3]);
    writer.set_metadata(
        "souschef.sim",
        BTreeMap::from([
            ("gaze_content".to_string(), rect(CONTENT)),
            ("gaze_entire".to_string(), rect(ENTIRE)),
        ]),
    );
    writer.finish().unwrap();
}

fn recordings(dir: &Path) -> Vec<(PathBuf, f64)> {
    [(1, 11.0), (2, 17.5), (3, 14.2), (4, 20.3)]
        .iter()
        .map(|&(seed, at)| {
            let path = dir.join(format!("butter-{seed}.mcap"));
            write_recording(&path, seed, at, true);
            (path, at)
        })
        .collect()
}

#[test]
fn probe_trained_on_labelled_recordings_finds_the_change_in_others() {
    let dir = tempfile::tempdir().unwrap();
    let recs = recordings(dir.path());
    let mut encoder = BuiltinEncoder::new();
    let mut timelines = Vec::new();
    for (path, _) in &recs {
        let source = Source::open(path).unwrap();
        let topic = source.topic(None).unwrap();
        assert_eq!(topic, TOPIC);
        let area = source.declared_gaze(CropKind::Content).unwrap();
        assert_eq!(area.rect, CONTENT);
        let annotation = source
            .stored_annotation("melted-butter", &topic)
            .unwrap()
            .unwrap();
        let emb = embed::embed_source(
            &source,
            &topic,
            Some(&area),
            &mut encoder,
            None,
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(emb.times.len(), 300);
        assert!((emb.times[10] - 1.0).abs() < 1e-6);
        timelines.push((path.display().to_string(), annotation, emb));
    }
    let mut set = TrainingSet::new(timelines[0].2.embeddings[0].len());
    for (name, annotation, emb) in &timelines[..3] {
        set.add(
            &LabelledTimeline {
                name: name.clone(),
                times: emb.times.clone(),
                embeddings: emb.embeddings.clone(),
                annotation: *annotation,
            },
            0.0,
        )
        .unwrap();
    }
    let meta = ProbeMeta {
        state: "melted-butter".into(),
        encoder: "builtin-v1".into(),
        encoder_spec: "builtin".into(),
        crop: CropKind::Content,
        topic: None,
        gaze: None,
        margin: 0.0,
    };
    let probe = Probe::train(&set, meta, &ProbeOptions::default()).unwrap();
    assert!(probe.metrics.validation_accuracy.unwrap() > 0.9);
    let (name, annotation, emb) = &timelines[3];
    let row = eval::evaluate(
        &probe,
        name,
        "",
        emb,
        *annotation,
        DetectorConfig::default(),
    )
    .unwrap();
    let diff = row.difference().expect("the change is detected");
    assert!(
        diff.abs() < 2.0,
        "detected {diff:+.1} s from the annotation"
    );
    // Before the change the probe is confident it has not happened yet.
    let early: Vec<f64> = row
        .trace
        .iter()
        .filter(|(t, _)| *t < annotation - 3.0)
        .map(|p| p.1)
        .collect();
    assert!(early.iter().all(|p| *p < 0.5));
}

fn souschef(cache: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_souschef"));
    cmd.env("SOUSCHEF_CACHE_DIR", cache);
    cmd
}

#[test]
fn train_and_eval_recognize_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let recs = recordings(dir.path());
    let cache = dir.path().join("cache");
    let probe = dir.path().join("probe.json");
    let out = souschef(&cache)
        .args(["train", "--state", "melted-butter", "--recordings"])
        .args(recs[..3].iter().map(|r| r.0.clone()))
        .arg("--out")
        .arg(&probe)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved: serde_json::Value = serde_json::from_slice(&std::fs::read(&probe).unwrap()).unwrap();
    assert_eq!(
        saved["encoder"],
        souschef::vision::encoder::BuiltinEncoder::IDENTITY
    );
    assert_eq!(saved["crop"], "content");
    assert_eq!(saved["state"], "melted-butter");
    assert_eq!(saved["training"].as_array().unwrap().len(), 3);
    assert!(
        std::fs::read_dir(&cache).unwrap().count() >= 3,
        "embeddings are cached"
    );

    let plot = dir.path().join("trace.png");
    let out = souschef(&cache)
        .args(["eval", "recognize", "--probe"])
        .arg(&probe)
        .arg(&recs[3].0)
        .arg("--json")
        .arg("--compare")
        .arg("--plot")
        .arg(&plot)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    // The plain row plus content/1, content/3, entire/1, entire/3.
    assert_eq!(rows.len(), 5, "{rows:?}");
    let plain = &rows[0];
    assert!((plain["annotation_s"].as_f64().unwrap() - 20.3).abs() < 1e-9);
    assert!(
        plain["difference_s"].as_f64().unwrap().abs() < 2.0,
        "{plain}"
    );
    let variants: Vec<&str> = rows
        .iter()
        .map(|r| r["variant"].as_str().unwrap())
        .collect();
    assert_eq!(
        variants,
        ["", "content/1", "content/3", "entire/1", "entire/3"]
    );
    let png = std::fs::read(&plot).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // The table form, with an annotation given on the command line.
    let out = souschef(&cache)
        .args(["eval", "recognize", "--probe"])
        .arg(&probe)
        .arg(format!("{}@19.0", recs[3].0.display()))
        .output()
        .unwrap();
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("annotation") && table.contains("19.0s"),
        "{table}"
    );
}

/// Trains `melted-butter` on one recording, which must be refused with exit code 2;
/// returns what the command said.
fn refused_training(cache: &Path, recording: &Path, out: &Path) -> String {
    let run = souschef(cache)
        .args(["train", "--state", "melted-butter", "--recordings"])
        .arg(recording)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    String::from_utf8_lossy(&run.stderr).into_owned()
}

#[test]
fn a_missing_recording_or_runtime_library_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let missing = dir.path().join("missing.mcap");
    let err = refused_training(&cache, &missing, &dir.path().join("p.json"));
    assert!(
        err.starts_with(&format!("error: {}: ", missing.display())),
        "{err}"
    );

    // No library in the environment or the config file: the error says where to name one.
    let model = dir.path().join("model.onnx");
    std::fs::write(&model, b"not read before the runtime is found").unwrap();
    let out = souschef(&cache)
        .env_remove("ORT_DYLIB_PATH")
        .env("SOUSCHEF_CONFIG", dir.path().join("no-config.toml"))
        .args(["bench", "encoder", "--frames", "1", "--encoder"])
        .arg(format!("clip:{}", model.display()))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("none is given") && err.contains("ORT_DYLIB_PATH") && err.contains("[vision]"),
        "{err}"
    );
}

#[test]
fn unlabelled_or_ungazed_recordings_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.mcap");
    write_recording(&path, 9, 12.0, false);
    let cache = dir.path().join("cache");
    let err = refused_training(&cache, &path, &dir.path().join("p.json"));
    assert!(
        err.contains("no label for `melted-butter`") && err.contains("@SECONDS"),
        "{err}"
    );

    // A directory of frames has no declared gazing area: --gaze is required.
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for i in 0..60 {
        let t = i as f64 / 2.0;
        frame(t, 15.0, &mut rng)
            .save(frames.join(format!("{t:.1}.png")))
            .unwrap();
    }
    let arg = format!("{}@15.0", frames.display());
    let out = souschef(&cache)
        .args([
            "train",
            "--state",
            "melted-butter",
            "--recordings",
            &arg,
            "--out",
        ])
        .arg(dir.path().join("p.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--gaze"));
    let out = souschef(&cache)
        .args([
            "train",
            "--state",
            "melted-butter",
            "--recordings",
            &arg,
            "--gaze",
            "50,30,110,90",
            "--out",
        ])
        .arg(dir.path().join("p.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // By default the probe judges which frames look like its training frames; 0 lets
    // every frame count, and a share that is not one is refused by name.
    let probe = |name: &str| -> serde_json::Value {
        let text = std::fs::read_to_string(dir.path().join(name)).unwrap();
        serde_json::from_str(&text).unwrap()
    };
    assert!(probe("p.json")["familiarity"]["stages"].is_array());
    let train_with = |share: &str, out: &str| {
        souschef(&cache)
            .args(["train", "--state", "melted-butter", "--recordings", &arg])
            .args(["--gaze", "50,30,110,90", "--familiar-share", share, "--out"])
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let all_count = train_with("0", "all.json");
    assert!(all_count.status.success());
    assert!(probe("all.json").get("familiarity").is_none());
    let refused = train_with("1.5", "bad.json");
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--familiar-share"));
    assert!(!dir.path().join("bad.json").exists());

    // A rule set by hand is kept in seconds; a share above 1 or a span that is not a
    // number is refused by name, and the two kinds of window do not mix.
    let train_rule = |rule: &[&str], out: &str| {
        souschef(&cache)
            .args(["train", "--state", "melted-butter", "--recordings", &arg])
            .args(["--gaze", "50,30,110,90"])
            .args(rule)
            .arg("--out")
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let held = train_rule(&["--sustained", "1.5"], "held.json");
    assert!(
        held.status.success(),
        "{}",
        String::from_utf8_lossy(&held.stderr)
    );
    let rule = &probe("held.json")["detector"]["rule"];
    assert_eq!(rule["rule"], "sustained");
    assert_eq!(
        (rule["span_s"].as_f64(), rule["share"].as_f64()),
        (Some(1.5), Some(0.75))
    );
    for bad in [&["--sustained", "1.0/1.5"][..], &["--sustained", "soon"]] {
        let refused = train_rule(bad, "bad.json");
        assert_eq!(refused.status.code(), Some(2), "{bad:?}");
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(
            stderr.contains("1.5") || stderr.contains("--sustained"),
            "{stderr}"
        );
        assert!(!dir.path().join("bad.json").exists());
    }
    let both = train_rule(&["--sustained", "1", "--k-of-n", "3/5"], "bad.json");
    assert_eq!(both.status.code(), Some(2));
}
