//! Stop is absolute. Whatever the robot driver is doing when the operator stops (the
//! kitchen still starting, a link still connecting, an action being sent or running,
//! approvals queued behind it), nothing reaches the robot after the stop, and the stop
//! is acknowledged with the world as the robot left it. Randomized stop timings against
//! the simulated kitchen and against a robot behind a loopback rosbridge server; the
//! assertions come from the journal and, for rosbridge, from what the server received.

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::{SinkExt, StreamExt};
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};
use souschef::app::clock::ScaledClock;
use souschef::app::effect::{Message, Report};
use souschef::app::execution::{
    ExecutionPort, ExecutionSetup, NoRecognition, RobotBackend, SharedJournal, kitchen_task,
};
use souschef::app::executor::NOT_SENT;
use souschef::app::resume::resume_from_journal;
use souschef::app::runtime::channel;
use souschef::recipe::{Atom, Scene};
use souschef::robot::GroundAction;
use souschef::robot::rosbridge::{CommandChannel, RosbridgeConfig};
use souschef::robot::sim::SimConfig;
use souschef::session::journal::{Event, replay};
use tokio::net::TcpListener;
use tokio_tungstenite::tungstenite::Message as WsMessage;

/// Actions that the bundled scene allows in a cycle, so any number can be queued.
const CYCLE: [&str; 4] = [
    "(move-to stove sink)",
    "(open-tap arm1)",
    "(close-tap arm1)",
    "(move-to sink stove)",
];

/// What the robot side saw, in order: `goal ACTION` or `cancel`.
type Wire = Arc<Mutex<Vec<String>>>;

fn kitchen() -> (souschef::app::execution::KitchenTask, BTreeSet<String>) {
    let text = souschef::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
    let scene = Scene::parse(text, "scene.pddl").unwrap();
    let init: BTreeSet<Atom> = scene.init.iter().cloned().collect();
    let task = kitchen_task(&scene, &init).unwrap();
    (task, init.iter().map(ToString::to_string).collect())
}

/// One trial: start a kitchen, approve `queued` actions at once (the driver queues
/// them), stop after `delay`; returns the facts the acknowledgement carried and the
/// number of journal lines written when the stop was given.
fn trial(
    dir: &Path,
    robot: RobotBackend,
    queued: usize,
    delay: Duration,
) -> Result<(Vec<String>, usize), String> {
    let setup = ExecutionSetup {
        clock: Arc::new(ScaledClock::new(20.0)),
        journal: Arc::new(SharedJournal::new(dir.join("journal.jsonl"))),
        recognition: Arc::new(NoRecognition),
        robot,
        sim: SimConfig::default(),
        faults: Vec::new(),
        session_dir: dir.to_path_buf(),
        first_index: 0,
    };
    let (reporter, mut inbox) = channel();
    let port = ExecutionPort::spawn(setup, reporter.clone());
    let (task, atoms) = kitchen();
    port.start(task, atoms);
    for (i, action) in CYCLE.iter().cycle().take(queued).enumerate() {
        let action = GroundAction::parse(action).expect("an action in PDDL form");
        port.execute(0, i, &action, true, &reporter);
    }
    std::thread::sleep(delay);
    port.stop(&reporter);
    // The moment the stop was given: every complete journal line now was written
    // before it. A send journals its line before it goes out, so any later send line
    // is an action sent after the stop.
    let journalled = std::fs::read(dir.join("journal.jsonl")).unwrap_or_default();
    let lines_at_stop = journalled.iter().filter(|&&b| b == b'\n').count();
    let deadline = Instant::now() + Duration::from_secs(10);
    let facts = loop {
        match inbox.try_recv() {
            Ok(Message::Report(Report::Stopped { facts })) => break facts,
            Ok(_) => {}
            Err(_) if Instant::now() > deadline => return Err("no acknowledgement".into()),
            Err(_) => std::thread::sleep(Duration::from_millis(1)),
        }
    };
    // Anything the driver would still send shows up here.
    std::thread::sleep(Duration::from_millis(40));
    drop(port);
    let facts = facts.ok_or_else(|| "acknowledged without the world".to_string())?;
    Ok((facts, lines_at_stop))
}

/// Checks the journal of a trial: nothing sent after the stop was given (the first
/// `lines_at_stop` lines) nor after the executor journalled it, and the acknowledged
/// world is the one that follows from what the robot confirmed. Returns the actions
/// the journal says were sent.
fn check_journal(
    dir: &Path,
    (acknowledged, lines_at_stop): &(Vec<String>, usize),
    what: &str,
) -> Vec<String> {
    let journal = replay(&dir.join("journal.jsonl")).unwrap();
    assert!(
        journal.problems.is_empty(),
        "{what}: {:?}",
        journal.problems
    );
    let stop = journal
        .entries
        .iter()
        .position(|e| matches!(e.event, Event::Stop { .. }))
        .unwrap_or_else(|| panic!("{what}: the stop is journalled"))
        .min(*lines_at_stop);
    let mut sent = Vec::new();
    for (at, entry) in journal.entries.iter().enumerate() {
        if let Event::ActionSent { action, .. } = &entry.event {
            assert!(
                at < stop,
                "{what}: {action} was sent after the stop: {:#?}",
                journal.entries
            );
            sent.push(action.clone());
        }
        // A send the client refused (its link was not up yet) reached no robot; the
        // executor sends the same action again once it is.
        if matches!(&entry.event, Event::Other { name, .. } if name == NOT_SENT) {
            sent.pop();
        }
    }
    let folded = resume_from_journal(&dir.join("journal.jsonl"))
        .unwrap()
        .expect("a kitchen ran");
    let acknowledged: BTreeSet<String> = acknowledged.iter().cloned().collect();
    assert_eq!(
        acknowledged, folded.facts,
        "{what}: the acknowledged world is what the robot confirmed"
    );
    sent
}

#[test]
fn no_action_reaches_the_simulated_kitchen_after_a_stop() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
    let trials = 120;
    let mut stopped_running = 0;
    for n in 0..trials {
        let dir = tempfile::tempdir().unwrap();
        let queued = rng.random_range(1..=5);
        let delay = Duration::from_micros(rng.random_range(0..150_000));
        let what = format!("trial {n} ({queued} queued, stop after {delay:?})");
        let outcome = trial(dir.path(), RobotBackend::Simulated, queued, delay)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let sent = check_journal(dir.path(), &outcome, &what);
        let confirmed = replay(&dir.path().join("journal.jsonl"))
            .unwrap()
            .confirmed_count();
        stopped_running += usize::from(sent.len() > confirmed);
    }
    // The timings must cover the interesting case, a stop while an action runs.
    assert!(
        stopped_running > trials / 10,
        "only {stopped_running} of {trials} stops came while an action ran"
    );
}

/// A robot behind rosbridge whose actions take `action_ms` to complete, and which
/// acknowledges a cancel at once; everything it receives is logged.
async fn robot_server(action_ms: u64) -> (String, Wire) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("ws://{}", listener.local_addr().unwrap());
    let wire: Wire = Arc::default();
    let log = wire.clone();
    tokio::spawn(async move {
        while let Ok((stream, _)) = listener.accept().await {
            tokio::spawn(serve(stream, log.clone(), action_ms));
        }
    });
    (url, wire)
}

async fn serve(stream: tokio::net::TcpStream, wire: Wire, action_ms: u64) {
    let Ok(ws) = tokio_tungstenite::accept_async(stream).await else {
        return;
    };
    let (mut sink, mut source) = ws.split();
    let (out, mut outbox) = tokio::sync::mpsc::unbounded_channel::<Value>();
    tokio::spawn(async move {
        while let Some(reply) = outbox.recv().await {
            if sink.send(WsMessage::text(reply.to_string())).await.is_err() {
                return;
            }
        }
    });
    // Goals still running, by wire id; a cancel ends them before their result.
    let running: Arc<Mutex<BTreeSet<String>>> = Arc::default();
    while let Some(Ok(message)) = source.next().await {
        let WsMessage::Text(text) = message else {
            continue;
        };
        let Ok(op) = serde_json::from_str::<Value>(text.as_str()) else {
            continue;
        };
        match op["op"].as_str().unwrap_or("") {
            "send_action_goal" => {
                let args = &op["args"];
                let mut words = vec![args["action"].as_str().unwrap_or("?").to_string()];
                if let Some(list) = args["arguments"].as_array() {
                    words.extend(list.iter().map(|a| a.as_str().unwrap_or("?").to_string()));
                }
                wire.lock()
                    .unwrap()
                    .push(format!("goal ({})", words.join(" ")));
                let id = op["id"].as_str().unwrap_or("").to_string();
                running.lock().unwrap().insert(id.clone());
                let (out, running, action) = (out.clone(), running.clone(), op["action"].clone());
                tokio::spawn(async move {
                    tokio::time::sleep(Duration::from_millis(action_ms)).await;
                    if running.lock().unwrap().remove(&id) {
                        let _ = out.send(json!({"op": "action_result", "id": id,
                            "action": action, "status": 4, "result": true,
                            "values": {"success": true}}));
                    }
                });
            }
            "cancel_action_goal" => {
                wire.lock().unwrap().push("cancel".into());
                let id = op["id"].as_str().unwrap_or("").to_string();
                if running.lock().unwrap().remove(&id) {
                    let _ = out.send(json!({"op": "action_result", "id": id,
                        "action": op["action"], "status": 5, "result": true, "values": {}}));
                }
            }
            _ => {}
        }
    }
}

#[test]
fn no_action_reaches_a_rosbridge_robot_after_a_stop() {
    let network = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(61);
    let trials = 100;
    let mut cancelled = 0;
    for n in 0..trials {
        let action_ms = rng.random_range(5..40);
        let (url, wire) = network.block_on(robot_server(action_ms));
        let mut config = RosbridgeConfig::new(&url, CommandChannel::default(), Vec::new());
        config.backoff_initial = Duration::from_millis(5);
        let dir = tempfile::tempdir().unwrap();
        let queued = rng.random_range(1..=5);
        let delay = Duration::from_micros(rng.random_range(0..120_000));
        let what =
            format!("trial {n} ({queued} queued, {action_ms} ms actions, stop after {delay:?})");
        let outcome = trial(dir.path(), RobotBackend::Rosbridge(config), queued, delay)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let sent = check_journal(dir.path(), &outcome, &what);
        // The robot received exactly what the journal sent before the stop, in order,
        // and nothing after a cancel.
        let wire = wire.lock().unwrap().clone();
        let goals: Vec<String> = wire
            .iter()
            .filter_map(|w| w.strip_prefix("goal ").map(str::to_string))
            .collect();
        assert_eq!(goals, sent, "{what}: the robot's goals are the journal's");
        if let Some(at) = wire.iter().position(|w| w == "cancel") {
            cancelled += 1;
            assert!(
                wire[at..].iter().all(|w| !w.starts_with("goal")),
                "{what}: a goal reached the robot after the cancel: {wire:?}"
            );
        }
    }
    assert!(
        cancelled > trials / 10,
        "only {cancelled} of {trials} stops came while an action ran"
    );
}

/// The operator's sequence that once let an action out after the stop: convert, plan,
/// approve, and stop within a fraction of a second, through the real binary at ten
/// times real speed. After the journal's `command stop` line, nothing is sent.
#[test]
fn a_stop_right_after_an_approval_reaches_the_robot_before_the_action() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1016);
    let root = tempfile::tempdir().unwrap();
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up");
    for trial in 0..6 {
        let dir = root
            .path()
            .join(format!("copy-{trial}/butter-sunny-side-up"));
        std::fs::create_dir_all(dir.join("probes")).unwrap();
        for file in ["recipe.md", "session.toml", "labels.toml"] {
            std::fs::copy(bundled.join(file), dir.join(file)).unwrap();
        }
        let pause = rng.random_range(0.0..0.2);
        // Idle first: a kitchen started late once spent seconds catching up, and the
        // orders queued behind its start went out after the stop.
        let idle = rng.random_range(1.0..4.0);
        let script = format!(
            "convert\nwait converted 30s\nplan\nwait planned 60s\npause {idle:.2}s\nauto\npause {pause:.3}s\nstop\n\
             wait mode stopped 20s\nexpect mode stopped\npause 3s\nforce-quit\n"
        );
        let script_path = root.path().join(format!("stop-{trial}.script"));
        std::fs::write(&script_path, script).unwrap();
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_souschef"))
            .args(["run", "--headless", "--speed", "10", "--session"])
            .arg(&dir)
            .arg("--script")
            .arg(&script_path)
            .env_remove("SOUSCHEF_CONFIG")
            .env("XDG_CONFIG_HOME", dir.join("config"))
            .output()
            .unwrap();
        let what = format!("trial {trial} (idle {idle:.2} s, stop {pause:.3} s after auto)");
        assert!(
            output.status.success(),
            "{what}: {}\n{}",
            String::from_utf8_lossy(&output.stderr),
            String::from_utf8_lossy(&output.stdout)
        );
        let journal = replay(&dir.join("journal.jsonl")).unwrap();
        let pressed = journal
            .entries
            .iter()
            .position(|e| {
                matches!(&e.event, Event::Other { name, payload }
                    if name == "command" && payload["detail"] == "stop")
            })
            .unwrap_or_else(|| panic!("{what}: the stop command is journalled"));
        let late: Vec<_> = journal.entries[pressed..]
            .iter()
            .filter(|e| matches!(e.event, Event::ActionSent { .. }))
            .collect();
        assert!(late.is_empty(), "{what}: sent after the stop: {late:#?}");
    }
}
