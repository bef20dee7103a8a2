//! Getting a real model: download an ONNX encoder into the user's data directory,
//! resuming an interrupted transfer with HTTP range requests, verify its SHA-256 and
//! register it under a name so that `clip:NAME` finds it. Nothing is downloaded unless
//! asked for.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::VisionError;

/// Where souschef keeps user data: `SOUSCHEF_DATA_DIR`, else the platform's data
/// directory (`~/.local/share/souschef` on Linux).
pub(crate) fn data_dir() -> Result<PathBuf, VisionError> {
    if let Some(d) = std::env::var_os("SOUSCHEF_DATA_DIR").filter(|d| !d.is_empty()) {
        return Ok(PathBuf::from(d));
    }
    dirs::data_dir()
        .map(|d| d.join("souschef"))
        .ok_or_else(|| VisionError::Download {
            url: String::new(),
            reason: "no data directory on this system; set SOUSCHEF_DATA_DIR".into(),
        })
}

/// The directory of fetched models.
pub(crate) fn models_dir() -> Result<PathBuf, VisionError> {
    Ok(data_dir()?.join("models"))
}

/// One registered model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModelEntry {
    /// File name inside the models directory.
    pub file: String,
    /// Its SHA-256, lowercase hex.
    pub sha256: String,
    /// Where it came from.
    pub url: String,
}

/// The registry of fetched models (`models.toml` in the models directory).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Registry {
    /// Models by name.
    #[serde(default)]
    pub models: BTreeMap<String, ModelEntry>,
}

impl Registry {
    fn path(dir: &Path) -> PathBuf {
        dir.join("models.toml")
    }

    /// Reads the registry of `dir` (empty when there is none).
    pub fn load(dir: &Path) -> Result<Registry, VisionError> {
        let path = Self::path(dir);
        match std::fs::read_to_string(&path) {
            Ok(text) => toml::from_str(&text).map_err(|e| VisionError::Format {
                path: path.clone(),
                reason: e.to_string(),
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Registry::default()),
            Err(e) => Err(VisionError::io(path, e)),
        }
    }

    /// Writes the registry of `dir` atomically.
    pub fn save(&self, dir: &Path) -> Result<(), VisionError> {
        let path = Self::path(dir);
        let text = toml::to_string_pretty(self).map_err(|e| VisionError::Format {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        crate::session::fs::write_atomic(&path, text.as_bytes())
            .map_err(|e| VisionError::io(&path, e))
    }
}

/// The file of a model registered under `name`, if any.
pub(crate) fn registered_model(name: &str) -> Result<Option<PathBuf>, VisionError> {
    let dir = models_dir()?;
    let registry = Registry::load(&dir)?;
    Ok(registry.models.get(name).map(|m| dir.join(&m.file)))
}

/// Checks that a name is usable as a file name.
fn check_name(name: &str) -> Result<(), VisionError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !name.starts_with('.');
    if ok {
        Ok(())
    } else {
        Err(VisionError::Download {
            url: String::new(),
            reason: format!("model name `{name}` may only hold letters, digits, `-`, `_` and `.`"),
        })
    }
}

/// The default name of a model: the last path segment of its URL without `.onnx`.
pub(crate) fn default_name(url: &str) -> String {
    let last = url
        .split(['?', '#'])
        .next()
        .unwrap_or(url)
        .rsplit('/')
        .find(|s| !s.is_empty())
        .unwrap_or("model");
    last.strip_suffix(".onnx").unwrap_or(last).to_string()
}

/// Progress of a download: bytes so far and the total when known.
pub trait Progress {
    /// Called whenever more bytes arrived.
    fn update(&mut self, done: u64, total: Option<u64>);
}

impl<F: FnMut(u64, Option<u64>)> Progress for F {
    fn update(&mut self, done: u64, total: Option<u64>) {
        self(done, total)
    }
}

/// What a fetch produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Fetched {
    /// The registered name.
    pub name: String,
    /// The model file.
    pub path: PathBuf,
    /// Bytes downloaded in this run (less than the size when resumed).
    pub downloaded: u64,
    /// Connections that broke and were resumed.
    pub resumed: u32,
}

/// Downloads `url` into the models directory as `NAME.onnx`, resuming a partial file
/// left by an earlier attempt, retrying broken connections up to `retries` times,
/// verifying `sha256`, and registering the model. A wrong checksum deletes the
/// partial file and registers nothing.
pub async fn fetch_model(
    url: &str,
    sha256: &str,
    name: Option<&str>,
    retries: u32,
    progress: &mut dyn Progress,
) -> Result<Fetched, VisionError> {
    let err = |reason: String| VisionError::Download {
        url: url.to_string(),
        reason,
    };
    let expected = sha256.trim().to_ascii_lowercase();
    if expected.len() != 64 || !expected.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(err(format!(
            "--sha256 `{sha256}` is not 64 hexadecimal digits"
        )));
    }
    let name = name
        .map(str::to_string)
        .unwrap_or_else(|| default_name(url));
    check_name(&name)?;
    let dir = models_dir()?;
    std::fs::create_dir_all(&dir).map_err(|e| VisionError::io(&dir, e))?;
    let file_name = format!("{name}.onnx");
    let target = dir.join(&file_name);
    let partial = dir.join(format!("{file_name}.part"));

    let client = reqwest::Client::builder()
        .build()
        .map_err(|e| err(e.to_string()))?;
    let mut downloaded = 0u64;
    let mut resumed = 0u32;
    loop {
        match download_once(&client, url, &partial, &mut downloaded, progress).await {
            Ok(()) => break,
            Err(Attempt::Fatal(reason)) => return Err(err(reason)),
            Err(Attempt::Broken(reason)) => {
                if resumed >= retries {
                    return Err(err(format!(
                        "{reason}; gave up after {resumed} resumptions (run again to continue)"
                    )));
                }
                resumed += 1;
            }
        }
    }

    let actual = file_sha256(&partial)?;
    if actual != expected {
        let _ = std::fs::remove_file(&partial);
        return Err(err(format!(
            "checksum mismatch: expected {expected}, got {actual}; the download was deleted"
        )));
    }
    std::fs::File::open(&partial)
        .and_then(|f| f.sync_all())
        .map_err(|e| VisionError::io(&partial, e))?;
    std::fs::rename(&partial, &target).map_err(|e| VisionError::io(&target, e))?;
    let mut registry = Registry::load(&dir)?;
    registry.models.insert(
        name.clone(),
        ModelEntry {
            file: file_name,
            sha256: expected,
            url: url.to_string(),
        },
    );
    registry.save(&dir)?;
    Ok(Fetched {
        name,
        path: target,
        downloaded,
        resumed,
    })
}

enum Attempt {
    /// The connection broke; resuming may help.
    Broken(String),
    /// The server refused or the file cannot be written.
    Fatal(String),
}

/// One request: continues `partial` from its current length with a range request.
async fn download_once(
    client: &reqwest::Client,
    url: &str,
    partial: &Path,
    downloaded: &mut u64,
    progress: &mut dyn Progress,
) -> Result<(), Attempt> {
    use futures::StreamExt;
    let have = std::fs::metadata(partial).map(|m| m.len()).unwrap_or(0);
    let mut request = client.get(url);
    if have > 0 {
        request = request.header(reqwest::header::RANGE, format!("bytes={have}-"));
    }
    let response = request.send().await.map_err(|e| {
        if e.is_connect() || e.is_timeout() || e.is_request() {
            Attempt::Broken(e.to_string())
        } else {
            Attempt::Fatal(e.to_string())
        }
    })?;
    let status = response.status();
    let (append, total) = if status == reqwest::StatusCode::PARTIAL_CONTENT {
        let total = response
            .headers()
            .get(reqwest::header::CONTENT_RANGE)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.rsplit('/').next())
            .and_then(|v| v.parse::<u64>().ok());
        (true, total)
    } else if status == reqwest::StatusCode::RANGE_NOT_SATISFIABLE && have > 0 {
        // The partial file is already complete.
        return Ok(());
    } else if status.is_success() {
        (false, response.content_length())
    } else {
        return Err(Attempt::Fatal(format!("server answered {status}")));
    };
    let io_fatal = |e: std::io::Error| Attempt::Fatal(format!("{}: {e}", partial.display()));
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(partial)
        .map_err(io_fatal)?;
    let mut done = if append { have } else { 0 };
    progress.update(done, total);
    let mut stream = response.bytes_stream();
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|e| Attempt::Broken(e.to_string()))?;
        file.write_all(&chunk).map_err(io_fatal)?;
        done += chunk.len() as u64;
        *downloaded += chunk.len() as u64;
        progress.update(done, total);
    }
    file.sync_all().map_err(io_fatal)?;
    if let Some(total) = total
        && done < total
    {
        return Err(Attempt::Broken(format!(
            "connection closed after {done} of {total} bytes"
        )));
    }
    Ok(())
}

/// SHA-256 of a file, lowercase hex.
pub(crate) fn file_sha256(path: &Path) -> Result<String, VisionError> {
    let mut file = std::fs::File::open(path).map_err(|e| VisionError::io(path, e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).map_err(|e| VisionError::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex::encode(hasher.finalize()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names_come_from_the_url() {
        assert_eq!(
            default_name("https://x.org/a/vit-b32.onnx?raw=1"),
            "vit-b32"
        );
        assert_eq!(default_name("http://127.0.0.1:9/model"), "model");
        assert!(check_name("vit-b32_v1.2").is_ok());
        assert!(check_name("../evil").is_err());
        assert!(check_name("").is_err());
    }
}
