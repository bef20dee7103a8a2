//! What the console saves in a session directory and reads back when the session opens:
//! the edited function sequence in `sequence.txt` (one call per line, as the recipe
//! reader reads it), and in `console.toml` the planning mode, the backend and model of
//! the conversion, the recipe section of each call, and the world state when the
//! operator edited it. Both are written atomically.
//!
//! A `sequence.txt` edited by hand into something the reader refuses is reported with
//! file:line:column, the session opens with its converted sequence (`functions.txt`)
//! instead, and the refused file is kept as `sequence.rejected.txt` before a save
//! replaces it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::command::PlanMode;
use super::effect::SavedSession;
use crate::recipe::{self, Scene};

/// The edited sequence, in the session directory.
pub const SEQUENCE_FILE: &str = "sequence.txt";
/// A saved sequence that could not be read, kept before a save replaces it.
pub const REJECTED_FILE: &str = "sequence.rejected.txt";
/// The console's other saved settings, in the session directory.
pub const CONSOLE_FILE: &str = "console.toml";
/// The converted sequence the session falls back to.
pub const CONVERTED_FILE: &str = "functions.txt";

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
    /// The sequence file has calls the recipe reader refuses (each error carries its
    /// file:line:column).
    #[error("{}", .errors.join("; "))]
    Sequence {
        /// The reader's errors.
        errors: Vec<String>,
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
    /// The calls with their recipe sections; empty when nothing was saved.
    pub calls: Vec<(String, Option<usize>)>,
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

/// Writes the console's files; returns what the status bar says.
pub fn save(dir: &Path, saved: &SavedSession, scene: Option<&Scene>) -> Result<String, SavedError> {
    let sequence_path = dir.join(SEQUENCE_FILE);
    // A hand-edited file that does not read is kept, not overwritten.
    if let Ok(text) = std::fs::read_to_string(&sequence_path)
        && read_sequence(&text, &sequence_path, scene).is_err()
    {
        let rejected = dir.join(REJECTED_FILE);
        super::services::write_atomically(&rejected, text.as_bytes()).map_err(io(&rejected))?;
    }
    let text: String = saved.calls.iter().map(|c| format!("{c}\n")).collect();
    super::services::write_atomically(&sequence_path, text.as_bytes())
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
    let toml =
        format!("# The console's saved settings; the sequence is in {SEQUENCE_FILE}.\n{toml}");
    super::services::write_atomically(&console_path, toml.as_bytes()).map_err(io(&console_path))?;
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

/// Reads a sequence file's calls, or every error with its file:line:column.
fn read_sequence(
    text: &str,
    path: &Path,
    scene: Option<&Scene>,
) -> Result<Vec<String>, SavedError> {
    let report = recipe::analyse_sequence(text, &path.display().to_string(), scene);
    if report.errors.is_empty() {
        Ok(report
            .sequence
            .calls
            .iter()
            .map(ToString::to_string)
            .collect())
    } else {
        Err(SavedError::Sequence {
            errors: report.errors.iter().map(ToString::to_string).collect(),
        })
    }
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

/// Reads what the session saved: the edited sequence (else, when it cannot be read,
/// the converted one) and the console's settings. Never fails: problems are listed
/// for the log and whatever could be read is used.
pub fn load(dir: &Path, scene: Option<&Scene>) -> Loaded {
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
    let sequence_path = dir.join(SEQUENCE_FILE);
    let mut from_saved = false;
    let calls = match std::fs::read_to_string(&sequence_path) {
        Ok(text) => match read_sequence(&text, &sequence_path, scene) {
            Ok(calls) => {
                from_saved = true;
                loaded.source = Some(sequence_path.clone());
                Some(calls)
            }
            Err(e) => {
                loaded.problems.push(e.to_string());
                fall_back(dir, scene, &mut loaded)
            }
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => {
            loaded.problems.push(io(&sequence_path)(e).to_string());
            fall_back(dir, scene, &mut loaded)
        }
    };
    if let Some(calls) = calls {
        let sections: Vec<usize> = console
            .as_ref()
            .filter(|_| from_saved)
            .map(|c| c.sections.clone())
            .filter(|s| s.len() == calls.len())
            .unwrap_or_default();
        loaded.calls = calls
            .into_iter()
            .enumerate()
            .map(|(i, c)| (c, sections.get(i).copied().filter(|s| *s > 0)))
            .collect();
    }
    if let Some(console) = console {
        loaded.mode = Some(console.mode);
        loaded.world = console.world;
        if from_saved {
            loaded.backend = console.backend;
            loaded.model = console.model;
        }
    }
    loaded
}

/// The converted sequence, when the saved one cannot be read.
fn fall_back(dir: &Path, scene: Option<&Scene>, loaded: &mut Loaded) -> Option<Vec<String>> {
    let path = dir.join(CONVERTED_FILE);
    let text = std::fs::read_to_string(&path).ok()?;
    match read_sequence(&text, &path, scene) {
        Ok(calls) => {
            loaded.source = Some(path);
            Some(calls)
        }
        Err(e) => {
            loaded.problems.push(e.to_string());
            None
        }
    }
}

/// Opens the console on what was saved: the sequence (ready to plan), the planning
/// mode, and, unless the kitchen resumed from the journal (`resumed`), the edited world
/// state. Problems go to the log and the status bar.
pub fn apply(loaded: Loaded, state: &mut super::state::AppState, resumed: bool) {
    use super::state::{Level, LogEntry, SequenceStep, WorkStatus};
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
    let n = loaded.calls.len();
    if n > 0 {
        state.sequence = loaded
            .calls
            .into_iter()
            .map(|(call, section)| SequenceStep {
                call,
                section,
                problem: None,
            })
            .collect();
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
    let message = match (loaded.problems.first(), source) {
        (Some(problem), Some(source)) => Some((
            Level::Error,
            format!(
                "{problem}; opened the {n} functions of {source} instead (the log lists every problem)"
            ),
        )),
        (Some(problem), None) => Some((
            Level::Error,
            format!("{problem}; press c to convert the recipe"),
        )),
        (None, Some(source)) => Some((
            Level::Info,
            format!(
                "opened the saved sequence ({n} functions, {}) from {source}: p plans it",
                state.plan.mode.name()
            ),
        )),
        (None, None) => None,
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

    #[test]
    fn a_saved_session_opens_as_it_was_saved() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        let said = save(dir.path(), &saved(), Some(&scene)).unwrap();
        assert!(said.starts_with("saved 3 functions"), "{said}");
        assert!(said.contains("edited world state (2 facts)"), "{said}");
        let loaded = load(dir.path(), Some(&scene));
        assert!(loaded.problems.is_empty(), "{:?}", loaded.problems);
        assert_eq!(
            loaded.calls,
            [
                ("pour(butter, frying-pan)".to_string(), Some(1)),
                ("heat(butter, melt)".to_string(), Some(1)),
                ("pour(egg, frying-pan)".to_string(), None),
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
        assert!(matches!(&state.message, Some((Level::Info, m)) if m.contains("sequence.txt")));
        // A kitchen resumed from the journal keeps the journal's world state.
        let mut resumed = AppState::default();
        apply(loaded, &mut resumed, true);
        assert!(!resumed.world.edited && resumed.world.facts.is_empty());
    }

    #[test]
    fn a_wrongly_edited_sequence_is_reported_where_it_is_wrong_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        std::fs::write(
            dir.path().join(CONVERTED_FILE),
            "pour(butter, frying-pan)\nheat(butter, melt)\n",
        )
        .unwrap();
        let broken = "pour(butter, frying-pan)\nsitr-fry(butter, melt, spatula)\n";
        std::fs::write(dir.path().join(SEQUENCE_FILE), broken).unwrap();
        let loaded = load(dir.path(), Some(&scene));
        let problem = loaded.problems.join("\n");
        assert!(problem.contains("sequence.txt:2:1"), "{problem}");
        assert!(problem.contains("stir-fry"), "{problem}");
        // The converted sequence opens instead.
        assert_eq!(loaded.calls.len(), 2);
        assert!(loaded.source.as_ref().unwrap().ends_with(CONVERTED_FILE));
        let mut state = AppState::default();
        apply(loaded, &mut state, false);
        assert!(
            matches!(&state.message, Some((Level::Error, m)) if m.contains("functions.txt instead")),
            "{:?}",
            state.message
        );
        assert!(
            state
                .log
                .iter()
                .any(|e| e.text.contains("sequence.txt:2:1"))
        );
        // The broken file is not lost when a save replaces it.
        save(dir.path(), &saved(), Some(&scene)).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.path().join(REJECTED_FILE)).unwrap(),
            broken
        );
        assert!(load(dir.path(), Some(&scene)).problems.is_empty());
    }

    #[test]
    fn a_broken_console_file_names_its_line_and_column_and_the_sequence_still_opens() {
        let dir = tempfile::tempdir().unwrap();
        let scene = scene();
        save(dir.path(), &saved(), Some(&scene)).unwrap();
        std::fs::write(
            dir.path().join(CONSOLE_FILE),
            "mode = \"whole\"\nmood = \"sunny\"\n",
        )
        .unwrap();
        let loaded = load(dir.path(), Some(&scene));
        let problem = loaded.problems.join("\n");
        assert!(problem.contains("console.toml:2:1"), "{problem}");
        assert!(problem.contains("mood"), "{problem}");
        assert_eq!(loaded.calls.len(), 3);
        assert_eq!(loaded.mode, None);
    }
}
