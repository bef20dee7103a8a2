//! The journal survives SIGKILL: a child process appends events and reports each one it
//! got acknowledged; the parent kills it mid-stream and reopens the journal.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use souschef::session::journal::{self, Event, Journal};

const CHILD_ENV: &str = "SOUSCHEF_TEST_JOURNAL_CHILD";

/// The writer side, run in a child process by the test below (ignored on its own).
#[test]
#[ignore = "run as a child process by sigkill_mid_execution_loses_nothing_acknowledged"]
fn journal_writer_child() {
    let Ok(path) = std::env::var(CHILD_ENV) else {
        panic!("{CHILD_ENV} is not set: this test only runs as a child process");
    };
    let (mut journal, replay) = Journal::open(&path).unwrap();
    let mut index = replay.resume_point().next_index;
    let stdout = std::io::stdout();
    loop {
        let action = format!("(stir broccoli frying-pan step-{index})");
        let sent = journal
            .append(Event::ActionSent {
                index,
                action: action.clone(),
            })
            .unwrap();
        let confirmed = journal
            .append(Event::ActionConfirmed { index, action })
            .unwrap();
        // Acknowledge only after append returned (the line is on disk).
        let mut out = stdout.lock();
        use std::io::Write;
        writeln!(out, "ack {} {} {index}", sent.seq, confirmed.seq).unwrap();
        out.flush().unwrap();
        index += 1;
    }
}

#[test]
fn sigkill_mid_execution_loses_nothing_acknowledged() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("journal.jsonl");
    {
        let (mut journal, _) = Journal::open(&path).unwrap();
        journal
            .append(Event::Plan {
                step: None,
                actions: vec!["(stir broccoli frying-pan)".into()],
            })
            .unwrap();
    }
    let mut last_acked = None;
    for round in 0..2 {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                &child_test_name(),
                "--ignored",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, &path)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let mut acks = 0;
        for line in BufReader::new(stdout).lines() {
            let line = line.unwrap();
            let Some(rest) = line.strip_prefix("ack ") else {
                continue;
            };
            let fields: Vec<u64> = rest.split(' ').map(|f| f.parse().unwrap()).collect();
            last_acked = Some((fields[1], fields[2]));
            acks += 1;
            if acks == 60 + round * 40 {
                // SIGKILL on Unix: no destructor, no flush, mid-stream.
                child.kill().unwrap();
                break;
            }
        }
        child.wait().unwrap();
        let (confirmed_seq, confirmed_index) = last_acked.unwrap();
        let replay = journal::replay(&path).unwrap();
        assert!(replay.problems.is_empty(), "{:?}", replay.problems);
        // Nothing acknowledged is lost, and the sequence has no gaps.
        assert!(replay.entries.len() as u64 > confirmed_seq);
        for (i, entry) in replay.entries.iter().enumerate() {
            assert_eq!(entry.seq, i as u64);
        }
        let point = replay.resume_point();
        assert!(point.next_index > confirmed_index);
        assert_eq!(point.confirmed.len() as u64, point.next_index);
        assert_eq!(
            point.confirmed[confirmed_index as usize],
            format!("(stir broccoli frying-pan step-{confirmed_index})")
        );
        assert_eq!(point.last_plan.as_ref().map(Vec::len), Some(1));
        // Reopening for writing resumes cleanly after whatever the kill left.
        let (journal, reopened) = Journal::open(&path).unwrap();
        assert_eq!(journal.next_seq(), reopened.entries.len() as u64);
        assert!(journal::replay(&path).unwrap().torn_tail.is_none());
    }
}

/// The child's name as the test harness knows it: its module path inside this test
/// binary, which changes when the file moves.
fn child_test_name() -> String {
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    if module.is_empty() {
        "journal_writer_child".to_string()
    } else {
        format!("{module}::journal_writer_child")
    }
}
