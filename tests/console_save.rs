//! An edited session survives a restart: a headless script converts the bundled
//! session, edits a step, switches the planning mode and saves; a second opening of the
//! same directory shows the edited sequence in that mode, ready to plan. A sequence
//! file broken by hand is reported with its line and column, the converted sequence
//! opens instead, and the broken file is kept when the next save replaces it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use souschef::app::App;
use souschef::app::PlanMode;
use souschef::app::clock::{Clock, ManualClock};
use souschef::app::services::{KitchenServices, SessionSetup};
use souschef::app::state::{AppState, Level};
use souschef::headless::{Script, run_script};

fn session_copy(root: &Path) -> PathBuf {
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up");
    let dir = root.join("butter-sunny-side-up");
    std::fs::create_dir_all(&dir).unwrap();
    for file in ["recipe.md", "functions.txt", "session.toml", "labels.toml"] {
        std::fs::copy(bundled.join(file), dir.join(file)).unwrap();
    }
    dir
}

fn open(dir: &Path) -> (App, Arc<KitchenServices>) {
    let setup = SessionSetup::open(dir, "person-set").unwrap();
    let checker = setup.checker();
    let services = Arc::new(KitchenServices::new(setup));
    let clock: Arc<dyn Clock> = Arc::new(ManualClock::new());
    (App::new(services.opening_state(), clock, checker), services)
}

fn run(dir: &Path, script: &str) -> AppState {
    let (app, services) = open(dir);
    let script = Script::parse("save.script", script).unwrap();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut out = Vec::new();
    match runtime.block_on(run_script(app, services, &script, &mut out)) {
        Ok(state) => state,
        Err(e) => panic!("{e}\n{}", String::from_utf8_lossy(&out)),
    }
}

#[test]
fn an_edited_sequence_and_mode_survive_a_restart() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let before = run(
        &dir,
        "convert\nwait converted 30s\nselect-step 4\nedit-step cook(egg, cooked-egg)\n\
         insert-step pour(egg, frying-pan)\nswitch-mode whole\nsave\nwait message saved 10s\n",
    );
    let edited: Vec<String> = before.sequence.iter().map(|s| s.call.clone()).collect();
    assert!(
        before.sequence.iter().all(|s| s.problem.is_none()),
        "{edited:?}"
    );
    assert!(!before.session.unsaved);

    let (app, _) = open(&dir);
    let after = app.state();
    let reopened: Vec<String> = after.sequence.iter().map(|s| s.call.clone()).collect();
    assert_eq!(reopened, edited);
    assert_eq!(after.plan.mode, PlanMode::Whole);
    assert_eq!(after.conversion.backend, before.conversion.backend);
    let sections: Vec<Option<usize>> = after.sequence.iter().map(|s| s.section).collect();
    let sections_before: Vec<Option<usize>> = before.sequence.iter().map(|s| s.section).collect();
    assert_eq!(sections, sections_before);
    assert!(!after.session.unsaved);
    assert!(
        matches!(&after.message, Some((Level::Info, m)) if m.contains("sequence.txt")),
        "{:?}",
        after.message
    );
    // The reopened sequence plans as it is.
    let planned = run(&dir, "plan\nwait planned 60s\n");
    assert_eq!(planned.plan.mode, PlanMode::Whole);
    assert_eq!(planned.plan.steps.len(), edited.len() + 1);
}

#[test]
fn a_sequence_broken_by_hand_is_shown_and_the_converted_one_opens() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let broken = "pour(butter, frying-pan)\nheat(butter, melt)\npour(egg frying-pan\n";
    std::fs::write(dir.join("sequence.txt"), broken).unwrap();
    let (app, _) = open(&dir);
    let state = app.state();
    let Some((Level::Error, message)) = &state.message else {
        panic!("{:?}", state.message);
    };
    assert!(message.contains("sequence.txt:3:"), "{message}");
    assert!(message.contains("functions.txt instead"), "{message}");
    let converted = std::fs::read_to_string(dir.join("functions.txt")).unwrap();
    assert_eq!(state.sequence.len(), converted.lines().count());
    // Saving keeps the broken file aside.
    run(&dir, "save\nwait message saved 10s\n");
    assert_eq!(
        std::fs::read_to_string(dir.join("sequence.rejected.txt")).unwrap(),
        broken
    );
}
