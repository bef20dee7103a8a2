//! A recipe's conversion from end to end, as the command line and the console both run
//! it: which backend the configuration asks for (the rule-based offline converter or a
//! model), the prompts and the scene's objects they are filled with, the convert loop
//! with its cache, and the calls of the result tied back to the recipe lines they came
//! from.
//!
//! A [`Converter`] is built once (from the `[llm]` configuration, a session directory,
//! or by hand) and converts any number of recipe texts.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::backend::Backend;
use super::cache::Cache;
use super::config::{self, BackendConfig, BackendKind, LlmSection};
use super::convert::{self, Asker, Attempt, PromptInputs, Validator};
use super::prompt::{Example, PromptSet, read_examples};
use super::validate::SceneValidator;
use super::{LlmError, Result};
use crate::recipe::function::CookingFunction;
use crate::recipe::lexicon::Lexicon;
use crate::recipe::{Scene, bundled, offline};
use crate::session::{SceneRef, Session};

/// The name the offline converter goes by wherever a backend is named.
pub const OFFLINE: &str = "offline";

/// The worked examples built into the binary: the three egg recipes of `prompts/examples/`.
const BUILTIN_EXAMPLES: [(&str, &str, &str); 3] = [
    (
        "scrambled-egg",
        include_str!("../../prompts/examples/scrambled-egg.md"),
        include_str!("../../prompts/examples/scrambled-egg.functions"),
    ),
    (
        "sunny-side-up",
        include_str!("../../prompts/examples/sunny-side-up.md"),
        include_str!("../../prompts/examples/sunny-side-up.functions"),
    ),
    (
        "poached-egg",
        include_str!("../../prompts/examples/poached-egg.md"),
        include_str!("../../prompts/examples/poached-egg.functions"),
    ),
];

/// What converts: the rule-based reader, or a model behind one of the three wire formats.
#[derive(Debug, Clone, PartialEq)]
pub enum BackendChoice {
    /// The deterministic rule-based converter; no network, no model.
    Offline,
    /// A language model, fully configured.
    Model(BackendConfig),
}

/// Values that win over the configuration file (command-line flags, a session's
/// `[conversion]` table).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Overrides {
    /// `offline`, `openai`, `anthropic` or `gemini`.
    pub backend: Option<String>,
    /// The model name.
    pub model: Option<String>,
    /// The API base URL.
    pub base_url: Option<String>,
}

impl BackendChoice {
    /// The backend that `overrides`, else the `[llm]` table's `backend`, names (offline
    /// when neither does); `origin` names the configuration file in errors.
    pub fn resolve(section: &LlmSection, origin: &str, overrides: &Overrides) -> Result<Self> {
        let (name, from) = match (&overrides.backend, &section.backend) {
            (Some(name), _) => (name.as_str(), "backend".to_string()),
            (None, Some(name)) => (name.as_str(), format!("{origin}: [llm] backend")),
            (None, None) => (OFFLINE, String::new()),
        };
        if name == OFFLINE {
            return Ok(BackendChoice::Offline);
        }
        let kind: BackendKind = name.parse().map_err(|message: String| LlmError::Config {
            origin: from,
            message: format!("{message} (or {OFFLINE})"),
        })?;
        let config = BackendConfig::resolve(
            kind,
            section.backend_section(kind),
            origin,
            overrides.model.as_deref(),
            overrides.base_url.as_deref(),
        )?;
        Ok(BackendChoice::Model(config))
    }

    /// The backend's name: `offline`, `openai`, `anthropic` or `gemini`.
    pub fn name(&self) -> &str {
        match self {
            BackendChoice::Offline => OFFLINE,
            BackendChoice::Model(config) => config.kind.name(),
        }
    }

    /// The model's name (`rule-based` for the offline converter).
    pub fn model(&self) -> &str {
        match self {
            BackendChoice::Offline => offline::NAME,
            BackendChoice::Model(config) => &config.model,
        }
    }
}

/// One call of a conversion with the place in the recipe it came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SourcedCall {
    /// The call as sequence text, e.g. `pour(butter, frying-pan)`.
    pub call: String,
    /// The recipe line (from 1) of the sentence it came from, when known.
    pub line: Option<usize>,
    /// The recipe section (the number of its non-blank line, see [`line_sections`]).
    pub section: Option<usize>,
    /// True when the line was inferred by aligning a model's calls with the rule-based
    /// reading of the recipe, false when the converter read it from the sentence itself.
    pub inferred: bool,
}

/// The outcome of converting one recipe.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct RecipeConversion {
    /// `offline`, `openai`, `anthropic` or `gemini`.
    pub backend: String,
    /// The model's name (`rule-based` offline).
    pub model: String,
    /// Every attempt, in order: the reply (or the offline text), its errors and warnings.
    pub attempts: Vec<Attempt>,
    /// The final sequence, each call with its recipe line and section.
    pub calls: Vec<SourcedCall>,
    /// The final attempt's warnings, and notes on how the conversion was checked.
    pub warnings: Vec<String>,
    /// Whether the final sequence validated.
    pub ok: bool,
}

impl RecipeConversion {
    /// The final sequence's calls as text.
    pub fn functions(&self) -> Vec<String> {
        self.calls.iter().map(|c| c.call.clone()).collect()
    }

    /// The final attempt's errors (empty when the conversion validated).
    pub fn errors(&self) -> &[String] {
        self.attempts.last().map_or(&[], |a| a.errors.as_slice())
    }

    /// Each call with its recipe section, in the shape the console's conversion pane
    /// shows (`(call, section)`).
    pub(crate) fn sectioned(&self) -> Vec<(String, Option<usize>)> {
        self.calls
            .iter()
            .map(|c| (c.call.clone(), c.section))
            .collect()
    }

    /// The errors of every attempt, in order (empty lists for attempts that validated).
    pub(crate) fn attempt_errors(&self) -> Vec<Vec<String>> {
        self.attempts.iter().map(|a| a.errors.clone()).collect()
    }

    /// Whether the rule-based converter produced this, rather than a model.
    pub fn is_offline(&self) -> bool {
        self.backend == OFFLINE
    }
}

/// Converts recipes with one backend, one prompt set and one scene.
#[derive(Debug, Clone)]
pub struct Converter {
    choice: BackendChoice,
    prompts: PromptSet,
    scene: Option<Scene>,
    cache_dir: Option<PathBuf>,
    replay: bool,
    attempts: u32,
    notes: Vec<String>,
    lexicon: Lexicon,
}

impl Converter {
    /// A converter with `choice` and `prompts`, no scene, no cache and the default
    /// number of attempts.
    pub fn new(choice: BackendChoice, prompts: PromptSet) -> Self {
        Converter {
            choice,
            prompts,
            scene: None,
            cache_dir: None,
            replay: false,
            attempts: convert::DEFAULT_ATTEMPTS,
            notes: Vec::new(),
            lexicon: Lexicon::builtin(),
        }
    }

    /// The converter the `[llm]` table and `overrides` describe: its backend, its
    /// prompts (see [`prompts_for`]) and its number of attempts.
    pub fn from_config(section: &LlmSection, origin: &str, overrides: &Overrides) -> Result<Self> {
        let choice = BackendChoice::resolve(section, origin, overrides)?;
        let converter =
            Converter::new(choice, prompts_for(section)?).with_lexicon(lexicon_for(section)?);
        match section.attempts {
            Some(attempts) => converter
                .with_attempts(attempts)
                .map_err(|_| LlmError::Config {
                    origin: format!("{origin}: [llm] attempts"),
                    message: "must be at least 1".to_string(),
                }),
            None => Ok(converter),
        }
    }

    /// The converter of an open session: the backend and model of its `[conversion]`
    /// table over the `[llm]` table, its scene, and its `llm/` cache.
    pub fn for_session(session: &Session, section: &LlmSection, origin: &str) -> Result<Self> {
        let overrides = Overrides {
            backend: Some(session.config.conversion.backend.clone()),
            model: session.config.conversion.model.clone(),
            base_url: None,
        };
        let mut converter = Converter::from_config(section, origin, &overrides)
            .map_err(|err| in_session(session, err))?;
        let (scene, note) = session_scene(session)?;
        converter.scene = scene;
        converter.notes.extend(note);
        Ok(converter.with_cache(session.llm_dir(), false))
    }

    /// Opens the session in `dir` and builds its converter, with the `[llm]` table of the
    /// configuration file (see [`config::load_configured`]).
    pub(crate) fn for_session_dir(dir: &Path) -> Result<Self> {
        let session = Session::open(dir)?;
        let (section, origin) = config::load_configured()?;
        Converter::for_session(&session, &section, &origin)
    }

    /// The same converter checking against `scene` (or the catalogue only, without one).
    pub fn with_scene(mut self, scene: Option<Scene>) -> Self {
        self.scene = scene;
        self
    }

    /// The same converter storing every request and reply under `dir`; with `replay`,
    /// answering from there only (a miss is an error).
    pub fn with_cache(mut self, dir: impl Into<PathBuf>, replay: bool) -> Self {
        self.cache_dir = Some(dir.into());
        self.replay = replay;
        self
    }

    /// The same converter reading recipes offline with `lexicon`.
    pub(crate) fn with_lexicon(mut self, lexicon: Lexicon) -> Self {
        self.lexicon = lexicon;
        self
    }

    /// The same converter without a cache: every request goes to the model, nothing is
    /// stored.
    pub fn without_cache(mut self) -> Self {
        self.cache_dir = None;
        self.replay = false;
        self
    }

    /// The same converter with `attempts` requests at most (the first reply and the
    /// feedback turns); zero is an error.
    pub fn with_attempts(mut self, attempts: u32) -> Result<Self> {
        if attempts == 0 {
            return Err(LlmError::Config {
                origin: "attempts".to_string(),
                message: "must be at least 1".to_string(),
            });
        }
        self.attempts = attempts;
        Ok(self)
    }

    /// The backend this converter uses.
    pub fn choice(&self) -> &BackendChoice {
        &self.choice
    }

    /// The scene replies are checked against.
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// Converts `recipe`, blocking the calling thread while a model is asked. Call it from
    /// a plain thread or tokio's blocking pool (`spawn_blocking`), never from inside an
    /// async task; there, use [`Converter::convert_async`].
    pub fn convert(&self, recipe: &str) -> Result<RecipeConversion> {
        if self.choice == BackendChoice::Offline {
            return Ok(self.convert_offline(recipe));
        }
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|err| LlmError::Runtime(err.to_string()))?;
        runtime.block_on(self.convert_async(recipe))
    }

    /// Converts `recipe` on the caller's async runtime.
    pub(crate) async fn convert_async(&self, recipe: &str) -> Result<RecipeConversion> {
        let config = match &self.choice {
            BackendChoice::Offline => return Ok(self.convert_offline(recipe)),
            BackendChoice::Model(config) => config,
        };
        check_recipe_size(recipe)?;
        let asker = Asker::new(
            Backend::new(config.clone())?,
            self.cache_dir.clone().map(Cache::new),
            self.replay,
        )?
        .for_recipe(&self.prompts.convert.text(), recipe);
        let functions = catalogue_text();
        let objects = scene_objects_text(self.scene.as_ref());
        let inputs = PromptInputs {
            prompts: &self.prompts,
            functions: &functions,
            objects: &objects,
            recipe,
        };
        let validator = SceneValidator::new(self.scene.clone(), "reply");
        let done = convert::convert(&asker, inputs, &validator, self.attempts).await?;
        let reading = offline::convert(recipe, self.scene.as_ref());
        let lines: Vec<usize> = reading.calls.iter().map(|c| c.span.line).collect();
        let read: Vec<String> = reading.calls.iter().map(|c| c.to_string()).collect();
        let aligned = align_lines(&done.functions, &read, &lines);
        let sections = line_sections(recipe);
        let calls = done
            .functions
            .iter()
            .zip(aligned)
            .map(|(call, line)| sourced(call.clone(), line, &sections, true))
            .collect();
        let mut warnings = done.warnings;
        warnings.extend(self.notes.iter().cloned());
        Ok(RecipeConversion {
            backend: done.backend,
            model: done.model,
            attempts: done.attempts,
            calls,
            warnings,
            ok: done.ok,
        })
    }

    /// The rule-based reading, checked like a model's reply; sentences it could not map
    /// are errors, sentences it kept aside (headings, remarks) are warnings.
    fn convert_offline(&self, recipe: &str) -> RecipeConversion {
        let reading = offline::convert_with(recipe, self.scene.as_ref(), &self.lexicon);
        let text = reading.to_text();
        let mut errors: Vec<String> = reading
            .unmapped
            .iter()
            .map(|u| format!("recipe:{u}"))
            .collect();
        let checked = if reading.calls.is_empty() {
            // The validator's "no calls" is worded for a model's reply; say it for the
            // recipe instead.
            errors.push(if recipe.trim().is_empty() {
                "recipe: the recipe is empty: there is nothing to convert".to_string()
            } else {
                format!(
                    "recipe: no cooking steps found{}; write the steps as instructions \
                     (\"Melt the butter in the frying pan.\")",
                    if reading.unmapped.is_empty() {
                        String::new()
                    } else {
                        " that the robot can do (see above)".to_string()
                    }
                )
            });
            super::convert::Checked::default()
        } else {
            SceneValidator::new(self.scene.clone(), OFFLINE).check(&text)
        };
        errors.extend(checked.errors);
        let sections = line_sections(recipe);
        let calls = reading
            .calls
            .iter()
            .map(|c| sourced(c.to_string(), Some(c.span.line), &sections, false))
            .collect();
        let mut warnings: Vec<String> = reading
            .skipped
            .iter()
            .map(|u| format!("recipe:{}: skipped {:?}: {}", u.span, u.text, u.reason))
            .collect();
        warnings.extend(checked.warnings.iter().cloned());
        warnings.extend(self.notes.iter().cloned());
        RecipeConversion {
            backend: OFFLINE.to_string(),
            model: offline::NAME.to_string(),
            ok: errors.is_empty(),
            attempts: vec![Attempt {
                reply: text,
                errors,
                warnings: checked.warnings,
                functions: checked.functions,
                cached: false,
                key: String::new(),
            }],
            calls,
            warnings,
        }
    }
}

fn sourced(
    call: String,
    line: Option<usize>,
    sections: &[Option<usize>],
    inferred: bool,
) -> SourcedCall {
    let section = line.and_then(|l| sections.get(l.wrapping_sub(1)).copied().flatten());
    SourcedCall {
        call,
        line,
        section,
        inferred: inferred && line.is_some(),
    }
}

/// The longest recipe sent to a model, in characters: a recipe is a page, and a longer
/// text is most likely the wrong file (and would cost many tokens).
pub(crate) const MAX_RECIPE_CHARS: usize = 20_000;

/// Refuses a recipe that is empty or longer than [`MAX_RECIPE_CHARS`] before anything is
/// sent: a model asked to convert nothing invents a recipe.
pub(crate) fn check_recipe_size(recipe: &str) -> Result<()> {
    if recipe.trim().is_empty() {
        return Err(LlmError::Recipe {
            message: "the recipe is empty: there is nothing to convert (nothing was sent)"
                .to_string(),
        });
    }
    let chars = recipe.chars().count();
    if chars > MAX_RECIPE_CHARS {
        return Err(LlmError::Recipe {
            message: format!(
                "the recipe has {chars} characters, more than the {MAX_RECIPE_CHARS} a recipe \
                 may have (nothing was sent); is it the right file?"
            ),
        });
    }
    Ok(())
}

/// Says which session an error of its configuration belongs to.
fn in_session(session: &Session, err: LlmError) -> LlmError {
    match err {
        LlmError::Config { origin, message } if origin == "backend" => LlmError::Config {
            origin: format!(
                "{}: [conversion] backend",
                session
                    .dir()
                    .join(crate::session::directory::SESSION_FILE)
                    .display()
            ),
            message,
        },
        other => other,
    }
}

/// The session's scene, or none with a note saying the calls are checked against the
/// catalogue only.
fn session_scene(session: &Session) -> Result<(Option<Scene>, Option<String>)> {
    match session.scene() {
        SceneRef::Bundled { recipe, scene } => match bundled::scene_text(&recipe, &scene) {
            Some(text) => {
                let file = bundled::scene_file_name(&recipe, &scene);
                let parsed = Scene::parse(text, &file).map_err(|err| LlmError::Scene {
                    origin: file,
                    message: err.to_string(),
                })?;
                Ok((Some(parsed), None))
            }
            None => Ok((
                None,
                Some(format!(
                    "no bundled scene {recipe}.{scene}: the calls were checked against the \
                     function catalogue only, not against the kitchen's objects"
                )),
            )),
        },
        SceneRef::File(path) => {
            let origin = path.display().to_string();
            let text = std::fs::read_to_string(&path).map_err(|err| LlmError::Scene {
                origin: origin.clone(),
                message: format!("cannot read: {err}"),
            })?;
            let parsed = Scene::parse(&text, &origin).map_err(|err| LlmError::Scene {
                origin,
                message: err.to_string(),
            })?;
            Ok((Some(parsed), None))
        }
    }
}

/// The prompt set of the `[llm]` table: the templates of its `prompts` directory (or of
/// `prompts/` in the working directory when it has `convert.md`), else the built-in ones;
/// the examples of that directory's `examples/`, else the built-in three.
pub fn prompts_for(section: &LlmSection) -> Result<PromptSet> {
    let dir = section.prompts.clone().or_else(|| {
        let local = PathBuf::from("prompts");
        local.join("convert.md").is_file().then_some(local)
    });
    let builtin: Vec<Example> = BUILTIN_EXAMPLES
        .iter()
        .map(|(name, recipe, functions)| Example {
            name: name.to_string(),
            recipe: recipe.to_string(),
            functions: functions.to_string(),
        })
        .collect();
    match dir {
        Some(dir) => {
            let examples = if dir.join("examples").is_dir() {
                read_examples(&dir.join("examples"))?
            } else {
                builtin
            };
            PromptSet::load(&dir, examples)
        }
        None => PromptSet::builtin(builtin),
    }
}

/// The offline converter's lexicon for the `[llm]` table: `lexicon.txt` of its
/// `prompts` directory (or of `prompts/` in the working directory), else the built-in one.
pub(crate) fn lexicon_for(section: &LlmSection) -> Result<Lexicon> {
    let dir = section
        .prompts
        .clone()
        .or_else(|| Some(PathBuf::from("prompts")));
    Lexicon::for_prompts_dir(dir.as_deref()).map_err(LlmError::Lexicon)
}

/// The function catalogue as the prompt shows it: one signature and its meaning a line.
pub(crate) fn catalogue_text() -> String {
    CookingFunction::ALL
        .iter()
        .map(|f| format!("{}: {}", f.signature(), f.doc()))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The scene's objects as the prompt shows them, grouped by kind, one group a line.
pub(crate) fn scene_objects_text(scene: Option<&Scene>) -> String {
    let Some(scene) = scene else {
        return "(no scene given: name objects in lower case with hyphens)".to_string();
    };
    let mut out = Vec::new();
    for (label, kinds) in [
        ("ingredients", &["ingredient", "mixture"][..]),
        ("vessels", &["vessel"][..]),
        ("tools", &["tool"][..]),
        ("heat levels", &["level"][..]),
        ("known states", &["state"][..]),
    ] {
        let mut names: Vec<String> = scene
            .all_names()
            .filter(|n| scene.kind_of(n).is_some_and(|k| kinds.contains(&k.name())))
            .map(str::to_string)
            .collect();
        names.sort();
        names.dedup();
        if !names.is_empty() {
            out.push(format!("{label}: {}", names.join(", ")));
        }
    }
    out.join("\n")
}

/// The section of each recipe line: non-blank lines are numbered from 1 in order, blank
/// lines have none (the numbering the console's recipe pane shows).
pub fn line_sections(recipe: &str) -> Vec<Option<usize>> {
    let mut section = 0;
    recipe
        .lines()
        .map(|line| {
            if line.trim().is_empty() {
                None
            } else {
                section += 1;
                Some(section)
            }
        })
        .collect()
}

/// The recipe line of each of a model's `calls`, found by aligning them with the
/// rule-based reading (`read`, whose calls came from `read_lines`): identical calls
/// match best, calls of the same function on the same first argument next. Calls left
/// unmatched take the line of the nearest matched call before them (after them at the
/// start); with nothing matched at all, no line is known.
pub(crate) fn align_lines(
    calls: &[String],
    read: &[String],
    read_lines: &[usize],
) -> Vec<Option<usize>> {
    let score = |a: &str, b: &str| -> usize {
        if a == b {
            3
        } else if head(a) == head(b) {
            1
        } else {
            0
        }
    };
    let (n, m) = (calls.len(), read.len());
    // best[i][j]: the best total score aligning calls[i..] with read[j..].
    let mut best = vec![vec![0usize; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            let s = score(&calls[i], &read[j]);
            let pair = if s > 0 { s + best[i + 1][j + 1] } else { 0 };
            best[i][j] = pair.max(best[i + 1][j]).max(best[i][j + 1]);
        }
    }
    let mut lines: Vec<Option<usize>> = vec![None; n];
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        let s = score(&calls[i], &read[j]);
        if s > 0 && best[i][j] == s + best[i + 1][j + 1] {
            lines[i] = read_lines.get(j).copied();
            i += 1;
            j += 1;
        } else if best[i][j] == best[i + 1][j] {
            i += 1;
        } else {
            j += 1;
        }
    }
    let mut last = lines.iter().flatten().next().copied();
    for line in &mut lines {
        match line {
            Some(known) => last = Some(*known),
            None => *line = last,
        }
    }
    lines
}

/// A call's function name and first argument: `pour(egg, pot)` -> `pour(egg`.
fn head(call: &str) -> &str {
    let end = call.find([',', ')']).unwrap_or(call.len());
    &call[..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_skip_blank_lines() {
        assert_eq!(
            line_sections("# Eggs\n\nMelt butter.\n  \nFry the egg.\n"),
            [Some(1), None, Some(2), None, Some(3)]
        );
    }

    #[test]
    fn alignment_follows_matches_and_fills_gaps() {
        let read: Vec<String> = [
            "pour(butter, frying-pan)",
            "heat(butter, melt)",
            "pour(egg, frying-pan)",
        ]
        .map(String::from)
        .to_vec();
        let calls: Vec<String> = [
            "pour(butter, frying-pan)",
            "heat(butter, melt)",
            "set-stove(low, frying-pan)",
            "pour(egg, pan)",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(
            align_lines(&calls, &read, &[1, 1, 2]),
            [Some(1), Some(1), Some(1), Some(2)]
        );
        assert_eq!(align_lines(&calls, &[], &[]), [None, None, None, None]);
        // An unmatched call at the start takes the first matched line after it.
        let calls: Vec<String> = ["wash(hands)", "pour(egg, pot)"].map(String::from).to_vec();
        assert_eq!(align_lines(&calls, &read, &[1, 1, 2]), [Some(2), Some(2)]);
    }

    #[test]
    fn an_unknown_backend_is_named_with_its_origin() {
        let section = config::parse_file("c.toml", "[llm]\nbackend = \"telepathy\"\n").unwrap();
        let err = BackendChoice::resolve(&section, "c.toml", &Overrides::default()).unwrap_err();
        assert!(err.to_string().contains("c.toml: [llm] backend"), "{err}");
        assert!(err.to_string().contains("telepathy"), "{err}");
        let choice =
            BackendChoice::resolve(&LlmSection::default(), "c.toml", &Overrides::default())
                .unwrap();
        assert_eq!(choice, BackendChoice::Offline);
    }

    #[test]
    fn zero_attempts_is_refused() {
        let converter = Converter::new(
            BackendChoice::Offline,
            prompts_for(&LlmSection::default()).unwrap(),
        );
        assert!(converter.with_attempts(0).is_err());
    }
}
