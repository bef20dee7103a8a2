//! The offline converter: a small language front end for recipes as people write them.
//!
//! Reading goes in three stages. [`segment`](super::segment) cuts the recipe into
//! sentences (list markers, headings, ingredient lists, wrapped prose);
//! [`clause`](super::clause) cuts each sentence into clauses and reads each into a frame
//! (verb, objects, destination, tool, heat, time, end state) with the words of the
//! [`lexicon`](super::lexicon); this module interprets the frames in order while it
//! keeps track of the kitchen: where each ingredient is, which burners are lit, what has
//! been heated, and what "it", "them" and "the pan" last referred to. The steps the
//! domain makes certain come from that state, not from phrasings: an ingredient is
//! poured into the vessel it is heated in when it is not there yet, cooking in the pot
//! is boiling, "turn on the stove" lights the burner of the vessel the next step heats,
//! and "once the water boils" is a boil when nothing has boiled the water yet.
//!
//! It is not a language model. What it cannot map is reported with its line and column
//! and a suggestion, never dropped; sentences that are not instructions (titles,
//! chatter, ingredient lists) are kept aside with a note.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::sync::OnceLock;

use super::Span;
use super::clause::{self, Frame, Mention, Nouns, Role, Slot};
use super::function::{CookingFunction, Kind, closest};
use super::lexicon::{Lexicon, Meaning};
use super::scene::{BURNER_VESSELS, DOMAIN_CONSTANTS, Scene};
use super::segment::{self, SentenceKind};
use super::sequence::FunctionCall;

mod kitchen;
mod resolve;
#[cfg(test)]
mod tests;
mod verbs;

/// How the converter names itself wherever a model name would be shown.
pub const NAME: &str = "rule-based";
/// A one-line description for operators.
pub const DESCRIPTION: &str = "the offline rule-based converter (a lexicon of recipe words and the kitchen's state, no language model)";

/// A sentence (or clause) the converter could not turn into functions, or one it kept
/// aside because it is not an instruction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unmapped {
    /// Where the problem is in the recipe text.
    pub span: Span,
    /// The sentence as written.
    pub text: String,
    /// Why no function was produced, and what to do about it.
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
    /// What it could not map (errors).
    pub unmapped: Vec<Unmapped>,
    /// What it kept aside as not being an instruction (headings, chatter, ingredient
    /// lists), with why.
    pub skipped: Vec<Unmapped>,
}

impl OfflineConversion {
    /// The calls as sequence text, one per line.
    pub fn to_text(&self) -> String {
        self.calls.iter().map(|c| format!("{c}\n")).collect()
    }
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

fn builtin_lexicon() -> &'static Lexicon {
    static LEXICON: OnceLock<Lexicon> = OnceLock::new();
    LEXICON.get_or_init(Lexicon::builtin)
}

/// Converts `recipe` with the scene's objects (or a built-in kitchen without one) and
/// the built-in lexicon.
pub fn convert(recipe: &str, scene: Option<&Scene>) -> OfflineConversion {
    convert_with(recipe, scene, builtin_lexicon())
}

/// Converts `recipe` with the scene's objects (or a built-in kitchen) and `lexicon`.
pub fn convert_with(recipe: &str, scene: Option<&Scene>, lexicon: &Lexicon) -> OfflineConversion {
    let mut reader = Reader::new(scene, lexicon);
    for sentence in segment::sentences(recipe) {
        reader.sentence(&sentence);
    }
    reader.finish()
}

/// The objects of the kitchen the recipe is read against.
fn kitchen_objects(scene: Option<&Scene>) -> Vec<(String, Kind)> {
    let mut objects: Vec<(String, Kind)> = match scene {
        Some(scene) => scene
            .objects()
            .map(|(n, k)| (n.to_string(), k))
            .chain(DOMAIN_CONSTANTS.iter().map(|(n, k)| (n.to_string(), *k)))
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
    objects
}

fn is_burner_vessel(vessel: &str) -> bool {
    BURNER_VESSELS.contains(&vessel)
}

/// A call being built; a stove call may wait for its vessel until a later step shows
/// which burner is meant.
#[derive(Debug, Clone)]
struct Pending {
    function: CookingFunction,
    /// The arguments; a stove call's vessel is empty while unknown.
    args: Vec<String>,
    span: Span,
    text: String,
}

struct Reader<'a> {
    lexicon: &'a Lexicon,
    nouns: Nouns,
    kinds: BTreeMap<String, Kind>,
    /// Where each ingredient is.
    location: BTreeMap<String, String>,
    /// Ingredients heated (cooked, boiled, ...) since they were last put somewhere.
    heated: BTreeSet<String>,
    /// Burners lit, by vessel.
    lit: BTreeSet<String>,
    last_ingredient: Option<String>,
    last_group: Vec<String>,
    last_vessel: Option<String>,
    last_mixture: Option<String>,
    /// The vessel last heated or lit.
    last_hot: Option<String>,
    calls: Vec<Pending>,
    /// Where the sentence being read starts and its text.
    span: Span,
    text: String,
    out: OfflineConversion,
}

/// What a clause could not do.
struct Problem {
    span: Span,
    reason: String,
}

type Step = Result<(), Problem>;

impl<'a> Reader<'a> {
    fn new(scene: Option<&Scene>, lexicon: &'a Lexicon) -> Reader<'a> {
        let objects = kitchen_objects(scene);
        let nouns = Nouns::new(&objects, lexicon);
        let kinds = objects.iter().cloned().collect();
        let mut location = BTreeMap::new();
        if let Some(scene) = scene {
            for atom in &scene.init {
                if atom.predicate == "in" && atom.args.len() == 2 {
                    location.insert(atom.args[0].clone(), atom.args[1].clone());
                }
            }
        }
        Reader {
            lexicon,
            nouns,
            kinds,
            location,
            heated: BTreeSet::new(),
            lit: BTreeSet::new(),
            last_ingredient: None,
            last_group: Vec::new(),
            last_vessel: None,
            last_mixture: None,
            last_hot: None,
            calls: Vec::new(),
            span: Span::new(1, 1),
            text: String::new(),
            out: OfflineConversion::default(),
        }
    }

    fn finish(mut self) -> OfflineConversion {
        for call in &self.calls {
            if call.args.iter().any(String::is_empty) {
                self.out.unmapped.push(Unmapped {
                    span: call.span,
                    text: call.text.clone(),
                    reason: format!(
                        "`{}`: which burner is meant? The recipe heats nothing on the stove \
                         after it; name the vessel (\"turn on the burner under the pot\")",
                        call.function
                    ),
                });
                continue;
            }
            let args: Vec<&str> = call.args.iter().map(String::as_str).collect();
            let mut made = FunctionCall::new(call.function, &args);
            made.span = call.span;
            self.out.calls.push(made);
        }
        self.out.unmapped.sort_by_key(|u| u.span);
        self.out
    }

    fn skip(&mut self, span: Span, reason: &str) {
        self.out.skipped.push(Unmapped {
            span,
            text: self.text.clone(),
            reason: reason.to_string(),
        });
    }

    fn sentence(&mut self, sentence: &segment::Sentence) {
        self.span = sentence.span;
        self.text = sentence.text.clone();
        match sentence.kind {
            SentenceKind::Heading => {
                self.skip(sentence.span, "a heading, not a step");
                return;
            }
            SentenceKind::IngredientLine => {
                self.ingredient_line(sentence);
                return;
            }
            SentenceKind::Step => {}
        }
        let clauses = clause::clauses(&sentence.tokens, self.lexicon);
        let frames: Vec<Frame> = clauses
            .iter()
            .map(|c| clause::read(c, self.lexicon, &self.nouns))
            .collect();
        let before = self.calls.len();
        let mut fronted: Vec<Frame> = Vec::new();
        let mut problems = 0;
        let mut chatter = 0;
        let mut index = 0;
        while index < frames.len() {
            let frame = &frames[index];
            index += 1;
            match frame.role {
                Role::Fronted => {
                    fronted.push(frame.clone());
                    continue;
                }
                Role::Condition => {
                    self.condition(frame);
                    continue;
                }
                Role::Manner | Role::Until => {
                    // Only reached when no instruction came before; it stands alone.
                }
                Role::Main => {}
            }
            let mut main = frame.clone();
            for extra in fronted.drain(..) {
                merge(&mut main, &extra);
            }
            while let Some(next) = frames.get(index)
                && matches!(next.role, Role::Manner | Role::Until)
            {
                merge(&mut main, next);
                if next.role == Role::Until && main.until.is_none() {
                    main.until = next.until.clone();
                }
                index += 1;
            }
            match self.instruction(&main) {
                Ok(true) => {}
                Ok(false) => chatter += 1,
                Err(problem) => {
                    problems += 1;
                    self.out.unmapped.push(Unmapped {
                        span: problem.span,
                        text: self.text.clone(),
                        reason: problem.reason,
                    });
                }
            }
        }
        if self.calls.len() == before && problems == 0 && chatter > 0 {
            self.skip(
                sentence.span,
                "not an instruction (no cooking verb); nothing for the robot to do",
            );
        }
    }

    fn ingredient_line(&mut self, sentence: &segment::Sentence) {
        let clauses = clause::clauses(&sentence.tokens, self.lexicon);
        for c in &clauses {
            let frame = clause::read(c, self.lexicon, &self.nouns);
            self.mention(&frame);
            for unknown in &frame.unknown {
                if frame.mentions.is_empty() {
                    self.skip(
                        unknown.span,
                        &format!(
                            "an ingredient list names {:?}, which the kitchen does not have; {}",
                            unknown.words,
                            self.kitchen_has(Kind::Ingredient)
                        ),
                    );
                    return;
                }
            }
        }
        self.skip(sentence.span, "an ingredient list, not a step");
    }

    /// Remembers what a clause mentions for later "it" and "them".
    fn mention(&mut self, frame: &Frame) {
        for (_, mention) in &frame.mentions {
            if let Mention::Object { name, kind, .. } = mention {
                match kind {
                    Kind::Ingredient | Kind::Mixture => {
                        self.last_ingredient = Some(name.clone());
                        self.last_group = vec![name.clone()];
                    }
                    Kind::Vessel => self.last_vessel = Some(name.clone()),
                    _ => {}
                }
            }
        }
    }

    /// Interprets a main clause. Ok(false) when it is not an instruction at all.
    fn instruction(&mut self, frame: &Frame) -> Result<bool, Problem> {
        let Some(verb) = frame.verb.clone() else {
            return self.verbless(frame);
        };
        if let Some(unknown) = frame
            .unknown
            .iter()
            .find(|u| matches!(u.slot, Slot::Object | Slot::Into | Slot::With))
        {
            let kind = match unknown.slot {
                Slot::Into => Kind::Vessel,
                Slot::With => Kind::Tool,
                _ => Kind::Ingredient,
            };
            let wanted = if unknown.slot == Slot::With && self.with_ingredient_verb(verb.meaning) {
                Kind::Ingredient
            } else {
                kind
            };
            return Err(self.unknown_object(&unknown.words, unknown.span, wanted));
        }
        let step = match verb.meaning {
            Meaning::Put => self.put(frame),
            Meaning::Fill => self.fill(frame),
            Meaning::Heat => self.heat(frame, None),
            Meaning::Melt => self.heat(frame, Some("melt")),
            Meaning::Wait => {
                if frame.until.is_none() && frame.duration.is_none() {
                    self.mention(frame);
                    return Ok(false);
                }
                self.heat(frame, None)
            }
            Meaning::Cook | Meaning::Fry => self.cook(frame),
            Meaning::Boil => self.boil(frame),
            Meaning::Stir => self.stir(frame, false),
            Meaning::Swirl => self.stir(frame, true),
            Meaning::StirFry => self.stir_fry(frame),
            Meaning::Mix => self.mix(frame),
            Meaning::Lower | Meaning::Raise
                if !self.ingredients_in(frame, Slot::Object).is_empty() =>
            {
                // "Lower the egg into the water": putting it in.
                self.put(frame)
            }
            Meaning::Turn
            | Meaning::TurnOn
            | Meaning::TurnOff
            | Meaning::Lower
            | Meaning::Raise
            | Meaning::Set
            | Meaning::Remove => self.stove(frame),
            Meaning::Preheat => self.preheat(frame),
            Meaning::Fetch => {
                self.mention(frame);
                self.out.skipped.push(Unmapped {
                    span: frame.span,
                    text: self.text.clone(),
                    reason: format!(
                        "`{}`: getting things out is left to the planner (it fetches what a \
                         step needs)",
                        verb.word
                    ),
                });
                Ok(())
            }
        };
        step.map(|()| true)
    }

    fn with_ingredient_verb(&self, meaning: Meaning) -> bool {
        matches!(meaning, Meaning::Fill | Meaning::Mix | Meaning::Put)
    }

    /// A clause without a verb of the lexicon: a fragment ("Butter in pan", "Egg in",
    /// "Stove off"), a verb the robot lacks ("Serve at once"), or not an instruction.
    fn verbless(&mut self, frame: &Frame) -> Result<bool, Problem> {
        let ingredients = self.ingredients_in(frame, Slot::Object);
        let into = frame.in_slot(Slot::Into).next().is_some() || frame.has_particle("in");
        let fragment_start = frame
            .mentions
            .first()
            .is_some_and(|(s, _)| *s == Slot::Object);
        if fragment_start && !ingredients.is_empty() && into && frame.unknown.is_empty() {
            return self.put(frame).map(|()| true);
        }
        let burner_first = matches!(frame.mentions.first(), Some((_, Mention::Burner { .. })));
        if burner_first
            && (frame.has_particle("off") || frame.has_particle("on") || frame.level.is_some())
        {
            return self.stove(frame).map(|()| true);
        }
        self.mention(frame);
        let Some((word, span)) = frame.first_word.clone() else {
            return Ok(false);
        };
        if self.lexicon.is_not_robot(&word) {
            return Err(Problem {
                span,
                reason: format!(
                    "no cooking function for {word:?}: it is a step the robot does not do; do it \
                     yourself and leave it out of the recipe"
                ),
            });
        }
        if self.looks_like_a_verb(frame, &word) {
            return Err(Problem {
                span,
                reason: self.unknown_verb(&word),
            });
        }
        Ok(false)
    }

    /// Whether the first word of a verbless clause is used as a verb ("Serve at once",
    /// "Drain the broccoli", "Enjoy") rather than starting a title or a remark.
    fn looks_like_a_verb(&self, frame: &Frame, word: &str) -> bool {
        let not_a_verb = word.chars().next().is_some_and(|c| c.is_ascii_digit())
            || clause::number(word).is_some()
            || word.ends_with("ed")
            || self.nouns.at(&[word], 0).is_some()
            || self.lexicon.is_burner(word)
            || self.lexicon.is_amount(word)
            || matches!(
                word,
                "i" | "you"
                    | "we"
                    | "he"
                    | "she"
                    | "they"
                    | "it"
                    | "this"
                    | "these"
                    | "that"
                    | "there"
                    | "here"
                    | "my"
                    | "our"
                    | "your"
                    | "the"
                    | "a"
                    | "an"
                    | "but"
                    | "or"
                    | "so"
                    | "if"
                    | "because"
                    | "today"
                    | "hi"
                    | "hello"
                    | "hey"
                    | "yes"
                    | "no"
                    | "wow"
                    | "note"
                    | "tip"
                    | "tips"
                    | "yum"
                    | "perfect"
                    | "easy"
                    | "simple"
                    | "quick"
                    | "classic"
                    | "best"
                    | "how"
                    | "why"
                    | "what"
                    | "makes"
                    | "serves"
                    | "for"
                    | "of"
                    | "not"
                    | "nothing"
                    | "everyone"
            );
        if not_a_verb {
            return false;
        }
        let position = frame.words.iter().position(|w| w == word).unwrap_or(0);
        let Some(next) = frame.words.get(position + 1) else {
            return true;
        };
        matches!(
            next.as_str(),
            "the"
                | "a"
                | "an"
                | "it"
                | "them"
                | "your"
                | "some"
                | "with"
                | "at"
                | "in"
                | "into"
                | "on"
                | "onto"
                | "for"
                | "until"
                | "immediately"
                | "off"
                | "out"
                | "up"
                | "down"
                | "over"
                | "to"
                | "from"
                | "and"
                | "all"
                | "everything"
                | "this"
                | "these"
                | "hot"
                | "warm"
                | "right"
                | "away"
        ) || next.ends_with("ly")
            || self.nouns.at(&[next.as_str()], 0).is_some()
    }

    fn unknown_verb(&self, word: &str) -> String {
        let suggestion = closest(word, self.lexicon.verb_words())
            .map(|w| format!("did you mean \"{w}\"? "))
            .unwrap_or_default();
        format!(
            "no cooking function for {word:?}: {suggestion}the robot can put, pour, fill, heat, \
             melt, cook, fry, boil, simmer, stir, stir-fry, whisk, mix, and turn the stove on, \
             up, down or off; do this step yourself and leave it out, write it with one of \
             those verbs, or add the verb to the lexicon (prompts/lexicon.txt)"
        )
    }

    fn kitchen_has(&self, kind: Kind) -> String {
        let names = match kind {
            Kind::Ingredient => {
                let mut n = self.nouns.names_of(Kind::Ingredient);
                n.extend(self.nouns.names_of(Kind::Mixture));
                n
            }
            other => self.nouns.names_of(other),
        };
        let what = match kind {
            Kind::Ingredient | Kind::Mixture => "ingredients",
            Kind::Vessel => "vessels",
            Kind::Tool => "tools",
            _ => "objects",
        };
        if names.is_empty() {
            format!("the kitchen has no {what}")
        } else {
            format!("the kitchen's {what} are {}", names.join(", "))
        }
    }

    fn unknown_object(&self, words: &str, span: Span, kind: Kind) -> Problem {
        let head = words.split(' ').next_back().unwrap_or(words);
        let candidates = match kind {
            Kind::Ingredient => {
                let mut n = self.nouns.names_of(Kind::Ingredient);
                n.extend(self.nouns.names_of(Kind::Mixture));
                n
            }
            other => self.nouns.names_of(other),
        };
        let suggestion = closest(head, candidates.iter().map(String::as_str))
            .map(|c| format!("did you mean `{c}`? "))
            .unwrap_or_default();
        Problem {
            span,
            reason: format!(
                "the kitchen has no {words:?}: {suggestion}{}; add it to the scene \
                 (`{} - {}` under :objects) or change the recipe",
                self.kitchen_has(kind),
                words.replace(' ', "-"),
                kind
            ),
        }
    }
}

/// Adds what a fronted phrase or a participle says to an instruction.
fn merge(main: &mut Frame, extra: &Frame) {
    for (slot, mention) in &extra.mentions {
        let slot = match slot {
            Slot::Object if extra.role != Role::Main => match mention {
                Mention::Object {
                    kind: Kind::Tool, ..
                } => Slot::With,
                Mention::Object {
                    kind: Kind::Vessel, ..
                } => Slot::Into,
                _ => Slot::Other,
            },
            other => *other,
        };
        main.mentions.push((slot, mention.clone()));
    }
    main.level = main.level.or(extra.level);
    if main.duration.is_none() {
        main.duration = extra.duration.clone();
    }
    if main.until.is_none() {
        main.until = extra.until.clone();
    }
    main.stirring |= extra.stirring || extra.role == Role::Manner && extra.verb.is_some();
}

fn verb_word(frame: &Frame) -> String {
    frame
        .verb
        .as_ref()
        .map(|v| v.word.clone())
        .or_else(|| frame.first_word.as_ref().map(|(w, _)| w.clone()))
        .unwrap_or_default()
}
