//! A file that is not ONNX Runtime (or an older version of it) is refused with an error
//! that names `ORT_DYLIB_PATH` and the config entry. Its own test binary, because ONNX
//! Runtime can be loaded only once per process.

use souschef::vision::VisionError;
use souschef::vision::encoder::{ClipEncoder, ClipOptions};

#[test]
fn a_file_that_is_not_the_runtime_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let fake = dir.path().join("libonnxruntime.so.1.32.0");
    std::fs::write(&fake, b"\x7fELF but not really").unwrap();
    let options = ClipOptions {
        library: Some(fake.clone()),
        ..ClipOptions::default()
    };
    let err = ClipEncoder::open(std::path::Path::new("model.onnx"), &options)
        .err()
        .expect("must fail");
    assert!(matches!(err, VisionError::RuntimeLibrary { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("ORT_DYLIB_PATH") && text.contains("onnxruntime = "),
        "{text}"
    );
    assert!(text.contains(&fake.display().to_string()), "{text}");
}
