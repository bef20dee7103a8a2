//! What the console saves in a session directory and reads back when the session opens:
//! the function sequence in the one file `session.toml` names (`functions = ...`, one
//! call per line, as the recipe reader reads it), and in `console.toml` the planning
//! mode, the backend and model of the conversion, the recipe section of each call, and
//! the world state when the operator edited it. Both are written atomically.
//!
//! A sequence file with a line the reader refuses still opens: the good calls are kept,
//! and the bad line is kept as a step marked with its file:line:column and why, so the
//! operator can fix or delete it; planning waits until then. Saving writes that step's
//! text back, so nothing typed is lost.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::command::PlanMode;
use super::effect::SavedSession;
use super::state::SequenceStep;
use crate::recipe::{self, Scene};

/// Where earlier versions kept the edited sequence, next to the functions file; read
/// when present, and removed once a save has written its steps to the functions file.
pub(crate) const LEGACY_SEQUENCE_FILE: &str = "sequence.txt";
/// The console's other saved settings, in the session directory.
pub(crate) const CONSOLE_FILE: &str = "console.toml";

/// What can go wrong saving or reading the console's files.
#[derive(Debug, thiserror::Error)]
pub enum SavedError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// `console.toml` is not valid.
    #[error("{path}:{line}:{column}: {message}")]
    Console {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
}

/// `console.toml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConsoleFile {
    /// The planning mode.
    #[serde(default)]
    mode: PlanMode,
    /// The backend and model that converted the recipe.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    backend: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    model: String,
    /// The recipe section of each call of the sequence, 0 when unknown.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    sections: Vec<usize>,
    /// The world state the operator set, when one was set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    world: Option<Vec<String>>,
}

/// What the session had saved, as read at open.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Loaded {
    /// The steps in file order with their recipe sections, a line the reader refuses
    /// marked with its problem; empty when nothing was saved.
    pub steps: Vec<SequenceStep>,
    /// Where the calls came from.
    pub source: Option<PathBuf>,
    /// The planning mode saved.
    pub mode: Option<PlanMode>,
    /// The backend and model of the conversion.
    pub backend: String,
    pub model: String,
    /// The edited world state saved.
    pub world: Option<Vec<String>>,
    /// Problems found, for the log (the session still opens).
    pub problems: Vec<String>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SavedError + '_ {
    move |source| SavedError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the sequence to `functions` (relative to `dir`, as `session.toml` names it)
/// and the console's settings; returns what the status bar says.
pub fn save(dir: &Path, functions: &Path, saved: &SavedSession) -> Result<String, SavedError> {
    let sequence_path = dir.join(functions);
    let text: String = saved.calls.iter().map(|c| format!("{c}\n")).collect();
    crate::session::fs::write_atomic(&sequence_path, text.as_bytes())
        .map_err(io(&sequence_path))?;
    let console = ConsoleFile {
        mode: saved.mode,
        backend: saved.backend.clone(),
        model: saved.model.clone(),
        sections: if saved.sections.iter().any(Option::is_some) {
            saved.sections.iter().map(|s| s.unwrap_or(0)).collect()
        } else {
            Vec::new()
        },
        world: saved.world.clone(),
    };
    let console_path = dir.join(CONSOLE_FILE);
    let toml = toml::to_string(&console).map_err(|e| SavedError::Console {
        path: console_path.clone(),
        line: 1,
        column: 1,
        message: e.to_string(),
    })?;
    let toml = format!(
        "# The console's saved settings; the sequence is in {}.\n{toml}",
        functions.display()
    );
    crate::session::fs::write_atomic(&console_path, toml.as_bytes()).map_err(io(&console_path))?;
    // The legacy file was read at open, so its steps are the ones just written; left
    // behind, it would win over them at the next open.
    let legacy = dir.join(LEGACY_SEQUENCE_FILE);
    if legacy != sequence_path && legacy.is_file() {
        std::fs::remove_file(&legacy).map_err(io(&legacy))?;
    }
    let mut what = format!(
        "saved {} functions to {}, planning mode {}",
        saved.calls.len(),
        sequence_path.display(),
        saved.mode.name()
    );
    if let Some(world) = &saved.world {
        what.push_str(&format!(
            " and the edited world state ({} facts)",
            world.len()
        ));
    }
    Ok(what)
}

/// Reads a sequence file line by line: a call the reader accepts is a step; a line it
/// refuses is a step too, its text kept as written and marked with every problem of
/// that line (file:line:column and why). Problems not tied to a line are returned.
fn read_sequence(
    text: &str,
    path: &Path,
    scene: Option<&Scene>,
) -> (Vec<SequenceStep>, Vec<String>) {
    let report = recipe::analyse_sequence(text, &path.display().to_string(), scene);
    let lines: Vec<&str> = text.lines().collect();
    // A file without a single call is one problem of the file, not of its first line.
    let (on_lines, unplaced): (Vec<_>, Vec<_>) = report.errors.iter().partition(|e| {
        e.problem != recipe::sequence::SequenceProblem::NoCalls
            && (1..=lines.len()).contains(&e.span.line)
    });
    let mut steps = Vec::new();
    for (index, line) in lines.iter().enumerate() {
        let number = index + 1;
        let problems: Vec<String> = on_lines
            .iter()
            .filter(|e| e.span.line == number)
            .map(ToString::to_string)
            .collect();
        if !problems.is_empty() {
            steps.push(SequenceStep {
                call: line.trim().to_string(),
                section: None,
                problem: Some(problems.join("; ")),
            });
        } else if let Some(call) = report.sequence.calls.iter().find(|c| c.span.line == number) {
            steps.push(SequenceStep {
                call: call.to_string(),
                section: None,
                problem: None,
            });
        }
    }
    (steps, unplaced.iter().map(ToString::to_string).collect())
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn read_console(path: &Path) -> Result<Option<ConsoleFile>, SavedError> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(path)(e)),
    };
    toml::from_str::<ConsoleFile>(&text).map(Some).map_err(|e| {
        let (line, column) = e
            .span()
            .map_or((1, 1), |span| line_column(&text, span.start));
        SavedError::Console {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().to_string(),
        }
    })
}

/// Reads what the session saved: the sequence in `functions` (relative to `dir`; a
/// legacy `sequence.txt` wins while it exists, it holds later edits) and the console's
/// settings. Never fails: problems are listed for the log and whatever could be read
/// is used.
pub fn load(dir: &Path, functions: &Path, scene: Option<&Scene>) -> Loaded {
    let mut loaded = Loaded::default();
    let console = match read_console(&dir.join(CONSOLE_FILE)) {
        Ok(console) => console,
        Err(e) => {
            loaded
                .problems
                .push(format!("{e}; the saved settings are not used"));
            None
        }
    };
    let legacy = dir.join(LEGACY_SEQUENCE_FILE);
    let sequence_path = if legacy.is_file() {
        legacy
    } else {
        dir.join(functions)
    };
    match std::fs::read_to_string(&sequence_path) {
        Ok(text) if text.trim().is_empty() => {}
        Ok(text) => {
            // Named as in the session, so that file:line reads the same on any machine.
            let name = sequence_path.strip_prefix(dir).unwrap_or(&sequence_path);
            let (mut steps, unplaced) = read_sequence(&text, name, scene);
            loaded.problems.extend(unplaced);
            let sections: Vec<usize> = console
                .as_ref()
                .map(|c| c.sections.clone())
                .filter(|s| s.len() == steps.len())
                .unwrap_or_default();
            for (step, section) in steps.iter_mut().zip(sections) {
                step.section = Some(section).filter(|s| *s > 0);
            }
            if !steps.is_empty() {
                loaded.source = Some(sequence_path);
            }
            loaded.steps = steps;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => loaded.problems.push(io(&sequence_path)(e).to_string()),
    }
    if let Some(console) = console {
        loaded.mode = Some(console.mode);
        loaded.world = console.world;
        loaded.backend = console.backend;
        loaded.model = console.model;
    }
    loaded
}

/// Opens the console on what was saved: the sequence (ready to plan), the planning
/// mode, and, unless the kitchen resumed from the journal (`resumed`), the edited world
/// state. Problems go to the log and the status bar.
pub fn apply(loaded: Loaded, state: &mut super::state::AppState, resumed: bool) {
    use super::state::{Level, LogEntry, WorkStatus};
    for problem in &loaded.problems {
        state.log.push(LogEntry {
            at: 0.0,
            level: Level::Error,
            text: problem.clone(),
        });
    }
    if let Some(mode) = loaded.mode {
        state.plan.mode = mode;
    }
    if let Some(world) = loaded.world.filter(|_| !resumed) {
        state.world.advance(world);
        state.world.before = state.world.facts.clone();
        state.world.edited = true;
    }
    state.session.saved = super::state::SavedBaseline {
        calls: loaded.steps.iter().map(|s| s.call.clone()).collect(),
        mode: state.plan.mode,
        world: state
            .world
            .edited
            .then(|| state.world.facts.iter().cloned().collect()),
    };
    let n = loaded.steps.len();
    let marked: Vec<(usize, String)> = loaded
        .steps
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.problem.clone().map(|p| (i + 1, p)))
        .collect();
    for (number, problem) in &marked {
        state.log.push(LogEntry {
            at: 0.0,
            level: Level::Error,
            text: format!("step {number} is marked: {problem}"),
        });
    }
    if n > 0 {
        state.sequence = loaded.steps;
        state.conversion.status = WorkStatus::Done;
        state.conversion.backend = if loaded.backend.is_empty() {
            "saved".to_string()
        } else {
            loaded.backend
        };
        state.conversion.model = loaded.model;
    }
    let source = loaded
        .source
        .as_ref()
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned());
    let message = match (marked.first(), loaded.problems.first(), source) {
        (Some((number, problem)), _, Some(source)) => Some((
            Level::Error,
            format!(
                "{problem}; opened {source} with step {number} marked{}: fix it (e) or delete it (d), then plan",
                match marked.len() {
                    1 => String::new(),
                    more => format!(" and {} more", more - 1),
                }
            ),
        )),
        (None, Some(problem), Some(source)) => Some((
            Level::Error,
            format!(
                "{problem}; opened the {n} functions of {source} (the log lists every problem)"
            ),
        )),
        (_, Some(problem), None) => Some((
            Level::Error,
            format!("{problem}; press c to convert the recipe"),
        )),
        (_, None, Some(source)) => Some((
            Level::Info,
            format!(
                "opened the sequence ({n} functions, {}) from {source}: p plans it",
                state.plan.mode.name()
            ),
        )),
        (_, None, None) => None,
    };
    if let Some(message) = message {
        if let Some((level, text)) = &state.message
            && *level != Level::Info
        {
            // Keep a warning already shown (a resumed kitchen), and log the new one.
            state.log.push(LogEntry {
                at: 0.0,
                level: message.0,
                text: message.1,
            });
            state.message = Some((*level, text.clone()));
        } else {
            state.message = Some(message);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::state::{AppState, Level, WorkStatus};

    fn scene() -> Scene {
        let text = recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
        Scene::parse(text, "scene").unwrap()
    }

    fn saved() -> SavedSession {
        SavedSession {
            calls: vec![
                "pour(butter, frying-pan)".into(),
                "heat(butter, melt)".into(),
                "pour(egg, frying-pan)".into(),
            ],
            sections: vec![Some(1), Some(1), None],
            mode: PlanMode::Whole,
            world: Some(vec![
                "(at frying-pan stove)".into(),
                "(robot-at stove)".into(),
            ]),
            backend: "offline".into(),
            model: "rules".into(),
        }
    }

    const FUNCTIONS: &str = "functions.txt";

    fn calls(loaded: &Loaded) -> Vec<(String, Option<usize>, Option<String>)> {
        loaded
            .steps
            .iter()
            .map(|s| (s.call.clone(), s.section, s.problem.clone()))
            .collect()
    }

    #[test]
    fn a_saved_session_opens_as_it_was_saved() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        let said = save(dir.path(), Path::new(FUNCTIONS), &saved()).unwrap();
        assert!(said.starts_with("saved 3 functions"), "{said}");
        assert!(said.contains("edited world state (2 facts)"), "{said}");
        assert!(dir.path().join(FUNCTIONS).is_file());
        assert!(!dir.path().join(LEGACY_SEQUENCE_FILE).exists());
        let loaded = load(dir.path(), Path::new(FUNCTIONS), Some(&scene));
        assert!(loaded.problems.is_empty(), "{:?}", loaded.problems);
        assert_eq!(
            calls(&loaded),
            [
                ("pour(butter, frying-pan)".to_string(), Some(1), None),
                ("heat(butter, melt)".to_string(), Some(1), None),
                ("pour(egg, frying-pan)".to_string(), None, None),
            ]
        );
        assert_eq!(loaded.mode, Some(PlanMode::Whole));
        assert_eq!(loaded.world, saved().world);
        assert_eq!(
            (loaded.backend.as_str(), loaded.model.as_str()),
            ("offline", "rules")
        );

        let mut state = AppState::default();
        apply(loaded.clone(), &mut state, false);
        assert_eq!(state.sequence.len(), 3);
        assert_eq!(state.plan.mode, PlanMode::Whole);
        assert_eq!(state.conversion.status, WorkStatus::Done);
        assert!(state.world.edited);
        assert!(state.world.facts.contains("(at frying-pan stove)"));
        assert!(matches!(&state.message, Some((Level::Info, m)) if m.contains(FUNCTIONS)));
        // A kitchen resumed from the journal keeps the journal's world state.
        let mut resumed = AppState::default();
        apply(loaded, &mut resumed, true);
        assert!(!resumed.world.edited && resumed.world.facts.is_empty());
    }

    #[test]
    fn the_sequence_goes_to_the_file_session_toml_names() {
        let dir = tempfile::tempdir().unwrap();
        let named = Path::new("cooking/steps.txt");
        std::fs::create_dir(dir.path().join("cooking")).unwrap();
        save(dir.path(), named, &saved()).unwrap();
        let written = std::fs::read_to_string(dir.path().join(named)).unwrap();
        assert_eq!(written.lines().count(), 3);
        assert!(!dir.path().join(FUNCTIONS).exists());
        let console = std::fs::read_to_string(dir.path().join(CONSOLE_FILE)).unwrap();
        assert!(
            console.contains("the sequence is in cooking/steps.txt"),
            "{console}"
        );
        assert_eq!(load(dir.path(), named, None).steps.len(), 3);
    }

    #[test]
    fn a_legacy_sequence_file_opens_and_the_next_save_moves_it_to_the_functions_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(FUNCTIONS), "pour(butter, frying-pan)\n").unwrap();
        std::fs::write(
            dir.path().join(LEGACY_SEQUENCE_FILE),
            "pour(butter, frying-pan)\nheat(butter, melt)\n",
        )
        .unwrap();
        assert_eq!(load(dir.path(), Path::new(FUNCTIONS), None).steps.len(), 2);
        save(dir.path(), Path::new(FUNCTIONS), &saved()).unwrap();
        assert!(!dir.path().join(LEGACY_SEQUENCE_FILE).exists());
        assert_eq!(load(dir.path(), Path::new(FUNCTIONS), None).steps.len(), 3);
    }

    #[test]
    fn one_bad_line_is_marked_where_it_is_wrong_and_the_good_steps_are_kept() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        let text = "pour(butter, frying-pan)\nsitr-fry(butter, melt, spatula)\n\
                    Then fry the egg.\npour(egg, frying-pan)\n";
        std::fs::write(dir.path().join(FUNCTIONS), text).unwrap();
        let loaded = load(dir.path(), Path::new(FUNCTIONS), Some(&scene));
        assert!(loaded.problems.is_empty(), "{:?}", loaded.problems);
        let steps = calls(&loaded);
        assert_eq!(steps.len(), 3, "{steps:?}");
        assert_eq!(steps[0], ("pour(butter, frying-pan)".into(), None, None));
        assert_eq!(steps[1].0, "sitr-fry(butter, melt, spatula)");
        let problem = steps[1].2.clone().unwrap_or_default();
        assert!(problem.starts_with("functions.txt:2:1: "), "{problem}");
        assert!(problem.contains("stir-fry"), "{problem}");
        assert_eq!(steps[2], ("pour(egg, frying-pan)".into(), None, None));

        let mut state = AppState::default();
        apply(loaded, &mut state, false);
        assert_eq!(state.sequence.len(), 3);
        assert!(state.sequence[1].problem.is_some());
        let Some((Level::Error, message)) = &state.message else {
            panic!("{:?}", state.message);
        };
        assert!(message.contains("functions.txt:2:1"), "{message}");
        assert!(message.contains("step 2 marked"), "{message}");
        assert!(
            state
                .log
                .iter()
                .any(|e| e.text.starts_with("step 2 is marked"))
        );
    }

    #[test]
    fn a_file_without_calls_is_one_problem_not_a_marked_step() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(FUNCTIONS), "Melt the butter.\n").unwrap();
        let loaded = load(dir.path(), Path::new(FUNCTIONS), None);
        assert!(loaded.steps.is_empty());
        assert_eq!(loaded.problems.len(), 1, "{:?}", loaded.problems);
        assert!(loaded.problems[0].starts_with("functions.txt:1:1"));
    }

    #[test]
    fn a_broken_console_file_names_its_line_and_column_and_the_sequence_still_opens() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        save(dir.path(), Path::new(FUNCTIONS), &saved()).unwrap();
        std::fs::write(
            dir.path().join(CONSOLE_FILE),
            "mode = \"whole\"\nmood = \"sunny\"\n",
        )
        .unwrap();
        let loaded = load(dir.path(), Path::new(FUNCTIONS), Some(&scene));
        let problem = loaded.problems.join("\n");
        assert!(problem.contains("console.toml:2:1"), "{problem}");
        assert!(problem.contains("mood"), "{problem}");
        assert_eq!(loaded.steps.len(), 3);
        assert_eq!(loaded.mode, None);
    }
}
