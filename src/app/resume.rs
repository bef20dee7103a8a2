//! Where a session's kitchen stands when the console opens: a fold over the journal.
//!
//! The journal is the only memory that survives a crash, so the fold trusts nothing it
//! cannot read: a line that does not parse or a gap in `seq` may hide a confirmed
//! action, and the world that follows is then marked as doubtful instead of being
//! presented as the kitchen's. An action sent and never confirmed is a doubt too (the
//! robot may have done it). A quit ends a run only when it took effect (the console
//! journals `quit` as it exits, not when it asks) and only with the kitchen safe: a
//! kitchen left with a burner on reopens as it was.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::execution::{KITCHEN_START, ground_kitchen};
use super::executor::NOT_SENT;
use super::world::unsafe_conditions;
use crate::robot::GroundAction;
use crate::robot::world::{ActionModel, TaskModel};
use crate::session::journal::{Event, JournalError};

/// The console's journal event written when it exits for good (see [`QUIT_EVENT`]).
pub(crate) const QUIT_EVENT: &str = "quit";
/// The console's journal event written when the operator, having checked the kitchen,
/// declares the world shown to be the kitchen's (its detail holds the facts).
pub(crate) const ACCEPT_WORLD_EVENT: &str = "accept-world";

/// Where a session that ended with its kitchen not reset stands, from its journal.
#[derive(Debug, Clone, PartialEq)]
pub struct Resumed {
    /// The kitchen's state: the last fresh kitchen's facts (or the world the operator
    /// accepted since) with every action confirmed after it applied. Empty when the
    /// journal lost even where the kitchen started.
    pub facts: BTreeSet<String>,
    /// Actions confirmed since that kitchen started.
    pub confirmed: usize,
    /// An action sent but neither confirmed nor failed: the robot may have done it.
    pub in_flight: Option<String>,
    /// Whether the last execution event was a stop.
    pub stopped: bool,
    /// The operator quit with the kitchen not safe; what was not safe.
    pub quit_unsafe: Vec<String>,
    /// Why `facts` may not be the kitchen's (lost journal lines, an action in flight):
    /// until the operator decides, only the safe shutdown may run.
    pub doubt: Option<String>,
}

/// A fresh kitchen and what happened in it since.
struct Run {
    facts: BTreeSet<String>,
    problem: String,
    confirmed: Vec<(u64, String)>,
    in_flight: Option<String>,
    stopped: bool,
    quit_unsafe: Vec<String>,
}

impl Run {
    fn new(facts: BTreeSet<String>, problem: String) -> Self {
        Run {
            facts,
            problem,
            confirmed: Vec::new(),
            in_flight: None,
            stopped: false,
            quit_unsafe: Vec::new(),
        }
    }

    /// The facts with the confirmed actions applied, as far as they apply, and why
    /// the rest did not (a journal that lost a line, or was edited, shows it so).
    fn facts_now(&self, journal: &Path) -> (BTreeSet<String>, Option<String>) {
        let mut facts = self.facts.clone();
        if self.confirmed.is_empty() {
            return (facts, None);
        }
        let model = match ground_kitchen(&self.problem) {
            Ok(kitchen) => TaskModel::new(kitchen.task),
            Err(e) => {
                let why = format!("the kitchen this journal started cannot be rebuilt: {e}");
                return (facts, Some(why));
            }
        };
        for (seq, text) in &self.confirmed {
            let applied = GroundAction::parse(text)
                .ok_or_else(|| "it is not an action".to_string())
                .and_then(|action| {
                    model
                        .apply(&action, &mut facts)
                        .map_err(|refused| refused.to_string())
                });
            if let Err(e) = applied {
                let why = format!(
                    "{} entry {seq}: the robot confirmed {text}, which does not follow from the \
                     journal before it ({e}); the world shown stops before it",
                    journal.display()
                );
                return (facts, Some(why));
            }
        }
        (facts, None)
    }
}

fn facts_of(value: &serde_json::Value) -> Option<BTreeSet<String>> {
    value.as_array().map(|a| {
        a.iter()
            .filter_map(|f| f.as_str().map(str::to_string))
            .collect()
    })
}

/// Why a journal cannot say where execution stands.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The journal cannot be read.
    #[error("cannot read {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: JournalError,
    },
    /// An entry that resuming needs lacks a part.
    #[error("{} line {line} (entry {entry}): `{event}` without {lacks}", .path.display())]
    Incomplete {
        path: PathBuf,
        line: usize,
        entry: u64,
        event: &'static str,
        lacks: &'static str,
    },
}

/// Reads where execution stands from a session journal: `None` when no kitchen ran, or
/// the operator quit after it with the kitchen safe, and nothing was lost; otherwise the
/// state that follows from what the robot confirmed, with any doubt about it (confirmed
/// actions that do not apply are one). Only a journal that cannot be read, or a kitchen
/// start without its facts, is an error.
pub fn resume_from_journal(path: &Path) -> Result<Option<Resumed>, ResumeError> {
    let replay = crate::session::journal::replay(path).map_err(|source| ResumeError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut run: Option<Run> = None;
    // Lost lines before the operator's last decision about the world no longer matter.
    let mut decided_at_line = 0;
    for (entry, &line) in replay.entries.iter().zip(&replay.lines) {
        match &entry.event {
            Event::Other { name, payload } if name == KITCHEN_START => {
                match (facts_of(&payload["facts"]), payload["problem"].as_str()) {
                    (Some(facts), Some(problem)) => {
                        run = Some(Run::new(facts, problem.to_string()));
                    }
                    _ => {
                        return Err(ResumeError::Incomplete {
                            path: path.to_path_buf(),
                            line,
                            entry: entry.seq,
                            event: KITCHEN_START,
                            lacks: "its facts and problem",
                        });
                    }
                }
            }
            Event::Other { name, payload } if name == ACCEPT_WORLD_EVENT => {
                let Some(facts) = facts_of(&payload["detail"]["facts"]) else {
                    return Err(ResumeError::Incomplete {
                        path: path.to_path_buf(),
                        line,
                        entry: entry.seq,
                        event: ACCEPT_WORLD_EVENT,
                        lacks: "its facts",
                    });
                };
                decided_at_line = line;
                let problem = match &run {
                    Some(run) => run.problem.clone(),
                    // Without a kitchen to apply actions in, the next kitchen start
                    // brings its own; until then the accepted facts are the world.
                    None => String::new(),
                };
                run = Some(Run::new(facts, problem));
            }
            Event::Other { name, .. } if name == QUIT_EVENT => {
                if let Some(current) = run.as_mut() {
                    // A world that cannot be folded is not known to be safe.
                    let unsafe_now = match current.facts_now(path) {
                        (facts, None) => unsafe_conditions(&facts),
                        (_, Some(why)) => vec![why],
                    };
                    if unsafe_now.is_empty() {
                        run = None;
                    } else {
                        current.quit_unsafe = unsafe_now;
                    }
                }
            }
            Event::ActionSent { action, .. } => {
                if let Some(run) = run.as_mut() {
                    run.in_flight = Some(action.clone());
                    run.stopped = false;
                }
            }
            Event::ActionConfirmed { action, .. } => {
                if let Some(run) = run.as_mut() {
                    run.confirmed.push((entry.seq, action.clone()));
                    run.in_flight = None;
                }
            }
            Event::ActionFailed { .. } => {
                if let Some(run) = run.as_mut() {
                    run.in_flight = None;
                }
            }
            // The robot refused the send before anything reached it (the link was down):
            // the action is not running, and the executor sends it again later.
            Event::Other { name, .. } if name == NOT_SENT => {
                if let Some(run) = run.as_mut() {
                    run.in_flight = None;
                }
            }
            Event::Stop { .. } => {
                if let Some(run) = run.as_mut() {
                    run.stopped = true;
                }
            }
            _ => {}
        }
    }
    let lost: Vec<String> = replay
        .problems
        .iter()
        .filter(|p| p.loses_events() && p.line > decided_at_line)
        .map(|p| format!("{} {p}", path.display()))
        .collect();
    let lost_text = (!lost.is_empty()).then(|| {
        format!(
            "the journal lost events, so the world shown may not be the kitchen's ({}); \
             what those lines held (a confirmed action, a stop, a quit) is not known",
            lost.join("; ")
        )
    });
    let Some(run) = run else {
        return Ok(lost_text.map(|doubt| Resumed {
            facts: BTreeSet::new(),
            confirmed: 0,
            in_flight: None,
            stopped: false,
            quit_unsafe: Vec::new(),
            doubt: Some(doubt),
        }));
    };
    let (facts, unfolded) = run.facts_now(path);
    let in_flight_text = run.in_flight.as_ref().map(|action| {
        format!(
            "{action} was sent to the robot and not confirmed when souschef ended: the robot may have done it"
        )
    });
    let doubts: Vec<String> = [lost_text, unfolded, in_flight_text]
        .into_iter()
        .flatten()
        .collect();
    let doubt = (!doubts.is_empty()).then(|| doubts.join("; "));
    Ok(Some(Resumed {
        facts,
        confirmed: run.confirmed.len(),
        in_flight: run.in_flight,
        stopped: run.stopped,
        quit_unsafe: run.quit_unsafe,
        doubt,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::execution::kitchen_task;
    use crate::recipe::{Atom, Scene};
    use crate::session::journal::Journal;
    use serde_json::json;

    /// A journal of a kitchen started in the bundled scene, in which the robot went to
    /// the sink and opened the tap: (path, the tempdir holding it, the kitchen's start).
    fn kitchen_journal(events: &[Event]) -> (std::path::PathBuf, tempfile::TempDir) {
        let text =
            crate::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
        let scene = Scene::parse(text, "scene.pddl").unwrap();
        let init: BTreeSet<Atom> = scene.init.iter().cloned().collect();
        let task = kitchen_task(&scene, &init).unwrap();
        let facts: Vec<String> = init.iter().map(ToString::to_string).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (mut journal, _) = Journal::open(&path).unwrap();
        journal
            .append(Event::Other {
                name: KITCHEN_START.into(),
                payload: json!({"facts": facts, "first_index": 0, "problem": task.problem}),
            })
            .unwrap();
        for event in events {
            journal.append(event.clone()).unwrap();
        }
        (path, dir)
    }

    fn sent(index: u64, action: &str) -> Event {
        Event::ActionSent {
            index,
            action: action.into(),
        }
    }

    fn confirmed(index: u64, action: &str) -> Event {
        Event::ActionConfirmed {
            index,
            action: action.into(),
        }
    }

    fn console(name: &str, detail: serde_json::Value) -> Event {
        Event::Other {
            name: name.into(),
            payload: json!({"t": 1.0, "detail": detail}),
        }
    }

    fn to_sink_and_open_tap() -> Vec<Event> {
        vec![
            sent(0, "(move-to stove sink)"),
            confirmed(0, "(move-to stove sink)"),
            sent(1, "(open-tap arm1)"),
            confirmed(1, "(open-tap arm1)"),
        ]
    }

    #[test]
    fn a_kitchen_start_without_its_facts_names_its_line_and_what_it_lacks() {
        let (path, _dir) = kitchen_journal(&to_sink_and_open_tap());
        // The first line is the kitchen start: keep the entry, drop its facts.
        let text = std::fs::read_to_string(&path).unwrap();
        let mut start: serde_json::Value =
            serde_json::from_str(text.lines().next().unwrap()).unwrap();
        let removed = remove_key(&mut start, "facts");
        assert!(removed, "{start}");
        damage(&path, 1, Some(&start.to_string()));
        match resume_from_journal(&path) {
            Err(ResumeError::Incomplete {
                line, event, lacks, ..
            }) => {
                assert_eq!(
                    (line, event, lacks),
                    (1, KITCHEN_START, "its facts and problem")
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_journal_left_without_quitting_resumes_at_the_confirmed_state() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(
            resume_from_journal(&dir.path().join("none.jsonl")),
            Ok(None)
        ));
        let (path, _dir) = kitchen_journal(&to_sink_and_open_tap());
        let resumed = resume_from_journal(&path).unwrap().expect("resumable");
        assert_eq!(resumed.confirmed, 2);
        assert_eq!(resumed.in_flight, None);
        assert_eq!(resumed.doubt, None);
        assert!(resumed.facts.contains("(tap-open)"));
        assert!(resumed.facts.contains("(robot-at sink)"));
        assert!(!resumed.facts.contains("(robot-at stove)"));
    }

    #[test]
    fn a_quit_counts_only_when_it_took_effect_and_the_kitchen_was_safe() {
        let mut events = to_sink_and_open_tap();
        // The operator asked to quit and declined: the run goes on.
        events.push(console("command", json!("quit")));
        let (path, _dir) = kitchen_journal(&events);
        let resumed = resume_from_journal(&path)
            .unwrap()
            .expect("a declined quit");
        assert!(resumed.facts.contains("(tap-open)"));
        // Quit with the tap open: the kitchen reopens as it was, saying why.
        events.push(console(QUIT_EVENT, json!({})));
        let (path, _dir) = kitchen_journal(&events);
        let resumed = resume_from_journal(&path).unwrap().expect("an unsafe quit");
        assert!(resumed.facts.contains("(tap-open)"));
        assert_eq!(resumed.quit_unsafe, ["the tap is open"]);
        // Closed the tap, then quit: the next opening starts from the scene.
        events.push(sent(2, "(close-tap arm1)"));
        events.push(confirmed(2, "(close-tap arm1)"));
        events.push(console(QUIT_EVENT, json!({})));
        let (path, _dir) = kitchen_journal(&events);
        assert!(matches!(resume_from_journal(&path), Ok(None)));
    }

    /// Removes `key` wherever it is in `value`; whether it was there.
    fn remove_key(value: &mut serde_json::Value, key: &str) -> bool {
        match value {
            serde_json::Value::Object(map) => {
                map.remove(key).is_some() | map.values_mut().any(|v| remove_key(v, key))
            }
            _ => false,
        }
    }

    /// Rewrites line `line` (from 1) of the journal at `path` with `with`, or drops it.
    fn damage(path: &Path, line: usize, with: Option<&str>) {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        match with {
            Some(replacement) => lines[line - 1] = replacement.to_string(),
            None => {
                lines.remove(line - 1);
            }
        }
        std::fs::write(path, lines.join("\n") + "\n").unwrap();
    }

    #[test]
    fn a_lost_line_is_a_doubt_that_names_it_and_the_operator_lifts() {
        let mut events = to_sink_and_open_tap();
        events.push(sent(2, "(close-tap arm1)"));
        events.push(confirmed(2, "(close-tap arm1)"));
        events.push(sent(3, "(move-to sink stove)"));
        events.push(confirmed(3, "(move-to sink stove)"));
        // Line 7 is the confirmation of close-tap: truncated, then deleted.
        for with in [
            Some(r#"{"seq":6,"at":"2026-05-06T07:08:09Z","kind":"action-conf"#),
            None,
        ] {
            let (path, _dir) = kitchen_journal(&events);
            damage(&path, 7, with);
            let resumed = resume_from_journal(&path).unwrap().expect("resumable");
            let doubt = resumed.doubt.clone().expect("a lost line is a doubt");
            assert!(doubt.contains("line 7"), "{doubt}");
            assert!(doubt.contains("journal lost events"), "{doubt}");
            // The world shown is what the readable lines say, marked as doubtful: the
            // tap's closing is lost, so the move back, which needs it closed, does not
            // apply, and the world stops before it, with the tap open.
            assert!(doubt.contains("does not follow"), "{doubt}");
            assert!(resumed.facts.contains("(tap-open)"));
            assert!(resumed.facts.contains("(robot-at sink)"));
        }
        // The operator checked the kitchen and accepted a world: the doubt is lifted.
        let (path, _dir) = kitchen_journal(&events);
        damage(&path, 7, None);
        let accepted = ["(arm-free arm1)", "(arm-free arm2)", "(robot-at stove)"];
        let mut journal = Journal::open(&path).unwrap().0;
        journal
            .append(console(ACCEPT_WORLD_EVENT, json!({"facts": accepted})))
            .unwrap();
        let resumed = resume_from_journal(&path).unwrap().expect("resumable");
        assert_eq!(resumed.doubt, None);
        assert_eq!(resumed.facts.len(), 3);
    }

    #[test]
    fn an_action_in_flight_is_a_doubt() {
        let mut events = to_sink_and_open_tap();
        events.push(sent(2, "(close-tap arm1)"));
        let (path, _dir) = kitchen_journal(&events);
        let resumed = resume_from_journal(&path).unwrap().expect("resumable");
        assert_eq!(resumed.in_flight.as_deref(), Some("(close-tap arm1)"));
        let doubt = resumed.doubt.expect("in flight");
        assert!(doubt.contains("may have done it"), "{doubt}");
        assert!(resumed.facts.contains("(tap-open)"));
    }

    #[test]
    fn an_action_the_robot_refused_unsent_is_not_in_flight() {
        let mut events = to_sink_and_open_tap();
        events.push(sent(2, "(close-tap arm1)"));
        events.push(Event::Other {
            name: NOT_SENT.into(),
            payload: json!({"index": 2, "reason": "the robot is not connected"}),
        });
        let (path, _dir) = kitchen_journal(&events);
        let resumed = resume_from_journal(&path).unwrap().expect("resumable");
        assert_eq!(resumed.in_flight, None);
        assert_eq!(resumed.doubt, None);
        assert!(resumed.facts.contains("(tap-open)"));
    }

    #[test]
    fn a_journal_that_lost_its_kitchen_start_is_still_a_doubt() {
        let (path, _dir) = kitchen_journal(&to_sink_and_open_tap());
        damage(&path, 1, Some("{not json"));
        let resumed = resume_from_journal(&path)
            .unwrap()
            .expect("not a fresh start");
        assert!(resumed.facts.is_empty());
        assert!(resumed.doubt.unwrap().contains("line 1"));
    }
}
