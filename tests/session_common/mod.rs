//! Shared by the session tests: the Python peer and small synthetic frames.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The fixture script that drives the Python MCAP packages.
pub fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/session_bags.py")
}

/// Whether the Python peer is usable; prints a note and returns false when it is not,
/// and panics instead when `SOUSCHEF_REQUIRE_PEERS=1`.
pub fn python_peer() -> bool {
    let ok = Command::new("python3")
        .arg(script())
        .arg("check")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        if std::env::var("SOUSCHEF_REQUIRE_PEERS").as_deref() == Ok("1") {
            panic!(
                "python3 with mcap, mcap-ros2-support and rosbags is required (SOUSCHEF_REQUIRE_PEERS=1)"
            );
        }
        eprintln!("note: skipped, python3 with mcap, mcap-ros2-support and rosbags is missing");
    }
    ok
}

/// Runs the fixture script and parses its JSON output.
pub fn run_script(args: &[&str]) -> serde_json::Value {
    let output = Command::new("python3")
        .arg(script())
        .args(args)
        .output()
        .expect("python3 runs");
    assert!(
        output.status.success(),
        "session_bags.py {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("the script prints JSON")
}

/// A small JPEG of a gradient whose colour depends on `seed`.
pub fn jpeg(width: u32, height: u32, seed: u8) -> Vec<u8> {
    let image = image::RgbImage::from_fn(width, height, |x, y| {
        image::Rgb([
            (x as u8).wrapping_add(seed),
            (y as u8).wrapping_mul(2),
            seed,
        ])
    });
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 85)
        .encode_image(&image)
        .expect("encode jpeg");
    out
}

/// A small PNG.
pub fn png(width: u32, height: u32, seed: u8) -> Vec<u8> {
    let image =
        image::RgbImage::from_fn(width, height, |x, y| image::Rgb([x as u8, y as u8, seed]));
    let mut out = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .expect("encode png");
    out
}

/// SHA-256 of bytes, as hex.
pub fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex::encode(sha2::Sha256::digest(bytes))
}
