//! The `[llm]` section of souschef's TOML configuration, one sub-table per backend.
//!
//! ```toml
//! [llm]
//! backend = "openai"          # used when --backend is not given; "offline" otherwise
//! attempts = 3                # conversion attempts (first reply + feedback turns)
//! prompts = "prompts"         # directory whose templates override the built-in ones
//!
//! [llm.openai]                # also Ollama, vLLM, llama.cpp, LM Studio via base_url
//! model = "gpt-4o"
//! base_url = "http://127.0.0.1:11434/v1"
//! api_key_env = "OPENAI_API_KEY"   # the *name* of the variable holding the key
//! temperature = 0.0
//! max_tokens = 1024
//! timeout_secs = 60
//! retries = 3
//! backoff_ms = 500
//! ```
//!
//! Keys are never written in the file: only the name of the environment variable.
//! Unknown fields are errors that name the field, so a typo is not silently ignored.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use serde::Deserialize;

use super::{LlmError, Result};

/// The three wire formats souschef speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BackendKind {
    /// OpenAI chat completions, and every server that imitates it.
    OpenAi,
    /// Anthropic's Messages API.
    Anthropic,
    /// Google Gemini's `generateContent`.
    Gemini,
}

impl BackendKind {
    /// Every backend, in the order they are documented.
    pub const ALL: [BackendKind; 3] = [
        BackendKind::OpenAi,
        BackendKind::Anthropic,
        BackendKind::Gemini,
    ];

    /// The name used on the command line, in the configuration and in the cache key.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::OpenAi => "openai",
            BackendKind::Anthropic => "anthropic",
            BackendKind::Gemini => "gemini",
        }
    }

    /// The public endpoint used when no `base_url` is configured.
    pub(crate) fn default_base_url(self) -> &'static str {
        match self {
            BackendKind::OpenAi => "https://api.openai.com/v1",
            BackendKind::Anthropic => "https://api.anthropic.com",
            BackendKind::Gemini => "https://generativelanguage.googleapis.com",
        }
    }

    /// The environment variable read for the key when `api_key_env` is not configured.
    pub(crate) fn default_key_env(self) -> &'static str {
        match self {
            BackendKind::OpenAi => "OPENAI_API_KEY",
            BackendKind::Anthropic => "ANTHROPIC_API_KEY",
            BackendKind::Gemini => "GEMINI_API_KEY",
        }
    }
}

impl fmt::Display for BackendKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BackendKind {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        BackendKind::ALL
            .into_iter()
            .find(|kind| kind.name() == s)
            .ok_or_else(|| format!("unknown backend {s:?} (expected openai, anthropic or gemini)"))
    }
}

/// One backend's table as written in the file; every field is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackendSection {
    /// The model name the API expects.
    pub model: Option<String>,
    /// The API's base URL (for OpenAI-compatible servers, up to and including `/v1`).
    pub base_url: Option<String>,
    /// The environment variable that holds the API key.
    pub api_key_env: Option<String>,
    /// Sampling temperature; 0 unless set.
    pub temperature: Option<f64>,
    /// Upper bound on the reply's length in tokens.
    pub max_tokens: Option<u32>,
    /// Seconds to wait for a whole reply.
    pub timeout_secs: Option<f64>,
    /// How many times a 429 or 5xx reply is retried.
    pub retries: Option<u32>,
    /// Base delay of the exponential backoff, in milliseconds.
    pub backoff_ms: Option<u64>,
}

/// The `[llm]` table as written in the file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LlmSection {
    /// The backend used when none is named on the command line.
    pub backend: Option<String>,
    /// Conversion attempts (the first reply and the feedback turns).
    pub attempts: Option<u32>,
    /// A directory whose `convert.md` / `feedback.md` override the built-in templates.
    pub prompts: Option<PathBuf>,
    /// The OpenAI-compatible backend.
    pub openai: Option<BackendSection>,
    /// The Anthropic backend.
    pub anthropic: Option<BackendSection>,
    /// The Gemini backend.
    pub gemini: Option<BackendSection>,
}

impl LlmSection {
    /// The table of one backend, if the file has it.
    pub(crate) fn backend_section(&self, kind: BackendKind) -> Option<&BackendSection> {
        match kind {
            BackendKind::OpenAi => self.openai.as_ref(),
            BackendKind::Anthropic => self.anthropic.as_ref(),
            BackendKind::Gemini => self.gemini.as_ref(),
        }
    }
}

#[derive(Deserialize)]
struct FileRoot {
    #[serde(default)]
    llm: Option<LlmSection>,
}

/// Reads the `[llm]` table of the TOML file at `path`; other tables belong to other parts
/// of souschef and are left alone.
pub(crate) fn load_file(path: &Path) -> Result<LlmSection> {
    let text = std::fs::read_to_string(path).map_err(|err| LlmError::Config {
        origin: path.display().to_string(),
        message: format!("cannot read: {err}"),
    })?;
    parse_file(&path.display().to_string(), &text)
}

/// The environment variable naming the configuration file.
pub(crate) const CONFIG_ENV: &str = "SOUSCHEF_CONFIG";
/// The configuration file read from the working directory when [`CONFIG_ENV`] is unset.
pub(crate) const CONFIG_FILE: &str = "souschef.toml";

/// The `[llm]` table of the configuration file and the file's name: the file that
/// `SOUSCHEF_CONFIG` names (an error when it is missing), else `souschef.toml` in the
/// working directory if there is one, else an empty table.
pub fn load_configured() -> Result<(LlmSection, String)> {
    match std::env::var_os(CONFIG_ENV) {
        Some(path) => {
            let path = PathBuf::from(path);
            if !path.is_file() {
                return Err(LlmError::Config {
                    origin: CONFIG_ENV.to_string(),
                    message: format!("names {}, which is not a file", path.display()),
                });
            }
            Ok((load_file(&path)?, path.display().to_string()))
        }
        None => {
            let path = PathBuf::from(CONFIG_FILE);
            if path.is_file() {
                Ok((load_file(&path)?, CONFIG_FILE.to_string()))
            } else {
                Ok((LlmSection::default(), CONFIG_FILE.to_string()))
            }
        }
    }
}

/// Parses configuration text; `origin` names it in errors.
pub(crate) fn parse_file(origin: &str, text: &str) -> Result<LlmSection> {
    let root: FileRoot = toml::from_str(text).map_err(|err| LlmError::Config {
        origin: origin.to_string(),
        message: err.to_string().trim_end().to_string(),
    })?;
    Ok(root.llm.unwrap_or_default())
}

/// A fully resolved backend configuration: every value decided, nothing secret inside.
#[derive(Debug, Clone, PartialEq)]
pub struct BackendConfig {
    /// Which wire format.
    pub kind: BackendKind,
    /// The model name.
    pub model: String,
    /// The base URL, without a trailing slash.
    pub base_url: String,
    /// The environment variable that holds the key.
    pub api_key_env: String,
    /// Sampling temperature.
    pub temperature: f64,
    /// Upper bound on the reply's length in tokens.
    pub max_tokens: u32,
    /// Time allowed for one request.
    pub timeout: Duration,
    /// Retries after a 429 or 5xx reply.
    pub retries: u32,
    /// Base delay of the exponential backoff.
    pub backoff: Duration,
}

impl BackendConfig {
    /// Default reply length bound.
    pub(crate) const DEFAULT_MAX_TOKENS: u32 = 1024;
    /// Default request timeout in seconds.
    pub(crate) const DEFAULT_TIMEOUT_SECS: f64 = 60.0;
    /// Default number of retries.
    pub(crate) const DEFAULT_RETRIES: u32 = 3;
    /// Default base backoff in milliseconds.
    pub(crate) const DEFAULT_BACKOFF_MS: u64 = 500;

    /// Decides every value of `kind` from the file's table and the command-line
    /// overrides; `origin` names the file in errors.
    pub fn resolve(
        kind: BackendKind,
        section: Option<&BackendSection>,
        origin: &str,
        model: Option<&str>,
        base_url: Option<&str>,
    ) -> Result<Self> {
        let empty = BackendSection::default();
        let section = section.unwrap_or(&empty);
        let field = |name: &str, message: String| LlmError::Config {
            origin: format!("{origin}: [llm.{kind}] {name}"),
            message,
        };
        let model = model
            .map(str::to_string)
            .or_else(|| section.model.clone())
            .filter(|m| !m.trim().is_empty())
            .ok_or_else(|| LlmError::Config {
                origin: format!("backend {kind}"),
                message: format!("no model: pass --model or set `model` in [llm.{kind}]"),
            })?;
        let base_url = base_url
            .map(str::to_string)
            .or_else(|| section.base_url.clone())
            .unwrap_or_else(|| kind.default_base_url().to_string());
        if !(base_url.starts_with("http://") || base_url.starts_with("https://")) {
            return Err(field(
                "base_url",
                format!("{base_url:?} is not an http:// or https:// URL"),
            ));
        }
        let temperature = section.temperature.unwrap_or(0.0);
        if !(0.0..=2.0).contains(&temperature) {
            return Err(field(
                "temperature",
                format!("{temperature} is outside 0..=2"),
            ));
        }
        let max_tokens = section.max_tokens.unwrap_or(Self::DEFAULT_MAX_TOKENS);
        if max_tokens == 0 {
            return Err(field("max_tokens", "must be at least 1".to_string()));
        }
        let timeout_secs = section.timeout_secs.unwrap_or(Self::DEFAULT_TIMEOUT_SECS);
        if !(timeout_secs.is_finite() && timeout_secs > 0.0) {
            return Err(field(
                "timeout_secs",
                format!("{timeout_secs} is not a positive number"),
            ));
        }
        let api_key_env = section
            .api_key_env
            .clone()
            .unwrap_or_else(|| kind.default_key_env().to_string());
        if api_key_env.is_empty() || api_key_env.contains(['=', '\0']) {
            return Err(field(
                "api_key_env",
                "must name an environment variable".to_string(),
            ));
        }
        Ok(BackendConfig {
            kind,
            model,
            base_url: base_url.trim_end_matches('/').to_string(),
            api_key_env,
            temperature,
            max_tokens,
            timeout: Duration::from_secs_f64(timeout_secs),
            retries: section.retries.unwrap_or(Self::DEFAULT_RETRIES),
            backoff: Duration::from_millis(section.backoff_ms.unwrap_or(Self::DEFAULT_BACKOFF_MS)),
        })
    }

    /// Whether the request may go without a key: only OpenAI-compatible servers at a
    /// base URL other than OpenAI's own (local Ollama, vLLM, llama.cpp, LM Studio).
    pub(crate) fn key_optional(&self) -> bool {
        self.kind == BackendKind::OpenAi && self.base_url != BackendKind::OpenAi.default_base_url()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_llm_table_and_ignores_others() {
        let text = r#"
            [vision]
            encoder = "clip"
            [llm]
            backend = "anthropic"
            [llm.anthropic]
            model = "claude-x"
            timeout_secs = 5
        "#;
        let section = parse_file("souschef.toml", text).unwrap();
        assert_eq!(section.backend.as_deref(), Some("anthropic"));
        let config = BackendConfig::resolve(
            BackendKind::Anthropic,
            section.backend_section(BackendKind::Anthropic),
            "souschef.toml",
            None,
            None,
        )
        .unwrap();
        assert_eq!(config.model, "claude-x");
        assert_eq!(config.temperature, 0.0);
        assert_eq!(config.timeout, Duration::from_secs(5));
        assert_eq!(config.api_key_env, "ANTHROPIC_API_KEY");
        assert_eq!(config.base_url, "https://api.anthropic.com");
    }

    #[test]
    fn unknown_field_is_named() {
        let err = parse_file("c.toml", "[llm.openai]\nmodle = \"x\"\n").unwrap_err();
        assert!(err.to_string().contains("modle"), "{err}");
    }

    #[test]
    fn missing_model_and_bad_values_are_errors() {
        let err = BackendConfig::resolve(BackendKind::Gemini, None, "c", None, None).unwrap_err();
        assert!(err.to_string().contains("--model"), "{err}");
        let section = BackendSection {
            temperature: Some(7.0),
            ..BackendSection::default()
        };
        let err = BackendConfig::resolve(BackendKind::OpenAi, Some(&section), "c", Some("m"), None)
            .unwrap_err();
        assert!(err.to_string().contains("temperature"), "{err}");
        let err =
            BackendConfig::resolve(BackendKind::OpenAi, None, "c", Some("m"), Some("ftp://x"))
                .unwrap_err();
        assert!(err.to_string().contains("base_url"), "{err}");
    }

    #[test]
    fn overrides_win_and_local_openai_needs_no_key() {
        let config = BackendConfig::resolve(
            BackendKind::OpenAi,
            None,
            "c",
            Some("llama3"),
            Some("http://127.0.0.1:11434/v1/"),
        )
        .unwrap();
        assert_eq!(config.base_url, "http://127.0.0.1:11434/v1");
        assert!(config.key_optional());
    }
}
