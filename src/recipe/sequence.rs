//! The function-sequence text format: one `name(arg, arg, ...)` per line.
//!
//! The reader accepts what language models really reply: numbering (`1.`, `2)`),
//! bullets, backticks and bold marks, markdown fences, and prose before and after the
//! calls. A line is a call only when, without that decoration, it has the shape
//! `name(args)`; every other non-blank line is kept as a note, so nothing is dropped
//! silently. A prose line that holds something call-like (`... then heat(butter, melt)
//! ...`, `pour(egg, pot`) is an error rather than a note, because a call in it would
//! otherwise be lost.

use std::fmt;

use super::Span;
use super::function::{CookingFunction, Kind, closest, closest_function};
use super::scene::{BURNER_VESSELS, Scene};

/// One call of a cooking function, e.g. `pour(egg, frying-pan)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FunctionCall {
    /// The function called.
    pub function: CookingFunction,
    /// The arguments, lower case, in call order.
    pub args: Vec<String>,
    /// Where the call starts in the text (the function name).
    pub span: Span,
}

impl FunctionCall {
    /// Builds a call from its parts (no checks; [`parse_sequence`] checks text).
    pub fn new(function: CookingFunction, args: &[&str]) -> FunctionCall {
        FunctionCall {
            function,
            args: args.iter().map(|a| a.to_string()).collect(),
            span: Span::new(1, 1),
        }
    }

    /// The argument at a parameter position.
    pub fn arg(&self, position: usize) -> &str {
        self.args.get(position).map_or("", String::as_str)
    }
}

impl fmt::Display for FunctionCall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.function, self.args.join(", "))
    }
}

/// Why a non-blank line was not read as a call.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NoteKind {
    /// A markdown code fence line (```` ``` ```` or `~~~`).
    Fence,
    /// A line of prose (a heading, an explanation, a label).
    Prose,
    /// Text after a call that starts like a comment (`# ...`, `// ...`, ` - ...`).
    TrailingComment,
}

/// A line, or part of one, that the reader kept aside, with why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note {
    /// Where the kept-aside text starts.
    pub span: Span,
    /// The text kept aside.
    pub text: String,
    /// Why it is not a call.
    pub kind: NoteKind,
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let why = match self.kind {
            NoteKind::Fence => "code fence",
            NoteKind::Prose => "not a call, skipped",
            NoteKind::TrailingComment => "comment after the call, skipped",
        };
        write!(f, "{}: {why}: {}", self.span, self.text)
    }
}

/// An object the sequence names that the scene did not have: a new target state or a
/// mixture made by `mix`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NewObject {
    /// The object name.
    pub name: String,
    /// Its kind (`state` or `mixture`).
    pub kind: Kind,
    /// Where it is first named.
    pub span: Span,
}

/// A parsed sequence: the calls in order, the notes on what was skipped, and the objects
/// it adds to the scene (when a scene was given).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FunctionSequence {
    /// The calls in recipe order.
    pub calls: Vec<FunctionCall>,
    /// Lines or parts of lines that are not calls.
    pub notes: Vec<Note>,
    /// Objects the calls introduce, in order of first use.
    pub new_objects: Vec<NewObject>,
}

impl FunctionSequence {
    /// The scene extended with the objects this sequence introduces.
    pub fn extend_scene(&self, scene: &Scene) -> Scene {
        let mut extended = scene.clone();
        for object in &self.new_objects {
            extended.add_object(&object.name, object.kind);
        }
        extended
    }
}

impl fmt::Display for FunctionSequence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for call in &self.calls {
            writeln!(f, "{call}")?;
        }
        Ok(())
    }
}

/// What is wrong with a part of a sequence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SequenceProblem {
    /// A call of a function that is not one of the ten.
    UnknownFunction {
        name: String,
        suggestion: Option<CookingFunction>,
    },
    /// A call with the wrong number of arguments.
    WrongArity {
        function: CookingFunction,
        found: usize,
    },
    /// An argument that is not a valid object name (empty, spaces, odd characters).
    BadName { arg: String, reason: String },
    /// An argument that is not an object of the scene and cannot be a new one.
    NotInScene {
        function: CookingFunction,
        position: usize,
        arg: String,
        suggestion: Option<String>,
    },
    /// An argument of the wrong kind (an ingredient where a vessel is needed).
    WrongKind {
        function: CookingFunction,
        position: usize,
        arg: String,
        found: Kind,
    },
    /// A stove function on a vessel that has no burner under it.
    NoBurner {
        function: CookingFunction,
        arg: String,
    },
    /// A line that holds something call-like but is not one clean call.
    Malformed { text: String, reason: String },
    /// The text holds no call at all.
    NoCalls,
}

/// A problem with its position in the sequence text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SequenceError {
    /// The file (or other source) name the text came from.
    pub file: String,
    /// Where the problem is.
    pub span: Span,
    /// What it is.
    pub problem: SequenceProblem,
}

impl std::error::Error for SequenceError {}

fn ordinal(position: usize) -> &'static str {
    ["first", "second", "third", "fourth", "fifth"]
        .get(position)
        .copied()
        .unwrap_or("next")
}

fn describe_param(function: CookingFunction, position: usize) -> String {
    let role = function
        .params()
        .get(position)
        .map_or("argument", |p| p.role);
    format!(
        "the {} argument of `{function}` ({role})",
        ordinal(position)
    )
}

impl fmt::Display for SequenceProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SequenceProblem::UnknownFunction { name, suggestion } => {
                write!(f, "unknown function `{name}`")?;
                match suggestion {
                    Some(s) => write!(f, "; did you mean `{s}`?"),
                    None => {
                        let names: Vec<&str> =
                            CookingFunction::ALL.iter().map(|c| c.name()).collect();
                        write!(f, "; the functions are {}", names.join(", "))
                    }
                }
            }
            SequenceProblem::WrongArity { function, found } => write!(
                f,
                "`{function}` takes {} argument{} ({}), found {found}",
                function.arity(),
                if function.arity() == 1 { "" } else { "s" },
                function.signature()
            ),
            SequenceProblem::BadName { arg, reason } => {
                write!(f, "`{arg}` is not a valid object name: {reason}")
            }
            SequenceProblem::NotInScene {
                function,
                position,
                arg,
                suggestion,
            } => {
                write!(
                    f,
                    "`{arg}`, {}, is not an object of the scene",
                    describe_param(*function, *position)
                )?;
                if let Some(s) = suggestion {
                    write!(f, "; did you mean `{s}`?")?;
                }
                Ok(())
            }
            SequenceProblem::WrongKind {
                function,
                position,
                arg,
                found,
            } => {
                let wanted = function
                    .params()
                    .get(*position)
                    .map_or(Kind::State, |p| p.kind);
                write!(
                    f,
                    "`{arg}` is {} {found}, but {} must be {} {wanted}",
                    article(*found),
                    describe_param(*function, *position),
                    article(wanted)
                )?;
                if wanted == Kind::Level {
                    write!(f, " (low, middle or high)")?;
                }
                Ok(())
            }
            SequenceProblem::NoBurner { function, arg } => write!(
                f,
                "`{arg}` has no burner under it: `{function}` works on {}",
                BURNER_VESSELS.join(" or ")
            ),
            SequenceProblem::Malformed { text, reason } => write!(f, "{reason}: `{text}`"),
            SequenceProblem::NoCalls => write!(
                f,
                "no function calls found; write one call such as `pour(egg, frying-pan)` per line"
            ),
        }
    }
}

fn article(kind: Kind) -> &'static str {
    match kind {
        Kind::Ingredient | Kind::Arm => "an",
        _ => "a",
    }
}

impl fmt::Display for SequenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.span, self.problem)
    }
}

/// Everything the reader found: calls, notes, new objects and errors together (the
/// conversion loop feeds the errors back while keeping the calls).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SequenceReport {
    /// The sequence as far as it could be read.
    pub sequence: FunctionSequence,
    /// Every problem, in text order.
    pub errors: Vec<SequenceError>,
}

/// Reads a function sequence; with a scene, also checks that each argument is an object
/// of the scene of the right kind (new states and mixtures are added as objects).
/// Returns every error found, each with its line and column in `file`.
pub fn parse_sequence(
    text: &str,
    file: &str,
    scene: Option<&Scene>,
) -> Result<FunctionSequence, Vec<SequenceError>> {
    let report = analyse_sequence(text, file, scene);
    if report.errors.is_empty() {
        Ok(report.sequence)
    } else {
        Err(report.errors)
    }
}

/// Like [`parse_sequence`], but returns what could be read next to the errors.
pub fn analyse_sequence(text: &str, file: &str, scene: Option<&Scene>) -> SequenceReport {
    let mut reader = Reader {
        file,
        scene: scene.cloned(),
        report: SequenceReport::default(),
    };
    for (index, line) in text.lines().enumerate() {
        reader.read_line(index + 1, line);
    }
    if reader.report.sequence.calls.is_empty() && reader.report.errors.is_empty() {
        reader.error(Span::new(1, 1), SequenceProblem::NoCalls);
    }
    reader.report
}

struct Reader<'a> {
    file: &'a str,
    scene: Option<Scene>,
    report: SequenceReport,
}

/// The column (1-based, in characters) of byte offset `at` of `line`.
fn column_of(line: &str, at: usize) -> usize {
    line[..at].chars().count() + 1
}

fn is_name_start(c: char) -> bool {
    c.is_ascii_alphabetic()
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '-' || c == '_'
}

/// Removes list decoration at the start: bullets, `1.`/`1)` numbering, `Step 1:`.
fn strip_leading_decoration(s: &str) -> &str {
    let mut s = s.trim_start();
    loop {
        let before = s.len();
        for bullet in ["- ", "* ", "+ ", "• ", "> "] {
            if let Some(rest) = s.strip_prefix(bullet) {
                s = rest.trim_start();
            }
        }
        let lower = s.to_ascii_lowercase();
        let numbered = if lower.starts_with("step ") {
            &s[5..]
        } else {
            s
        };
        let digits = numbered.len()
            - numbered
                .trim_start_matches(|c: char| c.is_ascii_digit())
                .len();
        if digits > 0 {
            let rest = &numbered[digits..];
            if let Some(after) = rest
                .strip_prefix('.')
                .or_else(|| rest.strip_prefix(')'))
                .or_else(|| rest.strip_prefix(':'))
            {
                s = after.trim_start();
            }
        }
        if s.len() == before {
            return s;
        }
    }
}

/// The byte range of `line` left after removing decoration around a call: list marks,
/// backticks, bold marks and a trailing `;`, `,` or `.`.
fn core_range(line: &str) -> (usize, usize) {
    let stripped = strip_leading_decoration(line);
    let mut start = line.len() - stripped.len();
    let mut end = line.trim_end().len().max(start);
    loop {
        let part = &line[start..end];
        let trimmed_start = part.trim_start_matches(['`', '*', '_', ' ']);
        let trimmed = trimmed_start.trim_end_matches(['`', '*', ' ', ';', ',', '.']);
        let new_start = start + (part.len() - trimmed_start.len());
        let new_end = new_start + trimmed.len();
        if (new_start, new_end) == (start, end) {
            return (start, end);
        }
        start = new_start;
        end = new_end.max(start);
    }
}

/// The comment markers accepted after a call.
const COMMENT_MARKERS: [&str; 5] = ["#", "//", "--", "- ", "—"];

impl Reader<'_> {
    fn error(&mut self, span: Span, problem: SequenceProblem) {
        self.report.errors.push(SequenceError {
            file: self.file.to_string(),
            span,
            problem,
        });
    }

    fn note(&mut self, span: Span, text: &str, kind: NoteKind) {
        self.report.sequence.notes.push(Note {
            span,
            text: text.to_string(),
            kind,
        });
    }

    fn read_line(&mut self, number: usize, line: &str) {
        let trimmed = line.trim();
        if trimmed.is_empty() {
            return;
        }
        let lead = column_of(line, line.len() - line.trim_start().len());
        if trimmed.starts_with("```") || trimmed.starts_with("~~~") {
            self.note(Span::new(number, lead), trimmed, NoteKind::Fence);
            return;
        }
        let (start, end) = core_range(line);
        let core = &line[start..end];
        if let Some(call_end) = self.try_call(number, line, start, core) {
            let rest = core[call_end..]
                .trim_start()
                .trim_start_matches([';', ',', '.'])
                .trim_start();
            if rest.trim_end().is_empty() {
                return;
            }
            let rest_at = start + core.len() - rest.len();
            let span = Span::new(number, column_of(line, rest_at));
            let trailing = line[rest_at..].trim_end();
            if COMMENT_MARKERS.iter().any(|m| rest.starts_with(m)) {
                self.note(span, trailing, NoteKind::TrailingComment);
            } else {
                self.error(
                    span,
                    SequenceProblem::Malformed {
                        text: trailing.to_string(),
                        reason: "text after the call (write one call per line)".into(),
                    },
                );
            }
            return;
        }
        if let Some((at, reason)) = call_like_inside(line) {
            self.error(
                Span::new(number, column_of(line, at)),
                SequenceProblem::Malformed {
                    text: line.trim().to_string(),
                    reason,
                },
            );
            return;
        }
        self.note(Span::new(number, lead), trimmed, NoteKind::Prose);
    }

    /// Reads a call at the start of `core` (which begins at byte `start` of `line`).
    /// Returns the byte length of the call within `core`, or `None` when `core` does not
    /// start with `name(`. Problems with the call are recorded as errors.
    fn try_call(&mut self, number: usize, line: &str, start: usize, core: &str) -> Option<usize> {
        if !core.starts_with(is_name_start) {
            return None;
        }
        let name_len = core.find(|c: char| !is_name_char(c)).unwrap_or(core.len());
        let after_name = &core[name_len..];
        let open = name_len + (after_name.len() - after_name.trim_start_matches(' ').len());
        if !core[open..].starts_with('(') {
            return None;
        }
        let name = core[..name_len].to_ascii_lowercase();
        let span = Span::new(number, column_of(line, start));
        let Some(close_rel) = core[open..].find(')') else {
            self.error(
                span,
                SequenceProblem::Malformed {
                    text: core.to_string(),
                    reason: "the call's `(` is never closed".into(),
                },
            );
            return Some(core.len());
        };
        let close = open + close_rel;
        let inner = &core[open + 1..close];
        if inner.contains('(') {
            self.error(
                span,
                SequenceProblem::Malformed {
                    text: core[..=close].to_string(),
                    reason: "arguments are object names and cannot hold calls".into(),
                },
            );
            return Some(close + 1);
        }
        let Some(function) = CookingFunction::from_name(&name) else {
            self.error(
                span,
                SequenceProblem::UnknownFunction {
                    suggestion: closest_function(&name),
                    name,
                },
            );
            return Some(close + 1);
        };
        let args = self.read_args(number, line, start + open + 1, inner);
        if let Some(args) = args {
            if args.len() != function.arity() {
                self.error(
                    span,
                    SequenceProblem::WrongArity {
                        function,
                        found: args.len(),
                    },
                );
            } else if let Some((arg, at)) = stove_vessel(function, &args) {
                self.error(
                    at,
                    SequenceProblem::NoBurner {
                        function,
                        arg: arg.to_string(),
                    },
                );
            } else if self.check_args(function, &args) {
                self.report.sequence.calls.push(FunctionCall {
                    function,
                    args: args.into_iter().map(|(a, _)| a).collect(),
                    span,
                });
            }
        }
        Some(close + 1)
    }

    /// Splits and normalises the arguments; `None` when one of them is not a name.
    fn read_args(
        &mut self,
        number: usize,
        line: &str,
        inner_at: usize,
        inner: &str,
    ) -> Option<Vec<(String, Span)>> {
        if inner.trim().is_empty() {
            return Some(Vec::new());
        }
        let mut args = Vec::new();
        let mut ok = true;
        let mut offset = 0;
        for piece in inner.split(',') {
            let lead = piece.len() - piece.trim_start().len();
            let span = Span::new(number, column_of(line, inner_at + offset + lead));
            offset += piece.len() + 1;
            let raw = piece.trim().trim_matches(['"', '\'', '`']);
            let arg = raw.to_lowercase();
            let reason = if arg.is_empty() {
                Some("the argument is empty".to_string())
            } else if arg.contains(char::is_whitespace) {
                let joined: Vec<&str> = arg.split_whitespace().collect();
                Some(format!(
                    "names have no spaces (write `{}`)",
                    joined.join("-")
                ))
            } else if !arg.starts_with(is_name_start) || !arg.chars().all(is_name_char) {
                Some("use letters, digits and hyphens, starting with a letter".to_string())
            } else {
                None
            };
            match reason {
                Some(reason) => {
                    ok = false;
                    self.error(span, SequenceProblem::BadName { arg, reason });
                }
                None => args.push((arg, span)),
            }
        }
        ok.then_some(args)
    }

    /// Checks arguments against the scene (if any); records new objects. True when the
    /// call is well formed.
    fn check_args(&mut self, function: CookingFunction, args: &[(String, Span)]) -> bool {
        let Some(scene) = self.scene.as_mut() else {
            return true;
        };
        let mut problems = Vec::new();
        let mut added = Vec::new();
        for (position, (arg, span)) in args.iter().enumerate() {
            let wanted = function.params()[position].kind;
            match scene.kind_of(arg) {
                Some(found) if found.is_a(wanted) => {}
                Some(found) => problems.push((
                    *span,
                    SequenceProblem::WrongKind {
                        function,
                        position,
                        arg: arg.clone(),
                        found,
                    },
                )),
                None if function.creates_object_at(position) => {
                    scene.add_object(arg, wanted);
                    added.push(NewObject {
                        name: arg.clone(),
                        kind: wanted,
                        span: *span,
                    });
                }
                None => {
                    let candidates: Vec<&str> = scene
                        .all_names()
                        .filter(|n| scene.kind_of(n).is_some_and(|k| k.is_a(wanted)))
                        .collect();
                    let suggestion = closest(arg, candidates.iter().copied())
                        .or_else(|| {
                            candidates
                                .iter()
                                .copied()
                                .find(|c| c.ends_with(&format!("-{arg}")))
                        })
                        .map(str::to_string);
                    problems.push((
                        *span,
                        SequenceProblem::NotInScene {
                            function,
                            position,
                            arg: arg.clone(),
                            suggestion,
                        },
                    ));
                }
            }
        }
        self.report.sequence.new_objects.extend(added);
        let ok = problems.is_empty();
        for (span, problem) in problems {
            self.error(span, problem);
        }
        ok
    }
}

/// The vessel argument of a stove function when it is not a vessel with a burner.
fn stove_vessel(function: CookingFunction, args: &[(String, Span)]) -> Option<(&str, Span)> {
    let stove = matches!(
        function,
        CookingFunction::TurnOnStove | CookingFunction::SetStove | CookingFunction::TurnOffStove
    );
    let (vessel, at) = args.last()?;
    (stove && !BURNER_VESSELS.contains(&vessel.as_str())).then_some((vessel.as_str(), *at))
}

/// Finds a call-like `name(` inside a prose line, where `name` is a cooking function or
/// close to one. Returns its byte offset and why the line is not a clean call.
fn call_like_inside(line: &str) -> Option<(usize, String)> {
    let bytes = line.as_bytes();
    let mut search = 0;
    while let Some(rel) = line[search..].find('(') {
        let open = search + rel;
        search = open + 1;
        let mut name_start = open;
        while name_start > 0 && is_name_char(bytes[name_start - 1] as char) {
            name_start -= 1;
        }
        let name = line[name_start..open].to_ascii_lowercase();
        if name.is_empty() {
            continue;
        }
        let known =
            CookingFunction::from_name(&name).is_some() || closest_function(&name).is_some();
        if known {
            let reason = if line[open..].contains(')') {
                "a call inside other text (write one call per line, nothing around it)"
            } else {
                "the call's `(` is never closed"
            };
            return Some((name_start, reason.to_string()));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calls(text: &str) -> Vec<String> {
        parse_sequence(text, "t", None)
            .unwrap()
            .calls
            .iter()
            .map(|c| c.to_string())
            .collect()
    }

    fn errors(text: &str, scene: Option<&Scene>) -> Vec<String> {
        parse_sequence(text, "f.txt", scene)
            .unwrap_err()
            .iter()
            .map(|e| e.to_string())
            .collect()
    }

    fn scene() -> Scene {
        Scene::parse(
            "(define (problem s) (:domain kitchen) (:objects egg butter - ingredient \
             bowl - vessel spatula - tool melt - state) (:init))",
            "s",
        )
        .unwrap()
    }

    #[test]
    fn reads_plain_lines() {
        assert_eq!(
            calls("pour(butter, frying-pan)\nheat(butter, melt)\n"),
            ["pour(butter, frying-pan)", "heat(butter, melt)"]
        );
    }

    #[test]
    fn reads_what_models_reply() {
        let reply = "Sure! Here is the function sequence:\n\n```\n1. `pour(Butter, frying-pan)`\n2) heat( butter , melt );\n- **pour(egg, frying-pan)**\n* Step 4: cook(egg, cooked-egg).  # done\n```\nLet me know if you need more.";
        let seq = parse_sequence(reply, "t", None).unwrap();
        let text: Vec<String> = seq.calls.iter().map(|c| c.to_string()).collect();
        assert_eq!(
            text,
            [
                "pour(butter, frying-pan)",
                "heat(butter, melt)",
                "pour(egg, frying-pan)",
                "cook(egg, cooked-egg)"
            ]
        );
        assert_eq!(seq.calls[0].span, Span::new(4, 5));
        let kinds: Vec<&NoteKind> = seq.notes.iter().map(|n| &n.kind).collect();
        assert_eq!(
            kinds,
            [
                &NoteKind::Prose,
                &NoteKind::Fence,
                &NoteKind::TrailingComment,
                &NoteKind::Fence,
                &NoteKind::Prose
            ]
        );
        assert_eq!(seq.notes[2].text, "# done");
    }

    #[test]
    fn unknown_function_names_the_closest_one() {
        let e = errors(
            "pour(egg, pot)\n  sitr-fry(egg, done, spatula)\nserve(egg, plate)",
            None,
        );
        assert_eq!(e.len(), 2);
        assert_eq!(
            e[0],
            "f.txt:2:3: unknown function `sitr-fry`; did you mean `stir-fry`?"
        );
        assert!(e[1].starts_with("f.txt:3:1: unknown function `serve`; the functions are pour"));
    }

    #[test]
    fn wrong_arity_is_reported() {
        let e = errors("pour(egg)\nturn-on-stove()", None);
        assert_eq!(
            e[0],
            "f.txt:1:1: `pour` takes 2 arguments (pour(ingredient, vessel)), found 1"
        );
        assert!(e[1].contains("found 0"), "{}", e[1]);
    }

    #[test]
    fn call_like_prose_is_an_error_not_a_note() {
        let e = errors(
            "First we heat(butter, melt) in the pan\npour(egg, pot",
            None,
        );
        assert_eq!(e.len(), 2);
        assert!(
            e[0].starts_with("f.txt:1:10: a call inside other text"),
            "{}",
            e[0]
        );
        assert!(
            e[1].starts_with("f.txt:2:1: the call's `(` is never closed"),
            "{}",
            e[1]
        );
        let e = errors("pour(egg, pot) and heat it", None);
        assert!(
            e[0].starts_with("f.txt:1:16: text after the call"),
            "{}",
            e[0]
        );
    }

    #[test]
    fn bad_names_are_reported_at_the_argument() {
        let e = errors("pour(salad oil, frying-pan)\npour(egg, )", None);
        assert_eq!(
            e[0],
            "f.txt:1:6: `salad oil` is not a valid object name: names have no spaces (write `salad-oil`)"
        );
        assert!(
            e[1].starts_with("f.txt:2:11: `` is not a valid"),
            "{}",
            e[1]
        );
    }

    #[test]
    fn checks_arguments_against_the_scene() {
        let s = scene();
        let e = errors(
            "pour(egg, bowls)\npour(egg, butter)\nset-stove(medium, pot)",
            Some(&s),
        );
        assert_eq!(
            e[0],
            "f.txt:1:11: `bowls`, the second argument of `pour` (vessel), is not an object of the scene; did you mean `bowl`?"
        );
        assert_eq!(
            e[1],
            "f.txt:2:11: `butter` is an ingredient, but the second argument of `pour` (vessel) must be a vessel"
        );
        assert!(e[2].contains("`medium`"), "{}", e[2]);
        let e = errors("stir-fry(egg, done, pan)", Some(&s));
        assert!(!e[0].contains("did you mean `frying-pan`"), "{}", e[0]);
        assert!(e[0].contains("(tool)"), "{}", e[0]);
    }

    #[test]
    fn new_states_and_mixtures_become_objects() {
        let s = scene();
        let seq = parse_sequence(
            "mix(egg, butter, egg-mixture, bowl, spatula)\nheat(egg-mixture, melted-butter)\nheat(butter, melt)",
            "t",
            Some(&s),
        )
        .unwrap();
        let added: Vec<(&str, Kind)> = seq
            .new_objects
            .iter()
            .map(|o| (o.name.as_str(), o.kind))
            .collect();
        assert_eq!(
            added,
            [
                ("egg-mixture", Kind::Mixture),
                ("melted-butter", Kind::State)
            ]
        );
        let extended = seq.extend_scene(&s);
        assert_eq!(extended.kind_of("melted-butter"), Some(Kind::State));
        // a new state cannot then be poured
        let e = errors("heat(egg, runny)\npour(runny, bowl)", Some(&s));
        assert!(e[0].contains("`runny` is a state"), "{}", e[0]);
    }

    #[test]
    fn stove_functions_need_a_vessel_with_a_burner() {
        let e = errors("turn-on-stove(bowl)\nset-stove(low, pot)", None);
        assert_eq!(
            e,
            [
                "f.txt:1:15: `bowl` has no burner under it: `turn-on-stove` works on pot or frying-pan"
            ]
        );
    }

    #[test]
    fn empty_text_has_no_calls() {
        let e = errors("Sorry, I cannot help with that.", None);
        assert_eq!(e.len(), 1);
        assert!(e[0].contains("no function calls found"));
    }
}
