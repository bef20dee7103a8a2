use std::sync::{Arc, Mutex};

use super::*;
use crate::app::clock::ManualClock;
use crate::robot::sim::{Fault, SimConfig, SimKitchen};
use crate::robot::world::TaskModel;
use crate::robot::world::tests::task_from;

/// A journal kept in memory and shared with the test.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<Event>>>);

impl JournalSink for Shared {
    fn record(&mut self, event: Event) -> Result<(), JournalWriteError> {
        self.0.lock().unwrap().push(event);
        Ok(())
    }
}

struct Broken;

impl JournalSink for Broken {
    fn record(&mut self, _event: Event) -> Result<(), JournalWriteError> {
        let path = PathBuf::from("journal.jsonl");
        Err(JournalWriteError::Append {
            path: path.clone(),
            source: JournalError::Io {
                path,
                source: std::io::Error::from(std::io::ErrorKind::StorageFull),
            },
        })
    }
}

struct ButterProbe;

impl Recognisers for ButterProbe {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        (ingredient == "butter" && state == "melt")
            .then(|| ("butter-melting".to_string(), Duration::from_secs(300)))
    }
}

fn task() -> Arc<crate::pddl::task::Task> {
    Arc::new(task_from(
        &[
            "(in butter frying-pan)",
            "(holding arm1 butter)",
            "(stove-on frying-pan)",
            "(heat-level frying-pan middle)",
            "(heated butter frying-pan melt)",
            "(heated butter frying-pan thirty-seconds)",
        ],
        &["(holding arm1 butter)"],
        &[
            (
                "pour",
                &["butter", "frying-pan", "arm1", "stove"],
                &["(holding arm1 butter)"],
                &["(in butter frying-pan)"],
                &[],
            ),
            (
                "turn-on-stove",
                &["frying-pan", "arm2"],
                &["!(stove-on frying-pan)"],
                &["(stove-on frying-pan)", "(heat-level frying-pan middle)"],
                &[],
            ),
            (
                "turn-off-stove",
                &["middle", "frying-pan", "arm2"],
                &["(stove-on frying-pan)"],
                &[],
                &["(stove-on frying-pan)", "(heat-level frying-pan middle)"],
            ),
            (
                "heat",
                &["butter", "frying-pan", "melt"],
                &["(stove-on frying-pan)", "(in butter frying-pan)"],
                &["(heated butter frying-pan melt)"],
                &[],
            ),
            (
                "heat",
                &["butter", "frying-pan", "thirty-seconds"],
                &["(stove-on frying-pan)", "(in butter frying-pan)"],
                &["(heated butter frying-pan thirty-seconds)"],
                &[],
            ),
        ],
    ))
}

fn plan(actions: &[&str]) -> Vec<PlannedAction> {
    actions
        .iter()
        .map(|a| PlannedAction {
            action: GroundAction::parse(a).unwrap(),
            step: None,
            filled_in: false,
        })
        .collect()
}

fn runner(
    actions: &[&str],
    recognisers: &dyn Recognisers,
) -> (Runner<SimKitchen>, ManualClock, Shared) {
    let model = TaskModel::new(task());
    let atoms = model.initial_atoms();
    let journal = Shared::default();
    let executor = Executor::new(
        plan(actions),
        atoms.clone(),
        Box::new(TaskModel::new(task())),
        recognisers,
        Box::new(journal.clone()),
    );
    let sim = SimKitchen::new(
        SimConfig {
            fps: 0.0,
            seed: 3,
            ..SimConfig::default()
        },
        Box::new(model),
        atoms,
    );
    let clock = ManualClock::new();
    (
        Runner::new(executor, sim, Box::new(clock.clone())),
        clock,
        journal,
    )
}

/// Advances the clock in steps, collecting outputs, until `until` says stop.
fn run(
    runner: &mut Runner<SimKitchen>,
    clock: &ManualClock,
    seconds: f64,
    until: impl Fn(&Output) -> bool,
) -> Vec<Output> {
    let mut seen = Vec::new();
    let mut t = 0.0;
    while t < seconds {
        clock.advance(0.1);
        t += 0.1;
        let step = runner.step().unwrap();
        let stop = step.outputs.iter().any(&until);
        seen.extend(step.outputs);
        if stop {
            break;
        }
    }
    seen
}

#[test]
fn duration_states_parse_in_words_and_digits() {
    assert_eq!(
        parse_duration_state("thirty-seconds"),
        Some(Duration::from_secs(30))
    );
    assert_eq!(
        parse_duration_state("3-minutes"),
        Some(Duration::from_secs(180))
    );
    assert_eq!(
        parse_duration_state("three-minutes"),
        Some(Duration::from_secs(180))
    );
    assert_eq!(
        parse_duration_state("twenty-seconds"),
        Some(Duration::from_secs(20))
    );
    assert_eq!(
        parse_duration_state("twenty-five-seconds"),
        Some(Duration::from_secs(25))
    );
    assert_eq!(
        parse_duration_state("half-a-minute"),
        Some(Duration::from_secs(30))
    );
    assert_eq!(
        parse_duration_state("a-minute"),
        Some(Duration::from_secs(60))
    );
    assert_eq!(parse_duration_state("melted"), None);
    assert_eq!(parse_duration_state("cooked-egg"), None);
    assert_eq!(parse_duration_state("0-seconds"), None);
}

#[test]
fn the_target_state_decides_how_an_action_ends() {
    let heat = |state: &str| GroundAction::new("heat", &["butter", "frying-pan", state]);
    assert_eq!(
        ending_for(&heat("thirty-seconds"), &ButterProbe),
        Ending::Timer(Duration::from_secs(30))
    );
    assert!(
        matches!(ending_for(&heat("melt"), &ButterProbe), Ending::Detector { probe, .. } if probe == "butter-melting")
    );
    match ending_for(
        &GroundAction::new("cook", &["egg", "cooked-egg"]),
        &ButterProbe,
    ) {
        Ending::Operator { why } => assert!(
            why.contains("no recogniser exists for `cooked-egg`"),
            "{why}"
        ),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        ending_for(
            &GroundAction::new("move-to", &["stove", "sink"]),
            &ButterProbe
        ),
        Ending::Robot
    );
}

#[test]
fn a_timer_ends_the_action_and_the_plan_completes_in_order() {
    let (mut runner, clock, journal) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
            "(heat butter frying-pan thirty-seconds)",
        ],
        &NoRecognisers,
    );
    runner.input(Input::Start).unwrap();
    let outputs = run(&mut runner, &clock, 120.0, |o| *o == Output::Completed);
    assert!(outputs.contains(&Output::Completed), "{outputs:?}");
    assert!(
        runner
            .executor
            .world()
            .contains("(heated butter frying-pan thirty-seconds)")
    );
    let events = journal.0.lock().unwrap().clone();
    let timer = events.iter().find_map(|e| match e {
        Event::Other { name, payload } if name == "executor.timer-elapsed" => {
            payload["after_s"].as_f64()
        }
        _ => None,
    });
    assert!(
        timer.is_some_and(|t| (30.0..30.2).contains(&t)),
        "{timer:?}"
    );
    // Sent and confirmed alternate, in plan order.
    let order: Vec<String> = events
        .iter()
        .filter_map(|e| match e {
            Event::ActionSent { index, .. } => Some(format!("sent {index}")),
            Event::ActionConfirmed { index, .. } => Some(format!("done {index}")),
            _ => None,
        })
        .collect();
    assert_eq!(
        order,
        ["sent 0", "done 0", "sent 1", "done 1", "sent 2", "done 2"]
    );
}

#[test]
fn a_visual_state_waits_for_the_detector_or_asks_after_the_timeout() {
    let (mut runner, clock, journal) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
            "(heat butter frying-pan melt)",
        ],
        &ButterProbe,
    );
    runner.input(Input::Start).unwrap();
    let outputs = run(&mut runner, &clock, 60.0, |o| {
        matches!(o, Output::Watch { .. })
    });
    assert!(
        outputs
            .iter()
            .any(|o| matches!(o, Output::Watch { probe, .. } if probe == "butter-melting"))
    );
    // No detection for the whole timeout: the operator is asked, and may keep waiting.
    let asked = run(&mut runner, &clock, 400.0, |o| {
        matches!(o, Output::Ask { .. })
    });
    assert!(
        matches!(asked.last(), Some(Output::Ask { question, .. }) if question.contains("keep waiting")),
        "{asked:?}"
    );
    assert!(runner.executor.world().contains("(stove-on frying-pan)"));
    assert!(
        !runner
            .executor
            .world()
            .contains("(heated butter frying-pan melt)")
    );
    runner.input(Input::OperatorKeepWaiting).unwrap();
    assert!(runner.executor.next_deadline().is_some());
    // The detector then sees the change: the action finishes and the plan completes.
    runner
        .input(Input::ChangeDetected {
            probe: "butter-melting".into(),
            probability: 0.93,
            log_time_ns: Some(5),
        })
        .unwrap();
    let outputs = run(&mut runner, &clock, 5.0, |o| *o == Output::Completed);
    assert!(outputs.contains(&Output::Completed));
    assert!(
        runner
            .executor
            .world()
            .contains("(heated butter frying-pan melt)")
    );
    assert!(journal.0.lock().unwrap().iter().any(|e| matches!(e, Event::Detection { state, vessel, .. } if state == "melt" && vessel == "frying-pan")));
}

#[test]
fn without_a_recogniser_the_operator_confirms() {
    let (mut runner, clock, _) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
            "(heat butter frying-pan melt)",
        ],
        &NoRecognisers,
    );
    runner.input(Input::Start).unwrap();
    let outputs = run(&mut runner, &clock, 60.0, |o| {
        matches!(o, Output::Ask { .. })
    });
    assert!(
        matches!(outputs.last(), Some(Output::Ask { question, .. }) if question.contains("no recogniser exists"))
    );
    let idle = run(&mut runner, &clock, 100.0, |o| *o == Output::Completed);
    assert!(
        !idle.contains(&Output::Completed),
        "nothing ends it but the operator"
    );
    runner.input(Input::OperatorConfirmed).unwrap();
    assert!(
        run(&mut runner, &clock, 5.0, |o| *o == Output::Completed).contains(&Output::Completed)
    );
}

#[test]
fn a_failed_action_stops_and_offers_replanning_from_the_observed_state() {
    let (mut runner, clock, journal) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
        ],
        &NoRecognisers,
    );
    runner.robot.inject(Fault::FailNext {
        action: Some("turn-on-stove".into()),
        reason: "the knob did not turn".into(),
    });
    runner.input(Input::Start).unwrap();
    let outputs = run(&mut runner, &clock, 60.0, |o| {
        matches!(o, Output::OfferReplan { .. })
    });
    match outputs.last() {
        Some(Output::OfferReplan { from, reason }) => {
            assert_eq!(reason, "the knob did not turn");
            assert!(
                from.contains("(in butter frying-pan)"),
                "the confirmed pour holds"
            );
            assert!(!from.contains("(stove-on frying-pan)"));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        runner.executor.phase(),
        Phase::Failed { index: 1, .. }
    ));
    assert!(
        journal
            .0
            .lock()
            .unwrap()
            .iter()
            .any(|e| matches!(e, Event::ActionFailed { index: 1, .. }))
    );
}

#[test]
fn stop_cancels_the_action_and_offers_the_safe_shutdown() {
    let (mut runner, clock, journal) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
            "(heat butter frying-pan melt)",
        ],
        &NoRecognisers,
    );
    runner.input(Input::Start).unwrap();
    run(&mut runner, &clock, 60.0, |o| {
        matches!(o, Output::Ask { .. })
    });
    let step = runner.input(Input::Stop).unwrap();
    // Nothing is offered until the robot acknowledges the stop.
    assert!(
        !step
            .outputs
            .iter()
            .any(|o| matches!(o, Output::OfferSafeShutdown { .. })),
        "{:?}",
        step.outputs
    );
    assert!(runner.executor.is_stopping());
    let outputs = run(&mut runner, &clock, 1.0, |o| {
        matches!(o, Output::OfferSafeShutdown { .. })
    });
    match outputs.last() {
        Some(Output::OfferSafeShutdown { from }) => assert!(
            from.contains("(stove-on frying-pan)"),
            "the burner is known to be on"
        ),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        runner.executor.phase(),
        Phase::Stopped { index: 2 }
    ));
    assert!(
        journal
            .0
            .lock()
            .unwrap()
            .iter()
            .any(|e| matches!(e, Event::Stop { .. }))
    );
    // The robot was told: the heat action never completes.
    runner.input(Input::OperatorConfirmed).unwrap();
    run(&mut runner, &clock, 10.0, |_| false);
    assert!(
        !runner
            .robot
            .atoms()
            .contains("(heated butter frying-pan melt)")
    );
}

#[test]
fn a_disconnect_pauses_without_losing_or_repeating_an_action() {
    let (mut runner, clock, journal) = runner(
        &[
            "(pour butter frying-pan arm1 stove)",
            "(turn-on-stove frying-pan arm2)",
            "(heat butter frying-pan thirty-seconds)",
        ],
        &NoRecognisers,
    );
    runner.robot.inject(Fault::Disconnect {
        from: Duration::from_secs(2),
        until: Duration::from_secs(60),
    });
    runner.input(Input::Start).unwrap();
    run(&mut runner, &clock, 50.0, |_| false);
    assert!(
        !runner.executor.world().contains("(in butter frying-pan)"),
        "not confirmed while unreachable"
    );
    let outputs = run(&mut runner, &clock, 120.0, |o| *o == Output::Completed);
    assert!(outputs.contains(&Output::Completed));
    let events = journal.0.lock().unwrap().clone();
    let sent = events
        .iter()
        .filter(|e| matches!(e, Event::ActionSent { .. }))
        .count();
    let confirmed = events
        .iter()
        .filter(|e| matches!(e, Event::ActionConfirmed { .. }))
        .count();
    assert_eq!((sent, confirmed), (3, 3), "each action once: {events:?}");
}

#[test]
fn a_send_refused_unsent_journals_the_lost_link_before_its_return() {
    // The refusal can be the executor's first news of the loss, ahead of the robot's
    // connection report: the journal must still show the loss that `robot-back` ends.
    let journal = Shared::default();
    let model = TaskModel::new(task());
    let mut executor = Executor::new(
        plan(&["(pour butter frying-pan arm1 stove)"]),
        model.initial_atoms(),
        Box::new(model),
        &NoRecognisers,
        Box::new(journal.clone()),
    );
    let now = Duration::from_secs(1);
    let sent = executor.handle(now, Input::Start).unwrap();
    let Some(Output::Send { id, action }) = sent.first().cloned() else {
        panic!("the first action is sent: {sent:?}");
    };
    executor
        .handle(
            now,
            Input::NotSent {
                id,
                reason: "not connected".into(),
            },
        )
        .unwrap();
    let back = executor
        .handle(
            now,
            Input::Robot(RobotEvent::Connection(
                crate::robot::ConnectionState::Connected,
            )),
        )
        .unwrap();
    assert!(
        matches!(back.as_slice(), [Output::Send { action: again, .. }] if *again == action),
        "the same action is sent again once the robot is back: {back:?}"
    );
    let notes: Vec<String> = journal
        .0
        .lock()
        .unwrap()
        .iter()
        .filter_map(|e| match e {
            Event::Other { name, .. } => Some(name.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(
        notes,
        [NOT_SENT, "executor.robot-lost", "executor.robot-back"],
        "{notes:?}"
    );
}

#[test]
fn a_journal_that_cannot_be_written_halts_before_anything_is_sent() {
    let model = TaskModel::new(task());
    let atoms = model.initial_atoms();
    let mut executor = Executor::new(
        plan(&["(pour butter frying-pan arm1 stove)"]),
        atoms,
        Box::new(model),
        &NoRecognisers,
        Box::new(Broken),
    );
    let err = executor.handle(Duration::ZERO, Input::Start).unwrap_err();
    assert!(err.to_string().contains("journal.jsonl"), "{err}");
    // The halt keeps why the disk refused, for whoever decides what to do about it.
    let ExecutorError::Journal(JournalWriteError::Append {
        source: JournalError::Io { source, .. },
        ..
    }) = &err
    else {
        panic!("not an append failure: {err:?}");
    };
    assert_eq!(source.kind(), std::io::ErrorKind::StorageFull);
    assert_eq!(*executor.phase(), Phase::Ready);
}
