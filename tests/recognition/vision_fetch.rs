//! `souschef model fetch` against a local HTTP server: a broken connection is resumed
//! with a range request, a download interrupted in one run continues in the next, and a
//! wrong checksum is refused without registering anything.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::path::Path;
use std::process::Command;
use std::sync::{Arc, Mutex};

use sha2::{Digest, Sha256};

/// How the server answers one connection.
#[derive(Clone, Copy)]
enum Mode {
    /// Sends the headers for the whole remaining body, then only half of it, and hangs up.
    BreakHalfway,
    /// Sends everything asked for (honouring `Range: bytes=N-`).
    Complete,
}

/// Serves `body` on 127.0.0.1, one scripted mode per connection (the last repeats);
/// records each request's Range header.
fn serve(body: Vec<u8>, modes: Vec<Mode>) -> (String, Arc<Mutex<Vec<Option<String>>>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!(
        "http://{}/models/tiny-clip.onnx",
        listener.local_addr().unwrap()
    );
    let seen = Arc::new(Mutex::new(Vec::new()));
    let log = seen.clone();
    std::thread::spawn(move || {
        for (i, stream) in listener.incoming().enumerate() {
            let Ok(mut stream) = stream else { return };
            let mode = modes[i.min(modes.len() - 1)];
            let mut reader = BufReader::new(stream.try_clone().unwrap());
            let mut range = None;
            loop {
                let mut line = String::new();
                if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
                    break;
                }
                if let Some(v) = line.to_ascii_lowercase().strip_prefix("range: bytes=") {
                    range = v.trim().trim_end_matches('-').parse::<usize>().ok();
                }
            }
            log.lock().unwrap().push(range.map(|r| r.to_string()));
            let from = range.unwrap_or(0).min(body.len());
            let rest = &body[from..];
            let head = if range.is_some() {
                format!(
                    "HTTP/1.1 206 Partial Content\r\nContent-Length: {}\r\nContent-Range: bytes {}-{}/{}\r\nConnection: close\r\n\r\n",
                    rest.len(),
                    from,
                    body.len() - 1,
                    body.len()
                )
            } else {
                format!(
                    "HTTP/1.1 200 OK\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                    rest.len()
                )
            };
            let _ = stream.write_all(head.as_bytes());
            let send = match mode {
                Mode::BreakHalfway => &rest[..rest.len() / 2],
                Mode::Complete => rest,
            };
            let _ = stream.write_all(send);
            let _ = stream.flush();
            drop(stream);
        }
    });
    (url, seen)
}

fn body() -> Vec<u8> {
    (0..300_000u32).map(|i| (i * 7 % 251) as u8).collect()
}

fn sha(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

fn fetch(data: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_souschef"))
        .env("SOUSCHEF_DATA_DIR", data)
        .arg("model")
        .arg("fetch")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_broken_connection_is_resumed_and_the_model_registered() {
    let data = tempfile::tempdir().unwrap();
    let body = body();
    let (url, seen) = serve(body.clone(), vec![Mode::BreakHalfway, Mode::Complete]);
    let out = fetch(
        data.path(),
        &[&url, "--sha256", &sha(&body), "--name", "tiny"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("resumed 1 time") && stdout.contains("clip:tiny"),
        "{stdout}"
    );
    let file = data.path().join("models/tiny.onnx");
    assert_eq!(std::fs::read(&file).unwrap(), body);
    assert!(!data.path().join("models/tiny.onnx.part").exists());
    // The second request continued where the first broke off.
    let ranges = seen.lock().unwrap().clone();
    assert_eq!(ranges, vec![None, Some((body.len() / 2).to_string())]);
    let registry = std::fs::read_to_string(data.path().join("models/models.toml")).unwrap();
    assert!(
        registry.contains("[models.tiny]") && registry.contains(&sha(&body)),
        "{registry}"
    );
}

#[test]
fn an_interrupted_download_continues_in_the_next_run() {
    let data = tempfile::tempdir().unwrap();
    let body = body();
    let (url, _) = serve(body.clone(), vec![Mode::BreakHalfway]);
    let out = fetch(
        data.path(),
        &[&url, "--sha256", &sha(&body), "--retries", "0"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("run again"));
    let part = data.path().join("models/tiny-clip.onnx.part");
    assert_eq!(
        std::fs::metadata(&part).unwrap().len() as usize,
        body.len() / 2
    );

    let (url2, seen) = serve(body.clone(), vec![Mode::Complete]);
    let url2 = url2.replace("/models/tiny-clip.onnx", "/mirror/tiny-clip.onnx");
    let out = fetch(
        data.path(),
        &[&url2, "--sha256", &sha(&body), "--name", "tiny-clip"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        seen.lock().unwrap().clone(),
        vec![Some((body.len() / 2).to_string())]
    );
    assert_eq!(
        std::fs::read(data.path().join("models/tiny-clip.onnx")).unwrap(),
        body
    );
}

#[test]
fn a_wrong_checksum_is_refused_and_nothing_is_registered() {
    let data = tempfile::tempdir().unwrap();
    let body = body();
    let (url, _) = serve(body.clone(), vec![Mode::Complete]);
    let wrong = sha(b"something else");
    let out = fetch(data.path(), &[&url, "--sha256", &wrong]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("checksum mismatch") && err.contains(&wrong),
        "{err}"
    );
    assert!(!data.path().join("models/tiny-clip.onnx").exists());
    assert!(!data.path().join("models/tiny-clip.onnx.part").exists());
    assert!(!data.path().join("models/models.toml").exists());

    let out = fetch(data.path(), &[&url, "--sha256", "abc"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("64 hexadecimal"));
}
