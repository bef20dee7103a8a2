//! Headless scripts against the application core: waits, expectations, the journal as
//! JSON lines, and failures that end the run. The kitchen here is a small in-test
//! implementation of `Services` whose robot finishes each action after a few
//! milliseconds, so the runner's waiting and timing are exercised for real.

use std::collections::BTreeSet;
use std::process::Command as Process;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use souschef::app::effect::{Converted, Event, PlanRequest, Planned, Report, SavedSession};
use souschef::app::runtime::{Reporter, Services};
use souschef::app::services::ServiceError;
use souschef::app::state::{AppState, LabellingView, Picture, PlanStep, RecipeView};
use souschef::app::update::{App, ShapeChecker, new_labelling_view, waiting_step};
use souschef::app::{PlanMode, SystemClock};
use souschef::headless::{HeadlessError, Script, run_script};
use souschef::robot::GroundAction;

use crate::{act, butter_steps};

/// A kitchen whose robot applies a fixed effect per action after a short delay.
#[derive(Default)]
struct TestKitchen {
    facts: Mutex<BTreeSet<String>>,
    labels: Mutex<Vec<(String, f64, bool)>>,
    journal: Mutex<Vec<String>>,
}

impl Services for TestKitchen {
    fn convert(&self, recipe: &str) -> Result<Converted, ServiceError> {
        if !recipe.contains("butter") {
            return Err(ServiceError::NoFunctions {
                problems: vec!["nothing to convert".into()],
            });
        }
        Ok(Converted {
            backend: "test".into(),
            model: String::new(),
            calls: vec![
                ("pour(butter, frying-pan)".into(), Some(1)),
                ("heat(butter, melted-butter)".into(), Some(1)),
            ],
            attempts: vec![vec![]],
            warnings: vec![],
        })
    }

    fn plan(&self, request: &PlanRequest) -> Result<Planned, ServiceError> {
        let all = butter_steps();
        *self.facts.lock().unwrap() = ["(robot-at stove)".to_string()].into();
        Ok(Planned {
            mode: request.mode,
            from_step: request.from_step,
            steps: all[request.from_step..].to_vec(),
            initial_state: vec!["(robot-at stove)".into()],
        })
    }

    fn plan_safe_shutdown(&self, _start: &[String]) -> Result<PlanStep, ServiceError> {
        Ok(waiting_step(
            "end",
            &[(act("(turn-off-stove middle frying-pan arm1)"), true)],
            &[],
        ))
    }

    fn execute(&self, step: usize, action: usize, ground: &GroundAction, reports: Reporter) {
        let added = match ground.name.as_str() {
            "pour" => "(in butter frying-pan)",
            "turn-on-stove" => "(stove-on frying-pan)",
            "heat" => "(heated butter melted-butter)",
            _ => "(arm-free arm1)",
        };
        let facts = {
            let mut facts = self.facts.lock().unwrap();
            facts.insert(added.to_string());
            facts.iter().cloned().collect()
        };
        let waits = ground.name == "heat";
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(5));
            reports.report(Report::ActionStarted { step, action });
            if waits {
                reports.report(Report::ChangeDetected { t: 1.0 });
            }
            reports.report(Report::ActionDone {
                step,
                action,
                facts,
            });
        });
    }

    fn stop(&self, reports: Reporter) {
        reports.report(Report::Stopped { facts: None });
    }

    fn confirm_change(&self, _step: usize, _action: usize, _reports: Reporter) {}

    fn mark_change(&self, at: f64) -> Result<String, ServiceError> {
        Ok(format!("marked at {at}"))
    }

    fn retrain(&self, state: &str) -> Result<String, ServiceError> {
        Ok(format!("retrained {state}"))
    }

    fn save(&self, saved: &SavedSession) -> Result<String, ServiceError> {
        Ok(format!("saved {} functions", saved.calls.len()))
    }

    fn open_recording(&self, name: Option<&str>) -> Result<LabellingView, ServiceError> {
        Ok(new_labelling_view(
            name.unwrap_or("latest.mcap"),
            20.0,
            10.0,
            vec!["melted-butter".into()],
        ))
    }

    fn load_frame(&self, _at: f64) -> Result<Picture, ServiceError> {
        Ok(Picture {
            width: 2,
            height: 2,
            rgb: vec![0; 12],
            generation: 1,
        })
    }

    fn write_label(&self, state: &str, at: f64, present: bool) -> Result<String, ServiceError> {
        self.labels
            .lock()
            .unwrap()
            .push((state.to_string(), at, present));
        Ok(format!("label {state} at {at}"))
    }

    fn journal(&self, event: &Event) -> Result<(), ServiceError> {
        self.journal.lock().unwrap().push(event.event.clone());
        Ok(())
    }
}

fn app() -> App {
    let state = AppState {
        recipe: RecipeView::from_text("r", "Melt the butter in the pan.\n"),
        ..AppState::default()
    };
    App::new(state, Arc::new(SystemClock::new()), Arc::new(ShapeChecker))
}

async fn run(
    text: &str,
) -> (
    Result<AppState, HeadlessError>,
    Vec<serde_json::Value>,
    Arc<TestKitchen>,
) {
    let kitchen = Arc::new(TestKitchen::default());
    let script = Script::parse("test.script", text).unwrap();
    let mut out = Vec::new();
    let result = run_script(app(), kitchen.clone(), &script, &mut out).await;
    let lines = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (result, lines, kitchen)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_session_converts_edits_plans_runs_and_stops() {
    let (result, lines, kitchen) = run("convert\nwait converted 5s\nexpect message converted\n\
         insert-step stir(butter, melted-butter, spatula)\ndelete-step\n\
         switch-mode whole\nplan\nwait planned 5s\nexpect actions 4\n\
         approve-step\nwait step 1 done 5s\nexpect fact (in butter frying-pan)\n\
         approve\nwait action-done 5s\napprove\nwait state-change 5s\nwait idle 5s\n\
         expect step 2 done\nstop\nwait question 2s\nyes\nwait actions 5 5s\n\
         approve-step\nwait step 3 done 5s\nexpect mode manual\nquit\n")
    .await;
    let state = result.unwrap();
    assert_eq!(state.plan.mode, PlanMode::Whole);
    assert!(state.world.facts.contains("(heated butter melted-butter)"));
    assert!(state.quit || state.overlay != Default::default());
    let events: Vec<&str> = lines.iter().filter_map(|l| l["event"].as_str()).collect();
    for expected in [
        "command",
        "converted",
        "planned",
        "approved",
        "action-done",
        "wait-ok",
        "expect-ok",
        "change-detected",
        "safe-shutdown-planned",
    ] {
        assert!(events.contains(&expected), "no {expected} in {events:?}");
    }
    let journal = kitchen.journal.lock().unwrap();
    assert!(journal.iter().filter(|e| *e == "action-done").count() >= 5);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_expectation_ends_the_run_with_its_line() {
    let (result, lines, _) = run("convert\nwait converted\nexpect step 1 done\nquit\n").await;
    match result {
        Err(HeadlessError::Expectation { line, found, .. }) => {
            assert_eq!(line, 3);
            assert!(found.contains("0 steps"), "{found}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(lines.last().unwrap()["event"], "expect-failed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wait_that_never_holds_times_out() {
    let (result, _, _) = run("wait planned 200ms\n").await;
    assert!(
        matches!(result, Err(HeadlessError::Timeout { line: 1, .. })),
        "{result:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wait_on_a_failed_conversion_ends_at_once_with_the_reason() {
    let state = AppState {
        recipe: RecipeView::from_text("r", "Boil the water.\n"),
        ..AppState::default()
    };
    let app = App::new(state, Arc::new(SystemClock::new()), Arc::new(ShapeChecker));
    let script = Script::parse("test.script", "convert\nwait converted 60s\nquit\n").unwrap();
    let mut out = Vec::new();
    let result = run_script(app, Arc::new(TestKitchen::default()), &script, &mut out).await;
    // A timeout would come after 60 s as `Timeout`; the failure ends the wait first.
    match result {
        Err(HeadlessError::Expectation { line, found, .. }) => {
            assert_eq!(line, 2);
            assert!(found.contains("nothing to convert"), "{found}");
        }
        other => panic!("{other:?}"),
    }
    let last: serde_json::Value =
        serde_json::from_str(String::from_utf8(out).unwrap().lines().last().unwrap()).unwrap();
    assert_eq!(last["event"], "wait-failed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_labelling_script_writes_labels_through_the_services() {
    let (result, _, kitchen) = run(
        "open-labelling rec.mcap\nwait screen labelling 2s\nseek 7.5\ntoggle-label\n\
         expect label melted-butter 7.5\npause 50ms\nmain-screen\n",
    )
    .await;
    result.unwrap();
    let labels = kitchen.labels.lock().unwrap();
    assert_eq!(*labels, [("melted-butter".to_string(), 7.5, true)]);
}

#[test]
fn the_binary_rejects_a_bad_script_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("bad.script");
    std::fs::write(&script, "convert\nwait for-ever\n").unwrap();
    let output = Process::new(env!("CARGO_BIN_EXE_souschef"))
        .args(["run", "--headless", "--script"])
        .arg(&script)
        .env("SOUSCHEF_DATA", dir.path())
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("bad.script:2: unknown condition `for-ever`"),
        "{stderr}"
    );
}

/// Writes a 3-second, 10 fps recording whose frames brighten over time.
fn write_recording(path: &std::path::Path) {
    use souschef::session::image::RawEncoding;
    use souschef::session::recording::{RecordingOptions, RecordingWriter};
    let mut writer = RecordingWriter::create(path, RecordingOptions::default()).unwrap();
    let start: i64 = 1_700_000_000_000_000_000;
    for i in 0..31u8 {
        let pixels = vec![i * 8; 8 * 6 * 3];
        writer
            .write_raw_image(
                "/camera/frying_pan/image_raw",
                start + i64::from(i) * 100_000_000,
                "frying_pan",
                RawEncoding::Rgb8,
                8,
                6,
                &pixels,
            )
            .unwrap();
    }
    writer.finish().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn labelling_a_real_recording_writes_labels_toml_when_marked() {
    use souschef::app::services::{KitchenServices, SessionSetup};
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("butter-sunny-side-up");
    std::fs::create_dir_all(session.join("recordings")).unwrap();
    std::fs::write(session.join("recipe.md"), "Melt the butter.\n").unwrap();
    write_recording(&session.join("recordings/take-1.mcap"));
    let setup = SessionSetup::open(&session, "person-set").unwrap();
    let services = Arc::new(KitchenServices::new(setup));
    let script = Script::parse(
        "label.script",
        "open-labelling\nwait screen labelling 5s\nseek 2.0\ntoggle-label\n\
         wait message labelled 5s\nexpect label state-change 2.0\n\
         wait frame 5s\n",
    )
    .unwrap();
    let mut out = Vec::new();
    let state = run_script(app(), services, &script, &mut out)
        .await
        .unwrap();
    let view = state.labelling.unwrap();
    assert_eq!(view.recording, "recordings/take-1.mcap");
    assert!((view.duration - 3.0).abs() < 1e-6, "{}", view.duration);
    assert!((view.fps - 10.0).abs() < 1e-6, "{}", view.fps);
    let frame = view.frame.expect("the frame at the cursor is decoded");
    assert_eq!(frame.width, 8);
    let saved = std::fs::read_to_string(session.join("labels.toml")).unwrap();
    assert!(saved.contains("state = \"state-change\""), "{saved}");
    assert!(saved.contains("at_s = 2.0"), "{saved}");
    assert!(saved.contains("source = \"operator\""), "{saved}");
}

#[test]
fn the_binary_runs_a_script_on_the_bundled_session_and_prints_the_journal() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("convert.script");
    std::fs::write(
        &script,
        "convert\nwait converted 10s\nexpect message converted\nselect-step 1\n\
         edit-step sitr-fry(butter, melt, spatula)\nexpect message did you mean\nquit\nyes\n",
    )
    .unwrap();
    let output = Process::new(env!("CARGO_BIN_EXE_souschef"))
        .args(["run", "--headless", "--script"])
        .arg(&script)
        .env("SOUSCHEF_DATA", dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let events: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(events.iter().any(|e| e["event"] == "converted"), "{stdout}");
    assert!(events.iter().any(|e| e["event"] == "expect-ok"), "{stdout}");
}
