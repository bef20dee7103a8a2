//! The second stage of reading a recipe: a sentence cut into clauses (at `;`, `:`,
//! "then", "and"/"," before a new verb, fronted "when/once/after ..." conditions,
//! fronted "Using the spoon, ..." phrases and ", stirring ..." participles), and each
//! clause read into a frame: its verb, the things it acts on, where to, with what, the
//! heat, the time and the state it ends in.

use std::collections::BTreeMap;

use super::Span;
use super::function::Kind;
use super::lexicon::{Form, Level, Lexicon, Meaning};
use super::segment::Token;

mod numbers;
#[cfg(test)]
mod tests;

pub(crate) use numbers::duration_at;
pub use numbers::{number, spell};

/// The kitchen's objects and the phrases that name them.
#[derive(Debug, Clone)]
pub struct Nouns {
    phrases: BTreeMap<Vec<String>, (String, Kind)>,
    longest: usize,
}

impl Nouns {
    /// The phrases of `objects` (their names, hyphens read as spaces) and of the
    /// lexicon's synonyms whose object the kitchen has (the first one it has wins).
    pub fn new(objects: &[(String, Kind)], lexicon: &Lexicon) -> Nouns {
        let kind_of: BTreeMap<&str, Kind> = objects.iter().map(|(n, k)| (n.as_str(), *k)).collect();
        let mut phrases = BTreeMap::new();
        for (name, kind) in objects {
            let key: Vec<String> = name.split('-').map(str::to_string).collect();
            phrases.insert(key, (name.clone(), *kind));
        }
        for (phrase, object) in lexicon.synonyms() {
            if phrases.contains_key(phrase) {
                continue;
            }
            if let Some(kind) = kind_of.get(object.as_str()) {
                phrases.insert(phrase.clone(), (object.clone(), *kind));
            }
        }
        let longest = phrases.keys().map(Vec::len).max().unwrap_or(1);
        Nouns { phrases, longest }
    }

    /// The object named at `words[at]`, its kind and how many words the name takes.
    pub fn at(&self, words: &[&str], at: usize) -> Option<(String, Kind, usize)> {
        if let Some(word) = words.get(at)
            && word.contains('-')
        {
            let parts: Vec<String> = word.split('-').map(str::to_string).collect();
            if let Some((name, kind)) = self.lookup(parts) {
                return Some((name, kind, 1));
            }
        }
        for len in (1..=self.longest.min(words.len().saturating_sub(at))).rev() {
            let key: Vec<String> = words[at..at + len].iter().map(|w| w.to_string()).collect();
            if let Some((name, kind)) = self.lookup(key) {
                return Some((name, kind, len));
            }
        }
        None
    }

    fn lookup(&self, mut key: Vec<String>) -> Option<(String, Kind)> {
        if let Some(found) = self.phrases.get(&key) {
            return Some(found.clone());
        }
        let last = key.pop()?;
        for singular in singulars(&last) {
            key.push(singular);
            if let Some(found) = self.phrases.get(&key) {
                return Some(found.clone());
            }
            key.pop();
        }
        None
    }

    /// The names of the objects of `kind`.
    pub fn names_of(&self, kind: Kind) -> Vec<String> {
        let mut names: Vec<String> = self
            .phrases
            .values()
            .filter(|(_, k)| *k == kind)
            .map(|(n, _)| n.clone())
            .collect();
        names.sort();
        names.dedup();
        names
    }
}

fn singulars(word: &str) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(stem) = word.strip_suffix("oes") {
        out.push(format!("{stem}o"));
    }
    if let Some(stem) = word.strip_suffix("ies") {
        out.push(format!("{stem}y"));
    }
    if let Some(stem) = word.strip_suffix("es") {
        out.push(stem.to_string());
    }
    if let Some(stem) = word.strip_suffix('s')
        && stem.len() > 1
    {
        out.push(stem.to_string());
    }
    out
}

/// What a clause does in its sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// An instruction.
    Main,
    /// "When/once/after ...": the state the next instruction waits for.
    Condition,
    /// "Using the spoon," "In the pan," "Over low heat,": parts of the next instruction.
    Fronted,
    /// ", stirring gently with a spatula": how the previous instruction is done.
    Manner,
    /// ", until just set" after a manner clause: the previous instruction's end.
    Until,
}

/// A clause: its role and its tokens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Clause {
    /// What it does in the sentence.
    pub role: Role,
    /// Its words and punctuation.
    pub tokens: Vec<Token>,
}

const CONDITION_WORDS: [&str; 5] = ["when", "once", "after", "while", "whenever"];
const FRONTED_WORDS: [&str; 9] = [
    "using", "with", "in", "over", "on", "at", "into", "under", "inside",
];

fn is_adverb(word: &str) -> bool {
    word.len() > 4 && word.ends_with("ly") && !matches!(word, "only" | "family" | "jelly")
}

/// Whether a new instruction starts at `words[at]`: skip words and adverbs, then a
/// verb of the lexicon in its base form.
fn starts_instruction(words: &[&str], at: usize, lexicon: &Lexicon) -> bool {
    let mut i = at;
    while i < words.len() && (lexicon.is_skip(words[i]) || is_adverb(words[i])) {
        if lexicon.verb(words[i]).is_some() && i > at {
            break;
        }
        i += 1;
    }
    words.get(i).is_some_and(|w| {
        lexicon.verb(w).is_some()
            || lexicon.is_not_robot(w)
            || CONDITION_WORDS.contains(w)
            || *w == "as"
    })
}

/// Cuts a sentence's tokens into clauses.
pub fn clauses(tokens: &[Token], lexicon: &Lexicon) -> Vec<Clause> {
    let mut out = Vec::new();
    let mut piece: Vec<Token> = Vec::new();
    for token in tokens {
        if token.punct && matches!(token.text.as_str(), ";" | ":") {
            split_piece(&piece, lexicon, &mut out);
            piece.clear();
        } else {
            piece.push(token.clone());
        }
    }
    split_piece(&piece, lexicon, &mut out);
    out
}

fn split_piece(tokens: &[Token], lexicon: &Lexicon, out: &mut Vec<Clause>) {
    if tokens.is_empty() {
        return;
    }
    let words: Vec<&str> = tokens.iter().map(|t| t.text.as_str()).collect();
    let mut role = opening_role(&words, 0, lexicon);
    let mut start = 0;
    let mut i = 0;
    let push = |role: Role, from: usize, to: usize, out: &mut Vec<Clause>| {
        let part: Vec<Token> = tokens[from..to]
            .iter()
            .filter(|t| !(t.punct && t.text == ","))
            .cloned()
            .collect();
        if part.iter().any(|t| !t.punct) {
            out.push(Clause { role, tokens: part });
        }
    };
    while i < words.len() {
        let word = words[i];
        let comma = word == "," && tokens[i].punct;
        // A condition or fronted phrase ends at its comma, or (a condition) before the
        // first verb of the instruction after it.
        if matches!(role, Role::Condition | Role::Fronted) {
            if comma {
                push(role, start, i, out);
                start = i + 1;
                role = opening_role(&words, start, lexicon);
                i += 1;
                continue;
            }
            if role == Role::Condition && i > start + 1 && condition_ends_at(&words, i, lexicon) {
                push(role, start, i, out);
                start = i;
                role = Role::Main;
                continue;
            }
            i += 1;
            continue;
        }
        if comma || matches!(word, "and" | "then" | "but" | "so" | "or") {
            let next = if comma
                && words
                    .get(i + 1)
                    .is_some_and(|w| matches!(*w, "and" | "then" | "but" | "so"))
            {
                i + 2
            } else {
                i + 1
            };
            let has_content = i > start;
            if word == "then" && has_content {
                push(role, start, i, out);
                start = i + 1;
                role = opening_role(&words, start, lexicon);
                i += 1;
                continue;
            }
            if comma && words.get(next).is_some_and(|w| *w == "until") && role == Role::Manner {
                push(role, start, i, out);
                start = next;
                role = Role::Until;
                i = next;
                continue;
            }
            if comma
                && let Some(w) = words.get(next)
                && let Some((_, entry, Form::Ing)) = lexicon.verb_form(w)
                && entry.meaning != Meaning::Wait
                && has_content
            {
                push(role, start, i, out);
                start = next;
                role = Role::Manner;
                i = next;
                continue;
            }
            if has_content && starts_instruction(&words, next, lexicon) {
                push(role, start, i, out);
                start = next;
                role = opening_role(&words, start, lexicon);
                i = next;
                continue;
            }
        }
        i += 1;
    }
    push(role, start, words.len(), out);
}

/// The role of a clause starting at `words[at]`.
fn opening_role(words: &[&str], at: usize, lexicon: &Lexicon) -> Role {
    let mut i = at;
    while words
        .get(i)
        .is_some_and(|w| matches!(*w, "and" | "then" | "but" | "so" | ","))
    {
        i += 1;
    }
    let Some(first) = words.get(i) else {
        return Role::Main;
    };
    let after_that = words
        .get(i + 1)
        .is_some_and(|w| matches!(*w, "that" | "this" | "which"));
    if (CONDITION_WORDS.contains(first) && !after_that)
        || (*first == "as" && words.get(i + 1).is_some_and(|w| *w == "soon"))
    {
        return Role::Condition;
    }
    if FRONTED_WORDS.contains(first) {
        let comma = words[i..].iter().position(|w| *w == ",");
        if let Some(comma) = comma {
            let verbless = words[i + 1..i + comma]
                .iter()
                .all(|w| lexicon.verb(w).is_none() || matches!(*w, "heat" | "whisk" | "spoon"));
            if verbless {
                return Role::Fronted;
            }
        }
    }
    Role::Main
}

/// Whether the instruction after a comma-less condition starts at `words[i]`.
fn condition_ends_at(words: &[&str], i: usize, lexicon: &Lexicon) -> bool {
    let Some(entry) = lexicon.verb(words[i]) else {
        return false;
    };
    let _ = entry;
    !matches!(
        words[i - 1],
        "has"
            | "have"
            | "is"
            | "are"
            | "it"
            | "they"
            | "to"
            | "a"
            | "the"
            | "starts"
            | "begins"
            | "will"
            | "can"
            | "does"
            | "low"
            | "medium"
            | "high"
    ) && !matches!(words[i], "heat" | "boil")
}

/// A thing a clause names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mention {
    /// An object of the kitchen.
    Object {
        name: String,
        kind: Kind,
        span: Span,
    },
    /// "it", "this" (one thing) or "them", "both" (several).
    Pronoun { plural: bool, span: Span },
    /// "the burner", "the stove", "the heat".
    Burner { span: Span },
}

/// Words of a noun phrase that name nothing the kitchen has.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    /// The words, as read.
    pub words: String,
    /// Where they start.
    pub span: Span,
    /// Where in the clause they stand.
    pub slot: Slot,
}

/// The places a noun phrase can fill in a clause.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// Right after the verb.
    Object,
    /// After in, into, to, onto.
    Into,
    /// After with, using.
    With,
    /// After from, off, out of.
    From,
    /// After "to make", "into" (a mixture).
    Product,
    /// Anywhere else (over, at, for, by).
    Other,
}

/// The verb of a clause.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VerbUse {
    /// As written (normalised).
    pub word: String,
    /// What it does.
    pub meaning: Meaning,
    /// The tool it names by itself.
    pub tool: Option<String>,
    /// Where it is.
    pub span: Span,
}

/// A clause read into its parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// The clause's role.
    pub role: Role,
    /// Where the clause starts.
    pub span: Span,
    /// The verb, when the clause has one of the lexicon's.
    pub verb: Option<VerbUse>,
    /// The first word when it is not a verb of the lexicon, with where it is.
    pub first_word: Option<(String, Span)>,
    /// The waiting verb in front of the verb ("let", "keep"), if any.
    pub waiting: bool,
    /// What the clause names, by slot, in order.
    pub mentions: Vec<(Slot, Mention)>,
    /// Noun phrases that name nothing the kitchen has.
    pub unknown: Vec<Unknown>,
    /// Particles: on, off, up, down, in, out.
    pub particles: Vec<String>,
    /// A heat level named in passing.
    pub level: Option<Level>,
    /// A duration, spelled out ("three-minutes").
    pub duration: Option<String>,
    /// The words after "until".
    pub until: Option<Vec<String>>,
    /// "to a boil", "to the boil".
    pub to_the_boil: bool,
    /// "stirring" in a manner clause.
    pub stirring: bool,
    /// The product's name when it is not a known object ("to make the batter").
    pub product_words: Option<String>,
    /// The clause's words (for conditions).
    pub words: Vec<String>,
}

impl Frame {
    /// The mentions in `slot`.
    pub fn in_slot(&self, slot: Slot) -> impl Iterator<Item = &Mention> {
        self.mentions
            .iter()
            .filter(move |(s, _)| *s == slot)
            .map(|(_, m)| m)
    }

    /// Whether the clause names a burner.
    pub fn names_burner(&self) -> bool {
        self.mentions
            .iter()
            .any(|(_, m)| matches!(m, Mention::Burner { .. }))
    }

    /// Whether `word` is one of the particles.
    pub fn has_particle(&self, word: &str) -> bool {
        self.particles.iter().any(|p| p == word)
    }
}

const DETERMINERS: [&str; 14] = [
    "the", "a", "an", "your", "my", "our", "some", "this", "that", "these", "those", "each", "any",
    "another",
];

/// Reads a clause into a frame.
pub fn read(clause: &Clause, lexicon: &Lexicon, nouns: &Nouns) -> Frame {
    let tokens: Vec<&Token> = clause.tokens.iter().filter(|t| !t.punct).collect();
    let words: Vec<&str> = tokens.iter().map(|t| t.text.as_str()).collect();
    let span_at = |i: usize| tokens.get(i).map_or(Span::new(1, 1), |t| t.span);
    let mut frame = Frame {
        role: clause.role,
        span: span_at(0),
        verb: None,
        first_word: None,
        waiting: false,
        mentions: Vec::new(),
        unknown: Vec::new(),
        particles: Vec::new(),
        level: None,
        duration: None,
        until: None,
        to_the_boil: false,
        stirring: false,
        product_words: None,
        words: words.iter().map(|w| w.to_string()).collect(),
    };
    let mut i = 0;
    if matches!(clause.role, Role::Main | Role::Manner) {
        i = read_verb(&words, &tokens, lexicon, nouns, &mut frame);
    } else if clause.role == Role::Until {
        i = 0;
    } else if clause.role == Role::Condition {
        // Skip the condition word itself.
        i = usize::from(!words.is_empty());
        if words.first() == Some(&"as") {
            i = 3.min(words.len());
        }
    }
    let mut slot = Slot::Object;
    let mut phrase = Phrase::default();
    while i < words.len() {
        let word = words[i];
        if frame.role != Role::Condition && matches!(word, "until" | "till") {
            phrase.close(&mut frame, slot);
            // "until hot, about 1 minute": a duration in it wins and ends the state.
            let mut end = words.len();
            for at in i + 1..words.len() {
                if let Some((duration, _)) = duration_at(&words, at, lexicon) {
                    frame.duration.get_or_insert(duration);
                    end = at;
                    break;
                }
            }
            frame.until = Some(words[i + 1..end].iter().map(|w| w.to_string()).collect());
            break;
        }
        if let Some((duration, used)) = duration_at(&words, i, lexicon) {
            phrase.close(&mut frame, slot);
            frame.duration.get_or_insert(duration);
            i += used;
            continue;
        }
        if matches!(word, "to" | "into")
            && let Some(used) = boil_phrase(&words, i + 1)
        {
            phrase.close(&mut frame, slot);
            frame.to_the_boil = true;
            i += 1 + used;
            continue;
        }
        let level_context = i == 0
            || matches!(
                words[i - 1],
                "over"
                    | "on"
                    | "at"
                    | "to"
                    | "a"
                    | "the"
                    | "with"
                    | "until"
                    | "down"
                    | "up"
                    | "from"
            )
            || frame.verb.as_ref().is_some_and(|v| {
                matches!(
                    v.meaning,
                    Meaning::Turn
                        | Meaning::Set
                        | Meaning::Lower
                        | Meaning::Raise
                        | Meaning::TurnOn
                )
            });
        if let Some((level, used)) = lexicon.level_at(&words, i)
            && (level_context || words.get(i + 1).is_some_and(|w| lexicon.is_burner(w)))
            && !(DETERMINERS.contains(&words.get(i.wrapping_sub(1)).copied().unwrap_or(""))
                && used == 1
                && nouns.at(&words, i + 1).is_some())
        {
            phrase.close(&mut frame, slot);
            frame.level = Some(level);
            i += used;
            continue;
        }
        if matches!(word, "you" | "i" | "we") && i > 0 {
            // "... and you are done": a remark, not part of the instruction.
            phrase.close(&mut frame, slot);
            slot = Slot::Other;
            i += 1;
            continue;
        }
        // "Break in the egg", "pour in the mixture": a particle before the object.
        if matches!(
            word,
            "in" | "into" | "on" | "off" | "up" | "down" | "out" | "over"
        ) && frame.verb.is_some()
            && !frame.mentions.iter().any(|(s, _)| *s == Slot::Object)
            && phrase.unknown.is_empty()
            && next_object_kind(&words, i + 1, lexicon, nouns)
                .is_some_and(|k| matches!(k, Kind::Ingredient | Kind::Mixture))
        {
            frame.particles.push(word.to_string());
            i += 1;
            continue;
        }
        match word {
            "in" | "into" | "inside" | "onto" | "to" | "on" | "under" | "off" | "out" | "up"
            | "down" | "from" | "with" | "using" | "over" | "at" | "for" | "by" | "of"
            | "through" | "around" => {
                if word == "of" {
                    i += 1;
                    continue;
                }
                phrase.close(&mut frame, slot);
                if matches!(word, "on" | "off" | "up" | "down" | "in" | "out") {
                    frame.particles.push(word.to_string());
                }
                slot = match word {
                    "in" | "into" | "inside" | "onto" | "to" | "on" | "under" => Slot::Into,
                    "with" | "using" => Slot::With,
                    "from" | "off" | "out" => Slot::From,
                    _ => Slot::Other,
                };
                if matches!(word, "to" | "into")
                    && words.get(i + 1).is_some_and(|w| {
                        matches!(*w, "make" | "form" | "create" | "get" | "an" | "a")
                    })
                    && (word == "to"
                        || words.get(i + 2).is_some_and(|w| {
                            *w == "mixture"
                                || nouns
                                    .at(&words, i + 2)
                                    .is_some_and(|(_, k, _)| k == Kind::Mixture)
                        }))
                {
                    if word == "to" && matches!(words[i + 1], "make" | "form" | "create" | "get") {
                        slot = Slot::Product;
                        i += 2;
                        continue;
                    }
                    if word == "into" {
                        slot = Slot::Product;
                    }
                }
                i += 1;
                continue;
            }
            "and" | "together" | "both" | "or" => {
                phrase.close(&mut frame, slot);
                if word == "both" {
                    frame.mentions.push((
                        slot,
                        Mention::Pronoun {
                            plural: true,
                            span: span_at(i),
                        },
                    ));
                }
                i += 1;
                continue;
            }
            "it" | "them" | "this" | "these" | "everything" | "they" | "all" => {
                let determiner = matches!(word, "this" | "these" | "all")
                    && (nouns.at(&words, i + 1).is_some()
                        || words
                            .get(i + 1)
                            .is_some_and(|w| lexicon.is_amount(w) || *w == "of"));
                if !determiner {
                    phrase.close(&mut frame, slot);
                    let plural = matches!(word, "them" | "these" | "everything" | "they" | "all");
                    frame.mentions.push((
                        slot,
                        Mention::Pronoun {
                            plural,
                            span: span_at(i),
                        },
                    ));
                    i += 1;
                    continue;
                }
            }
            _ => {}
        }
        if let Some((name, kind, used)) = nouns.at(&words, i) {
            // "the stove" is the burner, but "stove" may also be an object name.
            phrase.known = true;
            frame.mentions.push((
                slot,
                Mention::Object {
                    name,
                    kind,
                    span: span_at(i),
                },
            ));
            if slot == Slot::Product {
                frame.product_words = None;
            }
            i += used;
            continue;
        }
        if lexicon.is_burner(word) {
            phrase.known = true;
            frame
                .mentions
                .push((slot, Mention::Burner { span: span_at(i) }));
            i += 1;
            continue;
        }
        if slot == Slot::Product && word == "mixture" {
            i += 1;
            continue;
        }
        if let Some((_, entry, form)) = lexicon.verb_form(word)
            && matches!(form, Form::Ing)
        {
            if matches!(
                entry.meaning,
                Meaning::Stir | Meaning::StirFry | Meaning::Swirl
            ) {
                frame.stirring = true;
            }
            phrase.close(&mut frame, slot);
            i += 1;
            continue;
        }
        let filler = DETERMINERS.contains(&word)
            || lexicon.is_amount(word)
            || lexicon.is_skip(word)
            || is_adverb(word)
            || word.chars().next().is_some_and(|c| c.is_ascii_digit())
            || number(word).is_some()
            || matches!(
                word,
                "a" | "an"
                    | "not"
                    | "well"
                    | "each"
                    | "side"
                    | "sides"
                    | "again"
                    | "until"
                    | "more"
                    | "minute"
                    | "minutes"
                    | "second"
                    | "seconds"
            );
        if !filler && matches!(slot, Slot::Object | Slot::Into | Slot::With | Slot::Product) {
            if phrase.unknown.is_empty() {
                phrase.span = Some(span_at(i));
            }
            phrase.unknown.push(word.to_string());
        }
        i += 1;
    }
    phrase.close(&mut frame, slot);
    frame
}

/// The kind of the object named next from `at`, past determiners and amounts.
fn next_object_kind(words: &[&str], at: usize, lexicon: &Lexicon, nouns: &Nouns) -> Option<Kind> {
    let mut i = at;
    while i < words.len()
        && (DETERMINERS.contains(&words[i])
            || lexicon.is_amount(words[i])
            || number(words[i]).is_some()
            || words[i].starts_with(|c: char| c.is_ascii_digit()))
    {
        i += 1;
    }
    nouns.at(words, i).map(|(_, kind, _)| kind)
}

#[derive(Default)]
struct Phrase {
    known: bool,
    unknown: Vec<String>,
    span: Option<Span>,
}

impl Phrase {
    fn close(&mut self, frame: &mut Frame, slot: Slot) {
        if !self.known && !self.unknown.is_empty() {
            let words = self.unknown.join(" ");
            if slot == Slot::Product {
                frame.product_words = Some(self.unknown.join("-"));
            } else {
                frame.unknown.push(Unknown {
                    words,
                    span: self.span.unwrap_or(frame.span),
                    slot,
                });
            }
        }
        *self = Phrase::default();
    }
}

/// Finds the clause's verb (after skip words; a waiting verb hands over to the verb
/// after it); returns the index after it.
fn read_verb(
    words: &[&str],
    tokens: &[&Token],
    lexicon: &Lexicon,
    nouns: &Nouns,
    frame: &mut Frame,
) -> usize {
    let mut i = 0;
    let manner = frame.role == Role::Manner;
    while i < words.len() {
        let word = words[i];
        if let Some((_, entry, form)) = lexicon.verb_form(word)
            && (form == Form::Base || (manner && form == Form::Ing))
        {
            frame.verb = Some(VerbUse {
                word: word.to_string(),
                meaning: entry.meaning,
                tool: entry.tool.clone(),
                span: tokens[i].span,
            });
            frame.span = tokens[i].span;
            i += 1;
            break;
        }
        if lexicon.is_skip(word) || is_adverb(word) {
            i += 1;
            continue;
        }
        frame.first_word = Some((word.to_string(), tokens[i].span));
        return 0;
    }
    // A waiting verb: the verb after it (past "it", "them", a noun phrase, "to", "by").
    if frame
        .verb
        .as_ref()
        .is_some_and(|v| v.meaning == Meaning::Wait)
    {
        let mut j = i;
        while j < words.len() && j < i + 6 {
            let word = words[j];
            if let Some((_, entry, form)) = lexicon.verb_form(word)
                && matches!(form, Form::Base | Form::Ing)
                && entry.meaning != Meaning::Wait
                && nouns
                    .at(words, j)
                    .is_none_or(|(_, k, _)| k != Kind::Ingredient)
            {
                let objects_before: Vec<(Slot, Mention)> = (i..j)
                    .filter_map(|k| match words[k] {
                        "it" | "this" => Some((
                            Slot::Object,
                            Mention::Pronoun {
                                plural: false,
                                span: tokens[k].span,
                            },
                        )),
                        "them" | "these" => Some((
                            Slot::Object,
                            Mention::Pronoun {
                                plural: true,
                                span: tokens[k].span,
                            },
                        )),
                        _ => nouns.at(words, k).map(|(name, kind, _)| {
                            (
                                Slot::Object,
                                Mention::Object {
                                    name,
                                    kind,
                                    span: tokens[k].span,
                                },
                            )
                        }),
                    })
                    .collect();
                frame.mentions.extend(objects_before);
                frame.waiting = true;
                frame.verb = Some(VerbUse {
                    word: word.to_string(),
                    meaning: entry.meaning,
                    tool: entry.tool.clone(),
                    span: tokens[j].span,
                });
                return j + 1;
            }
            if matches!(word, "until" | "for" | "over" | "on" | "in" | "at") {
                break;
            }
            j += 1;
        }
        // "Let them sit for a minute", "leave it to rest": a verb the lexicon lacks
        // after the waiting verb and its object is the waiting itself.
        let mut k = i;
        while words
            .get(k)
            .is_some_and(|w| matches!(*w, "it" | "them" | "this" | "these" | "to" | "everything"))
        {
            k += 1;
        }
        if k > i
            && let Some(word) = words.get(k)
            && nouns.at(words, k).is_none()
            && lexicon.verb_form(word).is_none()
            && !lexicon.is_burner(word)
            && !matches!(
                *word,
                "until" | "till" | "for" | "over" | "on" | "in" | "at" | "a" | "the"
            )
            && duration_at(words, k, lexicon).is_none()
        {
            for (at, w) in words.iter().enumerate().take(k).skip(i) {
                let plural = match *w {
                    "it" | "this" => false,
                    "them" | "these" | "everything" => true,
                    _ => continue,
                };
                frame.mentions.push((
                    Slot::Object,
                    Mention::Pronoun {
                        plural,
                        span: tokens[at].span,
                    },
                ));
            }
            frame.waiting = true;
            return k + 1;
        }
    }
    i
}

/// "a boil", "the boil", "a rolling boil", "a gentle simmer": how many words.
fn boil_phrase(words: &[&str], at: usize) -> Option<usize> {
    let mut i = at;
    if words.get(i).is_some_and(|w| matches!(*w, "a" | "the")) {
        i += 1;
    }
    while words.get(i).is_some_and(|w| {
        matches!(
            *w,
            "rolling" | "gentle" | "full" | "good" | "steady" | "low" | "rapid"
        )
    }) {
        i += 1;
    }
    words
        .get(i)
        .is_some_and(|w| matches!(*w, "boil" | "simmer"))
        .then_some(i + 1 - at)
}
