//! Prompt templates with named slots (`{{recipe}}`, `{{errors}}`, ...).
//!
//! The conversion and feedback prompts are plain text files that an operator can edit
//! without recompiling: a directory given in the configuration (or `./prompts` when it
//! exists) overrides the copies built into the binary. A template is checked when it is
//! loaded: an unknown slot, an unclosed `{{` or a missing required slot is an error with
//! the line and column, so a typo never silently empties part of a prompt.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{LlmError, Result};

/// The conversion prompt built into the binary.
pub(crate) const DEFAULT_CONVERT: &str = include_str!("../../prompts/convert.md");
/// The feedback prompt built into the binary.
pub(crate) const DEFAULT_FEEDBACK: &str = include_str!("../../prompts/feedback.md");

/// Slots the conversion prompt may use; `recipe` is required.
pub(crate) const CONVERT_SLOTS: &[&str] = &["functions", "objects", "examples", "recipe"];
/// Slots the feedback prompt may use; `errors` is required.
pub(crate) const FEEDBACK_SLOTS: &[&str] = &["errors", "functions", "objects", "recipe"];

/// One piece of a parsed template.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    Text(String),
    Slot(String),
}

/// A parsed template: literal text interleaved with named slots.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Template {
    origin: String,
    pieces: Vec<Piece>,
}

impl Template {
    /// Parses `text`, accepting only the slot names in `allowed` and requiring those in
    /// `required`; `origin` names the template in errors (a path or `built-in NAME`).
    pub fn parse(origin: &str, text: &str, allowed: &[&str], required: &[&str]) -> Result<Self> {
        let error = |message: String| LlmError::Template {
            origin: origin.to_string(),
            message,
        };
        let mut pieces = Vec::new();
        let mut rest = text;
        let mut consumed = 0usize;
        while let Some(open) = rest.find("{{") {
            if open > 0 {
                pieces.push(Piece::Text(rest[..open].to_string()));
            }
            let after = &rest[open + 2..];
            let (line, column) = line_column(text, consumed + open);
            let close = after.find("}}").ok_or_else(|| {
                error(format!("{line}:{column}: `{{{{` is never closed by `}}}}`"))
            })?;
            let name = after[..close].trim();
            let well_formed = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
            if !well_formed {
                return Err(error(format!(
                    "{line}:{column}: `{{{{{}}}}}` is not a slot name (use lower-case letters, \
                     digits, `-` or `_`)",
                    &after[..close]
                )));
            }
            if !allowed.contains(&name) {
                return Err(error(format!(
                    "{line}:{column}: unknown slot `{name}`; this template may use {}",
                    allowed.join(", ")
                )));
            }
            pieces.push(Piece::Slot(name.to_string()));
            let step = open + 2 + close + 2;
            consumed += step;
            rest = &rest[step..];
        }
        if !rest.is_empty() {
            pieces.push(Piece::Text(rest.to_string()));
        }
        let template = Template {
            origin: origin.to_string(),
            pieces,
        };
        for slot in required {
            if !template.slots().any(|s| s == *slot) {
                return Err(error(format!(
                    "the required slot `{{{{{slot}}}}}` is missing"
                )));
            }
        }
        Ok(template)
    }

    /// The slot names the template uses, in order of appearance (with repeats).
    pub(crate) fn slots(&self) -> impl Iterator<Item = &str> {
        self.pieces.iter().filter_map(|piece| match piece {
            Piece::Slot(name) => Some(name.as_str()),
            Piece::Text(_) => None,
        })
    }

    /// Where the template came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The template's text as written, slots included (`{{recipe}}`).
    pub fn text(&self) -> String {
        self.pieces
            .iter()
            .map(|p| match p {
                Piece::Text(t) => t.clone(),
                Piece::Slot(name) => format!("{{{{{name}}}}}"),
            })
            .collect()
    }

    /// Fills every slot from `values`; a slot without a value is an error naming it.
    pub fn render(&self, values: &BTreeMap<&str, String>) -> Result<String> {
        let mut out = String::new();
        for piece in &self.pieces {
            match piece {
                Piece::Text(text) => out.push_str(text),
                Piece::Slot(name) => {
                    let value = values
                        .get(name.as_str())
                        .ok_or_else(|| LlmError::Template {
                            origin: self.origin.clone(),
                            message: format!("no value was given for the slot `{name}`"),
                        })?;
                    out.push_str(value);
                }
            }
        }
        Ok(out)
    }
}

/// 1-based line and column (in characters) of byte offset `at` in `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A recipe already converted, shown to the model as a worked example.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Example {
    /// The example's name (its file stem).
    pub name: String,
    /// The recipe text.
    pub recipe: String,
    /// Its function sequence, one call per line.
    pub functions: String,
}

/// The two templates and the worked examples that make up a conversion conversation.
#[derive(Debug, Clone)]
pub struct PromptSet {
    /// The first turn: instruction, catalogue, objects, examples and the recipe.
    pub convert: Template,
    /// Each follow-up turn: the errors of the last reply and a request for a fix.
    pub feedback: Template,
    /// The worked examples, in the order they are shown.
    pub examples: Vec<Example>,
}

impl PromptSet {
    /// The templates built into the binary, with the given examples.
    pub fn builtin(examples: Vec<Example>) -> Result<Self> {
        Ok(PromptSet {
            convert: Template::parse(
                "built-in convert.md",
                DEFAULT_CONVERT,
                CONVERT_SLOTS,
                &["recipe"],
            )?,
            feedback: Template::parse(
                "built-in feedback.md",
                DEFAULT_FEEDBACK,
                FEEDBACK_SLOTS,
                &["errors"],
            )?,
            examples,
        })
    }

    /// The templates of `dir` where present (`convert.md`, `feedback.md`), the built-in
    /// ones otherwise, with the given examples.
    pub fn load(dir: &Path, examples: Vec<Example>) -> Result<Self> {
        let mut set = PromptSet::builtin(examples)?;
        if let Some(text) = read_optional(&dir.join("convert.md"))? {
            let origin = dir.join("convert.md").display().to_string();
            set.convert = Template::parse(&origin, &text, CONVERT_SLOTS, &["recipe"])?;
        }
        if let Some(text) = read_optional(&dir.join("feedback.md"))? {
            let origin = dir.join("feedback.md").display().to_string();
            set.feedback = Template::parse(&origin, &text, FEEDBACK_SLOTS, &["errors"])?;
        }
        Ok(set)
    }

    /// Renders the first turn for `recipe`, given the catalogue and the scene's objects
    /// already written out as text.
    pub(crate) fn render_convert(
        &self,
        functions: &str,
        objects: &str,
        recipe: &str,
    ) -> Result<String> {
        let mut values = BTreeMap::new();
        values.insert("functions", functions.trim_end().to_string());
        values.insert("objects", objects.trim_end().to_string());
        values.insert("examples", render_examples(&self.examples));
        values.insert("recipe", recipe.trim().to_string());
        self.convert.render(&values)
    }

    /// Renders a follow-up turn listing `errors`, one per line.
    pub(crate) fn render_feedback(
        &self,
        errors: &[String],
        functions: &str,
        objects: &str,
        recipe: &str,
    ) -> Result<String> {
        let mut values = BTreeMap::new();
        let listed: Vec<String> = errors.iter().map(|e| format!("- {e}")).collect();
        values.insert("errors", listed.join("\n"));
        values.insert("functions", functions.trim_end().to_string());
        values.insert("objects", objects.trim_end().to_string());
        values.insert("recipe", recipe.trim().to_string());
        self.feedback.render(&values)
    }
}

/// The examples as `[Recipe]` / `[Function Sequence]` pairs, separated by blank lines.
pub(crate) fn render_examples(examples: &[Example]) -> String {
    let mut out = String::new();
    for example in examples {
        out.push_str("[Recipe]\n");
        out.push_str(&ensure_newline(example.recipe.trim()));
        out.push_str("[Function Sequence]\n");
        out.push_str(&ensure_newline(example.functions.trim()));
        out.push('\n');
    }
    out
}

/// Reads the examples of `dir`: every `NAME.md` that has a `NAME.functions` next to it,
/// sorted by name.
pub(crate) fn read_examples(dir: &Path) -> Result<Vec<Example>> {
    let entries = std::fs::read_dir(dir).map_err(|err| LlmError::Template {
        origin: dir.display().to_string(),
        message: format!("cannot list the examples: {err}"),
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .filter(|path| path.with_extension("functions").is_file())
        .collect();
    paths.sort();
    let mut examples = Vec::new();
    for path in paths {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let recipe = read_required(&path)?;
        let functions = read_required(&path.with_extension("functions"))?;
        examples.push(Example {
            name,
            recipe,
            functions,
        });
    }
    Ok(examples)
}

fn ensure_newline(text: &str) -> String {
    if text.ends_with('\n') {
        text.to_string()
    } else {
        format!("{text}\n")
    }
}

fn read_required(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|err| LlmError::Template {
        origin: path.display().to_string(),
        message: format!("cannot read: {err}"),
    })
}

fn read_optional(path: &Path) -> Result<Option<String>> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(Some(text)),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(err) => Err(LlmError::Template {
            origin: path.display().to_string(),
            message: format!("cannot read: {err}"),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_named_slots() {
        let t = Template::parse(
            "t",
            "a {{ recipe }} b {{errors}}.",
            &["recipe", "errors"],
            &[],
        )
        .unwrap();
        let mut values = BTreeMap::new();
        values.insert("recipe", "R".to_string());
        values.insert("errors", "E".to_string());
        assert_eq!(t.render(&values).unwrap(), "a R b E.");
    }

    #[test]
    fn unknown_slot_is_reported_with_position() {
        let err = Template::parse("t", "line one\n  {{recipie}}", &["recipe"], &[]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("2:3"), "{text}");
        assert!(text.contains("recipie"), "{text}");
    }

    #[test]
    fn unclosed_and_missing_required_slots_are_errors() {
        assert!(Template::parse("t", "{{recipe", &["recipe"], &[]).is_err());
        let err = Template::parse("t", "no slots", &["recipe"], &["recipe"]).unwrap_err();
        assert!(
            err.to_string().contains("required slot `{{recipe}}`"),
            "{err}"
        );
    }

    #[test]
    fn builtin_convert_prompt_has_recipe_and_examples() {
        let set = PromptSet::builtin(vec![Example {
            name: "x".into(),
            recipe: "Melt butter.".into(),
            functions: "heat(butter, melt)".into(),
        }])
        .unwrap();
        let text = set
            .render_convert(
                "pour(ingredient, vessel)",
                "butter - ingredient",
                "Boil water.",
            )
            .unwrap();
        assert!(text.contains("[Recipe]\nMelt butter.\n[Function Sequence]\nheat(butter, melt)\n"));
        assert!(
            text.trim_end()
                .ends_with("[Recipe]\nBoil water.\n[Function Sequence]")
        );
        assert!(text.contains("pour(ingredient, vessel)"));
        let feedback = set
            .render_feedback(&["unknown object `pan`".into()], "", "", "Boil water.")
            .unwrap();
        assert!(feedback.contains("- unknown object `pan`"));
    }
}
