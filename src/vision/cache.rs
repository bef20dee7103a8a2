//! The embedding cache: embeddings of a recording's frames stored per (recording file,
//! topic, encoder identity, crop), so retraining and re-evaluating skip the encoder.
//! A cache entry is keyed by the recording's path, size and modification time, so an
//! edited recording is embedded again. Files are written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::VisionError;

const MAGIC: &[u8; 8] = b"SCEMB01\n";

/// Where cached embeddings live: `SOUSCHEF_CACHE_DIR`, else the platform's cache
/// directory (`~/.cache/souschef/embeddings` on Linux).
pub(crate) fn cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("SOUSCHEF_CACHE_DIR").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d));
    }
    dirs::cache_dir().map(|d| d.join("souschef").join("embeddings"))
}

/// What an entry is the embedding of.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CacheKey {
    /// The recording as given.
    pub recording: String,
    /// Its size in bytes and modification time (ns since the epoch): a changed file misses.
    pub version: String,
    /// Camera topic.
    pub topic: String,
    /// Encoder identity.
    pub encoder: String,
    /// Gazing-area identity.
    pub crop: String,
}

impl CacheKey {
    /// The key of a recording file (or directory of frames) as it is now.
    pub fn new(
        recording: &Path,
        topic: &str,
        encoder: &str,
        crop: &str,
    ) -> Result<Self, VisionError> {
        let meta = std::fs::metadata(recording).map_err(|e| VisionError::io(recording, e))?;
        let mtime = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_nanos());
        let canonical =
            std::fs::canonicalize(recording).unwrap_or_else(|_| recording.to_path_buf());
        Ok(CacheKey {
            recording: canonical.display().to_string(),
            version: format!("{}:{mtime}", meta.len()),
            topic: topic.to_string(),
            encoder: encoder.to_string(),
            crop: crop.to_string(),
        })
    }

    fn file_name(&self) -> String {
        let mut h = Sha256::new();
        for part in [
            &self.recording,
            &self.version,
            &self.topic,
            &self.encoder,
            &self.crop,
        ] {
            h.update(part.as_bytes());
            h.update([0u8]);
        }
        format!("{}.emb", hex::encode(&h.finalize()[..16]))
    }
}

/// Cached embeddings of one timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct CachedEmbeddings {
    /// Frame times, seconds.
    pub times: Vec<f64>,
    /// One embedding per frame.
    pub embeddings: Vec<Vec<f32>>,
}

#[derive(Serialize, Deserialize)]
struct Header {
    key: CacheKey,
    dim: usize,
    count: usize,
}

/// An embedding cache in one directory.
#[derive(Debug, Clone)]
pub struct EmbeddingCache {
    dir: PathBuf,
}

impl EmbeddingCache {
    /// A cache in `dir` (created on first store).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        EmbeddingCache { dir: dir.into() }
    }

    /// The cache in [`cache_dir`], if the system has one.
    pub(crate) fn default_location() -> Option<Self> {
        cache_dir().map(Self::new)
    }

    /// The entry for `key`, if stored and intact; a damaged entry counts as missing.
    pub fn load(&self, key: &CacheKey) -> Option<CachedEmbeddings> {
        let bytes = std::fs::read(self.dir.join(key.file_name())).ok()?;
        let rest = bytes.strip_prefix(MAGIC.as_slice())?;
        let nl = rest.iter().position(|b| *b == b'\n')?;
        let header: Header = serde_json::from_slice(&rest[..nl]).ok()?;
        if &header.key != key {
            return None;
        }
        let body = &rest[nl + 1..];
        let need = header.count * 8 + header.count * header.dim * 4;
        if body.len() != need {
            return None;
        }
        let (t, e) = body.split_at(header.count * 8);
        let times = t
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        let flat: Vec<f32> = e
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
            .collect();
        let embeddings = if header.dim == 0 {
            vec![Vec::new(); header.count]
        } else {
            flat.chunks_exact(header.dim).map(<[f32]>::to_vec).collect()
        };
        Some(CachedEmbeddings { times, embeddings })
    }

    /// Stores an entry atomically.
    pub fn store(&self, key: &CacheKey, value: &CachedEmbeddings) -> Result<(), VisionError> {
        let dim = value.embeddings.first().map_or(0, Vec::len);
        if value.times.len() != value.embeddings.len()
            || value.embeddings.iter().any(|e| e.len() != dim)
        {
            return Err(VisionError::Mismatch(
                "cache entry with ragged embeddings".into(),
            ));
        }
        let header = Header {
            key: key.clone(),
            dim,
            count: value.times.len(),
        };
        let mut bytes = MAGIC.to_vec();
        bytes
            .extend(serde_json::to_vec(&header).map_err(|e| VisionError::Mismatch(e.to_string()))?);
        bytes.push(b'\n');
        for t in &value.times {
            bytes.extend(t.to_le_bytes());
        }
        for e in &value.embeddings {
            for v in e {
                bytes.extend(v.to_le_bytes());
            }
        }
        let path = self.dir.join(key.file_name());
        crate::session::fs::write_atomic(&path, &bytes).map_err(|e| VisionError::io(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_round_trip_and_miss_on_change() {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("a.mcap");
        std::fs::write(&rec, b"one").unwrap();
        let cache = EmbeddingCache::new(dir.path().join("cache"));
        let key = CacheKey::new(&rec, "/cam", "builtin-v1", "content:0,0,4,4").unwrap();
        assert!(cache.load(&key).is_none());
        let value = CachedEmbeddings {
            times: vec![0.0, 0.1],
            embeddings: vec![vec![1.0, 2.0], vec![3.0, 4.5]],
        };
        cache.store(&key, &value).unwrap();
        assert_eq!(cache.load(&key).unwrap(), value);
        let other_crop = CacheKey {
            crop: "entire:0,0,8,8".into(),
            ..key.clone()
        };
        assert!(cache.load(&other_crop).is_none());
        std::fs::write(&rec, b"changed!").unwrap();
        let changed = CacheKey::new(&rec, "/cam", "builtin-v1", "content:0,0,4,4").unwrap();
        assert!(cache.load(&changed).is_none());
        // A torn entry is a miss, not an error.
        let file = dir.path().join("cache").join(key.file_name());
        let bytes = std::fs::read(&file).unwrap();
        std::fs::write(&file, &bytes[..bytes.len() - 3]).unwrap();
        assert!(cache.load(&key).is_none());
    }
}
