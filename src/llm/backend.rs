//! The three chat wire formats over reqwest (rustls), with retries.
//!
//! * OpenAI chat completions: `POST {base_url}/chat/completions`, `authorization: Bearer`,
//!   reply text at `choices[0].message.content`. Ollama, vLLM, llama.cpp's server and
//!   LM Studio speak the same format at their own base URL.
//! * Anthropic Messages: `POST {base_url}/v1/messages`, `x-api-key` and
//!   `anthropic-version`, reply text in the `text` blocks of `content`.
//! * Gemini: `POST {base_url}/v1beta/models/{model}:generateContent`, `x-goog-api-key`,
//!   reply text in `candidates[0].content.parts[].text`.
//!
//! 429 and 5xx replies are retried with exponential backoff and jitter, waiting at least
//! what `Retry-After` asks. The key is read from its environment variable for each
//! request, marked sensitive in the headers, and scrubbed from any text that ends up in
//! an error.

use std::time::Duration;

use rand::Rng;
use reqwest::header::{HeaderMap, HeaderValue};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::config::{BackendConfig, BackendKind};
use super::{LlmError, Result};

/// The version header the Anthropic Messages API requires.
pub(crate) const ANTHROPIC_VERSION: &str = "2023-06-01";
/// The longest wait souschef accepts between two tries, whatever `Retry-After` says.
pub(crate) const MAX_RETRY_DELAY: Duration = Duration::from_secs(60);

/// Who speaks a turn of the conversation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// souschef (the prompt and the feedback turns).
    User,
    /// The model.
    Assistant,
}

/// One turn of the conversation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Message {
    /// Who speaks.
    pub role: Role,
    /// What is said.
    pub content: String,
}

impl Message {
    /// A turn of souschef's.
    pub fn user(content: impl Into<String>) -> Self {
        Message {
            role: Role::User,
            content: content.into(),
        }
    }

    /// A turn of the model's.
    pub fn assistant(content: impl Into<String>) -> Self {
        Message {
            role: Role::Assistant,
            content: content.into(),
        }
    }
}

/// A model's reply: the text, and the whole body for the record.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// The reply's text.
    pub text: String,
    /// The decoded response body as the API sent it.
    pub raw: Value,
}

/// An API key read from the environment; its `Debug` never shows it.
struct ApiKey(String);

impl std::fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ApiKey(<redacted>)")
    }
}

/// A client for one configured backend.
#[derive(Debug, Clone)]
pub struct Backend {
    config: BackendConfig,
    client: reqwest::Client,
}

impl Backend {
    /// Builds the HTTP client for `config`.
    pub fn new(config: BackendConfig) -> Result<Self> {
        let client = reqwest::Client::builder()
            .timeout(config.timeout)
            .connect_timeout(config.timeout.min(Duration::from_secs(10)))
            .build()
            .map_err(|err| LlmError::Transport {
                backend: config.kind.to_string(),
                url: config.base_url.clone(),
                message: format!("cannot build the HTTP client: {err}"),
            })?;
        Ok(Backend { config, client })
    }

    /// The configuration this client was built from.
    pub fn config(&self) -> &BackendConfig {
        &self.config
    }

    /// The URL requests go to.
    pub(crate) fn endpoint(&self) -> String {
        let base = &self.config.base_url;
        match self.config.kind {
            BackendKind::OpenAi => format!("{base}/chat/completions"),
            BackendKind::Anthropic => format!("{base}/v1/messages"),
            BackendKind::Gemini => {
                format!("{base}/v1beta/models/{}:generateContent", self.config.model)
            }
        }
    }

    /// The JSON body for `messages` in this backend's wire format.
    pub(crate) fn request_body(&self, messages: &[Message]) -> Value {
        let c = &self.config;
        match c.kind {
            BackendKind::OpenAi => json!({
                "model": c.model,
                "messages": messages,
                "temperature": c.temperature,
                "max_tokens": c.max_tokens,
            }),
            BackendKind::Anthropic => json!({
                "model": c.model,
                "max_tokens": c.max_tokens,
                "temperature": c.temperature,
                "messages": messages,
            }),
            BackendKind::Gemini => {
                let contents: Vec<Value> = messages
                    .iter()
                    .map(|m| {
                        let role = match m.role {
                            Role::User => "user",
                            Role::Assistant => "model",
                        };
                        json!({"role": role, "parts": [{"text": m.content}]})
                    })
                    .collect();
                json!({
                    "contents": contents,
                    "generationConfig": {
                        "temperature": c.temperature,
                        "maxOutputTokens": c.max_tokens,
                    },
                })
            }
        }
    }

    fn read_key(&self) -> Result<Option<ApiKey>> {
        match std::env::var(&self.config.api_key_env) {
            Ok(key) if !key.trim().is_empty() => Ok(Some(ApiKey(key.trim().to_string()))),
            _ if self.config.key_optional() => Ok(None),
            _ => Err(LlmError::MissingKey {
                backend: self.config.kind.to_string(),
                var: self.config.api_key_env.clone(),
            }),
        }
    }

    fn headers(&self, key: Option<&ApiKey>) -> Result<HeaderMap> {
        let mut headers = HeaderMap::new();
        headers.insert("content-type", HeaderValue::from_static("application/json"));
        let secret = |value: String| {
            let mut value = HeaderValue::from_str(&value).map_err(|_| LlmError::Config {
                origin: format!("environment variable {}", self.config.api_key_env),
                message: "the key holds characters that cannot go in an HTTP header".to_string(),
            })?;
            value.set_sensitive(true);
            Ok::<_, LlmError>(value)
        };
        match self.config.kind {
            BackendKind::OpenAi => {
                if let Some(key) = key {
                    headers.insert("authorization", secret(format!("Bearer {}", key.0))?);
                }
            }
            BackendKind::Anthropic => {
                if let Some(key) = key {
                    headers.insert("x-api-key", secret(key.0.clone())?);
                }
                headers.insert(
                    "anthropic-version",
                    HeaderValue::from_static(ANTHROPIC_VERSION),
                );
            }
            BackendKind::Gemini => {
                if let Some(key) = key {
                    headers.insert("x-goog-api-key", secret(key.0.clone())?);
                }
            }
        }
        Ok(headers)
    }

    /// Sends `messages` and returns the model's reply, retrying 429 and 5xx replies.
    pub async fn complete(&self, messages: &[Message]) -> Result<Reply> {
        let key = self.read_key()?;
        let headers = self.headers(key.as_ref())?;
        let url = self.endpoint();
        let body = self.request_body(messages);
        let backend = self.config.kind.to_string();
        let scrub = |text: &str| match &key {
            Some(k) if !k.0.is_empty() => text.replace(&k.0, "<redacted>"),
            _ => text.to_string(),
        };
        let mut tries = 0u32;
        loop {
            tries += 1;
            let sent = self
                .client
                .post(&url)
                .headers(headers.clone())
                .json(&body)
                .send()
                .await;
            let response = match sent {
                Ok(response) => response,
                Err(err) => return Err(self.transport_error(&url, &err, &scrub)),
            };
            let status = response.status().as_u16();
            let retry_after = response
                .headers()
                .get("retry-after")
                .and_then(|v| v.to_str().ok())
                .and_then(parse_retry_after);
            let text = match response.text().await {
                Ok(text) => text,
                Err(err) => return Err(self.transport_error(&url, &err, &scrub)),
            };
            if (200..300).contains(&status) {
                return parse_reply(self.config.kind, &text);
            }
            let message = scrub(&api_message(&text));
            match status {
                401 | 403 => {
                    return Err(LlmError::Unauthorized {
                        backend,
                        status,
                        var: self.config.api_key_env.clone(),
                        message,
                    });
                }
                404 => {
                    return Err(LlmError::NotFound {
                        backend,
                        url,
                        model: self.config.model.clone(),
                        message,
                    });
                }
                429 | 500..=599 if tries <= self.config.retries => {
                    tokio::time::sleep(retry_delay(self.config.backoff, tries, retry_after)).await;
                }
                _ => {
                    return Err(LlmError::Status {
                        backend,
                        url,
                        status,
                        tries,
                        message,
                    });
                }
            }
        }
    }

    fn transport_error(
        &self,
        url: &str,
        err: &reqwest::Error,
        scrub: &dyn Fn(&str) -> String,
    ) -> LlmError {
        if err.is_timeout() {
            LlmError::Timeout {
                backend: self.config.kind.to_string(),
                url: url.to_string(),
                seconds: self.config.timeout.as_secs_f64(),
            }
        } else {
            let mut message = err.to_string();
            let mut source = std::error::Error::source(err);
            while let Some(cause) = source {
                message.push_str(": ");
                message.push_str(&cause.to_string());
                source = cause.source();
            }
            LlmError::Transport {
                backend: self.config.kind.to_string(),
                url: url.to_string(),
                message: scrub(&message),
            }
        }
    }
}

/// The wait before try number `tries + 1`: `Retry-After` when the server gave one (capped
/// at [`MAX_RETRY_DELAY`]), otherwise `base * 2^(tries-1)` plus up to half as much jitter.
pub(crate) fn retry_delay(base: Duration, tries: u32, retry_after: Option<Duration>) -> Duration {
    if let Some(wait) = retry_after {
        return wait.min(MAX_RETRY_DELAY);
    }
    let exponential = base.saturating_mul(1u32 << (tries.saturating_sub(1)).min(16));
    let jitter = rand::rng().random_range(0.0..0.5);
    exponential.mul_f64(1.0 + jitter).min(MAX_RETRY_DELAY)
}

/// Reads a `Retry-After` value: delay seconds or an HTTP date.
pub(crate) fn parse_retry_after(value: &str) -> Option<Duration> {
    let value = value.trim();
    if let Ok(seconds) = value.parse::<u64>() {
        return Some(Duration::from_secs(seconds));
    }
    let when = chrono::DateTime::parse_from_rfc2822(value).ok()?;
    let wait = when.with_timezone(&chrono::Utc) - chrono::Utc::now();
    Some(wait.to_std().unwrap_or(Duration::ZERO))
}

/// The API's own error message (`error.message` in all three formats), or the start of
/// the body.
fn api_message(body: &str) -> String {
    if let Ok(value) = serde_json::from_str::<Value>(body)
        && let Some(message) = value.pointer("/error/message").and_then(Value::as_str)
    {
        return message.to_string();
    }
    let start: String = body.chars().take(200).collect();
    start.trim().to_string()
}

/// Extracts the reply text from a success body of `kind`, naming the missing field when
/// the body is not what the API documents.
pub(crate) fn parse_reply(kind: BackendKind, body: &str) -> Result<Reply> {
    let backend = kind.to_string();
    let raw: Value = serde_json::from_str(body).map_err(|err| LlmError::MalformedBody {
        backend: backend.clone(),
        message: err.to_string(),
        start: body.chars().take(80).collect(),
    })?;
    let missing = |field: &str| LlmError::MissingField {
        backend: backend.clone(),
        field: field.to_string(),
    };
    let text = match kind {
        BackendKind::OpenAi => {
            let choice = field_at(&raw, "choices", 0).ok_or_else(|| missing("choices[0]"))?;
            let message = choice
                .get("message")
                .ok_or_else(|| missing("choices[0].message"))?;
            message
                .get("content")
                .and_then(Value::as_str)
                .ok_or_else(|| missing("choices[0].message.content"))?
                .to_string()
        }
        BackendKind::Anthropic => {
            let blocks = raw
                .get("content")
                .and_then(Value::as_array)
                .ok_or_else(|| missing("content"))?;
            let texts: Vec<&str> = blocks
                .iter()
                .filter(|b| b.get("type").and_then(Value::as_str) == Some("text"))
                .filter_map(|b| b.get("text").and_then(Value::as_str))
                .collect();
            if texts.is_empty() {
                return Err(missing("content[].text"));
            }
            texts.concat()
        }
        BackendKind::Gemini => {
            let candidate =
                field_at(&raw, "candidates", 0).ok_or_else(|| missing("candidates[0]"))?;
            let parts = candidate
                .pointer("/content/parts")
                .and_then(Value::as_array)
                .ok_or_else(|| missing("candidates[0].content.parts"))?;
            let texts: Vec<&str> = parts
                .iter()
                .filter_map(|p| p.get("text").and_then(Value::as_str))
                .collect();
            if texts.is_empty() {
                return Err(missing("candidates[0].content.parts[].text"));
            }
            texts.concat()
        }
    };
    Ok(Reply { text, raw })
}

fn field_at<'a>(value: &'a Value, name: &str, index: usize) -> Option<&'a Value> {
    value.get(name)?.as_array()?.get(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retry_after_seconds_and_dates() {
        assert_eq!(parse_retry_after("1"), Some(Duration::from_secs(1)));
        assert_eq!(
            parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"),
            Some(Duration::ZERO)
        );
        assert_eq!(parse_retry_after("soon"), None);
    }

    #[test]
    fn backoff_grows_and_honours_retry_after() {
        let base = Duration::from_millis(100);
        let first = retry_delay(base, 1, None);
        let third = retry_delay(base, 3, None);
        assert!(first >= base && first < base.mul_f64(1.5));
        assert!(third >= base * 4 && third < base.mul_f64(6.0));
        assert_eq!(
            retry_delay(base, 1, Some(Duration::from_secs(2))),
            Duration::from_secs(2)
        );
        assert_eq!(
            retry_delay(base, 1, Some(Duration::from_secs(9999))),
            MAX_RETRY_DELAY
        );
    }

    #[test]
    fn missing_fields_are_named() {
        let err = parse_reply(BackendKind::OpenAi, r#"{"choices":[{"message":{}}]}"#).unwrap_err();
        assert!(
            err.to_string().contains("`choices[0].message.content`"),
            "{err}"
        );
        let err = parse_reply(BackendKind::Anthropic, r#"{"id":"x"}"#).unwrap_err();
        assert!(err.to_string().contains("`content`"), "{err}");
        let err = parse_reply(BackendKind::Gemini, r#"{"candidates":[]}"#).unwrap_err();
        assert!(err.to_string().contains("`candidates[0]`"), "{err}");
        let err = parse_reply(BackendKind::Gemini, "{not json").unwrap_err();
        assert!(matches!(err, LlmError::MalformedBody { .. }));
    }

    #[test]
    fn reply_text_is_joined_from_blocks() {
        let reply = parse_reply(
            BackendKind::Anthropic,
            r#"{"content":[{"type":"text","text":"a"},{"type":"tool_use"},{"type":"text","text":"b"}]}"#,
        )
        .unwrap();
        assert_eq!(reply.text, "ab");
        let reply = parse_reply(
            BackendKind::Gemini,
            r#"{"candidates":[{"content":{"role":"model","parts":[{"text":"x"},{"text":"y"}]}}]}"#,
        )
        .unwrap();
        assert_eq!(reply.text, "xy");
    }

    #[test]
    fn api_error_message_is_extracted() {
        assert_eq!(
            api_message(r#"{"error":{"message":"bad key","type":"x"}}"#),
            "bad key"
        );
        assert_eq!(api_message("plain text"), "plain text");
    }
}
