//! Recipe -> cooking functions with a language model: prompt rendering from named slots,
//! the backends (OpenAI-compatible, Anthropic, Gemini), the convert loop that validates
//! each reply and feeds the errors back, and the on-disk response cache.
//!
//! The pieces are kept apart so each can be checked on its own: [`prompt`] turns
//! editable templates into text, [`config`] reads the per-backend TOML sections,
//! [`backend`] speaks the three wire formats with retries, [`cache`] stores every
//! request and reply under the session so a conversion can be replayed offline,
//! [`convert`] runs parse -> validate -> feedback turns until a reply validates, and
//! [`conversion`] puts it all together (backend chosen from the configuration or a
//! session, the offline converter included) for the command line and the console.

pub mod backend;
pub mod cache;
pub mod config;
pub mod conversion;
pub mod convert;
pub mod eval;
pub mod prompt;
pub mod validate;

use std::path::PathBuf;

/// Everything that can go wrong between a recipe and a model's reply.
///
/// No variant ever carries an API key: keys are read from the environment at request
/// time and only the *name* of the variable is reported.
#[derive(Debug, thiserror::Error)]
pub enum LlmError {
    /// The configuration file or a command-line override is invalid.
    #[error("{origin}: {message}")]
    Config {
        /// Where the bad value came from (a file path, or `--flag`).
        origin: String,
        /// What is wrong, naming the offending field.
        message: String,
    },
    /// The environment variable that should hold the API key is not set.
    #[error("backend {backend}: the API key variable {var} is not set in the environment")]
    MissingKey {
        /// The backend's name.
        backend: String,
        /// The environment variable's name (never its value).
        var: String,
    },
    /// The API refused the key (HTTP 401 or 403).
    #[error(
        "backend {backend}: HTTP {status}: the API key from {var} was refused (check the key \
         and its permissions): {message}"
    )]
    Unauthorized {
        /// The backend's name.
        backend: String,
        /// 401 or 403.
        status: u16,
        /// The environment variable the key was read from.
        var: String,
        /// The API's own explanation, if any.
        message: String,
    },
    /// The API answered 404: the model name or the base URL is wrong.
    #[error(
        "backend {backend}: HTTP 404 from {url}: unknown model {model:?} or wrong base_url: {message}"
    )]
    NotFound {
        /// The backend's name.
        backend: String,
        /// The URL that was requested.
        url: String,
        /// The model asked for.
        model: String,
        /// The API's own explanation, if any.
        message: String,
    },
    /// No reply arrived within the configured timeout.
    #[error("backend {backend}: no reply from {url} within {seconds} s (timeout)")]
    Timeout {
        /// The backend's name.
        backend: String,
        /// The URL that was requested.
        url: String,
        /// The configured timeout.
        seconds: f64,
    },
    /// Any other HTTP error status, or a retryable one that persisted through every retry.
    #[error("backend {backend}: HTTP {status} from {url} after {tries} tries: {message}")]
    Status {
        /// The backend's name.
        backend: String,
        /// The URL that was requested.
        url: String,
        /// The last status seen.
        status: u16,
        /// How many requests were sent.
        tries: u32,
        /// The API's own explanation, if any.
        message: String,
    },
    /// The server could not be reached or the connection broke.
    #[error("backend {backend}: cannot talk to {url}: {message}")]
    Transport {
        /// The backend's name.
        backend: String,
        /// The URL that was requested.
        url: String,
        /// What the HTTP client reported.
        message: String,
    },
    /// The reply body is not JSON.
    #[error(
        "backend {backend}: the reply body is not valid JSON ({message}); it starts with {start:?}"
    )]
    MalformedBody {
        /// The backend's name.
        backend: String,
        /// The JSON parser's message.
        message: String,
        /// The first characters of the body.
        start: String,
    },
    /// The reply is JSON but lacks the field the API documents.
    #[error("backend {backend}: the reply lacks the field `{field}` that the API promises")]
    MissingField {
        /// The backend's name.
        backend: String,
        /// The JSON path of the missing field, e.g. `choices[0].message.content`.
        field: String,
    },
    /// `--replay` was asked for but the cache holds no reply for this request.
    #[error(
        "replay: no cached reply for this request (key {key}) in {dir}; run once without \
         --replay to record it"
    )]
    CacheMiss {
        /// The request's cache key.
        key: String,
        /// The cache directory that was searched.
        dir: PathBuf,
    },
    /// Reading or writing the cache failed, or a cache entry is damaged.
    #[error("cache {path}: {message}")]
    Cache {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A prompt template is malformed or cannot be read.
    #[error("prompt template {origin}: {message}")]
    Template {
        /// The template's file (or `built-in NAME`).
        origin: String,
        /// What is wrong, with line and column where it applies.
        message: String,
    },
    /// A scene file (or bundled scene) cannot be read or parsed.
    #[error("scene {origin}: {message}")]
    Scene {
        /// The scene's file or bundled name.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The offline converter's lexicon file has a mistake.
    #[error(transparent)]
    Lexicon(crate::recipe::lexicon::LexiconError),
    /// The recipe cannot be sent (empty, or far too long).
    #[error("recipe: {message}")]
    Recipe {
        /// What is wrong with it.
        message: String,
    },
    /// The session directory cannot be opened.
    #[error(transparent)]
    Session(#[from] crate::session::SessionError),
    /// The async runtime that drives the requests could not be started.
    #[error("cannot start the request runtime: {0}")]
    Runtime(String),
}

/// Shorthand for results of this module.
pub type Result<T> = std::result::Result<T, LlmError>;
