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
use super::lexicon::{Level, Lexicon, Meaning};
use super::scene::{BURNER_VESSELS, DOMAIN_CONSTANTS, Scene};
use super::segment::{self, SentenceKind};
use super::sequence::FunctionCall;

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

    // ---- resolving what a clause names ----

    /// The ingredients named in `slot`; "it"/"them" stand for the last mentioned.
    fn ingredients_in(&self, frame: &Frame, slot: Slot) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for mention in frame.in_slot(slot) {
            match mention {
                Mention::Object { name, kind, .. }
                    if matches!(kind, Kind::Ingredient | Kind::Mixture) =>
                {
                    let _ = kind;
                    if !out.contains(name) {
                        out.push(name.clone());
                    }
                }
                Mention::Pronoun { plural, .. } => {
                    let group = if *plural && self.last_group.len() > 1 {
                        self.last_group.clone()
                    } else {
                        self.last_ingredient.iter().cloned().collect()
                    };
                    for name in group {
                        if !out.contains(&name) {
                            out.push(name);
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The vessels named in `slot`; with `pronoun_is_vessel`, "it" is the last vessel.
    fn vessels_in(&self, frame: &Frame, slot: Slot, pronoun_is_vessel: bool) -> Vec<String> {
        let mut out = Vec::new();
        for mention in frame.in_slot(slot) {
            match mention {
                Mention::Object { name, kind, .. } if *kind == Kind::Vessel => {
                    out.push(name.clone())
                }
                Mention::Pronoun { .. } if pronoun_is_vessel => {
                    out.extend(self.last_vessel.clone())
                }
                _ => {}
            }
        }
        out
    }

    fn tools_in(&self, frame: &Frame) -> Vec<String> {
        frame
            .mentions
            .iter()
            .filter_map(|(_, m)| match m {
                Mention::Object { name, kind, .. } if *kind == Kind::Tool => Some(name.clone()),
                _ => None,
            })
            .collect()
    }

    /// The ingredients a clause acts on: those named, else the last mentioned one.
    fn patients(&self, frame: &Frame) -> Vec<String> {
        let named = self.ingredients_in(frame, Slot::Object);
        if !named.is_empty() {
            return named;
        }
        self.last_ingredient.iter().cloned().collect()
    }

    fn need_patients(&self, frame: &Frame) -> Result<Vec<String>, Problem> {
        let patients = self.patients(frame);
        if patients.is_empty() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` names no ingredient and none came before; name it ({})",
                    verb_word(frame),
                    self.kitchen_has(Kind::Ingredient)
                ),
            ));
        }
        Ok(patients)
    }

    fn problem(&self, frame: &Frame, reason: String) -> Problem {
        Problem {
            span: frame.verb.as_ref().map_or(frame.span, |v| v.span),
            reason,
        }
    }

    /// The vessel a clause heats in: named, else where the ingredient is (on a burner),
    /// else the last vessel on a burner, else `default`.
    fn heating_vessel(
        &self,
        frame: &Frame,
        ingredient: &str,
        default: &str,
    ) -> Result<String, Problem> {
        if let Some(vessel) = self.vessels_in(frame, Slot::Into, true).first() {
            if !is_burner_vessel(vessel) {
                return Err(self.problem(
                    frame,
                    format!(
                        "the {vessel} has no burner under it: heating happens in the {}",
                        BURNER_VESSELS.join(" or the ")
                    ),
                ));
            }
            return Ok(vessel.clone());
        }
        if let Some(vessel) = self
            .location
            .get(ingredient)
            .filter(|v| is_burner_vessel(v))
        {
            return Ok(vessel.clone());
        }
        if let Some(vessel) = self.last_vessel.as_ref().filter(|v| is_burner_vessel(v)) {
            return Ok(vessel.clone());
        }
        Ok(default.to_string())
    }

    // ---- emitting ----

    fn emit(&mut self, function: CookingFunction, args: &[&str]) {
        self.calls.push(Pending {
            function,
            args: args.iter().map(|a| a.to_string()).collect(),
            span: self.span,
            text: self.text.clone(),
        });
    }

    /// A vessel's burner is now known to be the one used: stove calls waiting for a
    /// vessel take it.
    fn burner_known(&mut self, vessel: &str) {
        if !is_burner_vessel(vessel) {
            return;
        }
        let mut lit = false;
        for call in &mut self.calls {
            if let Some(last) = call.args.last_mut()
                && last.is_empty()
            {
                *last = vessel.to_string();
                lit = call.function != CookingFunction::TurnOffStove;
            }
        }
        if lit {
            self.lit.insert(vessel.to_string());
        }
    }

    /// Pours `ingredient` into `vessel` unless it is there; water is fetched by the
    /// planner, never poured unless the recipe says so.
    fn ensure_in(&mut self, ingredient: &str, vessel: &str) {
        if self.location.get(ingredient).is_some_and(|v| v == vessel) {
            return;
        }
        if ingredient == "water" && !self.location.contains_key(ingredient) {
            self.location
                .insert(ingredient.to_string(), vessel.to_string());
            return;
        }
        self.emit(CookingFunction::Pour, &[ingredient, vessel]);
        self.put_into(ingredient, vessel);
    }

    fn put_into(&mut self, ingredient: &str, vessel: &str) {
        self.location
            .insert(ingredient.to_string(), vessel.to_string());
        self.heated.remove(ingredient);
        self.burner_known(vessel);
    }

    /// The heat named in passing, as a `set-stove` of `vessel`.
    fn apply_level(&mut self, frame: &Frame, vessel: &str) {
        if let Some(level) = frame.level
            && is_burner_vessel(vessel)
        {
            self.emit(CookingFunction::SetStove, &[level.name(), vessel]);
            self.lit.insert(vessel.to_string());
            self.last_hot = Some(vessel.to_string());
        }
    }

    fn heated_in(&mut self, ingredient: &str, vessel: &str) {
        self.heated.insert(ingredient.to_string());
        self.lit.insert(vessel.to_string());
        self.last_hot = Some(vessel.to_string());
        self.last_vessel = Some(vessel.to_string());
        self.set_last(ingredient);
        self.burner_known(vessel);
    }

    fn set_last(&mut self, ingredient: &str) {
        self.last_ingredient = Some(ingredient.to_string());
        self.last_group = vec![ingredient.to_string()];
    }

    /// The state a clause ends in: its duration, "to the boil", the words after
    /// "until", else `default`.
    fn state(&self, frame: &Frame, ingredient: &str, default: Option<String>) -> Option<String> {
        if let Some(duration) = &frame.duration {
            return Some(duration.clone());
        }
        if frame.to_the_boil {
            return Some(format!("boiled-{ingredient}"));
        }
        if let Some(until) = &frame.until {
            let words: Vec<&str> = until
                .iter()
                .map(String::as_str)
                .filter(|w| {
                    self.nouns
                        .at(&[w], 0)
                        .is_none_or(|(name, _, _)| name != ingredient)
                })
                .collect();
            return Some(self.lexicon.state_of(
                &words,
                ingredient,
                self.kinds.get(ingredient) == Some(&Kind::Mixture),
            ));
        }
        default
    }

    // ---- the verbs ----

    fn put(&mut self, frame: &Frame) -> Step {
        let mut patients = self.ingredients_in(frame, Slot::Object);
        if self.with_ingredient_verb(Meaning::Put) {
            for extra in self.ingredients_in(frame, Slot::With) {
                if !patients.contains(&extra) {
                    patients.push(extra);
                }
            }
        }
        let object_vessels = self.vessels_in(frame, Slot::Object, false);
        if let Some(vessel) = object_vessels.first() {
            // "Put the pot of water on the stove": the planner moves vessels; what the
            // phrase says the vessel holds is remembered.
            for ingredient in &patients {
                self.location.insert(ingredient.clone(), vessel.clone());
            }
            self.last_vessel = Some(vessel.clone());
            if let Some(last) = patients.last() {
                self.set_last(last);
            }
            let vessel = vessel.clone();
            self.apply_level(frame, &vessel);
            self.out.skipped.push(Unmapped {
                span: frame.span,
                text: self.text.clone(),
                reason: format!(
                    "placing the {vessel} is left to the planner (it moves vessels itself)"
                ),
            });
            return Ok(());
        }
        if patients.is_empty() {
            patients = self.patients(frame);
        }
        if patients.is_empty() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` names nothing to put in; {}",
                    verb_word(frame),
                    self.kitchen_has(Kind::Ingredient)
                ),
            ));
        }
        // "Into the water": into the vessel the water is in.
        let into_contents = self
            .ingredients_in(frame, Slot::Into)
            .into_iter()
            .find_map(|i| {
                self.location
                    .get(&i)
                    .cloned()
                    .or_else(|| (i == "water").then(|| "pot".to_string()))
            });
        let vessel = self
            .vessels_in(frame, Slot::Into, true)
            .first()
            .cloned()
            .or(into_contents)
            .or_else(|| self.last_vessel.clone())
            .ok_or_else(|| {
                self.problem(
                    frame,
                    format!(
                        "`{}` says into what nowhere in the recipe so far; name the vessel ({})",
                        verb_word(frame),
                        self.kitchen_has(Kind::Vessel)
                    ),
                )
            })?;
        for ingredient in &patients {
            if self.location.get(ingredient).is_some_and(|v| *v == vessel) {
                continue;
            }
            self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
            self.put_into(ingredient, &vessel);
        }
        self.apply_level(frame, &vessel);
        self.last_group = patients.clone();
        self.last_ingredient = patients.last().cloned();
        self.last_vessel = Some(vessel);
        Ok(())
    }

    fn fill(&mut self, frame: &Frame) -> Step {
        let vessel = self
            .vessels_in(frame, Slot::Object, true)
            .first()
            .cloned()
            .or_else(|| self.vessels_in(frame, Slot::Into, true).first().cloned())
            .or_else(|| self.last_vessel.clone())
            .ok_or_else(|| self.problem(frame, "`fill` names no vessel".to_string()))?;
        let mut what = self.ingredients_in(frame, Slot::With);
        if what.is_empty() {
            what.push("water".to_string());
        }
        for ingredient in &what {
            if self.location.get(ingredient).is_some_and(|v| *v == vessel) {
                continue;
            }
            self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
            self.put_into(ingredient, &vessel);
        }
        self.apply_level(frame, &vessel);
        self.last_group = what.clone();
        self.last_ingredient = what.last().cloned();
        self.last_vessel = Some(vessel);
        Ok(())
    }

    /// heat, melt, let/leave ... until: heating an ingredient (boiling when it is
    /// brought to the boil in the pot); heating an empty vessel lights its burner.
    fn heat(&mut self, frame: &Frame, default_state: Option<&str>) -> Step {
        let named = self.ingredients_in(frame, Slot::Object);
        let vessels = self.vessels_in(frame, Slot::Object, false);
        if named.is_empty() && !vessels.is_empty() {
            return self.light(frame, &vessels[0]);
        }
        if named.is_empty()
            && (frame.has_particle("off") || frame.has_particle("on") && frame.until.is_none())
            && default_state.is_none()
        {
            return self.stove(frame);
        }
        if named.is_empty()
            && frame.level.is_some()
            && frame.until.is_none()
            && frame.duration.is_none()
            && default_state.is_none()
            && !frame.waiting
        {
            // "Heat to low": the level alone.
            return self.stove(frame);
        }
        let patients = self.need_patients(frame)?;
        for ingredient in patients {
            let default = default_state
                .map(str::to_string)
                .unwrap_or_else(|| format!("heated-{ingredient}"));
            let state = self
                .state(frame, &ingredient, Some(default))
                .unwrap_or_default();
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            self.ensure_in(&ingredient, &vessel);
            self.apply_level(frame, &vessel);
            let function = if vessel == "pot" && state == format!("boiled-{ingredient}") {
                CookingFunction::Boil
            } else {
                CookingFunction::Heat
            };
            self.emit(function, &[&ingredient, &state]);
            self.heated_in(&ingredient, &vessel);
        }
        Ok(())
    }

    /// Lights the burner of an empty vessel ("heat the pan over medium heat").
    fn light(&mut self, frame: &Frame, vessel: &str) -> Step {
        if !is_burner_vessel(vessel) {
            return Err(self.problem(
                frame,
                format!(
                    "the {vessel} has no burner under it: only the {} stand on the stove",
                    BURNER_VESSELS.join(" and the ")
                ),
            ));
        }
        if !self.lit.contains(vessel) {
            self.emit(CookingFunction::TurnOnStove, &[vessel]);
        }
        self.lit.insert(vessel.to_string());
        self.apply_level(frame, vessel);
        self.last_hot = Some(vessel.to_string());
        self.last_vessel = Some(vessel.to_string());
        self.burner_known(vessel);
        Ok(())
    }

    fn preheat(&mut self, frame: &Frame) -> Step {
        let vessel = self
            .vessels_in(frame, Slot::Object, true)
            .first()
            .cloned()
            .or_else(|| self.last_vessel.clone().filter(|v| is_burner_vessel(v)))
            .unwrap_or_else(|| "frying-pan".to_string());
        self.light(frame, &vessel)
    }

    fn cook(&mut self, frame: &Frame) -> Step {
        let patients = self.need_patients(frame)?;
        let with_tool = !self.tools_in(frame).is_empty() || frame.stirring;
        let frying = frame
            .verb
            .as_ref()
            .is_some_and(|v| v.meaning == Meaning::Fry);
        for ingredient in patients {
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            if vessel == "pot" {
                self.boil_in_pot(frame, &ingredient)?;
                continue;
            }
            if with_tool && (frying || frame.stirring || !self.tools_in(frame).is_empty()) {
                self.stir_fry_one(frame, &ingredient, &vessel)?;
                continue;
            }
            let state = self
                .state(frame, &ingredient, Some(format!("cooked-{ingredient}")))
                .unwrap_or_default();
            self.ensure_in(&ingredient, &vessel);
            self.apply_level(frame, &vessel);
            self.emit(CookingFunction::Cook, &[&ingredient, &state]);
            self.heated_in(&ingredient, &vessel);
        }
        Ok(())
    }

    fn boil(&mut self, frame: &Frame) -> Step {
        if let Some(vessel) = self.vessels_in(frame, Slot::Into, true).first()
            && vessel != "pot"
        {
            return Err(self.problem(
                frame,
                format!("boiling happens in the pot, not in the {vessel}; write `cook` or `fry` for the pan"),
            ));
        }
        let mut patients = self.ingredients_in(frame, Slot::Object);
        if patients.is_empty() {
            // "Bring the pot to a boil", "Bring to a boil": what the pot holds, the last
            // thing mentioned when it is in the pot or nowhere yet, else water.
            let in_pot: Vec<String> = self
                .location
                .iter()
                .filter(|(_, v)| *v == "pot")
                .map(|(i, _)| i.clone())
                .collect();
            let last = self
                .last_ingredient
                .clone()
                .filter(|i| self.location.get(i).is_none_or(|v| v == "pot"));
            patients.push(
                last.or_else(|| in_pot.last().cloned())
                    .unwrap_or_else(|| "water".to_string()),
            );
        }
        for ingredient in patients {
            self.boil_in_pot(frame, &ingredient)?;
        }
        Ok(())
    }

    fn boil_in_pot(&mut self, frame: &Frame, ingredient: &str) -> Step {
        let state = self
            .state(frame, ingredient, Some(format!("boiled-{ingredient}")))
            .unwrap_or_default();
        self.ensure_in(ingredient, "pot");
        self.apply_level(frame, "pot");
        self.emit(CookingFunction::Boil, &[ingredient, &state]);
        self.heated_in(ingredient, "pot");
        Ok(())
    }

    fn tool(&self, frame: &Frame, preferred: &[&str]) -> Result<String, Problem> {
        if let Some(tool) = self.tools_in(frame).first() {
            return Ok(tool.clone());
        }
        let implied = frame.verb.as_ref().and_then(|v| v.tool.clone());
        implied
            .iter()
            .map(String::as_str)
            .chain(preferred.iter().copied())
            .find(|t| self.kinds.get(*t) == Some(&Kind::Tool))
            .map(str::to_string)
            .or_else(|| self.nouns.names_of(Kind::Tool).first().cloned())
            .ok_or_else(|| {
                self.problem(
                    frame,
                    format!(
                        "`{}` needs a tool and the kitchen has none; add one to the scene",
                        verb_word(frame)
                    ),
                )
            })
    }

    fn stir(&mut self, frame: &Frame, swirl: bool) -> Step {
        let patients = self.need_patients(frame)?;
        let tool = self.tool(
            frame,
            &["spoon", "wooden-spatula", "spatula", "wooden-spoon"],
        )?;
        for ingredient in patients {
            let default = if swirl {
                format!("vortexed-{ingredient}")
            } else {
                format!("stirred-{ingredient}")
            };
            let state = self
                .state(frame, &ingredient, Some(default))
                .unwrap_or_default();
            if let Some(vessel) = self.location.get(&ingredient).cloned() {
                self.apply_level(frame, &vessel);
            }
            self.emit(CookingFunction::Stir, &[&ingredient, &state, &tool]);
            self.set_last(&ingredient);
        }
        Ok(())
    }

    fn stir_fry(&mut self, frame: &Frame) -> Step {
        let patients = self.need_patients(frame)?;
        for ingredient in patients {
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            self.stir_fry_one(frame, &ingredient, &vessel)?;
        }
        Ok(())
    }

    fn stir_fry_one(&mut self, frame: &Frame, ingredient: &str, vessel: &str) -> Step {
        let tool = self.tool(frame, &["spatula", "wooden-spatula", "spoon"])?;
        let state = self
            .state(frame, ingredient, Some(format!("stir-fried-{ingredient}")))
            .unwrap_or_default();
        self.ensure_in(ingredient, vessel);
        self.apply_level(frame, vessel);
        self.emit(CookingFunction::StirFry, &[ingredient, &state, &tool]);
        self.heated_in(ingredient, vessel);
        Ok(())
    }

    fn mix(&mut self, frame: &Frame) -> Step {
        let mut ingredients = self.ingredients_in(frame, Slot::Object);
        for extra in self.ingredients_in(frame, Slot::With) {
            if !ingredients.contains(&extra) {
                ingredients.push(extra);
            }
        }
        let vessel = self
            .vessels_in(frame, Slot::Into, true)
            .first()
            .cloned()
            .or_else(|| {
                ingredients
                    .iter()
                    .find_map(|i| self.location.get(i).cloned())
                    .filter(|v| !is_burner_vessel(v))
            })
            .or_else(|| self.last_vessel.clone().filter(|v| !is_burner_vessel(v)))
            .or_else(|| {
                ["bowl", "small-bowl"]
                    .iter()
                    .find(|v| self.kinds.get(**v) == Some(&Kind::Vessel))
                    .map(|v| v.to_string())
            })
            .or_else(|| {
                self.nouns
                    .names_of(Kind::Vessel)
                    .into_iter()
                    .find(|v| !is_burner_vessel(v))
            })
            .ok_or_else(|| {
                self.problem(frame, "no bowl to mix in; add one to the scene".to_string())
            })?;
        if ingredients.len() < 2 {
            // "Whisk them", "mix in the milk": what the vessel holds.
            let mut held: Vec<String> = self
                .location
                .iter()
                .filter(|(i, v)| **v == vessel && !ingredients.contains(i))
                .map(|(i, _)| i.clone())
                .collect();
            // Keep the order the recipe put them in.
            held.sort_by_key(|i| self.pour_order(i));
            ingredients.splice(0..0, held);
        }
        let [first, second] = ingredients.as_slice() else {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` mixes two ingredients, and the recipe names {} here ({}); name both \
                     (\"whisk the egg and the milk\")",
                    verb_word(frame),
                    ingredients.len(),
                    if ingredients.is_empty() {
                        "none".to_string()
                    } else {
                        ingredients.join(", ")
                    }
                ),
            ));
        };
        let (first, second) = (first.clone(), second.clone());
        let product = frame
            .in_slot(Slot::Product)
            .find_map(|m| match m {
                Mention::Object { name, kind, .. } if *kind == Kind::Mixture => Some(name.clone()),
                _ => None,
            })
            .or_else(|| frame.product_words.clone())
            .unwrap_or_else(|| format!("{first}-mixture"));
        let tool = self.tool(frame, &["whisk", "spoon"])?;
        for ingredient in [&first, &second] {
            if self.location.get(ingredient).is_some_and(|v| *v != vessel) {
                self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
                self.put_into(ingredient, &vessel);
            }
        }
        self.emit(
            CookingFunction::Mix,
            &[&first, &second, &product, &vessel, &tool],
        );
        self.kinds.insert(product.clone(), Kind::Mixture);
        self.location.remove(&first);
        self.location.remove(&second);
        self.location.insert(product.clone(), vessel.clone());
        self.last_mixture = Some(product.clone());
        self.set_last(&product);
        self.last_vessel = Some(vessel);
        Ok(())
    }

    /// When an ingredient was last poured, for ordering what a vessel holds.
    fn pour_order(&self, ingredient: &str) -> usize {
        self.calls
            .iter()
            .rposition(|c| c.function == CookingFunction::Pour && c.args[0] == ingredient)
            .unwrap_or(0)
    }

    /// turn on/off/up/down, lower, raise, set, remove from the heat.
    fn stove(&mut self, frame: &Frame) -> Step {
        let meaning = frame.verb.as_ref().map(|v| v.meaning);
        let off = meaning == Some(Meaning::TurnOff)
            || (frame.has_particle("off") && meaning != Some(Meaning::Remove))
            || meaning == Some(Meaning::Remove);
        if meaning == Some(Meaning::Remove)
            && !(frame.names_burner()
                || frame.has_particle("off")
                || frame.in_slot(Slot::From).next().is_some())
        {
            return Err(Problem {
                span: frame.span,
                reason: self.unknown_verb(&verb_word(frame)),
            });
        }
        let level = match (frame.level, meaning) {
            (Some(level), _) => Some(level),
            (None, Some(Meaning::Lower)) => Some(Level::Low),
            (None, Some(Meaning::Raise)) => Some(Level::High),
            (None, _) if frame.has_particle("down") => Some(Level::Low),
            (None, _) if frame.has_particle("up") => Some(Level::High),
            _ => None,
        };
        let on = meaning == Some(Meaning::TurnOn) || frame.has_particle("on");
        if !off && !on && level.is_none() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` says neither on, off nor a heat level; write \"turn the stove on\", \
                     \"off\", or \"to low/medium/high\"",
                    verb_word(frame)
                ),
            ));
        }
        let named = [Slot::Object, Slot::Into, Slot::From, Slot::Other]
            .iter()
            .find_map(|slot| {
                self.vessels_in(frame, *slot, *slot == Slot::Object)
                    .first()
                    .cloned()
            });
        if let Some(vessel) = &named
            && !is_burner_vessel(vessel)
        {
            return Err(self.problem(
                frame,
                format!(
                    "the {vessel} has no burner under it: the burners are under the {}",
                    BURNER_VESSELS.join(" and the ")
                ),
            ));
        }
        let lit_one = || -> Option<String> {
            self.last_hot
                .clone()
                .filter(|v| self.lit.contains(v))
                .or_else(|| {
                    (self.lit.len() == 1)
                        .then(|| self.lit.iter().next().cloned())
                        .flatten()
                })
        };
        let last_burner = self.last_vessel.clone().filter(|v| is_burner_vessel(v));
        let vessel = if off {
            named
                .or_else(lit_one)
                .or(last_burner)
                .or_else(|| self.last_hot.clone())
        } else if on && level.is_none() {
            named.or(last_burner)
        } else {
            named.or_else(lit_one).or(last_burner)
        };
        let vessel_text = vessel.clone().unwrap_or_default();
        if off {
            self.emit(CookingFunction::TurnOffStove, &[&vessel_text]);
            if let Some(v) = &vessel {
                self.lit.remove(v);
                self.last_hot = Some(v.clone());
            }
            return Ok(());
        }
        let already_lit = vessel.as_ref().is_some_and(|v| self.lit.contains(v));
        if on && !already_lit {
            self.emit(CookingFunction::TurnOnStove, &[&vessel_text]);
        }
        if let Some(level) = level {
            self.emit(CookingFunction::SetStove, &[level.name(), &vessel_text]);
        }
        if let Some(v) = &vessel {
            self.lit.insert(v.clone());
            self.last_hot = Some(v.clone());
        }
        Ok(())
    }

    /// "When/once ...": when it names a state that heating brings about and nothing has
    /// heated its ingredient yet, the heating is a step of its own; "after 5 minutes"
    /// is the duration of the heating of what was just put into a hot vessel.
    fn condition(&mut self, frame: &Frame) {
        let words: Vec<&str> = frame.words.iter().map(String::as_str).collect();
        let subject = self
            .ingredients_in(frame, Slot::Object)
            .into_iter()
            .next()
            .or_else(|| self.last_ingredient.clone());
        self.mention(frame);
        let Some(ingredient) = subject else {
            return;
        };
        if self.heated.contains(&ingredient) {
            return;
        }
        let vessel = match self.location.get(&ingredient) {
            Some(v) if is_burner_vessel(v) => v.clone(),
            None if ingredient == "water" => "pot".to_string(),
            _ => return,
        };
        let state = if let Some(duration) = &frame.duration {
            if !self.lit.contains(&vessel) {
                return;
            }
            duration.clone()
        } else if self.lexicon.signs_heat(&words) {
            let rest: Vec<&str> = words
                .iter()
                .skip(1)
                .copied()
                .filter(|w| self.nouns.at(&[w], 0).is_none())
                .collect();
            self.lexicon.state_of(
                &rest,
                &ingredient,
                self.kinds.get(&ingredient) == Some(&Kind::Mixture),
            )
        } else {
            return;
        };
        if vessel == "pot" {
            self.ensure_in(&ingredient, "pot");
            self.emit(CookingFunction::Boil, &[&ingredient, &state]);
        } else if frame.duration.is_some() {
            self.emit(CookingFunction::Cook, &[&ingredient, &state]);
        } else {
            self.emit(CookingFunction::Heat, &[&ingredient, &state]);
        }
        self.heated_in(&ingredient, &vessel);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn calls(recipe: &str) -> Vec<String> {
        let out = convert(recipe, None);
        assert!(out.unmapped.is_empty(), "{:?}", out.unmapped);
        out.calls.iter().map(|c| c.to_string()).collect()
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
        assert_eq!(
            calls("Put the egg in the pot. Cook it in the pot for three minutes."),
            ["pour(egg, pot)", "boil(egg, three-minutes)"]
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

    #[test]
    fn the_stove_turned_on_is_the_one_the_next_step_heats() {
        assert_eq!(
            calls("Turn on the stove and bring the water to a boil."),
            ["turn-on-stove(pot)", "boil(water, boiled-water)"]
        );
        let out = convert("Turn on the stove.", None);
        assert!(out.calls.is_empty());
        assert!(
            out.unmapped[0].reason.contains("which burner"),
            "{:?}",
            out.unmapped
        );
    }

    #[test]
    fn heat_in_passing_is_a_set_stove() {
        assert_eq!(
            calls("Put the butter in the pan. Melt it over low heat."),
            [
                "pour(butter, frying-pan)",
                "set-stove(low, frying-pan)",
                "heat(butter, melt)"
            ]
        );
        assert_eq!(
            calls("Put butter in the pan. Turn the stove on high."),
            [
                "pour(butter, frying-pan)",
                "turn-on-stove(frying-pan)",
                "set-stove(high, frying-pan)"
            ]
        );
    }

    #[test]
    fn keep_stirring_with_a_spoon_is_a_stir() {
        assert_eq!(
            calls(
                "Pour the egg mixture into the pan. Keep stirring with the spoon until softly set."
            ),
            [
                "pour(egg-mixture, frying-pan)",
                "stir(egg-mixture, softly-set, spoon)"
            ]
        );
    }

    #[test]
    fn two_ingredients_are_mixed_into_the_named_mixture() {
        assert_eq!(
            calls("Whisk the egg and the milk together in the bowl to make the egg mixture."),
            ["mix(egg, milk, egg-mixture, bowl, whisk)"]
        );
    }

    #[test]
    fn an_ingredient_the_kitchen_lacks_is_an_error_naming_it() {
        let out = convert("Boil the water in the pot.\nAdd the spaghetti.", None);
        assert_eq!(out.calls.len(), 1);
        assert_eq!(out.unmapped.len(), 1);
        let e = &out.unmapped[0];
        assert_eq!(e.span, Span::new(2, 9));
        assert!(e.reason.contains("\"spaghetti\""), "{e}");
        assert!(e.reason.contains("egg"), "{e}");
    }

    #[test]
    fn fronted_clauses_give_their_parts_to_the_instruction() {
        assert_eq!(
            calls("Using the spoon, stir the water until it swirls."),
            ["stir(water, vortexed-water, spoon)"]
        );
        assert_eq!(
            calls("Melt the butter in the pan. When it foams, break in the egg."),
            [
                "pour(butter, frying-pan)",
                "heat(butter, melt)",
                "pour(egg, frying-pan)"
            ]
        );
    }
}
