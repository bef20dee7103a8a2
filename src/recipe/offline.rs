//! The offline converter: a deterministic, rule-based reading of recipes written in
//! short imperative sentences ("Melt the butter in the frying pan.").
//!
//! It is not a language model and does not pretend to understand free prose. Each
//! sentence is split into clauses at `then` / `and` + verb; each clause's verb phrase
//! picks a cooking function ("bring ... to the boil" -> `boil`, "melt" -> `pour` + `heat`,
//! "saute" -> `stir-fry`, "whisk ... and ..." -> `mix`); its noun phrases are resolved to
//! objects through a lexicon (the scene's objects, synonyms, plurals, `it`); and
//! "until ..." / "for N minutes" become target states. Steps the functions need but
//! recipes leave out are made explicit: an ingredient is poured into the vessel it is
//! heated in, and cooking in the pot is boiling. Every sentence it cannot map is
//! reported with its position and the reason, never dropped.

use std::collections::BTreeMap;
use std::fmt;

use super::Span;
use super::function::{CookingFunction, Kind};
use super::scene::Scene;
use super::sequence::FunctionCall;

/// How the converter names itself wherever a model name would be shown.
pub const NAME: &str = "rule-based";
/// A one-line description for operators.
pub const DESCRIPTION: &str =
    "the offline rule-based converter (fixed verb and noun rules, no language model)";

/// A sentence (or clause) the rules could not turn into functions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unmapped {
    /// Where the sentence starts in the recipe text.
    pub span: Span,
    /// The sentence or clause as written.
    pub text: String,
    /// Why no function was produced.
    pub reason: String,
}

impl fmt::Display for Unmapped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: could not map {:?}: {}",
            self.span, self.text, self.reason
        )
    }
}

/// What the converter made of a recipe.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct OfflineConversion {
    /// The calls, in recipe order.
    pub calls: Vec<FunctionCall>,
    /// The sentences it could not map.
    pub unmapped: Vec<Unmapped>,
}

impl OfflineConversion {
    /// The calls as sequence text, one per line.
    pub fn to_text(&self) -> String {
        self.calls.iter().map(|c| format!("{c}\n")).collect()
    }
}

/// Converts `recipe` with the scene's objects (or a built-in kitchen lexicon without one).
pub fn convert(recipe: &str, scene: Option<&Scene>) -> OfflineConversion {
    let mut converter = Converter::new(scene);
    for (line_index, line) in recipe.lines().enumerate() {
        for (column, sentence) in sentences(line) {
            converter.sentence(Span::new(line_index + 1, column), sentence);
        }
    }
    converter.out
}

/// Splits a line into sentences with their 1-based start columns; markdown headings and
/// list markers are left out.
fn sentences(line: &str) -> Vec<(usize, &str)> {
    let trimmed = line.trim_start();
    if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with("```") {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut start = 0;
    let bytes: Vec<(usize, char)> = line.char_indices().collect();
    for (i, &(at, c)) in bytes.iter().enumerate() {
        let next_is_space = bytes.get(i + 1).is_none_or(|&(_, n)| n.is_whitespace());
        if matches!(c, '.' | '!' | '?' | ';') && next_is_space {
            push_sentence(line, start, at, &mut out);
            start = at + c.len_utf8();
        }
    }
    push_sentence(line, start, line.len(), &mut out);
    out
}

fn push_sentence<'a>(line: &'a str, start: usize, end: usize, out: &mut Vec<(usize, &'a str)>) {
    let piece = &line[start..end];
    let lead = piece.len() - piece.trim_start().len();
    let mut text = piece.trim();
    // List markers: "1.", "2)", "-", "*".
    text = text.trim_start_matches(['-', '*', '•']).trim_start();
    if text.chars().any(|c| c.is_alphabetic()) {
        let column = line[..start + lead].chars().count() + 1;
        out.push((column, text));
    }
}

/// A word of a clause, lower-cased, with punctuation and possessives removed.
fn words(text: &str) -> Vec<String> {
    text.replace(',', " , ")
        .split(|c: char| c.is_whitespace() || c == ':' || c == '(' || c == ')')
        .map(|w| {
            if w == "," {
                return w.to_string();
            }
            let w = w.trim_matches(|c: char| !c.is_alphanumeric() && c != '-' && c != '\'');
            let w = w.to_lowercase().replace('é', "e");
            let w = w.strip_suffix("'s").map(str::to_string).unwrap_or(w);
            w.trim_matches('\'').to_string()
        })
        .filter(|w| !w.is_empty())
        .collect()
}

/// The verbs the rules know, by what they do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verb {
    /// Put the ingredient into a vessel.
    Put,
    /// Heat it (melt has its own default state).
    Heat { melt: bool },
    /// Cook it; `fry` becomes stir-frying when a tool is named.
    Cook { fry: bool },
    /// Boil it (bring to the boil, simmer, poach).
    Boil,
    /// Stir it (swirl has its own default state).
    Stir { swirl: bool },
    /// Stir-fry it (saute, toss).
    StirFry,
    /// Mix two ingredients (whisk, beat, combine).
    Mix,
    /// Light, adjust or switch off a burner.
    Turn,
    /// Lower or raise the heat.
    Level(&'static str),
    /// `let` / `leave` / `keep`: the real verb follows, or it is a heat.
    Let,
}

fn verb_of(word: &str) -> Option<Verb> {
    Some(match word {
        "put" | "add" | "pour" | "place" | "crack" | "break" | "slide" | "slip" | "drop"
        | "transfer" | "move" | "tip" | "return" | "tip-in" => Verb::Put,
        "heat" | "warm" | "reheat" => Verb::Heat { melt: false },
        "melt" => Verb::Heat { melt: true },
        "cook" => Verb::Cook { fry: false },
        "fry" | "pan-fry" => Verb::Cook { fry: true },
        "boil" | "bring" | "simmer" | "poach" | "blanch" => Verb::Boil,
        "stir" => Verb::Stir { swirl: false },
        "swirl" => Verb::Stir { swirl: true },
        "saute" | "sauté" | "stir-fry" | "toss" => Verb::StirFry,
        "whisk" | "beat" | "mix" | "combine" | "blend" => Verb::Mix,
        "turn" | "switch" | "light" | "ignite" | "shut" => Verb::Turn,
        "lower" | "reduce" => Verb::Level("low"),
        "raise" | "increase" => Verb::Level("high"),
        "let" | "leave" | "keep" | "allow" => Verb::Let,
        _ => return None,
    })
}

/// Words that may come before the verb without changing it.
fn is_lead_word(word: &str) -> bool {
    matches!(
        word,
        "then"
            | "next"
            | "now"
            | "finally"
            | "first"
            | "gently"
            | "quickly"
            | "briskly"
            | "carefully"
            | "slowly"
            | "immediately"
            | "and"
            | "afterwards"
            | "lastly"
    )
}

/// One entry of the noun lexicon.
#[derive(Debug, Clone)]
struct Noun {
    name: String,
    kind: Kind,
}

/// The objects known when no scene is given: the bundled recipes' kitchen.
const BUILTIN_OBJECTS: &[(&str, Kind)] = &[
    ("egg", Kind::Ingredient),
    ("butter", Kind::Ingredient),
    ("milk", Kind::Ingredient),
    ("salt", Kind::Ingredient),
    ("salad-oil", Kind::Ingredient),
    ("broccoli", Kind::Ingredient),
    ("water", Kind::Ingredient),
    ("egg-mixture", Kind::Mixture),
    ("frying-pan", Kind::Vessel),
    ("pot", Kind::Vessel),
    ("bowl", Kind::Vessel),
    ("small-bowl", Kind::Vessel),
    ("measuring-cup", Kind::Vessel),
    ("spoon", Kind::Tool),
    ("whisk", Kind::Tool),
    ("spatula", Kind::Tool),
    ("wooden-spatula", Kind::Tool),
];

/// Synonyms: a phrase and the object names it may stand for, in order of preference
/// (the first that the scene has wins).
const SYNONYMS: &[(&str, &[&str])] = &[
    ("pan", &["frying-pan"]),
    ("skillet", &["frying-pan"]),
    ("frypan", &["frying-pan"]),
    ("fry pan", &["frying-pan"]),
    ("saucepan", &["pot"]),
    ("sauce pan", &["pot"]),
    ("oil", &["salad-oil", "oil"]),
    ("vegetable oil", &["salad-oil"]),
    ("cooking oil", &["salad-oil"]),
    ("eggs", &["egg"]),
    ("mixture", &["egg-mixture"]),
    ("egg mixture", &["egg-mixture"]),
    ("beaten egg", &["egg-mixture"]),
    ("beaten eggs", &["egg-mixture"]),
    ("spatula", &["spatula", "wooden-spatula", "turner"]),
    ("turner", &["spatula", "wooden-spatula"]),
    ("wooden spoon", &["wooden-spatula", "wooden-spoon", "spoon"]),
    ("wooden spatula", &["wooden-spatula", "spatula"]),
    ("mixing bowl", &["bowl"]),
    ("florets", &["broccoli"]),
    ("broccoli florets", &["broccoli"]),
];

/// Nouns that name the burner of a vessel rather than an object.
fn is_burner_word(word: &str) -> bool {
    matches!(
        word,
        "burner" | "stove" | "heat" | "flame" | "hob" | "fire" | "cooker"
    )
}

struct Lexicon {
    phrases: BTreeMap<Vec<String>, Noun>,
    longest: usize,
}

impl Lexicon {
    fn new(scene: Option<&Scene>) -> Lexicon {
        let mut objects: Vec<(String, Kind)> = match scene {
            Some(scene) => scene
                .objects()
                .map(|(n, k)| (n.to_string(), k))
                .chain(
                    super::scene::DOMAIN_CONSTANTS
                        .iter()
                        .map(|(n, k)| (n.to_string(), *k)),
                )
                .collect(),
            None => BUILTIN_OBJECTS
                .iter()
                .map(|(n, k)| (n.to_string(), *k))
                .collect(),
        };
        objects.retain(|(_, k)| {
            matches!(
                k,
                Kind::Ingredient | Kind::Mixture | Kind::Vessel | Kind::Tool
            )
        });
        let kind_of: BTreeMap<String, Kind> = objects.iter().cloned().collect();
        let mut phrases = BTreeMap::new();
        for (name, kind) in &objects {
            let key: Vec<String> = name.split('-').map(str::to_string).collect();
            phrases.insert(
                key,
                Noun {
                    name: name.clone(),
                    kind: *kind,
                },
            );
        }
        for (phrase, candidates) in SYNONYMS {
            let key: Vec<String> = phrase.split(' ').map(str::to_string).collect();
            if phrases.contains_key(&key) {
                continue;
            }
            if let Some((name, kind)) = candidates
                .iter()
                .find_map(|c| kind_of.get(*c).map(|k| (c.to_string(), *k)))
            {
                phrases.insert(key, Noun { name, kind });
            }
        }
        let longest = phrases.keys().map(Vec::len).max().unwrap_or(1);
        Lexicon { phrases, longest }
    }

    /// The noun starting at `words[at]`, with how many words it spans.
    fn noun_at(&self, words: &[String], at: usize) -> Option<(Noun, usize)> {
        for len in (1..=self.longest.min(words.len() - at)).rev() {
            let mut key: Vec<String> = words[at..at + len].to_vec();
            if let Some(noun) = self.phrases.get(&key) {
                return Some((noun.clone(), len));
            }
            if let Some(last) = key.last_mut()
                && let Some(singular) = singular(last)
            {
                *last = singular;
                if let Some(noun) = self.phrases.get(&key) {
                    return Some((noun.clone(), len));
                }
            }
        }
        None
    }

    fn first_of_kind(&self, kind: Kind, preferred: &[&str]) -> Option<String> {
        let names: Vec<&Noun> = self.phrases.values().filter(|n| n.kind == kind).collect();
        preferred
            .iter()
            .find_map(|p| names.iter().find(|n| n.name == *p).map(|n| n.name.clone()))
            .or_else(|| names.first().map(|n| n.name.clone()))
    }
}

fn singular(word: &str) -> Option<String> {
    if let Some(stem) = word.strip_suffix("oes") {
        return Some(format!("{stem}o"));
    }
    if let Some(stem) = word.strip_suffix("ies") {
        return Some(format!("{stem}y"));
    }
    word.strip_suffix('s')
        .filter(|s| !s.ends_with('s') && s.len() > 1)
        .map(str::to_string)
}

/// A clause read into its parts.
#[derive(Debug, Default)]
struct Clause {
    verb: Option<Verb>,
    verb_word: String,
    particles: Vec<String>,
    ingredients: Vec<String>,
    vessels: Vec<String>,
    tools: Vec<String>,
    it_patient: bool,
    it_vessel: bool,
    burner: bool,
    to_the_boil: bool,
    duration: Option<String>,
    until: Option<Vec<String>>,
    mixture_name: Option<String>,
}

struct Converter {
    lexicon: Lexicon,
    kinds: BTreeMap<String, Kind>,
    location: BTreeMap<String, String>,
    current_ingredient: Option<String>,
    current_vessel: Option<String>,
    hot_vessel: Option<String>,
    /// Where the sentence being read starts: every call it produces points there.
    span: Span,
    out: OfflineConversion,
}

impl Converter {
    fn new(scene: Option<&Scene>) -> Converter {
        let lexicon = Lexicon::new(scene);
        let kinds = lexicon
            .phrases
            .values()
            .map(|n| (n.name.clone(), n.kind))
            .collect();
        let mut location = BTreeMap::new();
        if let Some(scene) = scene {
            for atom in &scene.init {
                if atom.predicate == "in" && atom.args.len() == 2 {
                    location.insert(atom.args[0].clone(), atom.args[1].clone());
                }
            }
        }
        Converter {
            lexicon,
            kinds,
            location,
            current_ingredient: None,
            current_vessel: None,
            hot_vessel: None,
            span: Span::new(1, 1),
            out: OfflineConversion::default(),
        }
    }

    fn sentence(&mut self, span: Span, text: &str) {
        self.span = span;
        let all = words(text);
        let all = strip_leading_condition(&all);
        for clause in split_clauses(&all) {
            if let Err(reason) = self.clause(&clause) {
                self.out.unmapped.push(Unmapped {
                    span,
                    text: text.to_string(),
                    reason,
                });
                return;
            }
        }
    }

    fn emit(&mut self, function: CookingFunction, args: &[&str]) {
        let mut call = FunctionCall::new(function, args);
        call.span = self.span;
        self.out.calls.push(call);
    }

    fn read(&self, words: &[String]) -> Clause {
        let mut clause = Clause::default();
        // The state part: "until ..." to the end.
        let until_at = words.iter().position(|w| w == "until" || w == "till");
        let (main, until) = match until_at {
            Some(at) => (&words[..at], Some(words[at + 1..].to_vec())),
            None => (words, None),
        };
        clause.until = until;
        let mut i = 0;
        while i < main.len() {
            let word = main[i].as_str();
            if clause.verb.is_none() {
                if is_lead_word(word) {
                    i += 1;
                    continue;
                }
                // Imperative sentences start with their verb; anything else is not ours.
                let Some(verb) = verb_of(word) else {
                    clause.verb_word = word.to_string();
                    return clause;
                };
                clause.verb = Some(verb);
                clause.verb_word = word.to_string();
                i += 1;
                continue;
            } else if clause.verb == Some(Verb::Let)
                && let Some(verb) = verb_of(word).filter(|v| *v != Verb::Let)
            {
                clause.verb = Some(verb);
                clause.verb_word = word.to_string();
                i += 1;
                continue;
            }
            if word == "for"
                && let Some((duration, used)) = duration_at(main, i + 1)
            {
                clause.duration = Some(duration);
                i += 1 + used;
                continue;
            }
            if (word == "to" || word == "into")
                && main.get(i + 1).is_some_and(|w| w == "the" || w == "a")
                && main.get(i + 2).is_some_and(|w| w == "boil")
            {
                clause.to_the_boil = true;
                i += 3;
                continue;
            }
            if word == "half"
                && main.get(i + 1).is_some_and(|w| w == "a")
                && let Some((duration, used)) = duration_at(main, i)
            {
                clause.duration = Some(duration);
                i += used;
                continue;
            }
            if matches!(word, "it" | "them" | "this") {
                let after_preposition = i > 0
                    && matches!(
                        main[i - 1].as_str(),
                        "in" | "into" | "to" | "onto" | "inside"
                    );
                if after_preposition {
                    clause.it_vessel = true;
                } else {
                    clause.it_patient = true;
                }
                i += 1;
                continue;
            }
            if is_burner_word(word) {
                clause.burner = true;
                i += 1;
                continue;
            }
            if let Some((noun, used)) = self.lexicon.noun_at(main, i) {
                let into_mixture = i > 0 && matches!(main[i - 1].as_str(), "into" | "make")
                    || i > 1 && main[i - 2] == "into";
                match noun.kind {
                    Kind::Mixture if into_mixture => clause.mixture_name = Some(noun.name),
                    Kind::Ingredient | Kind::Mixture
                        if !clause.ingredients.contains(&noun.name) =>
                    {
                        clause.ingredients.push(noun.name)
                    }
                    Kind::Vessel => clause.vessels.push(noun.name),
                    Kind::Tool => clause.tools.push(noun.name),
                    _ => {}
                }
                i += used;
                continue;
            }
            if clause.verb.is_some() {
                clause.particles.push(word.to_string());
            }
            i += 1;
        }
        clause
    }

    fn clause(&mut self, words: &[String]) -> Result<(), String> {
        let clause = self.read(words);
        let Some(verb) = clause.verb else {
            return Err(format!(
                "no cooking function for {:?} (the rules know put, add, pour, heat, melt, \
                 cook, fry, boil, bring ... to the boil, stir, saute, whisk, mix, turn on/off, \
                 lower the heat)",
                clause.verb_word
            ));
        };
        if !clause.it_vessel
            && let Some(v) = clause.vessels.first()
        {
            self.current_vessel = Some(v.clone());
        }
        match verb {
            Verb::Put => self.put(&clause),
            Verb::Heat { melt } => self.heat(&clause, melt),
            Verb::Let => self.heat(&clause, false),
            Verb::Cook { fry } => {
                if fry && !clause.tools.is_empty() {
                    self.stir_fry(&clause)
                } else {
                    self.cook(&clause)
                }
            }
            Verb::Boil => self.boil(&clause),
            Verb::Stir { swirl } => self.stir(&clause, swirl),
            Verb::StirFry => self.stir_fry(&clause),
            Verb::Mix => self.mix(&clause),
            Verb::Turn => self.turn(&clause),
            Verb::Level(level) => self.level(&clause, level),
        }
    }

    /// The ingredients a clause acts on: those named, or the current one for `it`.
    fn patients(&self, clause: &Clause) -> Result<Vec<String>, String> {
        if !clause.ingredients.is_empty() {
            return Ok(clause.ingredients.clone());
        }
        match &self.current_ingredient {
            Some(current) => Ok(vec![current.clone()]),
            None => Err(format!(
                "`{}` names no ingredient of the kitchen and none came before",
                clause.verb_word
            )),
        }
    }

    /// The vessel a clause works in: named, `in it`, or the current one.
    fn vessel(&self, clause: &Clause) -> Option<String> {
        if clause.it_vessel {
            return self.current_vessel.clone();
        }
        clause
            .vessels
            .first()
            .cloned()
            .or_else(|| self.current_vessel.clone())
    }

    /// Pours `ingredient` into `vessel` unless it is already there; water is never
    /// poured (the planner fetches it from the tap).
    fn ensure_in(&mut self, ingredient: &str, vessel: &str) {
        if ingredient == "water" || self.location.get(ingredient).is_some_and(|v| v == vessel) {
            return;
        }
        self.emit(CookingFunction::Pour, &[ingredient, vessel]);
        self.location
            .insert(ingredient.to_string(), vessel.to_string());
    }

    fn put(&mut self, clause: &Clause) -> Result<(), String> {
        let patients = self.patients(clause)?;
        let vessel = self.vessel(clause).ok_or_else(|| {
            format!(
                "`{}` says into what nowhere in the recipe so far",
                clause.verb_word
            )
        })?;
        for ingredient in &patients {
            if self.location.get(ingredient).is_some_and(|v| *v == vessel) {
                continue;
            }
            self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
            self.location.insert(ingredient.clone(), vessel.clone());
        }
        self.current_ingredient = patients.last().cloned();
        self.current_vessel = Some(vessel);
        Ok(())
    }

    /// The vessel the ingredient is heated in: named, else where it is, else the current.
    fn heating_vessel(&self, clause: &Clause, ingredient: &str) -> Option<String> {
        if clause.it_vessel || !clause.vessels.is_empty() {
            return self.vessel(clause);
        }
        self.location
            .get(ingredient)
            .filter(|v| self.kinds.get(*v) == Some(&Kind::Vessel) && is_burner_vessel(v))
            .cloned()
            .or_else(|| self.current_vessel.clone())
    }

    fn heat(&mut self, clause: &Clause, melt: bool) -> Result<(), String> {
        let ingredient = self.single_patient(clause)?;
        let state = match self.state(clause, &ingredient) {
            Some(state) => state,
            None if melt => "melt".to_string(),
            None => {
                return Err(format!(
                    "`{}` gives no target state (until ... / for ...)",
                    clause.verb_word
                ));
            }
        };
        let boil_state = state == format!("boiled-{ingredient}");
        let vessel = self
            .heating_vessel(clause, &ingredient)
            .ok_or_else(|| format!("no vessel to heat {ingredient} in"))?;
        self.ensure_in(&ingredient, &vessel);
        let function = if boil_state && vessel == "pot" {
            CookingFunction::Boil
        } else {
            CookingFunction::Heat
        };
        self.emit(function, &[&ingredient, &state]);
        self.after_heating(&ingredient, &vessel);
        Ok(())
    }

    fn cook(&mut self, clause: &Clause) -> Result<(), String> {
        let ingredient = self.single_patient(clause)?;
        let state = self
            .state(clause, &ingredient)
            .unwrap_or_else(|| format!("cooked-{ingredient}"));
        let vessel = self
            .heating_vessel(clause, &ingredient)
            .unwrap_or_else(|| "frying-pan".to_string());
        self.ensure_in(&ingredient, &vessel);
        let function = if vessel == "pot" {
            CookingFunction::Boil
        } else {
            CookingFunction::Cook
        };
        self.emit(function, &[&ingredient, &state]);
        self.after_heating(&ingredient, &vessel);
        Ok(())
    }

    fn boil(&mut self, clause: &Clause) -> Result<(), String> {
        let ingredient = self.single_patient(clause)?;
        let state = self
            .state(clause, &ingredient)
            .unwrap_or_else(|| format!("boiled-{ingredient}"));
        let vessel = if clause.it_vessel || !clause.vessels.is_empty() {
            self.vessel(clause).unwrap_or_else(|| "pot".to_string())
        } else {
            "pot".to_string()
        };
        if vessel != "pot" {
            return Err(format!("boiling happens in the pot, not in the {vessel}"));
        }
        self.ensure_in(&ingredient, &vessel);
        self.emit(CookingFunction::Boil, &[&ingredient, &state]);
        self.after_heating(&ingredient, &vessel);
        Ok(())
    }

    fn stir(&mut self, clause: &Clause, swirl: bool) -> Result<(), String> {
        let ingredient = self.single_patient(clause)?;
        let tool = self.tool(clause, &["spoon", "wooden-spatula", "spatula"])?;
        let state = match self.state(clause, &ingredient) {
            Some(state) => state,
            None if swirl => format!("vortexed-{ingredient}"),
            None => return Err("`stir` gives no target state (until ...)".to_string()),
        };
        self.emit(CookingFunction::Stir, &[&ingredient, &state, &tool]);
        self.current_ingredient = Some(ingredient);
        Ok(())
    }

    fn stir_fry(&mut self, clause: &Clause) -> Result<(), String> {
        let ingredient = self.single_patient(clause)?;
        let tool = self.tool(clause, &["spatula", "wooden-spatula"])?;
        let state = self.state(clause, &ingredient).ok_or_else(|| {
            format!(
                "`{}` gives no target state (until ... / for ...)",
                clause.verb_word
            )
        })?;
        let vessel = self
            .heating_vessel(clause, &ingredient)
            .unwrap_or_else(|| "frying-pan".to_string());
        self.ensure_in(&ingredient, &vessel);
        self.emit(CookingFunction::StirFry, &[&ingredient, &state, &tool]);
        self.after_heating(&ingredient, &vessel);
        Ok(())
    }

    fn mix(&mut self, clause: &Clause) -> Result<(), String> {
        let [first, second] = clause.ingredients.as_slice() else {
            return Err(format!(
                "`{}` needs exactly two ingredients, found {}",
                clause.verb_word,
                clause.ingredients.len()
            ));
        };
        let mixture = clause
            .mixture_name
            .clone()
            .or_else(|| {
                self.lexicon
                    .first_of_kind(Kind::Mixture, &[&format!("{first}-mixture")])
            })
            .unwrap_or_else(|| format!("{first}-mixture"));
        let vessel = clause
            .vessels
            .first()
            .cloned()
            .or_else(|| {
                self.lexicon
                    .first_of_kind(Kind::Vessel, &["bowl", "small-bowl"])
            })
            .ok_or_else(|| "no bowl to mix in".to_string())?;
        let implied = if clause.verb_word == "whisk" {
            "whisk"
        } else {
            ""
        };
        let tool = self.tool(clause, &[implied, "whisk", "spoon"])?;
        self.emit(
            CookingFunction::Mix,
            &[first, second, &mixture, &vessel, &tool],
        );
        self.kinds.insert(mixture.clone(), Kind::Mixture);
        self.location.insert(mixture.clone(), vessel.clone());
        self.location.remove(first);
        self.location.remove(second);
        self.current_ingredient = Some(mixture);
        self.current_vessel = Some(vessel);
        Ok(())
    }

    fn turn(&mut self, clause: &Clause) -> Result<(), String> {
        let has = |w: &str| clause.particles.iter().any(|p| p == w);
        let vessel = clause
            .vessels
            .first()
            .cloned()
            .or_else(|| self.hot_vessel.clone())
            .or_else(|| self.current_vessel.clone())
            .filter(|v| is_burner_vessel(v))
            .ok_or_else(|| "which burner is meant (the pot's or the frying pan's)?".to_string())?;
        if has("off") || clause.verb_word == "shut" {
            self.emit(CookingFunction::TurnOffStove, &[&vessel]);
        } else if has("down") || has("low") {
            self.emit(CookingFunction::SetStove, &["low", &vessel]);
        } else if has("high") || has("up") {
            self.emit(CookingFunction::SetStove, &["high", &vessel]);
        } else if has("medium") || has("middle") {
            self.emit(CookingFunction::SetStove, &["middle", &vessel]);
        } else if has("on") || matches!(clause.verb_word.as_str(), "light" | "ignite") {
            self.emit(CookingFunction::TurnOnStove, &[&vessel]);
        } else {
            return Err(format!(
                "`{}` says neither on, off nor a heat level",
                clause.verb_word
            ));
        }
        self.hot_vessel = Some(vessel);
        Ok(())
    }

    fn level(&mut self, clause: &Clause, level: &str) -> Result<(), String> {
        let vessel = clause
            .vessels
            .first()
            .cloned()
            .or_else(|| self.hot_vessel.clone())
            .filter(|v| is_burner_vessel(v))
            .ok_or_else(|| "which burner's heat is meant?".to_string())?;
        let level = if clause
            .particles
            .iter()
            .any(|p| p == "medium" || p == "middle")
        {
            "middle"
        } else {
            level
        };
        self.emit(CookingFunction::SetStove, &[level, &vessel]);
        Ok(())
    }

    fn single_patient(&self, clause: &Clause) -> Result<String, String> {
        let patients = self.patients(clause)?;
        match patients.as_slice() {
            [one] => Ok(one.clone()),
            _ => Err(format!(
                "`{}` acts on one ingredient at a time, found {}",
                clause.verb_word,
                patients.join(", ")
            )),
        }
    }

    fn tool(&self, clause: &Clause, preferred: &[&str]) -> Result<String, String> {
        if let Some(tool) = clause.tools.first() {
            return Ok(tool.clone());
        }
        let preferred: Vec<&str> = preferred
            .iter()
            .copied()
            .filter(|p| !p.is_empty())
            .collect();
        preferred
            .iter()
            .find(|p| self.kinds.get(**p) == Some(&Kind::Tool))
            .map(|p| p.to_string())
            .or_else(|| self.lexicon.first_of_kind(Kind::Tool, &preferred))
            .ok_or_else(|| {
                format!(
                    "`{}` needs a tool and the kitchen has none",
                    clause.verb_word
                )
            })
    }

    fn after_heating(&mut self, ingredient: &str, vessel: &str) {
        self.current_ingredient = Some(ingredient.to_string());
        self.current_vessel = Some(vessel.to_string());
        self.hot_vessel = Some(vessel.to_string());
    }

    /// The target state a clause names, if any.
    fn state(&self, clause: &Clause, ingredient: &str) -> Option<String> {
        if let Some(duration) = &clause.duration {
            return Some(duration.clone());
        }
        if clause.to_the_boil {
            return Some(format!("boiled-{ingredient}"));
        }
        let until = clause.until.as_ref()?;
        if let Some(at) = until.iter().position(|w| w == "for")
            && let Some((duration, _)) = duration_at(until, at + 1)
        {
            return Some(duration);
        }
        Some(visual_state(
            until,
            ingredient,
            self.kinds.get(ingredient) == Some(&Kind::Mixture),
        ))
    }
}

fn is_burner_vessel(vessel: &str) -> bool {
    super::scene::BURNER_VESSELS.contains(&vessel)
}

/// Drops a leading "once/when/after ..., " condition (it restates the previous step's
/// end) and a bare "after N minutes".
fn strip_leading_condition(words: &[String]) -> Vec<String> {
    let Some(first) = words.first() else {
        return Vec::new();
    };
    if matches!(first.as_str(), "once" | "when" | "after" | "as" | "while") {
        if let Some(comma) = words.iter().position(|w| w == ",") {
            return words[comma + 1..].to_vec();
        }
        if first == "after"
            && let Some((_, used)) = duration_at(words, 1)
        {
            return words[1 + used..].to_vec();
        }
        // The condition ends where the first verb of the rules starts after a subject.
        if let Some(at) = words
            .iter()
            .enumerate()
            .skip(2)
            .find(|(i, w)| {
                verb_of(w).is_some()
                    && !matches!(
                        words[i - 1].as_str(),
                        "has" | "is" | "have" | "are" | "it" | "they" | "to"
                    )
            })
            .map(|(i, _)| i)
        {
            return words[at..].to_vec();
        }
    }
    words.to_vec()
}

/// Splits a sentence at "then" and at "and" followed by a verb of the rules.
fn split_clauses(words: &[String]) -> Vec<Vec<String>> {
    let mut clauses = vec![Vec::new()];
    for (i, word) in words.iter().enumerate() {
        let next_is_verb = words
            .get(i + 1)
            .is_some_and(|n| verb_of(n).is_some() || (n == "then" && words.get(i + 2).is_some()));
        let current_has_verb = clauses
            .last()
            .is_some_and(|c: &Vec<String>| c.iter().any(|w| verb_of(w).is_some()));
        let boundary = current_has_verb
            && ((word == "then") || ((word == "and" || word == ",") && next_is_verb));
        if word == "," && !boundary {
            continue;
        }
        if boundary {
            clauses.push(Vec::new());
            continue;
        }
        if let Some(last) = clauses.last_mut() {
            last.push(word.clone());
        }
    }
    clauses.retain(|c| !c.is_empty());
    clauses
}

/// Reads "three minutes", "30 seconds", "half a minute", "a minute", "3 min" at `at`;
/// returns the spelled-out state and how many words it used.
fn duration_at(words: &[String], at: usize) -> Option<(String, usize)> {
    let word = |i: usize| words.get(at + i).map(String::as_str);
    if word(0) == Some("half")
        && word(1) == Some("a")
        && word(2).is_some_and(|u| unit(u) == Some("minute"))
    {
        return Some(("thirty-seconds".to_string(), 3));
    }
    let (count, used) = match word(0)? {
        "a" | "an" | "one" => (1, 1),
        w => (number(w)?, 1),
    };
    let unit = unit(word(used)?)?;
    let plural = if count == 1 { "" } else { "s" };
    Some((format!("{}-{unit}{plural}", spell(count)?), used + 1))
}

fn unit(word: &str) -> Option<&'static str> {
    match word {
        "second" | "seconds" | "sec" | "secs" | "s" => Some("second"),
        "minute" | "minutes" | "min" | "mins" | "m" => Some("minute"),
        "hour" | "hours" | "h" => Some("hour"),
        _ => None,
    }
}

const ONES: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];
const TENS: [&str; 10] = [
    "", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety",
];

fn number(word: &str) -> Option<u32> {
    if let Ok(n) = word.parse::<u32>() {
        return Some(n);
    }
    if let Some(n) = ONES.iter().position(|w| *w == word) {
        return Some(n as u32);
    }
    if let Some(n) = TENS.iter().position(|w| !w.is_empty() && *w == word) {
        return Some(10 * n as u32);
    }
    let (tens, ones) = word.split_once('-')?;
    let tens = TENS.iter().position(|w| !w.is_empty() && *w == tens)?;
    let ones = ONES
        .iter()
        .position(|w| *w == ones)
        .filter(|n| (1..10).contains(n))?;
    Some((10 * tens + ones) as u32)
}

fn spell(n: u32) -> Option<String> {
    match n {
        0..=19 => Some(ONES[n as usize].to_string()),
        20..=99 if n.is_multiple_of(10) => Some(TENS[(n / 10) as usize].to_string()),
        20..=99 => Some(format!(
            "{}-{}",
            TENS[(n / 10) as usize],
            ONES[(n % 10) as usize]
        )),
        _ => None,
    }
}

/// The state named by the words after "until": the lexicon of visual end states, or
/// the content words joined with hyphens.
fn visual_state(until: &[String], ingredient: &str, is_mixture: bool) -> String {
    let has = |w: &str| until.iter().any(|u| u == w);
    if has("melts") || has("melted") || has("melt") || has("melting") {
        return "melt".to_string();
    }
    if has("done") || has("cooked") || has("ready") {
        return format!("cooked-{ingredient}");
    }
    if has("boils") || has("boiling") || has("boil") || has("boiled") {
        return format!("boiled-{ingredient}");
    }
    if has("swirls") || has("swirling") || has("whirlpool") || has("vortex") || has("spins") {
        return format!("vortexed-{ingredient}");
    }
    if (has("edges") || has("edge") || has("sides") || has("surroundings"))
        && (has("set") || has("firm") || has("harden") || has("hardened") || has("firmed"))
    {
        return "surroundings-hardened".to_string();
    }
    if has("soft") || has("tender") || has("fluffy") {
        return if is_mixture {
            "whole-mixture-tender".to_string()
        } else {
            format!("{ingredient}-tender")
        };
    }
    let content: Vec<&str> = until
        .iter()
        .map(String::as_str)
        .filter(|w| {
            !matches!(
                *w,
                "it" | "they"
                    | "is"
                    | "are"
                    | "has"
                    | "have"
                    | "been"
                    | "the"
                    | "a"
                    | "an"
                    | "and"
                    | "all"
                    | "its"
                    | "their"
                    | "becomes"
                    | "become"
                    | "turns"
                    | "turn"
                    | "through"
                    | "just"
            )
        })
        .collect();
    if content.is_empty() {
        format!("done-{ingredient}")
    } else {
        content.join("-")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calls(recipe: &str) -> Vec<String> {
        let out = convert(recipe, None);
        assert!(out.unmapped.is_empty(), "{:?}", out.unmapped);
        out.calls.iter().map(|c| c.to_string()).collect()
    }

    #[test]
    fn durations_are_spelled_out() {
        let w = |s: &str| words(s);
        assert_eq!(duration_at(&w("3 minutes"), 0).unwrap().0, "three-minutes");
        assert_eq!(
            duration_at(&w("twenty seconds"), 0).unwrap().0,
            "twenty-seconds"
        );
        assert_eq!(
            duration_at(&w("half a minute"), 0).unwrap().0,
            "thirty-seconds"
        );
        assert_eq!(duration_at(&w("45 s"), 0).unwrap().0, "forty-five-seconds");
        assert_eq!(duration_at(&w("a minute"), 0).unwrap().0, "one-minute");
        assert!(duration_at(&w("a while"), 0).is_none());
    }

    #[test]
    fn melt_in_a_pan_is_pour_then_heat() {
        assert_eq!(
            calls("Melt the butter in a skillet."),
            ["pour(butter, frying-pan)", "heat(butter, melt)"]
        );
    }

    #[test]
    fn cooking_in_the_pot_is_boiling() {
        assert_eq!(
            calls("Boil water in the pot and cook the broccoli in it for 3 minutes."),
            [
                "boil(water, boiled-water)",
                "pour(broccoli, pot)",
                "boil(broccoli, three-minutes)"
            ]
        );
    }

    #[test]
    fn unmapped_sentences_are_named_with_their_position() {
        let out = convert("Melt the butter in the pan.\nServe on a warm plate.", None);
        assert_eq!(out.calls.len(), 2);
        assert_eq!(out.unmapped.len(), 1);
        assert_eq!(out.unmapped[0].span, Span::new(2, 1));
        assert!(
            out.unmapped[0].reason.contains("serve"),
            "{}",
            out.unmapped[0]
        );
    }

    #[test]
    fn the_heat_is_the_last_heated_burner() {
        assert_eq!(
            calls("Bring the water in the pot to a boil, then lower the heat."),
            ["boil(water, boiled-water)", "set-stove(low, pot)"]
        );
        assert_eq!(
            calls("Fry the egg in the pan until done. Turn off the heat."),
            [
                "pour(egg, frying-pan)",
                "cook(egg, cooked-egg)",
                "turn-off-stove(frying-pan)"
            ]
        );
    }
}
