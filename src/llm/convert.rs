//! The convert loop: ask, parse and validate the reply, send the errors back as a
//! follow-up turn, and try again, up to a number of attempts. Every attempt is kept.
//!
//! Validation is given from outside ([`Validator`]) because it needs the cooking
//! functions, the scene and the planner, which live above this module's concerns; the
//! loop only needs the verdict for a reply.

use serde::Serialize;

use super::backend::{Backend, Message};
use super::cache::{Cache, RequestKey};
use super::prompt::PromptSet;
use super::{LlmError, Result};

/// The default number of attempts (the first reply and two feedback turns).
pub const DEFAULT_ATTEMPTS: u32 = 3;

/// The verdict on one reply.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Checked {
    /// The calls read from the reply, written back out one per call (`pour(egg, pot)`).
    pub functions: Vec<String>,
    /// What makes the reply unusable; the feedback turn lists these.
    pub errors: Vec<String>,
    /// What looks suspicious but does not block the sequence.
    pub warnings: Vec<String>,
}

/// Judges a model's reply.
pub trait Validator {
    /// Parses `reply` and checks the calls found in it.
    fn check(&self, reply: &str) -> Checked;
}

/// One request and the verdict on its reply.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Attempt {
    /// The reply's text, as the model wrote it.
    pub reply: String,
    /// The errors found in it.
    pub errors: Vec<String>,
    /// The warnings found in it.
    pub warnings: Vec<String>,
    /// The calls read from it.
    pub functions: Vec<String>,
    /// Whether the reply came from the cache rather than the network.
    pub cached: bool,
    /// The cache key of the request.
    pub key: String,
}

/// The outcome of a conversion: every attempt and the final sequence.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Conversion {
    /// The backend's name.
    pub backend: String,
    /// The model's name.
    pub model: String,
    /// Every attempt, in order.
    pub attempts: Vec<Attempt>,
    /// The last attempt's calls.
    pub functions: Vec<String>,
    /// The last attempt's warnings.
    pub warnings: Vec<String>,
    /// Whether the last attempt validated.
    pub ok: bool,
}

impl Conversion {
    /// The last attempt's errors (empty when the conversion validated).
    pub fn errors(&self) -> &[String] {
        self.attempts.last().map_or(&[], |a| a.errors.as_slice())
    }
}

/// Answers requests from the cache, then the network (unless replaying).
#[derive(Debug, Clone)]
pub struct Asker {
    backend: Backend,
    cache: Option<Cache>,
    replay: bool,
    prompt: String,
    recipe: String,
}

impl Asker {
    /// An asker over `backend`, storing replies in `cache`; with `replay`, only the cache
    /// answers and a miss is an error.
    pub fn new(backend: Backend, cache: Option<Cache>, replay: bool) -> Result<Self> {
        if replay && cache.is_none() {
            return Err(LlmError::Config {
                origin: "--replay".to_string(),
                message: "replay needs a session cache directory".to_string(),
            });
        }
        Ok(Asker {
            backend,
            cache,
            replay,
            prompt: String::new(),
            recipe: String::new(),
        })
    }

    /// The same asker for one conversion: the prompt template and the recipe become
    /// part of every request's cache key.
    pub(crate) fn for_recipe(mut self, prompt: &str, recipe: &str) -> Self {
        self.prompt = prompt.to_string();
        self.recipe = recipe.to_string();
        self
    }

    /// The backend asked.
    pub fn backend(&self) -> &Backend {
        &self.backend
    }

    /// The cache key of `messages` for this backend and its parameters.
    pub(crate) fn request_key(&self, messages: &[Message]) -> RequestKey {
        let config = self.backend.config();
        RequestKey {
            backend: config.kind.to_string(),
            base_url: config.base_url.clone(),
            model: config.model.clone(),
            prompt: self.prompt.clone(),
            recipe: self.recipe.clone(),
            temperature: config.temperature,
            max_tokens: config.max_tokens,
            messages: messages.to_vec(),
        }
    }

    /// The reply to `messages` and whether it came from the cache. A cached reply that
    /// failed validation is not served: the request goes to the network again (with
    /// `replay`, that is an error).
    pub async fn ask(&self, messages: &[Message]) -> Result<(String, bool, String)> {
        let request = self.request_key(messages);
        let key = request.hash();
        if let Some(cache) = &self.cache {
            let entry = cache.get(&request)?;
            let rejected = entry.as_ref().is_some_and(|e| e.rejected.is_some());
            if let Some(entry) = entry.filter(|e| e.rejected.is_none()) {
                return Ok((entry.reply, true, key));
            }
            if self.replay {
                if rejected {
                    return Err(LlmError::Cache {
                        path: cache.dir().join(format!("{key}.json")),
                        message: "the cached reply failed validation and is not served again; \
                                  convert without --replay to ask anew"
                            .to_string(),
                    });
                }
                return Err(LlmError::CacheMiss {
                    key,
                    dir: cache.dir().to_path_buf(),
                });
            }
        }
        let reply = self.backend.complete(messages).await?;
        if let Some(cache) = &self.cache {
            cache.put(&request, &reply.text, &reply.raw)?;
        }
        Ok((reply.text, false, key))
    }

    /// Marks the cached reply to `messages` as failed with `errors`, so it is not served
    /// again.
    pub(crate) fn reject(&self, messages: &[Message], errors: &[String]) -> Result<()> {
        match &self.cache {
            Some(cache) => cache.reject(&self.request_key(messages), errors),
            None => Ok(()),
        }
    }
}

/// What the prompts are filled with, already written out as text.
#[derive(Debug, Clone, Copy)]
pub struct PromptInputs<'a> {
    /// The templates and examples.
    pub prompts: &'a PromptSet,
    /// The function catalogue, one signature per line.
    pub functions: &'a str,
    /// The scene's objects with their kinds.
    pub objects: &'a str,
    /// The recipe to convert.
    pub recipe: &'a str,
}

/// Converts the recipe: up to `attempts` requests, each after the first carrying the
/// previous reply and a feedback turn with its errors.
pub async fn convert(
    asker: &Asker,
    inputs: PromptInputs<'_>,
    validator: &dyn Validator,
    attempts: u32,
) -> Result<Conversion> {
    let first = inputs
        .prompts
        .render_convert(inputs.functions, inputs.objects, inputs.recipe)?;
    let mut messages = vec![Message::user(first)];
    let mut done = Vec::new();
    // How many turns each request had, and its reply's errors.
    let mut asked: Vec<(usize, Vec<String>)> = Vec::new();
    for number in 1..=attempts.max(1) {
        let (reply, cached, key) = asker.ask(&messages).await?;
        let checked = validator.check(&reply);
        let failed = !checked.errors.is_empty();
        asked.push((messages.len(), checked.errors.clone()));
        if failed && number < attempts {
            let feedback = inputs.prompts.render_feedback(
                &checked.errors,
                inputs.functions,
                inputs.objects,
                inputs.recipe,
            )?;
            messages.push(Message::assistant(reply.clone()));
            messages.push(Message::user(feedback));
        }
        done.push(Attempt {
            reply,
            errors: checked.errors,
            warnings: checked.warnings,
            functions: checked.functions,
            cached,
            key,
        });
        if !failed {
            break;
        }
    }
    let ok = done.last().is_some_and(|a: &Attempt| a.errors.is_empty());
    if !ok {
        // A conversation that ended invalid is never replayed: each of its replies is
        // marked rejected, so the next conversion asks the model anew. (The failed first
        // turns of a conversation that a correction made valid stay, so it replays.)
        for (turns, errors) in &asked {
            asker.reject(&messages[..*turns], errors)?;
        }
    }
    let config = asker.backend().config();
    let last = done.last().cloned();
    Ok(Conversion {
        backend: config.kind.to_string(),
        model: config.model.clone(),
        functions: last
            .as_ref()
            .map(|a| a.functions.clone())
            .unwrap_or_default(),
        warnings: last
            .as_ref()
            .map(|a| a.warnings.clone())
            .unwrap_or_default(),
        ok: last.is_some_and(|a| a.errors.is_empty()),
        attempts: done,
    })
}
