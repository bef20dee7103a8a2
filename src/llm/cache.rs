//! The response cache: every request and reply of a conversion, stored under the
//! session (`sessions/NAME/llm/KEY.json`).
//!
//! The key is the SHA-256 of the backend, its base URL, the model, the prompt template,
//! the recipe, the whole rendered conversation and the sampling parameters, so a
//! changed server, prompt, example, recipe or setting is a different request. Each entry
//! is a readable JSON file written atomically (temp file, fsync, rename), so a session
//! can be reviewed and replayed without the network. The replies of a conversation that
//! ended invalid are marked rejected in their entries and never served again: the next
//! conversion asks anew instead of repeating the same failure.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};

use super::backend::Message;
use super::{LlmError, Result};

/// What identifies a request: every input the reply depends on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RequestKey {
    /// The backend's name (`openai`, `anthropic`, `gemini`).
    pub backend: String,
    /// The server the request goes to.
    #[serde(default)]
    pub base_url: String,
    /// The model name.
    pub model: String,
    /// The conversion prompt's template, as loaded (before its slots are filled).
    #[serde(default)]
    pub prompt: String,
    /// The recipe being converted.
    #[serde(default)]
    pub recipe: String,
    /// Sampling temperature.
    pub temperature: f64,
    /// Reply length bound.
    pub max_tokens: u32,
    /// The conversation sent, turn by turn.
    pub messages: Vec<Message>,
}

impl RequestKey {
    /// The hex SHA-256 of the key's canonical JSON form.
    pub(crate) fn hash(&self) -> String {
        let canonical = json!({
            "backend": self.backend,
            "base_url": self.base_url,
            "model": self.model,
            "prompt": self.prompt,
            "recipe": self.recipe,
            "temperature": self.temperature,
            "max_tokens": self.max_tokens,
            "messages": self.messages,
        });
        let mut hasher = Sha256::new();
        hasher.update(canonical.to_string().as_bytes());
        hex::encode(hasher.finalize())
    }
}

/// A stored request and its reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The hash the entry is filed under.
    pub key: String,
    /// The request.
    pub request: RequestKey,
    /// The reply's text.
    pub reply: String,
    /// The whole response body as the API sent it.
    pub raw: Value,
    /// When the reply was received (RFC 3339, UTC).
    pub recorded_at: String,
    /// Why the reply failed validation, when it did; such a reply is never served again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rejected: Option<Vec<String>>,
}

/// A cache directory.
#[derive(Debug, Clone)]
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// The cache at `dir` (created on the first write).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache { dir: dir.into() }
    }

    /// The directory entries are stored in.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path_of(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.json"))
    }

    /// The stored entry for `request`, if any (rejected ones included); a damaged entry
    /// is an error, not a miss.
    pub fn get(&self, request: &RequestKey) -> Result<Option<Entry>> {
        let key = request.hash();
        let path = self.path_of(&key);
        let text = match fs::read_to_string(&path) {
            Ok(text) => text,
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(err) => {
                return Err(LlmError::Cache {
                    path,
                    message: format!("cannot read: {err}"),
                });
            }
        };
        let entry: Entry = serde_json::from_str(&text).map_err(|err| LlmError::Cache {
            path: path.clone(),
            message: format!("damaged entry: {err}"),
        })?;
        if entry.request != *request {
            return Err(LlmError::Cache {
                path,
                message: "the entry's request does not match its key".to_string(),
            });
        }
        Ok(Some(entry))
    }

    /// Stores the reply to `request` atomically and returns the entry.
    pub fn put(&self, request: &RequestKey, reply: &str, raw: &Value) -> Result<Entry> {
        let entry = Entry {
            key: request.hash(),
            request: request.clone(),
            reply: reply.to_string(),
            raw: raw.clone(),
            recorded_at: chrono::Utc::now().to_rfc3339(),
            rejected: None,
        };
        self.write(&entry)?;
        Ok(entry)
    }

    /// Marks the stored reply to `request` as having failed validation with `errors`,
    /// so that it is never served again. A request with no entry is left alone.
    pub(crate) fn reject(&self, request: &RequestKey, errors: &[String]) -> Result<()> {
        let Some(mut entry) = self.get(request)? else {
            return Ok(());
        };
        entry.rejected = Some(errors.to_vec());
        self.write(&entry)
    }

    fn write(&self, entry: &Entry) -> Result<()> {
        let path = self.path_of(&entry.key);
        let text = serde_json::to_string_pretty(&entry).map_err(|err| LlmError::Cache {
            path: path.clone(),
            message: format!("cannot encode: {err}"),
        })?;
        crate::session::fs::write_atomic(&path, text.as_bytes()).map_err(|err| LlmError::Cache {
            path,
            message: format!("cannot write: {err}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(prompt: &str) -> RequestKey {
        RequestKey {
            backend: "openai".into(),
            base_url: "https://api.openai.com/v1".into(),
            model: "m".into(),
            prompt: "template".into(),
            recipe: "recipe".into(),
            temperature: 0.0,
            max_tokens: 100,
            messages: vec![Message::user(prompt)],
        }
    }

    #[test]
    fn key_changes_with_every_input() {
        let base = request("p");
        let mut other = base.clone();
        other.temperature = 0.5;
        assert_ne!(base.hash(), other.hash());
        assert_ne!(base.hash(), request("q").hash());
        let mut other = base.clone();
        other.model = "n".into();
        assert_ne!(base.hash(), other.hash());
        let mut other = base.clone();
        other.base_url = "http://localhost:11434/v1".into();
        assert_ne!(
            base.hash(),
            other.hash(),
            "another server is another request"
        );
        let mut other = base.clone();
        other.prompt = "another template".into();
        assert_ne!(base.hash(), other.hash());
        let mut other = base.clone();
        other.recipe = "another recipe".into();
        assert_ne!(base.hash(), other.hash());
        let mut other = base.clone();
        other.backend = "anthropic".into();
        assert_ne!(base.hash(), other.hash());
        assert_eq!(base.hash(), request("p").hash());
    }

    #[test]
    fn stores_and_finds_entries() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path().join("llm"));
        let req = request("p");
        assert!(cache.get(&req).unwrap().is_none());
        cache
            .put(&req, "boil(water, boiled-water)", &json!({"x": 1}))
            .unwrap();
        let entry = cache.get(&req).unwrap().unwrap();
        assert_eq!(entry.reply, "boil(water, boiled-water)");
        assert!(cache.get(&request("other")).unwrap().is_none());
        cache.reject(&req, &["bad".to_string()]).unwrap();
        let entry = cache.get(&req).unwrap().unwrap();
        assert_eq!(entry.rejected, Some(vec!["bad".to_string()]));
        assert_eq!(entry.reply, "boil(water, boiled-water)");
        cache.reject(&request("never stored"), &[]).unwrap();
        let path = dir.path().join("llm").join(format!("{}.json", req.hash()));
        fs::write(&path, "{broken").unwrap();
        assert!(cache.get(&req).is_err());
    }
}
