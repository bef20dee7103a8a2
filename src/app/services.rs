//! The services the application runs on: the session directory, the kitchen scene, and
//! the core modules behind the [`Services`] trait. Parts whose module is missing from a
//! build answer with an error that says so, and the console shows it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::effect::{Converted, Event, PlanRequest, Planned};
use super::labelling::LabellingDesk;
use super::runtime::{Reporter, Services};
use super::state::{LabellingView, Picture, PlanStep, RecipeView, SessionView};
use super::update::{CallChecker, ShapeChecker};
use crate::recipe::{self, Scene};

/// What could not be done, for the operator.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    #[error("cannot read {path}: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{0}")]
    Scene(String),
}

/// A session as the console opens it: its directory, recipe and scene.
#[derive(Debug, Clone)]
pub struct SessionSetup {
    pub dir: PathBuf,
    pub name: String,
    pub recipe: String,
    /// The bundled recipe whose scenes this session uses (its directory name).
    pub recipe_name: String,
    pub scene_name: String,
    pub scene: Option<Scene>,
}

impl SessionSetup {
    /// Opens the session in `dir`: `recipe.md` (or `recipe.txt`) and the scene of the
    /// recipe of the same name (`person-set` unless `scene_name` says otherwise).
    pub fn open(dir: &Path, scene_name: &str) -> Result<SessionSetup, ServiceError> {
        let name = dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let recipe_path = ["recipe.md", "recipe.txt"]
            .iter()
            .map(|f| dir.join(f))
            .find(|p| p.exists())
            .ok_or_else(|| ServiceError::Read {
                path: dir.join("recipe.md"),
                message: "the session has no recipe.md".to_string(),
            })?;
        let recipe = std::fs::read_to_string(&recipe_path).map_err(|e| ServiceError::Read {
            path: recipe_path.clone(),
            message: e.to_string(),
        })?;
        let scene_file = dir.join("scene.pddl");
        let scene = if scene_file.exists() {
            let text = std::fs::read_to_string(&scene_file).map_err(|e| ServiceError::Read {
                path: scene_file.clone(),
                message: e.to_string(),
            })?;
            Some(
                Scene::parse(&text, &scene_file.display().to_string())
                    .map_err(|e| ServiceError::Scene(e.to_string()))?,
            )
        } else {
            match recipe::bundled::scene_text(&name, scene_name) {
                Some(text) => Some(
                    Scene::parse(text, &recipe::bundled::scene_file_name(&name, scene_name))
                        .map_err(|e| ServiceError::Scene(e.to_string()))?,
                ),
                None => None,
            }
        };
        Ok(SessionSetup {
            dir: dir.to_path_buf(),
            recipe_name: name.clone(),
            name,
            recipe,
            scene_name: scene_name.to_string(),
            scene,
        })
    }

    /// The recipe pane's view of the recipe.
    pub fn recipe_view(&self) -> RecipeView {
        RecipeView::from_text(&self.name, &self.recipe)
    }

    /// The status bar's view of the session.
    pub fn session_view(&self) -> SessionView {
        SessionView {
            name: self.name.clone(),
            dir: Some(self.dir.clone()),
            unsaved: false,
        }
    }

    /// The live validation the session's scene allows.
    pub fn checker(&self) -> Arc<dyn CallChecker> {
        match &self.scene {
            Some(scene) => Arc::new(SceneChecker {
                scene: scene.clone(),
            }),
            None => Arc::new(ShapeChecker),
        }
    }
}

/// Checks calls with the recipe module's sequence reader against a scene.
#[derive(Debug, Clone)]
pub struct SceneChecker {
    pub scene: Scene,
}

impl CallChecker for SceneChecker {
    fn check(&self, calls: &[String]) -> Vec<Result<String, String>> {
        let text: String = calls.iter().map(|c| format!("{c}\n")).collect();
        let report = recipe::analyse_sequence(&text, "sequence", Some(&self.scene));
        let mut results: Vec<Result<String, String>> =
            calls.iter().map(|c| Ok(c.trim().to_string())).collect();
        for call in &report.sequence.calls {
            if let Some(slot) = results.get_mut(call.span.line.saturating_sub(1)) {
                *slot = Ok(call.to_string());
            }
        }
        for error in &report.errors {
            if let Some(slot) = results.get_mut(error.span.line.saturating_sub(1)) {
                *slot = Err(error.problem.to_string());
            }
        }
        results
    }
}

fn missing(what: &str) -> String {
    format!("{what} is not available in this build yet")
}

/// The services of a session, backed by the core modules of this build.
pub struct KitchenServices {
    pub setup: SessionSetup,
    desk: LabellingDesk,
}

impl KitchenServices {
    /// Services for an opened session.
    pub fn new(setup: SessionSetup) -> Self {
        let desk = LabellingDesk::new(&setup.dir);
        KitchenServices { setup, desk }
    }
}

impl Services for KitchenServices {
    fn convert(&self, _recipe: &str) -> Result<Converted, String> {
        Err(missing("the offline converter"))
    }

    fn plan(&self, _request: &PlanRequest) -> Result<Planned, String> {
        Err(missing("the kitchen planner"))
    }

    fn plan_safe_shutdown(&self, _start: &[String]) -> Result<PlanStep, String> {
        Err(missing("the kitchen planner"))
    }

    fn execute(&self, step: usize, action: usize, _text: &str, reports: Reporter) {
        reports.report(super::effect::Report::ActionFailed {
            step,
            action,
            reason: missing("the robot"),
        });
    }

    fn stop(&self, reports: Reporter) {
        reports.report(super::effect::Report::Stopped);
    }

    fn confirm_change(&self, _step: usize, _action: usize, reports: Reporter) {
        reports.report(super::effect::Report::Log {
            error: true,
            text: missing("the executor"),
        });
    }

    fn mark_change(&self, _at: f64) -> Result<String, String> {
        Err(missing("recording labels"))
    }

    fn retrain(&self, _state: &str) -> Result<String, String> {
        Err(missing("probe training"))
    }

    fn save(&self, calls: &[String], _facts: &[String]) -> Result<String, String> {
        let text: String = calls.iter().map(|c| format!("{c}\n")).collect();
        let path = self.setup.dir.join("sequence.txt");
        write_atomically(&path, text.as_bytes())
            .map(|()| format!("saved {} functions to {}", calls.len(), path.display()))
            .map_err(|e| format!("cannot save {}: {e}", path.display()))
    }

    fn open_recording(&self, name: Option<&str>) -> Result<LabellingView, String> {
        self.desk.open(name)
    }

    fn load_frame(&self, at: f64) -> Result<Picture, String> {
        self.desk.frame(at)
    }

    fn write_label(&self, state: &str, at: f64, present: bool) -> Result<String, String> {
        self.desk.write_label(state, at, present)
    }

    fn journal(&self, _event: &Event) -> Result<(), String> {
        Ok(())
    }
}

/// Writes a file through a temporary file and a rename, fsyncing the data first.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let temp = dir.join(format!(".{name}.tmp"));
    {
        let mut file = std::fs::File::create(&temp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&temp, path)?;
    if let Ok(dir) = std::fs::File::open(dir) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// The bundled example session, embedded so the main job works from any directory.
pub const BUNDLED_SESSION_NAME: &str = "butter-sunny-side-up";
const BUNDLED_SESSION_FILES: &[(&str, &str)] = &[
    (
        "recipe.md",
        include_str!("../../sessions/butter-sunny-side-up/recipe.md"),
    ),
    (
        "functions.txt",
        include_str!("../../sessions/butter-sunny-side-up/functions.txt"),
    ),
];

/// The working copy of the bundled session under `data_root` (created from the embedded
/// files when missing), so running the example never writes into the source tree.
pub fn bundled_session_dir(data_root: &Path) -> std::io::Result<PathBuf> {
    let dir = data_root.join("sessions").join(BUNDLED_SESSION_NAME);
    std::fs::create_dir_all(&dir)?;
    for (name, text) in BUNDLED_SESSION_FILES {
        let path = dir.join(name);
        if !path.exists() {
            write_atomically(&path, text.as_bytes())?;
        }
    }
    Ok(dir)
}

/// Where souschef keeps its data: `$SOUSCHEF_DATA`, else the platform's data directory.
pub fn data_root() -> PathBuf {
    if let Some(dir) = std::env::var_os("SOUSCHEF_DATA").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    dirs::data_dir()
        .map(|d| d.join("souschef"))
        .unwrap_or_else(|| PathBuf::from(".souschef"))
}

/// The state the console opens a session with.
pub fn initial_state(setup: &SessionSetup) -> super::state::AppState {
    let mut state = super::state::AppState {
        recipe: setup.recipe_view(),
        session: setup.session_view(),
        ..Default::default()
    };
    state.robot.backend = "sim".to_string();
    state.message = Some((
        super::state::Level::Info,
        "welcome: c converts the recipe, p plans, a approves, space stops, ? lists the keys"
            .to_string(),
    ));
    state
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled_session() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up")
    }

    #[test]
    fn the_bundled_session_opens_with_its_scene() {
        let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
        assert_eq!(setup.name, "butter-sunny-side-up");
        assert!(setup.scene.is_some());
        assert!(setup.recipe.contains("butter"));
    }

    #[test]
    fn scene_checker_flags_unknown_functions_per_call() {
        let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
        let checker = setup.checker();
        let results = checker.check(&[
            "pour(butter,frying-pan)".to_string(),
            "sitr-fry(butter, melted, spatula)".to_string(),
        ]);
        assert_eq!(results[0], Ok("pour(butter, frying-pan)".to_string()));
        let problem = results[1].clone().unwrap_err();
        assert!(problem.contains("stir-fry"), "{problem}");
    }
}
