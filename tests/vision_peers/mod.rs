//! Finding the Python peers the vision tests compare against: skip with a note when
//! one is missing, fail instead when `SOUSCHEF_REQUIRE_PEERS=1`.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// Whether peers are required (CI sets this).
pub fn required() -> bool {
    std::env::var("SOUSCHEF_REQUIRE_PEERS").is_ok_and(|v| v == "1")
}

/// Reports a missing peer: panics when peers are required, else prints a note.
pub fn missing(what: &str) -> bool {
    assert!(
        !required(),
        "{what} is required (SOUSCHEF_REQUIRE_PEERS=1) but missing"
    );
    eprintln!("note: skipping, {what} is not available");
    false
}

/// Whether `python3` can import every module in `modules`.
pub fn python_has(modules: &[&str], what: &str) -> bool {
    let code = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = Command::new("python3")
        .args(["-c", &code])
        .output()
        .is_ok_and(|o| o.status.success());
    ok || missing(what)
}

/// ONNX Runtime's shared library from `ORT_DYLIB_PATH`, if set and present.
pub fn ort_library() -> Option<PathBuf> {
    match std::env::var_os("ORT_DYLIB_PATH").map(PathBuf::from) {
        Some(p) if p.is_file() => Some(p),
        _ => {
            missing("ONNX Runtime (ORT_DYLIB_PATH)");
            None
        }
    }
}

/// Runs the fixture script that writes ONNX encoders; returns the model path.
pub fn make_onnx(kind: &str, dir: &std::path::Path) -> Option<PathBuf> {
    if !python_has(&["onnx", "numpy"], "the Python onnx package") {
        return None;
    }
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/make_onnx_encoders.py");
    let out = dir.join(format!("{kind}.onnx"));
    let status = Command::new("python3")
        .arg(&script)
        .arg(kind)
        .arg(&out)
        .status()
        .expect("python3 runs");
    assert!(status.success(), "make_onnx_encoders.py {kind} failed");
    Some(out)
}
