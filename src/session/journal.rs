//! The session journal: an append-only JSON-lines log of everything that happens in a
//! session. Each event is written and fsynced before [`Journal::append`] returns, so an
//! event the operator saw acknowledged survives a crash. Reopening replays the log; a
//! last line torn by a crash mid-write is detected, reported, set aside and cut off, and
//! every complete line before it is kept.
//!
//! Events are typed where souschef itself needs to understand them on replay (actions,
//! plans, approvals, stops) and generic ([`Event::Other`]) for payloads an area adds.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

/// Something that happened in a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Event {
    /// The session was opened (by the console, the headless runner, ...).
    SessionOpened {
        /// Which driver opened it.
        by: String,
    },
    /// A recipe-to-functions conversion was tried.
    ConversionAttempt {
        /// Backend name (`offline`, `openai`, ...).
        backend: String,
        /// Attempt number within this conversion, from 1.
        attempt: u32,
        /// Whether the result validated.
        ok: bool,
        /// Validation feedback or the error, when not ok.
        #[serde(default, skip_serializing_if = "String::is_empty")]
        detail: String,
    },
    /// The operator edited something (the function sequence, the world state, a setting).
    Edit {
        /// What was edited (`functions`, `state`, ...).
        target: String,
        /// The change, in the editing area's own terms.
        #[serde(default)]
        change: serde_json::Value,
    },
    /// A plan was made.
    Plan {
        /// Recipe step it serves, when planning stepwise.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        step: Option<usize>,
        /// The ground actions, in order (`(pour butter small-bowl frying-pan)` ...).
        actions: Vec<String>,
    },
    /// The operator (or auto mode) approved actions for execution.
    Approval {
        /// The approved ground actions.
        actions: Vec<String>,
        /// True when auto mode approved them, false for an operator.
        #[serde(default)]
        auto: bool,
    },
    /// An action was sent to the robot.
    ActionSent {
        /// Position of the action in the session's execution, from 0.
        index: u64,
        /// The ground action.
        action: String,
    },
    /// The robot confirmed that an action completed; its effects now hold.
    ActionConfirmed {
        /// Position of the action in the session's execution, from 0.
        index: u64,
        /// The ground action.
        action: String,
    },
    /// The robot reported that an action failed.
    ActionFailed {
        /// Position of the action in the session's execution, from 0.
        index: u64,
        /// The ground action.
        action: String,
        /// What the robot said.
        reason: String,
    },
    /// The recogniser decided that a food state was reached.
    Detection {
        /// Vessel watched.
        vessel: String,
        /// State reached.
        state: String,
        /// Probability of the post-change state when it was decided.
        probability: f64,
        /// Log time of the frame it was decided on (ns), when known.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        log_time_ns: Option<u64>,
    },
    /// The operator marked a moment (a state change seen, a note).
    Mark {
        /// State seen, when the mark is a state change.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        state: Option<String>,
        /// Free text.
        #[serde(default, skip_serializing_if = "String::is_empty")]
        note: String,
        /// Log time of the frame on screen (ns), when known.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        log_time_ns: Option<u64>,
    },
    /// Execution was stopped.
    Stop {
        /// Why (operator, safety, failure).
        reason: String,
    },
    /// Something went wrong.
    Error {
        /// Area that reported it.
        #[serde(default)]
        area: String,
        /// What went wrong.
        message: String,
    },
    /// An event of another area, with its own payload (also how unknown kinds replay).
    Other {
        /// The area's name for the event.
        name: String,
        /// Its payload.
        #[serde(default)]
        payload: serde_json::Value,
    },
}

/// One line of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JournalEntry {
    /// Position in the journal, from 0, without gaps.
    pub seq: u64,
    /// When it was written.
    pub at: DateTime<Utc>,
    /// What happened.
    #[serde(flatten)]
    pub event: Event,
}

/// A journal problem that stops it from being read or written.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// The file could not be read, written or synced.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// An event could not be serialised.
    #[error("{path}: cannot serialise event: {reason}")]
    Serialise {
        /// File concerned.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// A damaged line found on replay (not the torn last line).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JournalProblem {
    /// Line number, from 1.
    pub line: usize,
    /// Byte offset of the line.
    pub offset: u64,
    /// Whether events may be lost, or only not understood.
    pub kind: ProblemKind,
    /// What is wrong and what was done.
    pub message: String,
}

/// How bad a journal problem is for whoever folds the journal into a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProblemKind {
    /// The line could not be read: the event it held is lost.
    Unreadable,
    /// The line's `seq` does not follow the one before: events between are lost.
    Gap,
    /// A well-formed event of a kind this build does not know, kept as [`Event::Other`].
    UnknownKind,
}

impl JournalProblem {
    /// True when events may be missing, so a state folded from the journal may be wrong.
    pub(crate) fn loses_events(&self) -> bool {
        self.kind != ProblemKind::UnknownKind
    }
}

impl std::fmt::Display for JournalProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {} (byte {}): {}",
            self.line, self.offset, self.message
        )
    }
}

/// The last line, cut short by a crash while it was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TornTail {
    /// Line number, from 1.
    pub line: usize,
    /// Byte offset where it starts (the journal is cut back to here).
    pub offset: u64,
    /// The bytes that were there.
    pub bytes: Vec<u8>,
}

/// Where execution stands according to the journal.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ResumePoint {
    /// Confirmed actions in execution order: apply their effects to the starting state.
    pub confirmed: Vec<String>,
    /// Execution index of the next action to run.
    pub next_index: u64,
    /// An action that was sent but neither confirmed nor reported failed: the robot may or
    /// may not have done it, so the operator must check before going on.
    pub in_flight: Option<(u64, String)>,
    /// The last plan made, if any.
    pub last_plan: Option<Vec<String>>,
    /// Whether the last execution event was a stop.
    pub stopped: bool,
}

/// What a journal holds.
#[derive(Debug, Clone, Default)]
pub struct Replay {
    /// Every readable event, in order.
    pub entries: Vec<JournalEntry>,
    /// The line (from 1) each entry was read from, so that problems can be placed
    /// among the entries.
    pub lines: Vec<usize>,
    /// Damaged lines in the middle (skipped) and unknown kinds (kept as [`Event::Other`]).
    pub problems: Vec<JournalProblem>,
    /// The torn last line, if any.
    pub torn_tail: Option<TornTail>,
    /// Length in bytes of the intact part.
    pub intact_len: u64,
}

impl Replay {
    /// Number of actions the robot confirmed.
    pub fn confirmed_count(&self) -> usize {
        self.entries
            .iter()
            .filter(|e| matches!(e.event, Event::ActionConfirmed { .. }))
            .count()
    }

    /// The last confirmed action: (execution index, ground action).
    pub fn last_confirmed(&self) -> Option<(u64, &str)> {
        self.entries.iter().rev().find_map(|e| match &e.event {
            Event::ActionConfirmed { index, action } => Some((*index, action.as_str())),
            _ => None,
        })
    }

    /// Where to resume execution.
    pub fn resume_point(&self) -> ResumePoint {
        let mut point = ResumePoint::default();
        let mut sent: Option<(u64, String)> = None;
        for entry in &self.entries {
            match &entry.event {
                Event::Plan { actions, .. } => point.last_plan = Some(actions.clone()),
                Event::ActionSent { index, action } => {
                    sent = Some((*index, action.clone()));
                    point.stopped = false;
                }
                Event::ActionConfirmed { index, action } => {
                    point.confirmed.push(action.clone());
                    point.next_index = point.next_index.max(index + 1);
                    if sent.as_ref().is_some_and(|(i, _)| i == index) {
                        sent = None;
                    }
                }
                Event::ActionFailed { index, .. }
                    if sent.as_ref().is_some_and(|(i, _)| i == index) =>
                {
                    sent = None;
                }
                Event::Stop { .. } => point.stopped = true,
                _ => {}
            }
        }
        point.in_flight = sent;
        point
    }
}

/// Reads a journal without changing it (a missing file is empty).
pub fn replay(path: &Path) -> Result<Replay, JournalError> {
    let mut bytes = Vec::new();
    match File::open(path) {
        Ok(mut file) => file
            .read_to_end(&mut bytes)
            .map_err(|source| JournalError::Io {
                path: path.to_path_buf(),
                source,
            })?,
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(Replay::default()),
        Err(source) => {
            return Err(JournalError::Io {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    Ok(parse(&bytes))
}

fn parse(bytes: &[u8]) -> Replay {
    let mut replay = Replay::default();
    let mut offset = 0usize;
    let mut line_no = 0usize;
    while offset < bytes.len() {
        line_no += 1;
        let (line, complete) = match bytes[offset..].iter().position(|&b| b == b'\n') {
            Some(end) => (&bytes[offset..offset + end], true),
            None => (&bytes[offset..], false),
        };
        let next = offset + line.len() + usize::from(complete);
        let parsed = parse_line(line);
        // Only the last line can lack its newline. A crash while writing leaves a partial
        // last line, which was never acknowledged.
        let torn = next >= bytes.len() && (!complete || parsed.is_err());
        if torn {
            replay.torn_tail = Some(TornTail {
                line: line_no,
                offset: offset as u64,
                bytes: bytes[offset..].to_vec(),
            });
        } else {
            let problem = |kind, message| JournalProblem {
                line: line_no,
                offset: offset as u64,
                kind,
                message,
            };
            match parsed {
                Ok((entry, unknown)) => {
                    if let Some(message) = unknown {
                        replay
                            .problems
                            .push(problem(ProblemKind::UnknownKind, message));
                    }
                    // Sequence numbers start at 0 and never skip: a jump means lines
                    // were removed (or the file was spliced), so events are missing.
                    let expected = replay.entries.last().map_or(0, |e| e.seq + 1);
                    if entry.seq != expected {
                        let message = match entry.seq.checked_sub(expected) {
                            Some(missing) => format!(
                                "seq {} where {expected} was due: {missing} event(s) before this line are missing",
                                entry.seq
                            ),
                            None => format!(
                                "seq {} where {expected} was due: the journal goes back in its sequence",
                                entry.seq
                            ),
                        };
                        replay.problems.push(problem(ProblemKind::Gap, message));
                    }
                    replay.entries.push(entry);
                    replay.lines.push(line_no);
                }
                Err(message) => replay.problems.push(problem(
                    ProblemKind::Unreadable,
                    format!("{message}; the event it held is lost"),
                )),
            }
            replay.intact_len = next as u64;
        }
        offset = next;
    }
    replay
}

fn parse_line(line: &[u8]) -> Result<(JournalEntry, Option<String>), String> {
    if line.iter().all(u8::is_ascii_whitespace) {
        return Err("empty line".into());
    }
    let value: serde_json::Value =
        serde_json::from_slice(line).map_err(|e| format!("not JSON ({e})"))?;
    match serde_json::from_value::<JournalEntry>(value.clone()) {
        Ok(entry) => Ok((entry, None)),
        Err(err) => {
            let seq = value.get("seq").and_then(serde_json::Value::as_u64);
            let at = value
                .get("at")
                .and_then(|v| serde_json::from_value::<DateTime<Utc>>(v.clone()).ok());
            let kind = value
                .get("kind")
                .and_then(|v| v.as_str())
                .map(str::to_string);
            match (seq, at, kind) {
                (Some(seq), Some(at), Some(kind)) => Ok((
                    JournalEntry {
                        seq,
                        at,
                        event: Event::Other {
                            name: kind.clone(),
                            payload: value,
                        },
                    },
                    Some(format!(
                        "event `{kind}` not understood ({err}); kept as `other`"
                    )),
                )),
                _ => Err(format!("not a journal event ({err})")),
            }
        }
    }
}

/// An open journal, ready to append to.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
    next_seq: u64,
    len: u64,
}

impl Journal {
    /// Opens (or creates) a journal and replays it. A torn last line is copied to
    /// `<journal>.torn` and cut off, so that new events start on a clean line.
    pub fn open(path: impl AsRef<Path>) -> Result<(Journal, Replay), JournalError> {
        let path = path.as_ref().to_path_buf();
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(io)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let replay = parse(&bytes);
        if let Some(torn) = &replay.torn_tail {
            let mut aside = path.as_os_str().to_os_string();
            aside.push(".torn");
            let mut side = OpenOptions::new()
                .create(true)
                .append(true)
                .open(PathBuf::from(aside))
                .map_err(io)?;
            writeln!(side, "# torn line {} at byte {}", torn.line, torn.offset).map_err(io)?;
            side.write_all(&torn.bytes).map_err(io)?;
            side.write_all(b"\n").map_err(io)?;
            side.sync_all().map_err(io)?;
            file.set_len(torn.offset).map_err(io)?;
            file.sync_all().map_err(io)?;
        }
        let next_seq = replay.entries.last().map_or(0, |e| e.seq + 1);
        let len = replay
            .torn_tail
            .as_ref()
            .map_or(bytes.len() as u64, |t| t.offset);
        super::fs::sync_dir_of(&path);
        Ok((
            Journal {
                path,
                file,
                next_seq,
                len,
            },
            replay,
        ))
    }

    /// Path of the journal file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Sequence number the next event will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Appends an event stamped now; returns once it is on disk.
    pub fn append(&mut self, event: Event) -> Result<JournalEntry, JournalError> {
        self.append_at(event, Utc::now())
    }

    /// Appends an event with a given time (scripts and tests use their own clock);
    /// returns once it is on disk.
    pub(crate) fn append_at(
        &mut self,
        event: Event,
        at: DateTime<Utc>,
    ) -> Result<JournalEntry, JournalError> {
        let entry = JournalEntry {
            seq: self.next_seq,
            at,
            event,
        };
        let mut line = serde_json::to_vec(&entry).map_err(|e| JournalError::Serialise {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        line.push(b'\n');
        let written = self
            .file
            .write_all(&line)
            .and_then(|()| self.file.sync_data());
        if let Err(source) = written {
            // Cut back a partial line so the next append starts clean.
            let _ = self.file.set_len(self.len);
            return Err(JournalError::Io {
                path: self.path.clone(),
                source,
            });
        }
        self.len += line.len() as u64;
        self.next_seq += 1;
        Ok(entry)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at() -> DateTime<Utc> {
        DateTime::parse_from_rfc3339("2026-05-06T07:08:09Z")
            .unwrap()
            .with_timezone(&Utc)
    }

    #[test]
    fn events_round_trip_with_kebab_kinds() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (mut journal, replay) = Journal::open(&path).unwrap();
        assert!(replay.entries.is_empty());
        let events = vec![
            Event::Plan {
                step: Some(0),
                actions: vec!["(pour butter small-bowl frying-pan)".into()],
            },
            Event::ActionSent {
                index: 0,
                action: "(pour butter small-bowl frying-pan)".into(),
            },
            Event::Other {
                name: "probe-trained".into(),
                payload: serde_json::json!({"state": "melt", "accuracy": 0.97}),
            },
        ];
        for event in &events {
            journal.append_at(event.clone(), at()).unwrap();
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with(r#"{"seq":0,"at":"2026-05-06T07:08:09Z","kind":"plan""#),
            "{text}"
        );
        assert!(text.contains(r#""kind":"action-sent""#), "{text}");
        let replay = replay_file(&path);
        let back: Vec<Event> = replay.entries.into_iter().map(|e| e.event).collect();
        assert_eq!(back, events);
    }

    fn replay_file(path: &Path) -> Replay {
        super::replay(path).unwrap()
    }

    #[test]
    fn torn_last_line_is_reported_set_aside_and_cut() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (mut journal, _) = Journal::open(&path).unwrap();
        journal
            .append_at(
                Event::Stop {
                    reason: "operator".into(),
                },
                at(),
            )
            .unwrap();
        drop(journal);
        let mut file = OpenOptions::new().append(true).open(&path).unwrap();
        file.write_all(br#"{"seq":1,"at":"2026-05-06T07:08:09Z","kind":"ac"#)
            .unwrap();
        drop(file);
        let read_only = replay_file(&path);
        assert_eq!(read_only.entries.len(), 1);
        assert_eq!(read_only.torn_tail.as_ref().unwrap().line, 2);
        let (mut journal, replay) = Journal::open(&path).unwrap();
        let torn = replay.torn_tail.unwrap();
        assert_eq!(torn.offset, replay.intact_len);
        assert_eq!(journal.next_seq(), 1);
        journal
            .append_at(
                Event::Stop {
                    reason: "again".into(),
                },
                at(),
            )
            .unwrap();
        let replay = replay_file(&path);
        assert!(replay.torn_tail.is_none() && replay.problems.is_empty());
        assert_eq!(replay.entries.len(), 2);
        let aside = std::fs::read_to_string(dir.path().join("journal.jsonl.torn")).unwrap();
        assert!(aside.contains(r#""kind":"ac"#), "{aside}");
    }

    #[test]
    fn a_damaged_middle_line_is_skipped_and_unknown_kinds_kept() {
        let text = concat!(
            r#"{"seq":0,"at":"2026-05-06T07:08:09Z","kind":"stop","reason":"x"}"#,
            "\n",
            "garbage\n",
            r#"{"seq":2,"at":"2026-05-06T07:08:09Z","kind":"teleport","to":"mars"}"#,
            "\n"
        );
        let replay = parse(text.as_bytes());
        assert_eq!(replay.entries.len(), 2);
        // The garbage line, the unknown kind, and the gap the garbage line leaves.
        assert_eq!(replay.problems.len(), 3, "{:?}", replay.problems);
        assert_eq!(replay.problems[2].kind, ProblemKind::Gap);
        assert_eq!(replay.problems[0].line, 2);
        assert!(replay.problems[0].to_string().contains("not JSON"));
        assert_eq!(replay.problems[0].kind, ProblemKind::Unreadable);
        assert_eq!(replay.problems[1].kind, ProblemKind::UnknownKind);
        assert!(!replay.problems[1].loses_events());
        assert!(
            matches!(&replay.entries[1].event, Event::Other { name, .. } if name == "teleport")
        );
        assert!(replay.torn_tail.is_none());
    }

    #[test]
    fn a_missing_line_is_a_gap_in_seq() {
        let line = |seq: u64| {
            format!(r#"{{"seq":{seq},"at":"2026-05-06T07:08:09Z","kind":"stop","reason":"x"}}"#)
        };
        let text = [line(0), line(1), line(3), line(4), line(2)].join("\n") + "\n";
        let replay = parse(text.as_bytes());
        assert_eq!(replay.entries.len(), 5, "no event is dropped for a gap");
        let gaps: Vec<_> = replay
            .problems
            .iter()
            .filter(|p| p.kind == ProblemKind::Gap)
            .collect();
        assert_eq!(gaps.len(), 2, "{:?}", replay.problems);
        assert_eq!(gaps[0].line, 3);
        assert!(gaps[0].message.contains("1 event(s)"), "{}", gaps[0]);
        assert_eq!(gaps[1].line, 5);
        assert!(gaps[1].message.contains("goes back"), "{}", gaps[1]);
        assert!(gaps.iter().all(|p| p.loses_events()));
    }

    #[test]
    fn resume_point_follows_confirmations() {
        let mut replay = Replay::default();
        let events = [
            Event::Plan {
                step: None,
                actions: vec!["(a)".into(), "(b)".into(), "(c)".into()],
            },
            Event::ActionSent {
                index: 0,
                action: "(a)".into(),
            },
            Event::ActionConfirmed {
                index: 0,
                action: "(a)".into(),
            },
            Event::ActionSent {
                index: 1,
                action: "(b)".into(),
            },
            Event::ActionConfirmed {
                index: 1,
                action: "(b)".into(),
            },
            Event::ActionSent {
                index: 2,
                action: "(c)".into(),
            },
        ];
        for (seq, event) in events.into_iter().enumerate() {
            replay.entries.push(JournalEntry {
                seq: seq as u64,
                at: at(),
                event,
            });
        }
        let point = replay.resume_point();
        assert_eq!(point.confirmed, vec!["(a)", "(b)"]);
        assert_eq!(point.next_index, 2);
        assert_eq!(point.in_flight, Some((2, "(c)".to_string())));
        assert_eq!(point.last_plan.unwrap().len(), 3);
        assert_eq!(replay.confirmed_count(), 2);
        assert_eq!(replay.last_confirmed(), Some((1, "(b)")));
    }
}
