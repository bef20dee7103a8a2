//! The scripted headless runner: the same application core as the console, driven by a
//! script of command names instead of a terminal.
//!
//! The script language is described in [`SCRIPT_REFERENCE`], which `souschef run
//! --help` prints.

use std::fmt;
use std::io::Write;
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::json;
use tokio::sync::mpsc::UnboundedReceiver;

use crate::app::command::Command;
use crate::app::effect::{Effect, Message, Report};
use crate::app::runtime::{Runtime, Services, channel};
use crate::app::state::{AppState, ExecMode, Overlay, Screen, StepStatus, WorkStatus};
use crate::app::update::{App, normalize_fact};

/// The script language as `souschef run --help` prints it. Every indented line that
/// starts with `wait` or `expect` is an example a test parses, so this list and the
/// parser cannot drift apart.
pub const SCRIPT_REFERENCE: &str = "\
Scripts (--headless --script FILE): one instruction per line, `#` starts a comment.
An instruction is a console command as the palette writes it (`approve`,
`insert-step pour(egg, frying-pan)`), or one of:
  wait CONDITION [TIMEOUT]   wait until it holds (TIMEOUT like 30s or 500ms; 60s if none)
  expect CONDITION           fail unless it holds now
  pause DURATION             let time pass (1.5s, 200ms)

Conditions:
  wait converted             the conversion is done (a failed one ends the wait at once)
  wait planned               a plan is done and not stale
  wait idle                  nothing converts, plans or moves
  wait action-done           one more action finished since the previous instruction
  wait state-change          one more change of the food detected since then
  wait question              a question waits for yes or no
  expect step 2 done         step N is done, running, waiting, failed or unplanned
  expect fact (in butter frying-pan)
  expect not fact (stove-on frying-pan)
  expect mode manual         manual, step, auto, stopping or stopped
  expect screen labelling    main or labelling
  expect label melted-butter 7.5
                             a label for the state (at that time, in seconds)
  expect frame               the labelling desk shows the frame at its cursor
  expect actions 18          the plan has that many actions
  expect message converted   the message line contains the text

The journal is printed on stdout as JSON lines, with one line per wait and expect.
Exit code 0 when the script ran to its end, 1 when a wait or expect failed, 2 for a
script that does not parse.
Example: tests/scripts/cook-butter-sunny-side-up.script cooks the bundled recipe.
";

/// Why a script could not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    /// The script itself is malformed.
    #[error("{file}:{line}: {message}")]
    Script {
        file: String,
        line: usize,
        message: String,
    },
    /// An expectation did not hold.
    #[error("{file}:{line}: expectation failed: {condition}: {found}")]
    Expectation {
        file: String,
        line: usize,
        condition: String,
        found: String,
    },
    /// A wait ran out of time.
    #[error("{file}:{line}: timed out after {seconds} s waiting for {condition}: {found}")]
    Timeout {
        file: String,
        line: usize,
        condition: String,
        seconds: f64,
        found: String,
    },
    #[error("cannot run the script: {0}")]
    Io(#[from] std::io::Error),
}

impl HeadlessError {
    /// True for a malformed script (exit code 2); false for a run that failed (1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, HeadlessError::Script { .. } | HeadlessError::Io(_))
    }
}

/// A condition on the application state (or on what happened since the last line).
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    Converted,
    Planned,
    Idle,
    ActionDone,
    StateChange,
    Question,
    Step(usize, StepStatus),
    Fact(String),
    NotFact(String),
    Mode(ExecMode),
    Screen(Screen),
    Label(String, Option<f64>),
    Actions(usize),
    Message(String),
    /// The labelling desk shows the decoded frame at its cursor.
    Frame,
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Converted => write!(f, "converted"),
            Condition::Planned => write!(f, "planned"),
            Condition::Idle => write!(f, "idle"),
            Condition::ActionDone => write!(f, "action-done"),
            Condition::StateChange => write!(f, "state-change"),
            Condition::Question => write!(f, "question"),
            Condition::Step(n, status) => {
                write!(f, "step {n} {}", status_name(*status))
            }
            Condition::Fact(fact) => write!(f, "fact {fact}"),
            Condition::NotFact(fact) => write!(f, "not fact {fact}"),
            Condition::Mode(mode) => write!(f, "mode {}", mode.name().to_lowercase()),
            Condition::Screen(screen) => write!(f, "screen {}", screen.name()),
            Condition::Label(state, Some(at)) => write!(f, "label {state} {at}"),
            Condition::Label(state, None) => write!(f, "label {state}"),
            Condition::Actions(n) => write!(f, "actions {n}"),
            Condition::Message(text) => write!(f, "message {text}"),
            Condition::Frame => write!(f, "frame"),
        }
    }
}

fn status_name(status: StepStatus) -> &'static str {
    match status {
        StepStatus::Waiting => "waiting",
        StepStatus::Running => "running",
        StepStatus::Done => "done",
        StepStatus::Failed => "failed",
        StepStatus::Unplanned => "unplanned",
    }
}

fn parse_condition(text: &str) -> Result<Condition, String> {
    let text = text.trim();
    let (head, rest) = text
        .split_once(char::is_whitespace)
        .map_or((text, ""), |(h, r)| (h, r.trim()));
    let no_rest = |c: Condition| {
        if rest.is_empty() {
            Ok(c)
        } else {
            Err(format!("`{head}` takes nothing after it (got `{rest}`)"))
        }
    };
    match head {
        "converted" | "conversion" => no_rest(Condition::Converted),
        "planned" | "plan" => no_rest(Condition::Planned),
        "idle" => no_rest(Condition::Idle),
        "action-done" => no_rest(Condition::ActionDone),
        "state-change" => no_rest(Condition::StateChange),
        "question" => no_rest(Condition::Question),
        "frame" => no_rest(Condition::Frame),
        "step" => {
            let words: Vec<&str> = rest.split_whitespace().collect();
            let [n, status] = words[..] else {
                return Err("write `step N done|running|waiting|failed|unplanned`".to_string());
            };
            let n: usize = n
                .parse()
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| format!("`{n}` is not a step number (from 1)"))?;
            let status = match status {
                "done" => StepStatus::Done,
                "running" => StepStatus::Running,
                "waiting" => StepStatus::Waiting,
                "failed" => StepStatus::Failed,
                "unplanned" => StepStatus::Unplanned,
                other => return Err(format!("unknown step status `{other}`")),
            };
            Ok(Condition::Step(n, status))
        }
        "fact" => Ok(Condition::Fact(normalize_fact(rest)?)),
        "not" => {
            let fact = rest
                .strip_prefix("fact")
                .ok_or_else(|| "write `not fact (pred args)`".to_string())?;
            Ok(Condition::NotFact(normalize_fact(fact)?))
        }
        "mode" => Ok(Condition::Mode(match rest {
            "manual" => ExecMode::Manual,
            "step" => ExecMode::Step,
            "auto" => ExecMode::Auto,
            "stopping" => ExecMode::Stopping,
            "stopped" => ExecMode::Stopped,
            other => {
                return Err(format!(
                    "unknown mode `{other}` (manual, step, auto, stopping, stopped)"
                ));
            }
        })),
        "screen" => Ok(Condition::Screen(match rest {
            "main" => Screen::Main,
            "labelling" => Screen::Labelling,
            other => return Err(format!("unknown screen `{other}` (main, labelling)")),
        })),
        "label" => {
            let words: Vec<&str> = rest.split_whitespace().collect();
            match words[..] {
                [state] => Ok(Condition::Label(state.to_string(), None)),
                [state, at] => {
                    let at: f64 = at
                        .trim_end_matches('s')
                        .parse()
                        .map_err(|_| format!("`{at}` is not a time"))?;
                    Ok(Condition::Label(state.to_string(), Some(at)))
                }
                _ => Err("write `label STATE [SECONDS]`".to_string()),
            }
        }
        "actions" => rest
            .parse()
            .map(Condition::Actions)
            .map_err(|_| format!("`{rest}` is not a number of actions")),
        "message" if !rest.is_empty() => Ok(Condition::Message(rest.to_string())),
        other => Err(format!("unknown condition `{other}`")),
    }
}

/// One instruction of a script.
#[derive(Debug, Clone, PartialEq)]
pub enum Instruction {
    Command(Command),
    Wait { condition: Condition, timeout: f64 },
    Expect(Condition),
    Pause(f64),
}

/// A parsed script: instructions with their line numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    pub file: String,
    pub lines: Vec<(usize, Instruction)>,
}

/// The timeout of a `wait` without one.
pub(crate) const DEFAULT_TIMEOUT: f64 = 60.0;

fn parse_duration(word: &str) -> Option<f64> {
    let number = word.strip_suffix("ms").map_or_else(
        || word.strip_suffix('s').and_then(|n| n.parse::<f64>().ok()),
        |ms| ms.parse::<f64>().ok().map(|v| v / 1000.0),
    )?;
    (number.is_finite() && number >= 0.0).then_some(number)
}

impl Script {
    /// Parses a script; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Script, HeadlessError> {
        let mut lines = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let text = raw.split_once('#').map_or(raw, |(code, _)| code).trim();
            if text.is_empty() {
                continue;
            }
            let error = |message: String| HeadlessError::Script {
                file: file.to_string(),
                line,
                message,
            };
            let (head, rest) = text
                .split_once(char::is_whitespace)
                .map_or((text, ""), |(h, r)| (h, r.trim()));
            let instruction = match head {
                "wait" => {
                    let (condition, timeout) = match rest.rsplit_once(char::is_whitespace) {
                        Some((condition, last)) if parse_duration(last).is_some() => {
                            (condition, parse_duration(last).unwrap_or(DEFAULT_TIMEOUT))
                        }
                        _ => (rest, DEFAULT_TIMEOUT),
                    };
                    Instruction::Wait {
                        condition: parse_condition(condition).map_err(error)?,
                        timeout,
                    }
                }
                "expect" => Instruction::Expect(parse_condition(rest).map_err(error)?),
                "pause" => Instruction::Pause(
                    parse_duration(rest)
                        .ok_or_else(|| error(format!("`{rest}` is not a duration like 1.5s")))?,
                ),
                _ => {
                    Instruction::Command(text.parse::<Command>().map_err(|e| error(e.to_string()))?)
                }
            };
            lines.push((line, instruction));
        }
        Ok(Script {
            file: file.to_string(),
            lines,
        })
    }
}

/// Counters of events that `wait action-done` and `wait state-change` look for.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    actions_done: usize,
    changes: usize,
}

/// True when `condition` waits for a conversion or a plan that has failed: nothing
/// but a new command can change that, and a script's wait issues none.
fn failed_for_good(condition: &Condition, state: &AppState) -> bool {
    match condition {
        Condition::Converted => matches!(state.conversion.status, WorkStatus::Failed(_)),
        Condition::Planned => matches!(state.plan.status, WorkStatus::Failed(_)),
        _ => false,
    }
}

/// Whether the condition holds, and if not, what was found instead.
fn check(condition: &Condition, state: &AppState, seen: Seen, mark: Seen) -> Result<(), String> {
    let ok = |holds: bool, found: String| if holds { Ok(()) } else { Err(found) };
    match condition {
        Condition::Converted => match &state.conversion.status {
            WorkStatus::Done => Ok(()),
            WorkStatus::Failed(e) => Err(format!("conversion failed: {e}")),
            other => Err(format!("conversion is {other:?}")),
        },
        Condition::Planned => match &state.plan.status {
            WorkStatus::Done if !state.plan.stale => Ok(()),
            WorkStatus::Done => Err("the plan is stale".to_string()),
            WorkStatus::Failed(e) => Err(format!("planning failed: {e}")),
            other => Err(format!("planning is {other:?}")),
        },
        Condition::Idle => ok(
            state.conversion.status != WorkStatus::Running
                && state.plan.status != WorkStatus::Running
                && !state.robot.moving,
            "work is still running".to_string(),
        ),
        Condition::ActionDone => ok(
            seen.actions_done > mark.actions_done,
            format!("{} actions done so far", seen.actions_done),
        ),
        Condition::StateChange => ok(
            seen.changes > mark.changes,
            format!("{} state changes detected so far", seen.changes),
        ),
        Condition::Question => ok(
            matches!(state.overlay, Overlay::Confirm(_)),
            "no question is open".to_string(),
        ),
        Condition::Step(n, status) => match state.plan.steps.get(n - 1) {
            Some(step) => ok(
                step.status() == *status,
                format!("step {n} is {}", status_name(step.status())),
            ),
            None => Err(format!("the plan has {} steps", state.plan.steps.len())),
        },
        Condition::Fact(fact) => ok(
            state.world.facts.contains(fact),
            format!("{fact} is not in the world state"),
        ),
        Condition::NotFact(fact) => ok(
            !state.world.facts.contains(fact),
            format!("{fact} is in the world state"),
        ),
        Condition::Mode(mode) => ok(
            state.exec == *mode,
            format!("the mode is {}", state.exec.name()),
        ),
        Condition::Screen(screen) => ok(
            state.screen == *screen,
            format!("the screen is {}", state.screen.name()),
        ),
        Condition::Label(name, at) => {
            let Some(view) = &state.labelling else {
                return Err("no recording is open".to_string());
            };
            let found = view.labels.iter().any(|l| {
                l.state == *name && at.is_none_or(|t| (l.at - t).abs() <= view.frame_step())
            });
            let labels: Vec<String> = view
                .labels
                .iter()
                .map(|l| format!("{} @ {:.2}", l.state, l.at))
                .collect();
            ok(found, format!("labels: [{}]", labels.join(", ")))
        }
        Condition::Frame => {
            let Some(view) = &state.labelling else {
                return Err("no recording is open".to_string());
            };
            ok(
                view.frame.is_some() && view.frame_at == Some(view.cursor),
                match view.frame_at {
                    Some(at) => format!(
                        "the frame shown is at {at:.2} s, the cursor at {:.2} s",
                        view.cursor
                    ),
                    None => "no frame is decoded yet".to_string(),
                },
            )
        }
        Condition::Actions(n) => ok(
            state.plan.total_actions() == *n,
            format!("the plan has {} actions", state.plan.total_actions()),
        ),
        Condition::Message(text) => {
            let found = state
                .message
                .as_ref()
                .map(|(_, m)| m.as_str())
                .unwrap_or("");
            ok(
                found.contains(text.as_str()),
                format!("the message is `{found}`"),
            )
        }
    }
}

struct Runner<'a, W: Write> {
    app: App,
    effects: Runtime,
    inbox: UnboundedReceiver<Message>,
    seen: Seen,
    out: &'a mut W,
}

impl<W: Write> Runner<'_, W> {
    fn apply(&mut self, message: Message) -> bool {
        if let Message::Report(report) = &message {
            match report {
                Report::ActionDone { .. } => self.seen.actions_done += 1,
                Report::ChangeDetected { .. } => self.seen.changes += 1,
                _ => {}
            }
        }
        let mut go_on = true;
        for effect in self.app.update(message) {
            if let Effect::Record(event) = &effect
                && let Ok(line) = serde_json::to_string(event)
            {
                // The journal goes out as it happens; a closed stdout must not stop the run.
                let _ = writeln!(self.out, "{line}");
            }
            go_on &= self.effects.run(effect);
        }
        go_on
    }

    fn drain(&mut self) -> bool {
        let mut go_on = true;
        while let Ok(message) = self.inbox.try_recv() {
            go_on &= self.apply(message);
        }
        go_on
    }

    fn print(&mut self, value: serde_json::Value) -> std::io::Result<()> {
        writeln!(self.out, "{value}")?;
        self.out.flush()
    }

    async fn wait_until(&mut self, deadline: Instant) -> bool {
        let sleep = tokio::time::sleep_until(deadline.into());
        tokio::select! {
            message = self.inbox.recv() => match message {
                Some(message) => self.apply(message),
                None => false,
            },
            _ = sleep => true,
        }
    }
}

/// Runs a script against the application; returns the final state. Journal lines and
/// the runner's own notes go to `out` as JSON lines.
pub async fn run_script<W: Write>(
    app: App,
    services: Arc<dyn Services>,
    script: &Script,
    out: &mut W,
) -> Result<AppState, HeadlessError> {
    let (reporter, inbox) = channel();
    let effects = Runtime::new(services, reporter);
    let mut runner = Runner {
        app,
        effects,
        inbox,
        seen: Seen::default(),
        out,
    };
    let mut mark = Seen::default();
    let file = script.file.clone();
    for (line, instruction) in &script.lines {
        let line = *line;
        runner.drain();
        match instruction {
            Instruction::Command(command) => {
                if !runner.apply(Message::Command(command.clone())) {
                    // `quit`: give the last effects a moment to land, then end.
                    tokio::task::yield_now().await;
                    runner.drain();
                    break;
                }
            }
            Instruction::Pause(seconds) => {
                let deadline = Instant::now() + Duration::from_secs_f64(*seconds);
                while Instant::now() < deadline {
                    runner.wait_until(deadline).await;
                }
            }
            Instruction::Expect(condition) => {
                if let Err(found) = check(condition, runner.app.state(), runner.seen, mark) {
                    runner.print(json!({"event": "expect-failed", "line": line,
                        "condition": condition.to_string(), "found": found}))?;
                    return Err(HeadlessError::Expectation {
                        file,
                        line,
                        condition: condition.to_string(),
                        found,
                    });
                }
                runner.print(
                    json!({"event": "expect-ok", "line": line, "condition": condition.to_string()}),
                )?;
            }
            Instruction::Wait { condition, timeout } => {
                let started = Instant::now();
                let deadline = started + Duration::from_secs_f64(*timeout);
                loop {
                    runner.drain();
                    match check(condition, runner.app.state(), runner.seen, mark) {
                        Ok(()) => break,
                        // Waiting longer cannot help once the work it waits for failed.
                        Err(found) if failed_for_good(condition, runner.app.state()) => {
                            runner.print(json!({"event": "wait-failed", "line": line,
                                "condition": condition.to_string(), "found": found}))?;
                            return Err(HeadlessError::Expectation {
                                file,
                                line,
                                condition: condition.to_string(),
                                found,
                            });
                        }
                        Err(found) if Instant::now() >= deadline => {
                            runner.print(json!({"event": "wait-timeout", "line": line,
                                "condition": condition.to_string(), "found": found}))?;
                            return Err(HeadlessError::Timeout {
                                file,
                                line,
                                condition: condition.to_string(),
                                seconds: *timeout,
                                found,
                            });
                        }
                        Err(_) => {
                            runner.wait_until(deadline).await;
                        }
                    }
                }
                runner.print(json!({"event": "wait-ok", "line": line,
                    "condition": condition.to_string(),
                    "seconds": (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0}))?;
            }
        }
        if !matches!(instruction, Instruction::Expect(_)) {
            mark = runner.seen;
        }
        if runner.app.state().quit {
            break;
        }
    }
    runner.drain();
    Ok(runner.app.state().clone())
}

/// Runs a script on a fresh tokio runtime, printing to stdout.
pub fn run_blocking(
    app: App,
    services: Arc<dyn Services>,
    script: &Script,
) -> Result<AppState, HeadlessError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let mut stdout = std::io::stdout();
    let outcome = runtime.block_on(run_script(app, services, script, &mut stdout));
    runtime.shutdown_timeout(Duration::from_millis(200));
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Which condition this is, by a match the compiler keeps complete.
    fn kind(condition: &Condition) -> usize {
        match condition {
            Condition::Converted => 0,
            Condition::Planned => 1,
            Condition::Idle => 2,
            Condition::ActionDone => 3,
            Condition::StateChange => 4,
            Condition::Question => 5,
            Condition::Step(..) => 6,
            Condition::Fact(_) => 7,
            Condition::NotFact(_) => 8,
            Condition::Mode(_) => 9,
            Condition::Screen(_) => 10,
            Condition::Label(..) => 11,
            Condition::Actions(_) => 12,
            Condition::Message(_) => 13,
            Condition::Frame => 14,
        }
    }
    const CONDITION_KINDS: usize = 15;

    #[test]
    fn the_reference_shows_every_condition_and_each_example_parses() {
        let mut shown = std::collections::BTreeSet::new();
        for line in SCRIPT_REFERENCE.lines() {
            let example = line.trim_start();
            if !line.starts_with("  ")
                || !(example.starts_with("wait ") || example.starts_with("expect "))
            {
                continue;
            }
            if example.contains("CONDITION") {
                continue;
            }
            // The example ends where its description starts, after a run of spaces.
            let example = example.split("  ").next().unwrap_or(example);
            let script = Script::parse("reference", example)
                .unwrap_or_else(|e| panic!("`{example}` does not parse: {e}"));
            let [(_, instruction)] = &script.lines[..] else {
                panic!("`{example}` is not one instruction");
            };
            let condition = match instruction {
                Instruction::Wait { condition, .. } | Instruction::Expect(condition) => condition,
                other => panic!("`{example}` parsed as {other:?}"),
            };
            shown.insert(kind(condition));
        }
        assert_eq!(shown.len(), CONDITION_KINDS, "conditions shown: {shown:?}");
    }

    #[test]
    fn scripts_parse_commands_waits_and_expectations() {
        let script = Script::parse(
            "s.txt",
            "# a comment\nconvert\nwait converted 5s\nexpect step 2 done\n\
             expect fact (in Butter  frying-pan)\nwait not fact (tap-open)\npause 250ms\n",
        )
        .unwrap();
        assert_eq!(
            script.lines,
            [
                (2, Instruction::Command(Command::Convert)),
                (
                    3,
                    Instruction::Wait {
                        condition: Condition::Converted,
                        timeout: 5.0
                    }
                ),
                (4, Instruction::Expect(Condition::Step(2, StepStatus::Done))),
                (
                    5,
                    Instruction::Expect(Condition::Fact("(in butter frying-pan)".into()))
                ),
                (
                    6,
                    Instruction::Wait {
                        condition: Condition::NotFact("(tap-open)".into()),
                        timeout: DEFAULT_TIMEOUT
                    }
                ),
                (7, Instruction::Pause(0.25)),
            ]
        );
    }

    #[test]
    fn script_errors_name_the_file_and_line() {
        let err = Script::parse("s.txt", "convert\n\naprove\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "s.txt:3: unknown command `aprove` (did you mean `approve`?)"
        );
        let err = Script::parse("s.txt", "wait step three done\n").unwrap_err();
        assert!(err.to_string().starts_with("s.txt:1: "), "{err}");
        assert!(err.is_bad_input());
        let err = Script::parse("s.txt", "expect fact in butter pan\n").unwrap_err();
        assert!(err.to_string().contains("not a fact"), "{err}");
    }

    #[test]
    fn the_frame_condition_holds_only_once_the_frame_at_the_cursor_arrived() {
        let seen = Seen::default();
        let mut state = AppState::default();
        let err = check(&Condition::Frame, &state, seen, seen).unwrap_err();
        assert_eq!(err, "no recording is open");
        let mut view = crate::app::update::new_labelling_view("take.mcap", 3.0, 10.0, vec![]);
        view.cursor = 2.0;
        view.frame = Some(Arc::new(crate::app::state::Picture {
            width: 1,
            height: 1,
            rgb: vec![0; 3],
            generation: 0,
        }));
        view.frame_at = Some(0.0);
        state.labelling = Some(view);
        let err = check(&Condition::Frame, &state, seen, seen).unwrap_err();
        assert!(err.contains("at 0.00 s, the cursor at 2.00 s"), "{err}");
        state.labelling.as_mut().unwrap().frame_at = Some(2.0);
        assert_eq!(check(&Condition::Frame, &state, seen, seen), Ok(()));
    }
}
