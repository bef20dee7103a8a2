//! The CLIP encoder through ONNX Runtime, on a tiny model with CLIP's interface: names
//! and sizes come from the model, batches equal single runs, and the embeddings equal
//! those of the Python onnxruntime on the same input.

use crate::vision_peers;

use image::RgbImage;
use souschef::vision::encoder::{ClipEncoder, ClipOptions, Encoder};
use souschef::vision::{CropKind, CropView, GazingArea, VisionError};

fn frames() -> Vec<RgbImage> {
    (0..5)
        .map(|k| {
            RgbImage::from_fn(320, 240, |x, y| {
                image::Rgb([(x * 255 / 320) as u8, (y + k * 40) as u8, (k * 50) as u8])
            })
        })
        .collect()
}

#[test]
fn tiny_model_runs_and_matches_python_onnxruntime() {
    let Some(library) = vision_peers::ort_library() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let Some(model) = vision_peers::make_onnx("tiny", dir.path()) else {
        return;
    };
    let options = ClipOptions {
        library: Some(library),
        intra_threads: 1,
        max_batch: 2,
        spinning: false,
    };
    let mut enc = ClipEncoder::open(&model, &options).unwrap();
    assert_eq!(enc.io_names(), ("pixel_values", "image_embeds"));
    assert_eq!(enc.input_size(), (224, 224));
    assert_eq!(enc.dim(), 8);
    assert!(enc.identity().starts_with("clip:tiny:"));

    let images = frames();
    let area = GazingArea::rect(CropKind::Content, [40, 30, 300, 220]).unwrap();
    let views: Vec<CropView<'_>> = images.iter().map(|i| area.view(i).unwrap()).collect();
    // Five crops with batches of two: runs of 2, 2 and 1.
    let batched = enc.encode(&views).unwrap();
    assert_eq!(batched.len(), 5);
    for (k, view) in views.iter().enumerate() {
        let single = enc.encode(std::slice::from_ref(view)).unwrap();
        for (a, b) in single[0].iter().zip(&batched[k]) {
            assert!(
                (a - b).abs() < 1e-5,
                "frame {k}: batch and single runs differ"
            );
        }
        let norm: f32 = batched[k].iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4);
    }
    assert!(
        batched[0]
            .iter()
            .zip(&batched[4])
            .any(|(a, b)| (a - b).abs() > 1e-3),
        "different frames must give different embeddings"
    );

    if !vision_peers::python_has(&["onnxruntime", "numpy"], "the Python onnxruntime") {
        return;
    }
    let pixels = enc.preprocess(&views);
    let raw = dir.path().join("pixels.f32");
    let bytes: Vec<u8> = pixels.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&raw, bytes).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/make_onnx_encoders.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(["run"])
        .arg(&model)
        .arg(&raw)
        .arg("5")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for (k, line) in text.lines().enumerate() {
        let raw: Vec<f32> = line.split(' ').map(|v| v.parse().unwrap()).collect();
        let norm = raw.iter().map(|v| v * v).sum::<f32>().sqrt();
        for (a, b) in raw.iter().map(|v| v / norm).zip(&batched[k]) {
            assert!((a - b).abs() < 1e-4, "frame {k}: {a} (Python) vs {b}");
        }
    }
}

#[test]
fn a_missing_library_names_the_setting_to_fix() {
    let options = ClipOptions {
        library: Some("/nonexistent/libonnxruntime.so.1.32.0".into()),
        ..ClipOptions::default()
    };
    let err = match ClipEncoder::open(std::path::Path::new("model.onnx"), &options) {
        Err(e) => e,
        Ok(_) => panic!("opened a model without a runtime"),
    };
    assert!(matches!(err, VisionError::RuntimeLibrary { .. }));
    let text = err.to_string();
    assert!(
        text.contains("ORT_DYLIB_PATH") && text.contains("[vision]"),
        "{text}"
    );
    assert!(
        text.contains("/nonexistent/libonnxruntime.so.1.32.0"),
        "{text}"
    );
}

#[test]
fn a_model_that_is_not_an_image_encoder_is_refused() {
    let Some(library) = vision_peers::ort_library() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let bogus = dir.path().join("bogus.onnx");
    std::fs::write(&bogus, b"not a model").unwrap();
    let options = ClipOptions {
        library: Some(library),
        ..ClipOptions::default()
    };
    let err = ClipEncoder::open(&bogus, &options)
        .err()
        .expect("must fail");
    assert!(matches!(err, VisionError::Model { .. }), "{err}");
    assert!(err.to_string().contains("bogus.onnx"));
}
