//! The butter sunny-side-up session, run headless from its recipe text to the end
//! condition in the simulated kitchen, through the same core as the console: the
//! offline converter, the planner, the executor with the builtin encoder and the
//! bundled probes (trained on simulated recordings of other seeds), and a robot that
//! drops its connection halfway. Asserts that the butter-melted and egg-cooked changes
//! are each detected near the simulator's ground truth (2 s and 5 s), and that every planned
//! action was sent and confirmed exactly once, in order, across the disconnect.
//! `SOUSCHEF_E2E_SEED=N` runs the kitchen with another seed.

use std::sync::Arc;
use std::time::Duration;

use crate::bundled_session::session_copy;
use souschef::app::App;
use souschef::app::clock::{Clock, ScaledClock};
use souschef::app::execution::TRUE_CHANGE_EVENT;
use souschef::app::executor::NOT_SENT;
use souschef::app::recognition::SessionRecognition;
use souschef::app::services::{KitchenServices, ServiceOptions, SessionSetup};
use souschef::app::state::ActionStatus;
use souschef::headless::{Script, run_script};
use souschef::robot::sim::Fault;
use souschef::session::Session;
use souschef::session::journal::{Event, replay};
use souschef::session::labels::{LabelSet, LabelSource};

/// The simulated kitchen runs this many times faster than real time.
const SPEED: f64 = 10.0;
/// The run's seed unless `SOUSCHEF_E2E_SEED` gives another; the bundled probes were
/// trained on seeds 11 to 22.
const SEED: u64 = 5;

fn seed() -> u64 {
    match std::env::var("SOUSCHEF_E2E_SEED") {
        Ok(text) => text
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("SOUSCHEF_E2E_SEED must be a number, not `{text}`")),
        Err(_) => SEED,
    }
}

/// The example script of the documentation, so that what it shows keeps working.
const SCRIPT: &str = include_str!("../scripts/cook-butter-sunny-side-up.script");

#[test]
fn the_butter_session_cooks_headless_detecting_its_changes_across_a_disconnect() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let setup = SessionSetup::open(&dir, "person-set").unwrap();
    let recognition = SessionRecognition::open(&dir).unwrap();
    let clock: Arc<dyn Clock> = Arc::new(ScaledClock::new(SPEED));
    let mut options = ServiceOptions {
        clock: clock.clone(),
        recognition: Arc::new(recognition),
        faults: vec![Fault::Disconnect {
            from: Duration::from_secs(25),
            until: Duration::from_secs(40),
        }],
        ..ServiceOptions::default()
    };
    options.sim.seed = seed();
    let checker = setup.checker();
    let services = Arc::new(KitchenServices::with_options(setup, options));
    let app = App::new(services.opening_state(), clock, checker);
    let script = Script::parse("cook-butter-sunny-side-up.script", SCRIPT).unwrap();

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut printed = Vec::new();
    let outcome = runtime.block_on(run_script(app, services.clone(), &script, &mut printed));
    let printed = String::from_utf8_lossy(&printed);
    let state = match outcome {
        Ok(state) => state,
        Err(err) => panic!("{err}\n{printed}"),
    };

    // Every planned action ran, and the journal holds each exactly once, in order.
    let planned: Vec<String> = state
        .plan
        .steps
        .iter()
        .flat_map(|s| s.actions.iter())
        .map(|a| {
            assert_eq!(a.status, ActionStatus::Done, "{}", a.action);
            a.action.to_string()
        })
        .collect();
    let journal = replay(&dir.join("journal.jsonl")).unwrap();
    // A send is journaled before the robot gets it, so that a crash cannot hide an
    // action the robot may be running. When the link drops between the executor's
    // last news of it and the send, the robot refuses the action unsent, a
    // `not-sent` note follows, and the same action is sent again once the robot is
    // back: that first entry reached no robot.
    let mut sent: Vec<(u64, String)> = Vec::new();
    for entry in &journal.entries {
        match &entry.event {
            Event::ActionSent { index, action } => sent.push((*index, action.clone())),
            Event::Other { name, .. } if name == NOT_SENT => {
                assert!(sent.pop().is_some(), "a not-sent note follows a send");
            }
            _ => {}
        }
    }
    let confirmed: Vec<(u64, String)> = journal
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::ActionConfirmed { index, action } => Some((*index, action.clone())),
            _ => None,
        })
        .collect();
    let confirmed_actions: Vec<String> = confirmed.iter().map(|(_, a)| a.clone()).collect();
    assert_eq!(confirmed_actions, planned, "confirmed actions are the plan");
    let indices: Vec<u64> = confirmed.iter().map(|(i, _)| *i).collect();
    assert_eq!(indices, (0..planned.len() as u64).collect::<Vec<_>>());
    assert_eq!(
        sent, confirmed,
        "each action was sent once and confirmed once"
    );
    let notes: Vec<&str> = journal
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::Other { name, .. } => Some(name.as_str()),
            _ => None,
        })
        .collect();
    assert!(
        notes.contains(&"executor.robot-lost") && notes.contains(&"executor.robot-back"),
        "the disconnect happened during the run: {notes:?}"
    );

    // Both changes were detected, each near the simulator's ground truth.
    let detections: Vec<(String, u64)> = journal
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::Detection {
                state,
                log_time_ns: Some(ns),
                ..
            } => Some((state.clone(), *ns)),
            _ => None,
        })
        .collect();
    // The simulator's ground truth of each watched change, as journalled.
    let truths: Vec<(String, u64, bool)> = journal
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::Other { name, payload } if name == TRUE_CHANGE_EVENT => Some((
                payload["state"].as_str()?.to_string(),
                payload["stamp_ns"].as_u64()?,
                payload["recorded"].as_bool()?,
            )),
            _ => None,
        })
        .collect();
    let labels = LabelSet::load(&dir.join("labels.toml")).unwrap();
    let mut errors = Vec::new();
    for state in ["melt", "cooked-egg"] {
        let detected = detections
            .iter()
            .find(|(s, _)| s == state)
            .unwrap_or_else(|| panic!("no detection of {state}: {detections:?}"))
            .1;
        let (_, truth, recorded) =
            truths
                .iter()
                .find(|(s, _, _)| s == state)
                .unwrap_or_else(|| {
                    panic!("no ground truth of {state} (detected at {detected} ns): {truths:?}")
                });
        // A truth the recording holds is its label; one it does not hold labels
        // nothing, since a label must point at a recorded frame.
        let label = labels
            .labels()
            .iter()
            .find(|l| l.state == state && l.source == LabelSource::Simulator);
        match (recorded, label) {
            (true, Some(label)) => assert_eq!(label.stamp_ns, *truth, "{state}"),
            (false, None) => {}
            (recorded, label) => panic!("{state}: truth recorded {recorded}, label {label:?}"),
        }
        errors.push((state, (detected as f64 - *truth as f64) / 1e9));
    }
    // Every label lies within the frames of its recording.
    let findings = Session::open(&dir)
        .unwrap()
        .check(souschef::vision::probe_check::probe_status);
    let label_errors: Vec<String> = findings
        .iter()
        .filter(|f| f.file == "labels.toml")
        .map(|f| f.to_string())
        .collect();
    assert!(label_errors.is_empty(), "{label_errors:?}");
    let text: Vec<String> = errors
        .iter()
        .map(|(state, error)| format!("{state}: {error:+.2} s"))
        .collect();
    println!(
        "seed {}: detection error (detected - true): {}",
        seed(),
        text.join(", ")
    );
    // The butter is held to the 2 s the executor aims at. The egg's white sets slowly
    // near its labelled fraction, so its probe, like in tests/recognition/vision_live.rs, is held
    // to what it measures on unseen seeds: up to 4.2 s off on seeds 1-10. A change
    // that had not happened when the run ended has its truth journalled as when the
    // kitchen, left as it is, makes it happen (the egg sets on in the cooling pan), so
    // an early detection is measured.
    for (state, error) in &errors {
        let allowed = if *state == "cooked-egg" { 5.0 } else { 2.0 };
        assert!(
            error.abs() <= allowed,
            "{state} was detected too far from the truth: {}",
            text.join(", ")
        );
    }
}
