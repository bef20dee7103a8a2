//! The session directory and its `session.toml`.
//!
//! ```text
//! sessions/NAME/
//!   session.toml      recipe file, scene, conversion backend, encoder, camera views with
//!                     their gazing areas, probes per state
//!   recipe.md         the recipe in plain language
//!   functions.txt     its conversion into cooking functions
//!   plan.json         the current plan
//!   journal.jsonl     everything that happened (see `journal`)
//!   recordings/*.mcap camera timelines
//!   labels.toml       state-change labels (see `labels`)
//!   probes/*.json     trained food-state probes
//!   llm/              the conversion cache
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::journal;
use super::labels::{LabelError, LabelSet};
use super::recording::RecordingReader;

/// File name of a session's configuration.
pub const SESSION_FILE: &str = "session.toml";
/// File name of the journal.
pub const JOURNAL_FILE: &str = "journal.jsonl";
/// File name of the labels.
pub const LABELS_FILE: &str = "labels.toml";
/// File name of the current plan.
pub(crate) const PLAN_FILE: &str = "plan.json";
/// Directory of the recordings.
pub(crate) const RECORDINGS_DIR: &str = "recordings";
/// Directory of the probes.
pub const PROBES_DIR: &str = "probes";
/// Directory of the conversion cache.
pub const LLM_DIR: &str = "llm";

/// Conversion backends souschef knows.
pub(crate) const BACKENDS: &[&str] = &["offline", "openai", "anthropic", "gemini"];

/// How the recipe is converted into cooking functions.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConversionConfig {
    /// Backend name: `offline`, `openai`, `anthropic` or `gemini`.
    #[serde(default = "default_backend")]
    pub backend: String,
    /// Model name for a hosted backend.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
}

impl Default for ConversionConfig {
    fn default() -> Self {
        Self {
            backend: default_backend(),
            model: None,
        }
    }
}

fn default_backend() -> String {
    "offline".into()
}

/// Robot backends souschef knows.
pub(crate) const ROBOT_BACKENDS: &[&str] = &["sim", "rosbridge"];

/// Which robot runs the approved actions: the simulated kitchen, or a real robot
/// reached through its rosbridge server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// `sim` (the simulated kitchen) or `rosbridge`.
    #[serde(default = "default_robot_backend")]
    pub backend: String,
    /// The rosbridge server, `ws://host:9090`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub url: Option<String>,
    /// How actions reach a rosbridge robot (default: the `/souschef/execute` action).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<CommandChannel>,
}

/// How actions reach the robot.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum CommandChannel {
    /// A ROS action server (`send_action_goal`); the goal is
    /// `{action, arguments, open_ended}`.
    Action { name: String, action_type: String },
    /// A ROS service (`call_service`) with the same request fields; open-ended actions
    /// are confirmed started, then ended by a second call whose `action` is `finish`.
    Service { name: String },
    /// `std_msgs/String` JSON commands on `command_topic`; the robot answers on
    /// `status_topic` with `{id, status: progress|done|failed|stopped, progress, message}`.
    Topic {
        command_topic: String,
        status_topic: String,
    },
}

impl Default for CommandChannel {
    /// The `/souschef/execute` action server, the channel a robot integration is
    /// expected to offer unless its configuration names another.
    fn default() -> Self {
        CommandChannel::Action {
            name: "/souschef/execute".into(),
            action_type: "souschef_msgs/action/Execute".into(),
        }
    }
}

/// True for an address the client can connect to (`ws://` or `wss://`).
pub(crate) fn is_websocket_url(url: &str) -> bool {
    url.starts_with("ws://") || url.starts_with("wss://")
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            backend: default_robot_backend(),
            url: None,
            command: None,
        }
    }
}

fn default_robot_backend() -> String {
    "sim".into()
}

/// Which encoder to use, as written on the command line and in `session.toml`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EncoderSpec {
    /// The built-in colour and texture feature extractor.
    Builtin,
    /// Ten plain colour and texture statistics, the baseline the others are measured
    /// against.
    ColourStats,
    /// A CLIP image tower in ONNX: a file path or the name of a fetched model.
    Clip(String),
}

impl FromStr for EncoderSpec {
    type Err = EncoderSpecError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "builtin" => return Ok(EncoderSpec::Builtin),
            "colour-stats" => return Ok(EncoderSpec::ColourStats),
            _ => {}
        }
        match s.strip_prefix("clip:") {
            Some(rest) if !rest.is_empty() => Ok(EncoderSpec::Clip(rest.to_string())),
            _ => Err(EncoderSpecError {
                spec: s.to_string(),
                reason: "expected `builtin`, `colour-stats` or `clip:PATH` (an ONNX file or a \
                         fetched model's name)"
                    .into(),
            }),
        }
    }
}

impl fmt::Display for EncoderSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncoderSpec::Builtin => f.write_str("builtin"),
            EncoderSpec::ColourStats => f.write_str("colour-stats"),
            EncoderSpec::Clip(p) => write!(f, "clip:{p}"),
        }
    }
}

/// An encoder specification that is neither `builtin` nor `clip:PATH`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("encoder `{spec}`: {reason}")]
pub struct EncoderSpecError {
    /// The specification as given.
    pub spec: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A rectangle in image pixels (`[x0, y0, x1, y1]`, end exclusive) with an optional
/// polygon mask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GazeRegion {
    /// `[x0, y0, x1, y1]` in pixels, end exclusive.
    pub rect: [u32; 4],
    /// Polygon vertices `[x, y]` in image pixels; pixels outside are ignored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Vec<[f32; 2]>>,
}

/// One camera view of one vessel, with its gazing areas.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewConfig {
    /// Name of the view (`pan`, `pot`).
    pub name: String,
    /// The vessel it shows (a PDDL object such as `frying-pan`).
    pub vessel: String,
    /// Camera topic in recordings and on the robot.
    pub topic: String,
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// The vessel's contents only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub content: Option<GazeRegion>,
    /// The whole vessel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub entire: Option<GazeRegion>,
}

/// The contents of `session.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// Session name (defaults to the directory name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The recipe, relative to the session directory.
    #[serde(default = "default_recipe")]
    pub recipe: PathBuf,
    /// The cooking functions, relative to the session directory.
    #[serde(default = "default_functions")]
    pub functions: PathBuf,
    /// The kitchen before cooking: a bundled scene (`all-in-kitchen`, or `RECIPE.SCENE`
    /// for another recipe's), or a `.pddl` file relative to the session directory.
    pub scene: String,
    /// Image encoder: `builtin` or `clip:PATH`.
    #[serde(default = "default_encoder")]
    pub encoder: String,
    /// Recipe conversion.
    #[serde(default)]
    pub conversion: ConversionConfig,
    /// Camera views with their gazing areas.
    #[serde(default, rename = "view", skip_serializing_if = "Vec::is_empty")]
    pub views: Vec<ViewConfig>,
    /// Trained probe per food state (`melt = "probes/melt.json"`), relative paths.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub probes: BTreeMap<String, PathBuf>,
    /// The robot (default: the simulated kitchen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotConfig>,
}

fn default_recipe() -> PathBuf {
    PathBuf::from("recipe.md")
}

fn default_functions() -> PathBuf {
    PathBuf::from("functions.txt")
}

fn default_encoder() -> String {
    "builtin".into()
}

/// Where a session's scene comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SceneRef {
    /// A scene shipped with souschef: `pddl/kitchen/scenes/RECIPE.SCENE.pddl`.
    Bundled {
        /// The recipe the scene was written for.
        recipe: String,
        /// The scene's name (`all-in-kitchen`, `person-set`).
        scene: String,
    },
    /// A PDDL file in or relative to the session directory.
    File(PathBuf),
}

/// A problem with a session directory.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A file or directory could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The directory has no `session.toml`.
    #[error("{dir}: not a session directory (no {SESSION_FILE})")]
    NotASession {
        /// Directory given.
        dir: PathBuf,
    },
    /// `session.toml` is not valid TOML or has a field of the wrong type or name.
    #[error("{path}: {message}")]
    Syntax {
        /// File concerned.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A field holds an impossible value.
    #[error("{path}: {field}: {reason}")]
    Field {
        /// File concerned.
        path: PathBuf,
        /// The field, as a TOML path (`view[1].content.rect`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Creating a session where one already exists.
    #[error("{dir}: already exists")]
    Exists {
        /// Directory given.
        dir: PathBuf,
    },
}

/// How serious a finding of [`Session::check`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Something is not there yet (not converted, not trained, not recorded).
    Warning,
    /// Something is broken or contradicts another file.
    Error,
}

/// One thing `session check` reports.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Finding {
    /// How serious it is.
    pub severity: Severity,
    /// The file concerned, relative to the session directory.
    pub file: String,
    /// What is missing or inconsistent.
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let level = match self.severity {
            Severity::Warning => "warning",
            Severity::Error => "error",
        };
        write!(f, "{level}: {}: {}", self.file, self.message)
    }
}

/// An open session directory.
#[derive(Debug, Clone)]
pub struct Session {
    dir: PathBuf,
    /// Its configuration.
    pub config: SessionConfig,
}

impl Session {
    /// Opens a session directory, reading and checking `session.toml`.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self, SessionError> {
        let dir = dir.as_ref().to_path_buf();
        let path = dir.join(SESSION_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => {
                return Err(SessionError::NotASession { dir });
            }
            Err(source) => return Err(SessionError::Io { path, source }),
        };
        let config = SessionConfig::parse(&text, &path)?;
        Ok(Self { dir, config })
    }

    /// A directory without `session.toml` seen as a session with `config` (a scratch
    /// directory holding a recipe); nothing is written.
    pub(crate) fn unconfigured(dir: impl AsRef<Path>, config: SessionConfig) -> Self {
        Self {
            dir: dir.as_ref().to_path_buf(),
            config,
        }
    }

    /// Creates a session directory with its configuration, the recipe text, an empty
    /// journal and labels file, and the recordings, probes and cache directories.
    pub fn create(
        dir: impl AsRef<Path>,
        config: SessionConfig,
        recipe_text: &str,
    ) -> Result<Self, SessionError> {
        let dir = dir.as_ref().to_path_buf();
        if dir.join(SESSION_FILE).exists() {
            return Err(SessionError::Exists { dir });
        }
        let path = dir.join(SESSION_FILE);
        config.validate(&path)?;
        let io = |path: PathBuf| move |source| SessionError::Io { path, source };
        for sub in [RECORDINGS_DIR, PROBES_DIR, LLM_DIR] {
            std::fs::create_dir_all(dir.join(sub)).map_err(io(dir.join(sub)))?;
        }
        let session = Self { dir, config };
        let write = |path: PathBuf, bytes: &[u8]| {
            super::fs::write_atomic(&path, bytes).map_err(io(path.clone()))
        };
        write(session.recipe_path(), recipe_text.as_bytes())?;
        write(
            session.labels_path(),
            LabelSet::default().to_toml().unwrap_or_default().as_bytes(),
        )?;
        write(session.journal_path(), b"")?;
        write(path, session.config.to_toml().as_bytes())?;
        Ok(session)
    }

    /// The session directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The session's name: `name` from the file, else the directory name.
    pub fn name(&self) -> String {
        self.config.name.clone().unwrap_or_else(|| {
            self.dir
                .canonicalize()
                .unwrap_or_else(|_| self.dir.clone())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
    }

    /// Path of the recipe.
    pub(crate) fn recipe_path(&self) -> PathBuf {
        self.dir.join(&self.config.recipe)
    }

    /// Path of the cooking functions.
    pub(crate) fn functions_path(&self) -> PathBuf {
        self.dir.join(&self.config.functions)
    }

    /// Path of the current plan.
    pub(crate) fn plan_path(&self) -> PathBuf {
        self.dir.join(PLAN_FILE)
    }

    /// Path of the journal.
    pub fn journal_path(&self) -> PathBuf {
        self.dir.join(JOURNAL_FILE)
    }

    /// Path of the labels.
    pub fn labels_path(&self) -> PathBuf {
        self.dir.join(LABELS_FILE)
    }

    /// Directory of the recordings.
    pub(crate) fn recordings_dir(&self) -> PathBuf {
        self.dir.join(RECORDINGS_DIR)
    }

    /// Directory of the probes.
    pub(crate) fn probes_dir(&self) -> PathBuf {
        self.dir.join(PROBES_DIR)
    }

    /// Directory of the conversion cache.
    pub fn llm_dir(&self) -> PathBuf {
        self.dir.join(LLM_DIR)
    }

    /// Where the scene comes from.
    pub fn scene(&self) -> SceneRef {
        let scene = self.config.scene.trim();
        if scene.ends_with(".pddl") {
            return SceneRef::File(self.dir.join(scene));
        }
        match scene.split_once('.') {
            Some((recipe, name)) => SceneRef::Bundled {
                recipe: recipe.to_string(),
                scene: name.to_string(),
            },
            None => SceneRef::Bundled {
                recipe: self.name(),
                scene: scene.to_string(),
            },
        }
    }

    /// The view of a vessel, if configured.
    pub fn view_of(&self, vessel: &str) -> Option<&ViewConfig> {
        self.config.views.iter().find(|v| v.vessel == vessel)
    }

    /// The recordings, sorted by file name.
    pub fn recordings(&self) -> Result<Vec<PathBuf>, SessionError> {
        let dir = self.recordings_dir();
        let entries = match std::fs::read_dir(&dir) {
            Ok(entries) => entries,
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => return Err(SessionError::Io { path: dir, source }),
        };
        let mut out: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
            .collect();
        out.sort();
        Ok(out)
    }

    /// The name a label uses for a recording of this session (`recordings/NAME.mcap`).
    pub(crate) fn recording_name(&self, recording: &Path) -> String {
        let file = recording
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        format!("{RECORDINGS_DIR}/{}", file.unwrap_or_default())
    }

    /// The labels.
    pub fn labels(&self) -> Result<LabelSet, LabelError> {
        LabelSet::load(&self.labels_path())
    }

    /// Reports what is missing or inconsistent in the directory: everything that would
    /// stop `souschef run` from opening it or make a run go wrong is an error. Reads
    /// everything, changes nothing.
    pub fn check(&self, read: super::loader::ProbeReader) -> Vec<Finding> {
        let mut findings = Findings::default();
        self.check_texts(&mut findings);
        self.check_scene(&mut findings);
        self.check_plan_and_journal(&mut findings);
        let spans = self.check_recordings(&mut findings);
        self.check_labels(&mut findings, &spans);
        self.check_probes(&mut findings, read);
        for dir in [RECORDINGS_DIR, PROBES_DIR, LLM_DIR] {
            if !self.dir.join(dir).is_dir() {
                findings.warning(dir, "missing directory (created when first needed)");
            }
        }
        findings.0
    }

    fn check_texts(&self, findings: &mut Findings) {
        let recipe = self.config.recipe.display().to_string();
        match std::fs::read_to_string(self.recipe_path()) {
            Ok(text) if text.trim().is_empty() => findings.error(&recipe, "the recipe is empty"),
            Ok(_) => {}
            Err(err) => findings.error(&recipe, format!("cannot read the recipe: {err}")),
        }
        let functions = self.config.functions.display().to_string();
        match std::fs::read_to_string(self.functions_path()) {
            Ok(text) if text.trim().is_empty() => {
                findings.warning(&functions, "empty: the recipe is not converted yet")
            }
            Ok(_) => {}
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => findings.warning(
                &functions,
                "missing: the recipe is not converted yet (souschef convert)",
            ),
            Err(err) => findings.error(&functions, format!("cannot read: {err}")),
        }
    }

    fn check_scene(&self, findings: &mut Findings) {
        use super::loader::LoadError;
        let Err(err) = super::loader::configured_scene(self) else {
            return;
        };
        let (file, message) = match &err {
            LoadError::SceneFile { path, reason } => (
                self.relative(path),
                format!("cannot read the scene: {reason}"),
            ),
            // `FILE:LINE:COLUMN: problem` becomes `LINE:COLUMN: problem` under FILE.
            LoadError::SceneSyntax { path, message } => {
                let prefix = format!("{}:", path.display());
                let at = message.strip_prefix(&prefix).unwrap_or(message);
                (self.relative(path), at.to_string())
            }
            other => (
                SESSION_FILE.to_string(),
                strip_file(&other.to_string(), SESSION_FILE, &self.dir),
            ),
        };
        findings.error(&file, message);
    }

    /// `path` relative to the session directory when it lies inside it.
    fn relative(&self, path: &Path) -> String {
        path.strip_prefix(&self.dir)
            .unwrap_or(path)
            .display()
            .to_string()
    }

    fn check_plan_and_journal(&self, findings: &mut Findings) {
        match std::fs::read(self.plan_path()) {
            Ok(bytes) => {
                if let Err(err) = serde_json::from_slice::<serde_json::Value>(&bytes) {
                    findings.error(PLAN_FILE, format!("not valid JSON: {err}"));
                }
            }
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => {}
            Err(err) => findings.error(PLAN_FILE, format!("cannot read: {err}")),
        }
        if !self.journal_path().exists() {
            findings.warning(JOURNAL_FILE, "missing: created when the session is opened");
            return;
        }
        match journal::replay(&self.journal_path()) {
            Ok(replay) => {
                for problem in &replay.problems {
                    let lost = if problem.loses_events() {
                        ", so the kitchen state after it cannot be trusted on resume"
                    } else {
                        ""
                    };
                    findings.error(JOURNAL_FILE, format!("{problem}{lost}"));
                }
                if let Some(torn) = &replay.torn_tail {
                    findings.warning(
                        JOURNAL_FILE,
                        format!(
                            "line {} (byte {}) was torn by a crash; it is set aside when the \
                             session is next opened",
                            torn.line, torn.offset
                        ),
                    );
                }
            }
            Err(err) => findings.error(JOURNAL_FILE, err.to_string()),
        }
    }

    fn check_recordings(&self, findings: &mut Findings) -> BTreeMap<String, RecordingSpan> {
        let mut spans = BTreeMap::new();
        for unfinished in super::loader::unfinished_recordings(self) {
            let (file, message) = unfinished
                .split_once(": ")
                .unwrap_or((RECORDINGS_DIR, unfinished.as_str()));
            findings.error(file, message);
        }
        let recordings = match self.recordings() {
            Ok(recordings) => recordings,
            Err(err) => {
                findings.error(RECORDINGS_DIR, err.to_string());
                return spans;
            }
        };
        for path in recordings {
            let name = self.recording_name(&path);
            let reader = match RecordingReader::open(&path) {
                Ok(reader) => reader,
                Err(err) => {
                    findings.error(&name, err.to_string());
                    continue;
                }
            };
            for warning in reader.warnings() {
                findings.error(&name, warning.to_string());
            }
            let topics: BTreeSet<String> = reader.topics().into_iter().map(|t| t.name).collect();
            for view in &self.config.views {
                if !topics.contains(&view.topic) {
                    findings.warning(
                        &name,
                        format!("no frames of view `{}` (topic {})", view.name, view.topic),
                    );
                }
            }
            let span = RecordingSpan {
                start_ns: reader.start_ns(),
                end_ns: reader.end_ns(),
                topics,
            };
            spans.insert(name, span);
        }
        spans
    }

    fn check_labels(&self, findings: &mut Findings, spans: &BTreeMap<String, RecordingSpan>) {
        let labels = match self.labels() {
            Ok(labels) => labels,
            Err(err) => {
                findings.error(LABELS_FILE, err.to_string());
                return;
            }
        };
        for (i, label) in labels.labels().iter().enumerate() {
            let at = format!("label[{i}] ({} at {} s)", label.state, label.at_s);
            let Some(span) = spans.get(&label.recording) else {
                findings.error(
                    LABELS_FILE,
                    format!("{at}: no recording {}", label.recording),
                );
                continue;
            };
            if !span.topics.contains(&label.topic) {
                findings.error(
                    LABELS_FILE,
                    format!("{at}: {} has no topic {}", label.recording, label.topic),
                );
            }
            let (Some(start), Some(end)) = (span.start_ns, span.end_ns) else {
                continue;
            };
            if label.stamp_ns < start || label.stamp_ns > end {
                findings.error(
                    LABELS_FILE,
                    format!("{at}: stamp {} ns is outside the recording", label.stamp_ns),
                );
            }
            let expected = label.stamp_ns.saturating_sub(start) as f64 / 1e9;
            if (expected - label.at_s).abs() > 1e-3 {
                findings.error(
                    LABELS_FILE,
                    format!("{at}: at_s disagrees with stamp_ns ({expected:.3} s from the start)"),
                );
            }
        }
    }

    fn check_probes(&self, findings: &mut Findings, read: super::loader::ProbeReader) {
        let mut referenced = BTreeSet::new();
        for entry in super::loader::probe_entries(self, read) {
            let file = entry.file.display().to_string();
            match &entry.status {
                super::loader::ProbeStatus::NotTrained => findings.warning(
                    &file,
                    format!(
                        "missing: the probe for `{}` is not trained yet (souschef train); \
                         until it is, that state is confirmed by eye",
                        entry.state
                    ),
                ),
                super::loader::ProbeStatus::Unreadable(_) => {
                    let problem = entry.problem().unwrap_or_default();
                    let message = problem
                        .strip_prefix(&format!("{file}: "))
                        .unwrap_or(&problem)
                        .to_string();
                    findings.error(&file, message);
                }
                super::loader::ProbeStatus::Ready { .. } => {}
            }
            referenced.insert(self.dir.join(&entry.file));
        }
        let Ok(entries) = std::fs::read_dir(self.probes_dir()) else {
            return;
        };
        let mut unused: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "json") && !referenced.contains(p))
            .collect();
        unused.sort();
        for path in unused {
            let file = path.file_name().unwrap_or_default().to_string_lossy();
            findings.warning(
                &format!("{PROBES_DIR}/{file}"),
                "not used by any state in session.toml [probes]",
            );
        }
    }
}

/// `message` without a leading `FILE: ` (the finding names the file already).
fn strip_file(message: &str, file: &str, dir: &Path) -> String {
    let absolute = format!("{}: ", dir.join(file).display());
    message
        .strip_prefix(&absolute)
        .or_else(|| message.strip_prefix(&format!("{file}: ")))
        .unwrap_or(message)
        .to_string()
}

/// What `check` needs to know of a recording to check labels against it.
struct RecordingSpan {
    start_ns: Option<u64>,
    end_ns: Option<u64>,
    topics: BTreeSet<String>,
}

#[derive(Default)]
struct Findings(Vec<Finding>);

impl Findings {
    fn push(&mut self, severity: Severity, file: &str, message: impl Into<String>) {
        self.0.push(Finding {
            severity,
            file: file.to_string(),
            message: message.into(),
        });
    }

    fn error(&mut self, file: &str, message: impl Into<String>) {
        self.push(Severity::Error, file, message);
    }

    fn warning(&mut self, file: &str, message: impl Into<String>) {
        self.push(Severity::Warning, file, message);
    }
}

impl SessionConfig {
    /// A configuration with defaults for everything but the scene.
    pub fn new(scene: &str) -> Self {
        Self {
            name: None,
            recipe: default_recipe(),
            functions: default_functions(),
            scene: scene.to_string(),
            encoder: default_encoder(),
            conversion: ConversionConfig::default(),
            views: Vec::new(),
            probes: BTreeMap::new(),
            robot: None,
        }
    }

    /// Parses and checks the text of a `session.toml`; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SessionError> {
        let config: SessionConfig = toml::from_str(text).map_err(|err| SessionError::Syntax {
            path: path.to_path_buf(),
            message: err.to_string().trim_end().to_string(),
        })?;
        config.validate(path)?;
        Ok(config)
    }

    /// The configuration as TOML, with a comment on top.
    pub(crate) fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!(
            "# A souschef session. Paths are relative to this directory.\n\
             # scene: a bundled scene (`all-in-kitchen`, `person-set`, or `RECIPE.SCENE`) or a .pddl file.\n\
             # encoder: `builtin` or `clip:PATH`. [[view]]: a camera view of one vessel, with\n\
             # gazing areas `content` and `entire` (rect = [x0, y0, x1, y1] in pixels, optional mask\n\
             # polygon). [probes]: the trained probe of each food state.\n{body}"
        )
    }

    /// Checks values that parse but cannot be right, naming the field.
    pub fn validate(&self, path: &Path) -> Result<(), SessionError> {
        let field = |field: String, reason: String| SessionError::Field {
            path: path.to_path_buf(),
            field,
            reason,
        };
        if self.scene.trim().is_empty() {
            return Err(field("scene".into(), "must name a scene".into()));
        }
        if self.encoder.parse::<EncoderSpec>().is_err() {
            return Err(field(
                "encoder".into(),
                format!(
                    "`{}` is not `builtin`, `colour-stats` or `clip:PATH`",
                    self.encoder
                ),
            ));
        }
        if !BACKENDS.contains(&self.conversion.backend.as_str()) {
            return Err(field(
                "conversion.backend".into(),
                format!(
                    "`{}` is not one of {}",
                    self.conversion.backend,
                    BACKENDS.join(", ")
                ),
            ));
        }
        if let Some(robot) = &self.robot {
            check_robot(robot).map_err(|(what, reason)| field(format!("robot.{what}"), reason))?;
        }
        let mut names = BTreeSet::new();
        for (i, view) in self.views.iter().enumerate() {
            let at = |what: &str| format!("view[{i}].{what}");
            if view.name.trim().is_empty() {
                return Err(field(at("name"), "must not be empty".into()));
            }
            if !names.insert(view.name.as_str()) {
                return Err(field(
                    at("name"),
                    format!("view `{}` is defined twice", view.name),
                ));
            }
            if view.vessel.trim().is_empty() {
                return Err(field(at("vessel"), "must name a vessel".into()));
            }
            if view.topic.trim().is_empty() {
                return Err(field(at("topic"), "must name a camera topic".into()));
            }
            if view.width == 0 || view.height == 0 {
                return Err(field(at("width"), "the frame size must not be zero".into()));
            }
            for (kind, region) in [("content", &view.content), ("entire", &view.entire)] {
                let Some(region) = region else { continue };
                check_region(region, view.width, view.height)
                    .map_err(|(what, reason)| field(at(&format!("{kind}.{what}")), reason))?;
            }
        }
        for (state, probe) in &self.probes {
            if state.trim().is_empty() || state.contains(char::is_whitespace) {
                return Err(field(
                    format!("probes.{state:?}"),
                    "not a state name".into(),
                ));
            }
            if probe.as_os_str().is_empty() {
                return Err(field(
                    format!("probes.{state}"),
                    "must name a probe file".into(),
                ));
            }
        }
        Ok(())
    }
}

fn check_robot(robot: &RobotConfig) -> Result<(), (&'static str, String)> {
    if !ROBOT_BACKENDS.contains(&robot.backend.as_str()) {
        return Err((
            "backend",
            format!(
                "`{}` is not one of {}",
                robot.backend,
                ROBOT_BACKENDS.join(", ")
            ),
        ));
    }
    match (&robot.url, robot.backend.as_str()) {
        (None, "rosbridge") => Err((
            "url",
            "a rosbridge robot needs `url = \"ws://host:9090\"`".into(),
        )),
        (Some(url), _) if !is_websocket_url(url) => {
            Err(("url", format!("`{url}` is not a ws:// or wss:// address")))
        }
        _ => Ok(()),
    }
}

fn check_region(
    region: &GazeRegion,
    width: u32,
    height: u32,
) -> Result<(), (&'static str, String)> {
    let [x0, y0, x1, y1] = region.rect;
    if x1 <= x0 || y1 <= y0 {
        return Err((
            "rect",
            format!("{:?} is empty (need x0 < x1 and y0 < y1)", region.rect),
        ));
    }
    if x1 > width || y1 > height {
        return Err((
            "rect",
            format!("{:?} does not fit the {width}x{height} frame", region.rect),
        ));
    }
    if let Some(mask) = &region.mask {
        if mask.len() < 3 {
            return Err(("mask", "a polygon needs at least three vertices".into()));
        }
        if let Some(p) = mask.iter().find(|[x, y]| {
            !x.is_finite()
                || !y.is_finite()
                || *x < 0.0
                || *y < 0.0
                || *x > width as f32
                || *y > height as f32
        }) {
            return Err((
                "mask",
                format!("vertex {p:?} lies outside the {width}x{height} frame"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
