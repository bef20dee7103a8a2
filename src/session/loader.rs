//! Reading a session the way every driver uses it: `session.toml` parsed and validated,
//! then each thing it names resolved and read — the recipe, the scene (a bundled scene or
//! a scene file in the session), the probes — so that the console, the script runner,
//! `session check`, `convert` and `plan` cannot disagree about what a session is.
//!
//! What cannot work is an error naming the file and, for `session.toml`, the field. A
//! probe that is named but not trained yet is not an error (its state is confirmed by
//! eye); a probe file that cannot be read is, because a step waiting on it would wait
//! for a recogniser that never comes.

use std::path::{Path, PathBuf};

use super::directory::{
    RECORDINGS_DIR, SESSION_FILE, SceneRef, Session, SessionConfig, SessionError,
};
use crate::recipe::{Scene, bundled};

/// A scene as a session uses it, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionScene {
    /// Where it was read from.
    pub source: SceneRef,
    /// Whether `--scene` chose it instead of `session.toml`.
    pub overridden: bool,
    /// The parsed scene.
    pub scene: Scene,
}

impl SessionScene {
    /// How the scene is shown to the operator: `butter-sunny-side-up.all-in-kitchen
    /// (bundled)` or the file's path.
    pub fn describe(&self) -> String {
        let what = match &self.source {
            SceneRef::Bundled { recipe, scene } => format!("{recipe}.{scene} (bundled)"),
            SceneRef::File(path) => path.display().to_string(),
        };
        if self.overridden {
            format!("{what}, chosen by --scene")
        } else {
            what
        }
    }

    /// The bundled scene's name (`all-in-kitchen`), or the file's stem.
    pub(crate) fn short_name(&self) -> String {
        match &self.source {
            SceneRef::Bundled { scene, .. } => scene.clone(),
            SceneRef::File(path) => path.file_stem().map_or_else(
                || path.display().to_string(),
                |s| s.to_string_lossy().into_owned(),
            ),
        }
    }
}

/// Whether a `[probes]` entry can be used.
#[derive(Debug, Clone, PartialEq)]
pub enum ProbeStatus {
    /// The file reads as a probe.
    Ready {
        /// The ingredient the probe file names, if any.
        ingredient: Option<String>,
        /// The state it was trained on (`melted-butter`).
        trained_state: String,
    },
    /// No file yet: the state is confirmed by eye until it is trained.
    NotTrained,
    /// The file is there but is not a usable probe.
    Unreadable(String),
}

/// One `[probes]` entry of `session.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeEntry {
    /// The state as the cooking functions name it (`melt`).
    pub state: String,
    /// The file, relative to the session directory.
    pub file: PathBuf,
    /// Whether it can be used.
    pub status: ProbeStatus,
}

impl ProbeEntry {
    /// The problem with an unreadable probe, for the operator: the file, what is wrong,
    /// and what to do.
    pub fn problem(&self) -> Option<String> {
        match &self.status {
            ProbeStatus::Unreadable(reason) => Some(format!(
                "{}: {reason}; the state `{state}` has no recogniser: retrain it \
                 (souschef train), restore the file, or remove `{state}` from [probes] in \
                 {SESSION_FILE} to confirm it by eye",
                self.file.display(),
                state = self.state,
            )),
            _ => None,
        }
    }
}

/// A session directory, read and resolved.
#[derive(Debug, Clone)]
pub struct LoadedSession {
    /// The directory and its configuration.
    pub session: Session,
    /// The session's name: `name` from `session.toml`, else the directory's name.
    pub name: String,
    /// The recipe in plain language.
    pub recipe: String,
    /// The kitchen before cooking.
    pub scene: SessionScene,
    /// The `[probes]` entries, in `session.toml` order.
    pub probes: Vec<ProbeEntry>,
}

/// What stops a session from being opened.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// `session.toml` is missing, unreadable or invalid.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The recipe cannot be read or is empty.
    #[error("{path}: {reason}")]
    Recipe {
        /// The recipe file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// `session.toml`'s `scene` names no scene souschef has.
    #[error("{path}: scene: {reason}")]
    UnknownScene {
        /// The `session.toml` concerned.
        path: PathBuf,
        /// What is wrong and what would work.
        reason: String,
    },
    /// `--scene` names no scene souschef has.
    #[error("--scene {value}: {reason}")]
    UnknownOverride {
        /// The value given.
        value: String,
        /// What is wrong and what would work.
        reason: String,
    },
    /// The scene file cannot be read.
    #[error("{path}: cannot read the scene: {reason}")]
    SceneFile {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The scene file is not a kitchen scene.
    #[error("{message}")]
    SceneSyntax {
        /// The scene file.
        path: PathBuf,
        /// What is wrong, as `FILE:LINE:COLUMN: problem`.
        message: String,
    },
}

impl LoadedSession {
    /// Opens the session in `dir` with the scene of its `session.toml`.
    pub fn load(dir: &Path, read: ProbeReader) -> Result<LoadedSession, LoadError> {
        Self::load_with_scene(dir, None, read)
    }

    /// Opens the session in `dir`; `scene`, when given (the command line's `--scene`),
    /// replaces the scene of `session.toml`: a bundled scene name (`person-set`, or
    /// `RECIPE.SCENE`) or a `.pddl` file, relative to the working directory.
    pub fn load_with_scene(
        dir: &Path,
        scene: Option<&str>,
        read: ProbeReader,
    ) -> Result<LoadedSession, LoadError> {
        let session = Session::open(dir)?;
        Self::resolve(session, scene, read)
    }

    /// Resolves what an open session names.
    pub fn resolve(
        session: Session,
        scene: Option<&str>,
        read: ProbeReader,
    ) -> Result<LoadedSession, LoadError> {
        let recipe = read_recipe(&session)?;
        let scene = match scene {
            Some(value) => override_scene(&session, value)?,
            None => configured_scene(&session)?,
        };
        let probes = probe_entries(&session, read);
        Ok(LoadedSession {
            name: session.name(),
            session,
            recipe,
            scene,
            probes,
        })
    }

    /// The session directory.
    pub fn dir(&self) -> &Path {
        self.session.dir()
    }

    /// The configuration of `session.toml`.
    pub fn config(&self) -> &SessionConfig {
        &self.session.config
    }

    /// The `[probes]` entries whose file cannot be used, each described for the operator.
    pub fn unreadable_probes(&self) -> Vec<String> {
        self.probes.iter().filter_map(ProbeEntry::problem).collect()
    }

    /// Recordings that were never finished (`recordings/*.mcap.partial`), each with what
    /// to do about it.
    pub fn unfinished_recordings(&self) -> Vec<String> {
        unfinished_recordings(&self.session)
    }
}

fn read_recipe(session: &Session) -> Result<String, LoadError> {
    let path = session.recipe_path();
    match std::fs::read_to_string(&path) {
        Ok(text) if text.trim().is_empty() => Err(LoadError::Recipe {
            path,
            reason: "the recipe is empty".into(),
        }),
        Ok(text) => Ok(text),
        Err(err) => Err(LoadError::Recipe {
            reason: format!("cannot read the recipe ({err}); `recipe` in {SESSION_FILE} names it"),
            path,
        }),
    }
}

/// Every bundled scene, as `RECIPE.SCENE`.
pub fn bundled_scene_list() -> String {
    let mut names = Vec::new();
    for recipe in bundled::RECIPES {
        for scene in bundled::SCENE_NAMES {
            names.push(format!("{recipe}.{scene}"));
        }
    }
    names.join(", ")
}

/// Why a bundled scene reference does not resolve, with what would.
fn unknown_bundled(recipe: &str, scene: &str) -> String {
    let known = bundled::SCENE_NAMES.contains(&scene);
    let what = if known {
        format!(
            "no bundled scene `{scene}` for the recipe `{recipe}` (a bare scene name picks the \
             scene of the recipe named by `name`, else by the directory)"
        )
    } else {
        format!(
            "`{scene}` is not a bundled scene ({})",
            bundled::SCENE_NAMES.join(", ")
        )
    };
    format!(
        "{what}; write `RECIPE.SCENE` (one of {}) or a .pddl file in the session directory",
        bundled_scene_list()
    )
}

/// The scene `session.toml` names, read and parsed.
pub(crate) fn configured_scene(session: &Session) -> Result<SessionScene, LoadError> {
    let source = session.scene();
    let scene = match &source {
        SceneRef::Bundled { recipe, scene } => {
            let text =
                bundled::scene_text(recipe, scene).ok_or_else(|| LoadError::UnknownScene {
                    path: session.dir().join(SESSION_FILE),
                    reason: unknown_bundled(recipe, scene),
                })?;
            parse_bundled(text, recipe, scene)?
        }
        SceneRef::File(path) => read_scene_file(path)?,
    };
    Ok(SessionScene {
        source,
        overridden: false,
        scene,
    })
}

fn override_scene(session: &Session, value: &str) -> Result<SessionScene, LoadError> {
    let value = value.trim();
    let as_path = Path::new(value);
    if value.ends_with(".pddl") || as_path.is_file() {
        let scene = read_scene_file(as_path)?;
        return Ok(SessionScene {
            source: SceneRef::File(as_path.to_path_buf()),
            overridden: true,
            scene,
        });
    }
    let (recipe, scene) = match value.split_once('.') {
        Some((recipe, scene)) => (recipe.to_string(), scene.to_string()),
        None => (session.name(), value.to_string()),
    };
    let text = bundled::scene_text(&recipe, &scene).ok_or_else(|| LoadError::UnknownOverride {
        value: value.to_string(),
        reason: unknown_bundled(&recipe, &scene),
    })?;
    Ok(SessionScene {
        scene: parse_bundled(text, &recipe, &scene)?,
        source: SceneRef::Bundled { recipe, scene },
        overridden: true,
    })
}

fn parse_bundled(text: &str, recipe: &str, scene: &str) -> Result<Scene, LoadError> {
    let file = bundled::scene_file_name(recipe, scene);
    Scene::parse(text, &file).map_err(|err| LoadError::SceneSyntax {
        path: PathBuf::from(&file),
        message: err.to_string(),
    })
}

fn read_scene_file(path: &Path) -> Result<Scene, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|err| LoadError::SceneFile {
        path: path.to_path_buf(),
        reason: err.to_string(),
    })?;
    Scene::parse(&text, &path.display().to_string()).map_err(|err| LoadError::SceneSyntax {
        path: path.to_path_buf(),
        message: err.to_string(),
    })
}

/// Reads a probe file far enough to say whether the console can use it. The file's
/// format is the recogniser's, so the layer that has it gives the reader
/// (`vision::probe_check::probe_status`); this layer only lists the entries.
pub type ProbeReader = fn(&Path) -> ProbeStatus;

/// Each `[probes]` entry, its file read by `read`.
pub fn probe_entries(session: &Session, read: ProbeReader) -> Vec<ProbeEntry> {
    session
        .config
        .probes
        .iter()
        .map(|(state, file)| ProbeEntry {
            state: state.clone(),
            file: file.clone(),
            status: read(&session.dir().join(file)),
        })
        .collect()
}

/// `recordings/*.mcap.partial` of a session, each described with what to do.
pub fn unfinished_recordings(session: &Session) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(session.recordings_dir()) else {
        return Vec::new();
    };
    let mut partial: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".mcap.partial"))
        .collect();
    partial.sort();
    partial
        .iter()
        .map(|path| {
            let file = path.file_name().unwrap_or_default().to_string_lossy();
            let finished = file.trim_end_matches(".partial");
            let frames = super::recording::RecordingReader::open(path).map(|reader| {
                let seconds = match (reader.start_ns(), reader.end_ns()) {
                    (Some(a), Some(b)) => b.saturating_sub(a) as f64 / 1e9,
                    _ => 0.0,
                };
                (reader.message_count(), seconds)
            });
            let what_to_do = match frames {
                Ok((count, seconds)) if count > 0 => format!(
                    "{count} frame(s), {seconds:.1} s readable); souschef was ending or crashed \
                     while it recorded. Unless souschef is running on this session now, keep \
                     it with `mv {RECORDINGS_DIR}/{file} {RECORDINGS_DIR}/{finished}` (a \
                     cut-short recording is read up to its last whole record) or delete it"
                ),
                Ok(_) => "no frame in it can be read); souschef was ending or crashed while \
                          it recorded. Unless souschef is running on this session now, delete it"
                    .to_string(),
                Err(err) => format!(
                    "it cannot be read: {err}); unless souschef is running on this session \
                     now, delete it"
                ),
            };
            format!("{RECORDINGS_DIR}/{file}: a recording that was never finished ({what_to_do}")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::probe_check::probe_status;

    fn bundled_session() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up")
    }

    /// A copy of the bundled session's configuration and recipe under `name`.
    fn copy_as(root: &Path, name: &str) -> PathBuf {
        let dir = root.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        for file in ["recipe.md", "session.toml"] {
            std::fs::copy(bundled_session().join(file), dir.join(file)).unwrap();
        }
        dir
    }

    fn set(dir: &Path, from: &str, to: &str) {
        let path = dir.join(SESSION_FILE);
        let text = std::fs::read_to_string(&path).unwrap().replace(from, to);
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn a_copy_under_another_name_reads_the_name_and_scene_of_its_session_toml() {
        let root = tempfile::tempdir().unwrap();
        let dir = copy_as(root.path(), "s1");
        let loaded = LoadedSession::load(&dir, probe_status).unwrap();
        assert_eq!(loaded.name, "butter-sunny-side-up");
        assert_eq!(
            loaded.scene.scene.name,
            "butter-sunny-side-up-all-in-kitchen"
        );
        assert_eq!(
            loaded.scene.describe(),
            "butter-sunny-side-up.all-in-kitchen (bundled)"
        );
        assert!(loaded.recipe.contains("butter"));
        assert_eq!(loaded.config().views.len(), 2);
        // Not trained yet is no error: those states are confirmed by eye.
        assert!(
            loaded
                .probes
                .iter()
                .all(|p| p.status == ProbeStatus::NotTrained)
        );
        assert!(loaded.unreadable_probes().is_empty());

        let chosen =
            LoadedSession::load_with_scene(&dir, Some("person-set"), probe_status).unwrap();
        assert_eq!(chosen.scene.scene.name, "butter-sunny-side-up-person-set");
        assert!(chosen.scene.overridden);
        let other =
            LoadedSession::load_with_scene(&dir, Some("poached-egg.all-in-kitchen"), probe_status)
                .unwrap();
        assert_eq!(other.scene.scene.name, "poached-egg-all-in-kitchen");
    }

    #[test]
    fn what_cannot_be_opened_names_the_file_and_the_field() {
        let root = tempfile::tempdir().unwrap();
        let dir = copy_as(root.path(), "s1");
        let err = LoadedSession::load_with_scene(&dir, Some("garden"), probe_status).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("--scene garden: `garden` is not a bundled scene"),
            "{err}"
        );

        set(
            &dir,
            "name = \"butter-sunny-side-up\"",
            "name = \"omelette\"",
        );
        let err = LoadedSession::load(&dir, probe_status)
            .unwrap_err()
            .to_string();
        let toml = dir.join(SESSION_FILE).display().to_string();
        assert!(
            err.starts_with(&format!(
                "{toml}: scene: no bundled scene `all-in-kitchen` for the recipe `omelette`"
            )),
            "{err}"
        );
        assert!(err.contains("butter-sunny-side-up.all-in-kitchen"), "{err}");

        set(
            &dir,
            "scene = \"all-in-kitchen\"",
            "scene = \"kitchen.pddl\"",
        );
        let err = LoadedSession::load(&dir, probe_status)
            .unwrap_err()
            .to_string();
        assert!(err.contains("kitchen.pddl: cannot read the scene"), "{err}");
        std::fs::write(
            dir.join("kitchen.pddl"),
            "(define (problem k) (:domain bakery))",
        )
        .unwrap();
        let err = LoadedSession::load(&dir, probe_status)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("kitchen.pddl:1:21: scene is for domain `bakery`"),
            "{err}"
        );

        std::fs::write(dir.join("recipe.md"), " \n").unwrap();
        let err = LoadedSession::load(&dir, probe_status)
            .unwrap_err()
            .to_string();
        assert!(err.ends_with("recipe.md: the recipe is empty"), "{err}");
    }

    #[test]
    fn an_unreadable_probe_is_told_apart_from_one_not_trained_yet() {
        let root = tempfile::tempdir().unwrap();
        let dir = copy_as(root.path(), "s1");
        std::fs::create_dir_all(dir.join("probes")).unwrap();
        std::fs::write(
            dir.join("probes/melted-butter.json"),
            "{\"not\": \"a probe\"",
        )
        .unwrap();
        std::fs::copy(
            bundled_session().join("probes/cooked-egg.json"),
            dir.join("probes/cooked-egg.json"),
        )
        .unwrap();
        let loaded = LoadedSession::load(&dir, probe_status).unwrap();
        let status: Vec<(&str, &ProbeStatus)> = loaded
            .probes
            .iter()
            .map(|p| (p.state.as_str(), &p.status))
            .collect();
        assert_eq!(
            status[0],
            (
                "cooked-egg",
                &ProbeStatus::Ready {
                    ingredient: Some("egg".into()),
                    trained_state: "cooked-egg".into()
                }
            )
        );
        assert_eq!(
            loaded.unreadable_probes(),
            [
                "probes/melted-butter.json: not a probe file: EOF while parsing an object at line 1 \
              column 17; the state `melt` has no recogniser: retrain it (souschef train), \
              restore the file, or remove `melt` from [probes] in session.toml to confirm it \
              by eye"
            ]
        );
        // Valid JSON that is no probe is no better.
        std::fs::write(
            dir.join("probes/melted-butter.json"),
            "{\"not\": \"a probe\"}",
        )
        .unwrap();
        let problems = LoadedSession::load(&dir, probe_status)
            .unwrap()
            .unreadable_probes();
        assert!(
            problems[0].contains("not a probe file: missing field"),
            "{problems:?}"
        );
    }
}
