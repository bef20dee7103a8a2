//! The offline converter's lexicon: verbs and what they do, other names of the
//! kitchen's objects, heat words, burner words, the visual end states, amount words and
//! the words that may come before a verb. It is a data file (`prompts/lexicon.txt`,
//! built into the binary) that an operator can copy and extend; every mistake in it is
//! reported with the file's line and column.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::Path;

/// The lexicon built into the binary.
pub(crate) const BUILTIN: &str = include_str!("../../prompts/lexicon.txt");
/// The name of the lexicon file in a prompts directory.
pub(crate) const FILE_NAME: &str = "lexicon.txt";

/// What a verb does in the kitchen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Meaning {
    /// Put the ingredient into a vessel.
    Put,
    /// Fill a vessel with an ingredient ("fill the pot with water").
    Fill,
    /// Heat the ingredient (or, with no ingredient, light the burner of the vessel).
    Heat,
    /// Heat until melted.
    Melt,
    /// Cook in the frying pan (boil in the pot).
    Cook,
    /// Fry: cook, or stir-fry when a tool is named.
    Fry,
    /// Boil in the pot.
    Boil,
    /// Stir with a tool.
    Stir,
    /// Stir until the water swirls.
    Swirl,
    /// Stir-fry with a tool.
    StirFry,
    /// Mix two ingredients with a tool.
    Mix,
    /// Turn a burner on, off, up or down (the particle says which).
    Turn,
    /// Light a burner.
    TurnOn,
    /// Switch a burner off.
    TurnOff,
    /// Lower the heat.
    Lower,
    /// Raise the heat.
    Raise,
    /// Set the heat to a level.
    Set,
    /// Take a vessel off the heat.
    Remove,
    /// Heat an empty vessel (light its burner).
    Preheat,
    /// Hands over to the verb after it ("let it boil"); alone, waiting over the heat.
    Wait,
    /// Getting a vessel or a tool ("grab a spoon"): the planner does that by itself.
    Fetch,
}

impl Meaning {
    const NAMES: [(&'static str, Meaning); 21] = [
        ("fetch", Meaning::Fetch),
        ("put", Meaning::Put),
        ("fill", Meaning::Fill),
        ("heat", Meaning::Heat),
        ("melt", Meaning::Melt),
        ("cook", Meaning::Cook),
        ("fry", Meaning::Fry),
        ("boil", Meaning::Boil),
        ("stir", Meaning::Stir),
        ("swirl", Meaning::Swirl),
        ("stir-fry", Meaning::StirFry),
        ("mix", Meaning::Mix),
        ("turn", Meaning::Turn),
        ("turn-on", Meaning::TurnOn),
        ("turn-off", Meaning::TurnOff),
        ("lower", Meaning::Lower),
        ("raise", Meaning::Raise),
        ("set", Meaning::Set),
        ("remove", Meaning::Remove),
        ("preheat", Meaning::Preheat),
        ("wait", Meaning::Wait),
    ];

    fn from_name(name: &str) -> Option<Meaning> {
        Meaning::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, m)| *m)
    }

    fn names() -> String {
        Meaning::NAMES.map(|(n, _)| n).join(", ")
    }
}

/// A verb of the lexicon: what it does, and the tool it implies (whisk -> the whisk).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct VerbEntry {
    /// What the verb does.
    pub meaning: Meaning,
    /// The tool the verb names by itself, if any.
    pub tool: Option<String>,
}

/// A heat level of the stove.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Low,
    Middle,
    High,
}

impl Level {
    /// The level's name in the kitchen domain.
    pub fn name(self) -> &'static str {
        match self {
            Level::Low => "low",
            Level::Middle => "middle",
            Level::High => "high",
        }
    }

    fn from_name(name: &str) -> Option<Level> {
        match name {
            "low" => Some(Level::Low),
            "middle" => Some(Level::Middle),
            "high" => Some(Level::High),
            _ => None,
        }
    }
}

/// A visual end state and the cues that name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct StateEntry {
    /// The state's name; `{i}` stands for the ingredient.
    pub template: String,
    /// Each cue is a set of words that must all appear.
    pub cues: Vec<Vec<String>>,
}

impl StateEntry {
    /// The state for `ingredient` when every word of one cue is among `words`.
    fn matches(&self, words: &BTreeSet<&str>, ingredient: &str) -> Option<String> {
        self.cues
            .iter()
            .any(|cue| cue.iter().all(|w| words.contains(w.as_str())))
            .then(|| self.template.replace("{i}", ingredient))
    }
}

/// A mistake in a lexicon file, with where it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct LexiconError {
    /// The file (or `built-in lexicon`).
    pub file: String,
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1.
    pub column: usize,
    /// What is wrong and how to mend it.
    pub message: String,
}

/// The words the converter knows.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Lexicon {
    verbs: BTreeMap<String, VerbEntry>,
    /// Phrase (words) -> the objects it may stand for, in order of preference.
    synonyms: Vec<(Vec<String>, String)>,
    levels: Vec<(Vec<String>, Level)>,
    burner: BTreeSet<String>,
    states: Vec<StateEntry>,
    mixture_states: Vec<StateEntry>,
    state_filler: BTreeSet<String>,
    amounts: BTreeSet<String>,
    skip: BTreeSet<String>,
    signs: BTreeSet<String>,
    not_robot: BTreeSet<String>,
}

const SECTIONS: [&str; 11] = [
    "not-robot",
    "signs",
    "verbs",
    "objects",
    "heat",
    "burner",
    "states",
    "mixture-states",
    "state-filler",
    "quantities",
    "skip",
];

impl Lexicon {
    /// The lexicon built into the binary.
    pub fn builtin() -> Lexicon {
        // The built-in file is tested to parse (see the tests below).
        Lexicon::parse(BUILTIN, "built-in lexicon").unwrap_or_default()
    }

    /// Reads a lexicon file.
    pub fn load(path: &Path) -> Result<Lexicon, LexiconError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|err| LexiconError {
            file: file.clone(),
            line: 1,
            column: 1,
            message: format!("cannot read the lexicon: {err}"),
        })?;
        Lexicon::parse(&text, &file)
    }

    /// The lexicon of a prompts directory when it has one, else the built-in one.
    pub(crate) fn for_prompts_dir(dir: Option<&Path>) -> Result<Lexicon, LexiconError> {
        match dir.map(|d| d.join(FILE_NAME)).filter(|p| p.is_file()) {
            Some(path) => Lexicon::load(&path),
            None => Ok(Lexicon::builtin()),
        }
    }

    /// Parses lexicon text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Lexicon, LexiconError> {
        let mut lexicon = Lexicon::default();
        let mut section: Option<&str> = None;
        for (index, raw) in text.lines().enumerate() {
            let line_no = index + 1;
            let err = |column: usize, message: String| LexiconError {
                file: file.to_string(),
                line: line_no,
                column,
                message,
            };
            let line = raw.split('#').next().unwrap_or("");
            let trimmed = line.trim();
            if trimmed.is_empty() {
                continue;
            }
            let lead = line.len() - line.trim_start().len();
            let column_of = |byte: usize| raw[..byte.min(raw.len())].chars().count() + 1;
            if let Some(rest) = trimmed.strip_prefix('[') {
                let name = rest.strip_suffix(']').ok_or_else(|| {
                    err(column_of(lead), "a section heading is `[name]`".to_string())
                })?;
                let found = SECTIONS
                    .iter()
                    .find(|s| **s == name.trim())
                    .ok_or_else(|| {
                        err(
                            column_of(lead),
                            format!(
                                "unknown section `[{name}]`; the sections are {}",
                                SECTIONS.map(|s| format!("[{s}]")).join(", ")
                            ),
                        )
                    })?;
                section = Some(found);
                continue;
            }
            let Some(section) = section else {
                return Err(err(
                    column_of(lead),
                    "an entry before any [section]; start with a heading such as [verbs]"
                        .to_string(),
                ));
            };
            let Some(colon) = line.find(':') else {
                return Err(err(
                    column_of(lead),
                    "expected `KEY: word, word, ...`".to_string(),
                ));
            };
            let key = line[..colon].trim().to_lowercase();
            let key_column = column_of(lead);
            if key.is_empty() {
                return Err(err(key_column, "the key before `:` is empty".to_string()));
            }
            let mut phrases = Vec::new();
            let mut offset = colon + 1;
            for piece in line[colon + 1..].split(',') {
                let start = offset + (piece.len() - piece.trim_start().len());
                offset += piece.len() + 1;
                let phrase: Vec<String> = piece
                    .split_whitespace()
                    .map(normalise)
                    .filter(|w| !w.is_empty())
                    .collect();
                if phrase.is_empty() {
                    return Err(err(
                        column_of(start),
                        "an empty entry (two commas, or a comma at the end)".to_string(),
                    ));
                }
                phrases.push((phrase, column_of(start)));
            }
            lexicon.add(section, &key, key_column, phrases, &err)?;
        }
        Ok(lexicon)
    }

    fn add(
        &mut self,
        section: &str,
        key: &str,
        key_column: usize,
        phrases: Vec<(Vec<String>, usize)>,
        err: &dyn Fn(usize, String) -> LexiconError,
    ) -> Result<(), LexiconError> {
        let single = |phrase: &[String], column: usize| -> Result<String, LexiconError> {
            match phrase {
                [word] => Ok(word.clone()),
                _ => Err(err(
                    column,
                    format!(
                        "`{}` is several words; this list takes single words",
                        phrase.join(" ")
                    ),
                )),
            }
        };
        match section {
            "verbs" => {
                let (meaning_name, tool) = match key.split_once('/') {
                    Some((m, t)) => (m.trim(), Some(t.trim().to_string())),
                    None => (key, None),
                };
                let meaning = Meaning::from_name(meaning_name).ok_or_else(|| {
                    err(
                        key_column,
                        format!(
                            "unknown verb meaning `{meaning_name}`; the meanings are {}",
                            Meaning::names()
                        ),
                    )
                })?;
                for (phrase, column) in phrases {
                    let word = single(&phrase, column)?;
                    self.verbs.insert(
                        word,
                        VerbEntry {
                            meaning,
                            tool: tool.clone(),
                        },
                    );
                }
            }
            "objects" => {
                if !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
                    return Err(err(
                        key_column,
                        format!("`{key}` is not an object name (lower case, digits, hyphens)"),
                    ));
                }
                for (phrase, _) in phrases {
                    self.synonyms.push((phrase, key.to_string()));
                }
            }
            "heat" => {
                let level = Level::from_name(key).ok_or_else(|| {
                    err(
                        key_column,
                        format!("unknown heat level `{key}`; the levels are low, middle, high"),
                    )
                })?;
                for (phrase, _) in phrases {
                    self.levels.push((phrase, level));
                }
            }
            "states" | "mixture-states" => {
                let entry = StateEntry {
                    template: key.to_string(),
                    cues: phrases.into_iter().map(|(p, _)| p).collect(),
                };
                if section == "states" {
                    self.states.push(entry);
                } else {
                    self.mixture_states.push(entry);
                }
            }
            "burner" | "state-filler" | "quantities" | "skip" | "signs" | "not-robot" => {
                let set = match section {
                    "not-robot" => &mut self.not_robot,
                    "burner" => &mut self.burner,
                    "signs" => &mut self.signs,
                    "state-filler" => &mut self.state_filler,
                    "quantities" => &mut self.amounts,
                    _ => &mut self.skip,
                };
                for (phrase, column) in phrases {
                    set.insert(single(&phrase, column)?);
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The verb `word` (already a base form), if the lexicon has it.
    pub(crate) fn verb(&self, word: &str) -> Option<&VerbEntry> {
        self.verbs.get(word)
    }

    /// The verb a written form stands for: the word itself, or its base form
    /// ("stirring" -> stir, "melts" -> melt), with whether it was the base form.
    pub(crate) fn verb_form(&self, word: &str) -> Option<(String, &VerbEntry, Form)> {
        if let Some(entry) = self.verbs.get(word) {
            return Some((word.to_string(), entry, Form::Base));
        }
        for (stem, form) in base_forms(word) {
            if let Some(entry) = self.verbs.get(&stem) {
                return Some((stem, entry, form));
            }
        }
        None
    }

    /// The synonyms: phrases and the object each may stand for, in file order.
    pub(crate) fn synonyms(&self) -> &[(Vec<String>, String)] {
        &self.synonyms
    }

    /// The heat level named by the words at `at`, with how many words it takes
    /// (a trailing "heat", "flame" or "setting" included).
    pub(crate) fn level_at(&self, words: &[&str], at: usize) -> Option<(Level, usize)> {
        let mut best: Option<(Level, usize)> = None;
        for (phrase, level) in &self.levels {
            let n = phrase.len();
            if at + n <= words.len()
                && phrase.iter().zip(&words[at..at + n]).all(|(a, b)| a == b)
                && best.is_none_or(|(_, m)| n > m)
            {
                best = Some((*level, n));
            }
        }
        let (level, mut used) = best?;
        if words
            .get(at + used)
            .is_some_and(|w| self.is_burner(w) || matches!(*w, "setting" | "power" | "temperature"))
        {
            used += 1;
        }
        Some((level, used))
    }

    /// Whether `word` names a burner ("stove", "heat", "hob").
    pub(crate) fn is_burner(&self, word: &str) -> bool {
        self.burner.contains(word)
    }

    /// Whether `word` is an amount or a describing word skipped before an ingredient.
    pub(crate) fn is_amount(&self, word: &str) -> bool {
        self.amounts.contains(word)
    }

    /// Whether `word` may come before a verb without changing it.
    pub(crate) fn is_skip(&self, word: &str) -> bool {
        self.skip.contains(word)
    }

    /// The state named by the words after "until" for `ingredient`: a lexicon state
    /// whose cue they hold, else their content words joined by hyphens.
    pub(crate) fn state_of(&self, words: &[&str], ingredient: &str, is_mixture: bool) -> String {
        let set: BTreeSet<&str> = words.iter().copied().collect();
        let lists: Vec<&Vec<StateEntry>> = if is_mixture {
            vec![&self.mixture_states, &self.states]
        } else {
            vec![&self.states]
        };
        for list in lists {
            if let Some(state) = list.iter().find_map(|s| s.matches(&set, ingredient)) {
                return state;
            }
        }
        let content: Vec<&str> = words
            .iter()
            .copied()
            .filter(|w| !self.state_filler.contains(*w) && w.chars().any(char::is_alphanumeric))
            .filter(|w| *w != ingredient)
            .collect();
        if content.is_empty() {
            format!("done-{ingredient}")
        } else {
            content.join("-")
        }
    }

    /// Whether the words hold one of the lexicon's state cues (any ingredient).
    pub(crate) fn names_state(&self, words: &[&str]) -> bool {
        let set: BTreeSet<&str> = words.iter().copied().collect();
        self.states
            .iter()
            .chain(&self.mixture_states)
            .any(|s| s.matches(&set, "x").is_some())
    }

    /// Whether the words say that heating has done its work ("boils", "is hot").
    pub(crate) fn signs_heat(&self, words: &[&str]) -> bool {
        self.names_state(words) || words.iter().any(|w| self.signs.contains(*w))
    }

    /// Whether `word` is a verb of a step the robot does not do ("serve", "season").
    pub(crate) fn is_not_robot(&self, word: &str) -> bool {
        self.not_robot.contains(word)
    }

    /// The verbs the lexicon knows, for messages.
    pub(crate) fn verb_words(&self) -> impl Iterator<Item = &str> {
        self.verbs.keys().map(String::as_str)
    }
}

/// How a verb was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Form {
    /// The base form ("stir").
    Base,
    /// The -ing form ("stirring").
    Ing,
    /// The -s form ("stirs").
    S,
    /// The -ed form ("stirred").
    Ed,
}

/// Candidate base forms of an inflected word, most likely first.
fn base_forms(word: &str) -> Vec<(String, Form)> {
    let mut out = Vec::new();
    let undouble = |stem: &str| -> Option<String> {
        let chars: Vec<char> = stem.chars().collect();
        let n = chars.len();
        (n >= 2 && chars[n - 1] == chars[n - 2]).then(|| chars[..n - 1].iter().collect())
    };
    for (suffix, form) in [("ing", Form::Ing), ("ed", Form::Ed)] {
        if let Some(stem) = word.strip_suffix(suffix)
            && stem.len() >= 2
        {
            out.push((stem.to_string(), form));
            out.push((format!("{stem}e"), form));
            if let Some(single) = undouble(stem) {
                out.push((single, form));
            }
            if let Some(y) = stem.strip_suffix('i') {
                out.push((format!("{y}y"), form));
            }
        }
    }
    if let Some(stem) = word.strip_suffix("ies") {
        out.push((format!("{stem}y"), Form::S));
    }
    if let Some(stem) = word.strip_suffix("es") {
        out.push((stem.to_string(), Form::S));
    }
    if let Some(stem) = word.strip_suffix('s')
        && !stem.ends_with('s')
    {
        out.push((stem.to_string(), Form::S));
    }
    out
}

/// A word as the lexicon and the converter compare it: lower case, accents of the
/// usual recipe words folded, surrounding punctuation removed.
pub(crate) fn normalise(word: &str) -> String {
    let lower = word.to_lowercase();
    let folded: String = lower
        .chars()
        .map(|c| match c {
            'é' | 'è' | 'ê' => 'e',
            'á' | 'à' | 'â' => 'a',
            'í' | 'î' => 'i',
            'ó' | 'ô' => 'o',
            'ú' | 'û' => 'u',
            '’' => '\'',
            other => other,
        })
        .collect();
    folded
        .trim_matches(|c: char| !c.is_alphanumeric() && c != '\'' && c != '-')
        .trim_matches(['\'', '-'])
        .to_string()
}

impl fmt::Display for Level {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_lexicon_parses() {
        let lexicon = Lexicon::parse(BUILTIN, "built-in").unwrap();
        assert_eq!(lexicon.verb("melt").unwrap().meaning, Meaning::Melt);
        assert_eq!(
            lexicon.verb("whisk").unwrap().tool.as_deref(),
            Some("whisk")
        );
        let (base, entry, form) = lexicon.verb_form("stirring").unwrap();
        assert_eq!(
            (base.as_str(), entry.meaning, form),
            ("stir", Meaning::Stir, Form::Ing)
        );
        assert_eq!(lexicon.verb_form("frying").unwrap().0, "fry");
        assert_eq!(lexicon.verb_form("melted").unwrap().2, Form::Ed);
        assert_eq!(
            lexicon.level_at(&["over", "low", "heat"], 1),
            Some((Level::Low, 2))
        );
        assert_eq!(
            lexicon.level_at(&["medium-high"], 0),
            Some((Level::High, 1))
        );
        assert_eq!(lexicon.state_of(&["it", "melts"], "butter", false), "melt");
        assert_eq!(
            lexicon.state_of(&["the", "edges", "are", "set"], "egg-mixture", true),
            "surroundings-hardened"
        );
        assert_eq!(
            lexicon.state_of(&["it", "is", "soft"], "egg-mixture", true),
            "whole-mixture-tender"
        );
        assert_eq!(
            lexicon.state_of(&["golden", "brown"], "egg", false),
            "golden-brown"
        );
    }

    #[test]
    fn mistakes_are_named_with_line_and_column() {
        let e = Lexicon::parse("[verbs]\nheat: warm\nbake: roast\n", "lex.txt").unwrap_err();
        assert_eq!(e.line, 3);
        assert_eq!(e.column, 1);
        assert!(
            e.to_string()
                .starts_with("lex.txt:3:1: unknown verb meaning `bake`"),
            "{e}"
        );
        let e = Lexicon::parse("[verbs]\nheat: warm,, toast\n", "lex.txt").unwrap_err();
        assert_eq!((e.line, e.column), (2, 12), "{e}");
        let e = Lexicon::parse("melt: melt\n", "lex.txt").unwrap_err();
        assert!(e.message.contains("before any [section]"), "{e}");
        let e = Lexicon::parse("[nouns]\n", "lex.txt").unwrap_err();
        assert!(e.message.contains("unknown section `[nouns]`"), "{e}");
        let e = Lexicon::parse("[heat]\nwarmish: lukewarm\n", "lex.txt").unwrap_err();
        assert!(e.message.contains("low, middle, high"), "{e}");
        let e = Lexicon::parse("[verbs]\nput: pop in\n", "lex.txt").unwrap_err();
        assert!(e.message.contains("several words"), "{e}");
        assert_eq!(e.column, 6);
    }

    #[test]
    fn an_operator_file_extends_what_is_known() {
        let text = format!("{BUILTIN}\n[verbs]\nput: pop\n");
        let lexicon = Lexicon::parse(&text, "mine.txt").unwrap();
        assert_eq!(lexicon.verb("pop").unwrap().meaning, Meaning::Put);
        assert!(Lexicon::builtin().verb("pop").is_none());
    }
}
