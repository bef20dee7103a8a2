//! An edited session survives a restart: a headless script converts the bundled
//! session, edits a step, switches the planning mode and saves to the functions file
//! `session.toml` names; a second opening of the same directory shows the edited
//! sequence in that mode, ready to plan. A line of that file broken by hand is marked
//! with its line and why, the good steps open with it, and planning waits for a fix.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use souschef::app::PlanMode;
use souschef::app::clock::{Clock, ManualClock};
use souschef::app::effect::{Effect, Message};
use souschef::app::services::{KitchenServices, SessionSetup};
use souschef::app::state::{AppState, Level};
use souschef::app::{App, Command};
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
    // One file: the one session.toml names.
    let written = std::fs::read_to_string(dir.join("functions.txt")).unwrap();
    assert_eq!(written.lines().collect::<Vec<_>>(), edited);
    assert!(!dir.join("sequence.txt").exists());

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
        matches!(&after.message, Some((Level::Info, m)) if m.contains("functions.txt")),
        "{:?}",
        after.message
    );
    // The reopened sequence plans as it is.
    let planned = run(&dir, "plan\nwait planned 60s\n");
    assert_eq!(planned.plan.mode, PlanMode::Whole);
    assert_eq!(planned.plan.steps.len(), edited.len() + 1);
}

#[test]
fn a_line_broken_by_hand_is_marked_and_the_good_steps_open_with_it() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let broken = "pour(butter, frying-pan)\nheat(butter, melt)\npour(egg frying-pan\n\
                  cook(egg, cooked-egg)\n";
    std::fs::write(dir.join("functions.txt"), broken).unwrap();
    let (mut app, _) = open(&dir);
    let state = app.state();
    let calls: Vec<&str> = state.sequence.iter().map(|s| s.call.as_str()).collect();
    assert_eq!(
        calls,
        [
            "pour(butter, frying-pan)",
            "heat(butter, melt)",
            "pour(egg frying-pan",
            "cook(egg, cooked-egg)"
        ]
    );
    let marked: Vec<usize> = (0..calls.len())
        .filter(|&i| state.sequence[i].problem.is_some())
        .collect();
    assert_eq!(marked, [2]);
    let problem = state.sequence[2].problem.clone().unwrap();
    assert!(problem.starts_with("functions.txt:3:"), "{problem}");
    let Some((Level::Error, message)) = &state.message else {
        panic!("{:?}", state.message);
    };
    assert!(message.contains("step 3 marked"), "{message}");

    // Planning waits until the marked step is fixed.
    let effects = app.update(Message::Command(Command::Plan));
    assert!(!effects.iter().any(|e| matches!(e, Effect::Plan(_))));
    let fixed = Command::EditStep(Some("pour(egg, frying-pan)".into()));
    app.update(Message::Command(Command::SelectStep(3)));
    app.update(Message::Command(fixed));
    assert!(app.state().sequence.iter().all(|s| s.problem.is_none()));
    let effects = app.update(Message::Command(Command::Plan));
    assert!(
        effects
            .iter()
            .any(|e| matches!(e, Effect::Plan(r) if r.calls.len() == 4))
    );
}

#[test]
fn saving_a_marked_step_keeps_its_text() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let broken = "pour(butter, frying-pan)\npour(egg frying-pan\n";
    std::fs::write(dir.join("functions.txt"), broken).unwrap();
    run(&dir, "save\nwait message saved 10s\n");
    assert_eq!(
        std::fs::read_to_string(dir.join("functions.txt")).unwrap(),
        broken
    );
}
