//! Crash safety: `kill -9` at random moments of a cooking run, then a reopening that
//! finishes the recipe. Nothing the console acknowledged is lost (every action it
//! printed as done is confirmed in the journal and in the world it reopens with), and
//! nothing is repeated (after the crash, no action is sent before the operator approves
//! it in the new run). The default run tries a few kill points; set
//! `SOUSCHEF_CRASH_TRIALS` for a soak (`cargo test --release --test sessions --
//! --ignored session_crash` runs 50).

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::bundled_session::session_copy;
use rand::{Rng, SeedableRng};
use serde_json::Value;
use souschef::app::resume::resume_from_journal;
use souschef::session::journal::{Event, replay};

/// Cooks the bundled recipe start to end, confirming each food state by eye.
const COOK: &str = include_str!("../scripts/cook-by-eye.script");

/// After the crash: answer the opening question, take the world shown as the
/// kitchen's (the simulated kitchen died with the process, so nothing in flight
/// happened), plan from it and finish, whatever step the crash came at.
fn finish_script() -> String {
    let mut script =
        String::from("no\naccept-world\nconvert\nwait converted 30s\nplan\nwait planned 60s\n");
    for _ in 0..6 {
        script
            .push_str("auto\nwait idle 60s\napprove\npause 0.3s\nconfirm-change\nwait idle 60s\n");
    }
    script.push_str(
        "expect not fact (stove-on frying-pan)\nexpect fact (arm-free arm1)\nexpect fact (arm-free arm2)\nforce-quit\n",
    );
    script
}

fn souschef(dir: &Path, script: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_souschef"));
    command
        .args(["run", "--headless", "--speed", "20", "--session"])
        .arg(dir)
        .arg("--script")
        .arg(script)
        .env_remove("SOUSCHEF_CONFIG")
        .env("XDG_CONFIG_HOME", dir.join("config"));
    command
}

/// Runs the cooking script and kills it with SIGKILL after `after`; returns the
/// actions it printed as done (acknowledged to the operator) before it died.
fn cook_and_kill(dir: &Path, script: &Path, after: Duration) -> Vec<String> {
    let mut child = souschef(dir, script)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut done = Vec::new();
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Ok(event) = serde_json::from_str::<Value>(&line)
                && event["event"] == "action-done"
                && let Some(text) = event["detail"]["text"].as_str()
            {
                done.push(text.to_string());
            }
        }
        done
    });
    let deadline = Instant::now() + after;
    while Instant::now() < deadline {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // SIGKILL: nothing of the process runs after it.
    let _ = child.kill();
    let _ = child.wait();
    reader.join().unwrap()
}

/// The actions confirmed in the journal, in order.
fn confirmed(journal: &Path) -> Vec<String> {
    replay(journal)
        .unwrap()
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::ActionConfirmed { action, .. } => Some(action.clone()),
            _ => None,
        })
        .collect()
}

fn trial(root: &Path, n: usize, after: Duration) {
    let what = format!("kill {n} after {after:?}");
    // Each copy has its own parent directory; the bundled name chooses the scene.
    let dir = session_copy(&root.join(format!("crash-{n}")));
    let cook = root.join(format!("cook-{n}.script"));
    std::fs::write(&cook, COOK).unwrap();
    let acknowledged = cook_and_kill(&dir, &cook, after);
    let journal_path = dir.join("journal.jsonl");
    let journal = replay(&journal_path).unwrap();
    assert!(
        journal.problems.is_empty(),
        "{what}: a crash only ever tears the last line: {:?}",
        journal.problems
    );
    // Lost: every action shown as done is confirmed on disk, in the same order.
    let on_disk = confirmed(&journal_path);
    assert!(
        on_disk.starts_with(&acknowledged),
        "{what}: shown done {acknowledged:?}, journalled {on_disk:?}"
    );
    // The reopened world follows from every confirmation.
    let resumed = resume_from_journal(&journal_path).unwrap();
    if let Some(resumed) = &resumed {
        assert_eq!(resumed.confirmed, on_disk.len(), "{what}");
    }
    let before_reopen = journal.entries.len();

    let finish = root.join(format!("finish-{n}.script"));
    std::fs::write(&finish, finish_script()).unwrap();
    let output = souschef(&dir, &finish).output().unwrap();
    assert!(
        output.status.success(),
        "{what}: the reopened session does not finish:\n{}\n{}",
        String::from_utf8_lossy(&output.stderr),
        String::from_utf8_lossy(&output.stdout)
    );
    // Repeated: after the crash, nothing is sent before an approval of the new run.
    let journal = replay(&journal_path).unwrap();
    let after_crash = &journal.entries[before_reopen..];
    let first_approval = after_crash
        .iter()
        .position(|e| matches!(&e.event, Event::Other { name, .. } if name == "approved"));
    let first_send = after_crash
        .iter()
        .position(|e| matches!(e.event, Event::ActionSent { .. }));
    if let Some(send) = first_send {
        assert!(
            first_approval.is_some_and(|approval| approval < send),
            "{what}: an action was sent after the crash before any approval"
        );
    }
    // The world the first run's confirmations left is where the second run began.
    if let Some(resumed) = resumed {
        let started = after_crash.iter().find_map(|e| match &e.event {
            Event::Other { name, payload } if name == "kitchen.start" => Some(
                payload["facts"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|f| f.as_str().unwrap().to_string())
                    .collect::<BTreeSet<String>>(),
            ),
            _ => None,
        });
        if let Some(started) = started {
            assert_eq!(
                started, resumed.facts,
                "{what}: the kitchen restarted elsewhere"
            );
        }
    }
    let last = resume_from_journal(&journal_path).unwrap();
    assert!(
        last.is_none(),
        "{what}: a finished, quit session starts afresh: {last:?}"
    );
}

fn trials(count: usize, seed: u64) {
    let root = tempfile::tempdir().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for n in 0..count {
        let after = Duration::from_millis(rng.random_range(50..6000));
        trial(root.path(), n, after);
    }
}

#[test]
fn a_kill_at_a_random_moment_loses_and_repeats_nothing() {
    let count = std::env::var("SOUSCHEF_CRASH_TRIALS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(3);
    trials(count, 9);
}

#[test]
#[ignore = "a soak of 50 kill points; run with --ignored"]
fn fifty_kills_at_random_moments_lose_and_repeat_nothing() {
    trials(50, 50);
}
