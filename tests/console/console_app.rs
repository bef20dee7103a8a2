//! The application core driven by messages, as the console and the scripts drive it:
//! approval, stop, quit, editing with live validation, the palette and labelling.

use std::sync::Arc;

use souschef::app::command::Pane;
use souschef::app::effect::{Converted, Effect, Message, Planned, Report};
use souschef::app::labelling::DeskError;
use souschef::app::saved::SavedError;
use souschef::app::services::ServiceError;
use souschef::app::state::{
    ActionStatus, AppState, ExecMode, Level, LineInput, Overlay, PlanAction, PlanStep,
    PromptPurpose, Question, RecipeView, Screen, StepStatus, TextEdit, WorkStatus,
};
use souschef::app::update::{App, ShapeChecker, new_labelling_view, waiting_step};
use souschef::app::{ManualClock, PlanMode};
use souschef::session::labels::LabelError;

use crate::{act, butter_steps};

fn app() -> (App, ManualClock) {
    let clock = ManualClock::new();
    let state = AppState {
        recipe: RecipeView::from_text("r", "Melt the butter.\nFry the egg.\n"),
        ..AppState::default()
    };
    (
        App::new(state, Arc::new(clock.clone()), Arc::new(ShapeChecker)),
        clock,
    )
}

fn run(app: &mut App, command: &str) -> Vec<Effect> {
    app.update(Message::Command(command.parse().unwrap()))
}

fn without_records(effects: Vec<Effect>) -> Vec<Effect> {
    effects
        .into_iter()
        .filter(|e| !matches!(e, Effect::Record(_)))
        .collect()
}

fn planned_app() -> App {
    planned_app_saved(&[])
}

/// The planned app of a session that had `saved` as its saved sequence.
fn planned_app_saved(saved: &[&str]) -> App {
    let (app, _) = app();
    let mut state = app.state().clone();
    state.session.saved.calls = saved.iter().map(|c| c.to_string()).collect();
    let mut app = App::new(state, Arc::new(ManualClock::new()), Arc::new(ShapeChecker));
    run(&mut app, "convert");
    app.update(Message::Report(Report::Converted(Ok(Converted {
        backend: "offline".into(),
        model: String::new(),
        calls: vec![
            ("pour(butter, frying-pan)".into(), Some(1)),
            ("heat(butter, melted-butter)".into(), Some(1)),
        ],
        attempts: vec![vec![]],
        warnings: vec![],
    }))));
    let effects = without_records(run(&mut app, "plan"));
    assert!(matches!(&effects[..], [Effect::Plan(r)] if r.from_step == 0 && r.calls.len() == 2));
    app.update(Message::Report(Report::Planned(Ok(Planned {
        mode: PlanMode::Stepwise,
        from_step: 0,
        steps: butter_steps(),
        initial_state: vec![
            "(robot-at stove)".into(),
            "(at butter stove)".into(),
            "(arm-free arm1)".into(),
            "(arm-free arm2)".into(),
        ],
    }))));
    app
}

fn done(app: &mut App, step: usize, action: usize, facts: &[&str]) -> Vec<Effect> {
    without_records(app.update(Message::Report(Report::ActionDone {
        step,
        action,
        facts: facts.iter().map(|s| s.to_string()).collect(),
    })))
}

#[test]
fn approve_sends_one_action_at_a_time_and_marks_it_running() {
    let mut app = planned_app();
    assert_eq!(app.state().plan.status, WorkStatus::Done);
    assert!(app.state().world.facts.contains("(robot-at stove)"));
    let effects = without_records(run(&mut app, "approve"));
    assert_eq!(
        effects,
        [Effect::Execute {
            step: 0,
            action: 0,
            ground: act("(hold butter arm1 stove)")
        }]
    );
    assert!(app.state().robot.moving);
    let message = |app: &App| {
        app.state()
            .message
            .clone()
            .map(|(_, m)| m)
            .unwrap_or_default()
    };
    assert_eq!(message(&app), "running (hold butter arm1 stove)");
    // A second approval while the action runs sends nothing.
    assert!(without_records(run(&mut app, "approve")).is_empty());
    assert_eq!(message(&app), "(hold butter arm1 stove) is still running");
    // Manual mode: when the action is done, nothing else starts, and the message
    // line no longer says it runs.
    assert!(done(&mut app, 0, 0, &["(holding arm1 butter)"]).is_empty());
    assert_eq!(message(&app), "done: (hold butter arm1 stove)");
    assert!(app.state().world.facts.contains("(holding arm1 butter)"));
    assert_eq!(
        app.state().world.removed().cloned().collect::<Vec<_>>(),
        [
            "(arm-free arm1)",
            "(arm-free arm2)",
            "(at butter stove)",
            "(robot-at stove)"
        ]
    );
}

#[test]
fn the_robots_progress_does_not_hide_an_error() {
    let mut app = planned_app();
    run(&mut app, "approve");
    let full = std::io::Error::new(std::io::ErrorKind::StorageFull, "disk full");
    let unwritten = ServiceError::Labelling(DeskError::Labels(LabelError::Io {
        path: "labels.json".into(),
        source: full,
    }));
    app.update(Message::Report(Report::LabelWritten(Err(unwritten.into()))));
    done(&mut app, 0, 0, &[]);
    let (level, text) = app.state().message.clone().unwrap();
    assert_eq!(
        (level, text.as_str()),
        (Level::Error, "labels.json: disk full")
    );
    // The log still has the progress.
    assert!(
        app.state()
            .log
            .iter()
            .any(|e| e.text == "done: (hold butter arm1 stove)")
    );
}

#[test]
fn approve_step_runs_the_rest_of_the_step_then_stops() {
    let mut app = planned_app();
    run(&mut app, "approve-step");
    let next = done(&mut app, 0, 0, &[]);
    assert!(matches!(
        &next[..],
        [Effect::Execute {
            step: 0,
            action: 1,
            ..
        }]
    ));
    let after_step = done(&mut app, 0, 1, &[]);
    assert!(after_step.is_empty(), "{after_step:?}");
    assert_eq!(app.state().plan.steps[0].status(), StepStatus::Done);
    assert_eq!(app.state().exec, ExecMode::Manual);
}

#[test]
fn auto_pauses_before_an_action_that_waits_on_the_food() {
    let mut app = planned_app();
    run(&mut app, "auto");
    for action in 0..2 {
        let next = done(&mut app, 0, action, &[]);
        assert!(matches!(&next[..], [Effect::Execute { .. }]), "{next:?}");
    }
    // (turn-on-stove ...) is done; (heat ...) waits on the food, so auto pauses.
    assert!(done(&mut app, 1, 0, &[]).is_empty());
    assert_eq!(app.state().exec, ExecMode::Manual);
    assert_eq!(app.state().plan.current(), Some((1, 1)));
}

#[test]
fn stop_works_from_any_overlay_and_offers_the_safe_shutdown() {
    let mut app = planned_app();
    run(&mut app, "approve");
    for overlay in [
        Overlay::Help,
        Overlay::Palette(LineInput::with_text("pla")),
        Overlay::Confirm(Question::Quit { reason: "x".into() }),
    ] {
        let mut state = app.state().clone();
        state.overlay = overlay;
        let mut probe = App::new(state, Arc::new(ManualClock::new()), Arc::new(ShapeChecker));
        let effects = run(&mut probe, "stop");
        assert_eq!(
            effects.first(),
            Some(&Effect::Stop),
            "the stop goes out first"
        );
        assert_eq!(without_records(effects), [Effect::Stop]);
        // Until the robot acknowledges, nothing can be approved and nothing is offered.
        assert_eq!(probe.state().exec, ExecMode::Stopping);
        assert!(!matches!(probe.state().overlay, Overlay::Confirm(_)));
        assert!(without_records(run(&mut probe, "approve")).is_empty());
        probe.update(Message::Report(Report::Stopped { facts: None }));
        assert_eq!(probe.state().exec, ExecMode::Stopped);
        assert_eq!(
            probe.state().overlay,
            Overlay::Confirm(Question::SafeShutdown)
        );
    }
    run(&mut app, "stop");
    // The robot finished grasping before the stop reached it: the offer starts there.
    let mut acknowledged: Vec<String> = app.state().world.facts.iter().cloned().collect();
    acknowledged.push("(holding arm1 small-bowl)".into());
    app.update(Message::Report(Report::Stopped {
        facts: Some(acknowledged.clone()),
    }));
    assert!(!app.state().robot.moving);
    assert!(
        app.state()
            .world
            .facts
            .contains("(holding arm1 small-bowl)")
    );
    assert_eq!(
        app.state().plan.steps[0].actions[0].status,
        ActionStatus::Waiting
    );
    let effects = without_records(run(&mut app, "yes"));
    assert!(
        matches!(&effects[..], [Effect::PlanSafeShutdown { start }] if start.contains(&"(holding arm1 small-bowl)".to_string())),
        "the safe shutdown plans from the acknowledged world: {effects:?}"
    );
    // The message counts what the shutdown does, and says when it has nothing to do.
    for (actions, said) in [
        (
            0,
            "safe shutdown: nothing to do, the kitchen is already safe",
        ),
        (1, "safe shutdown: 1 action; approve-step runs it"),
        (2, "safe shutdown: 2 actions; approve-step runs them"),
    ] {
        let step = PlanStep {
            function: "safe shutdown".into(),
            actions: (0..actions)
                .map(|_| PlanAction {
                    action: act("(turn-off-stove middle frying-pan arm1)"),
                    filled_in: true,
                    status: ActionStatus::Waiting,
                })
                .collect(),
            state_after: Vec::new(),
            explanation: None,
        };
        app.update(Message::Report(Report::SafeShutdownPlanned(Ok(step))));
        assert_eq!(app.state().message.clone().unwrap().1, said);
    }
}

#[test]
fn quit_asks_while_the_robot_moves_or_work_is_unsaved() {
    let mut app = planned_app();
    run(&mut app, "approve");
    assert!(without_records(run(&mut app, "quit")).is_empty());
    assert!(matches!(
        &app.state().overlay,
        Overlay::Confirm(Question::Quit { reason }) if reason.contains("moving")
    ));
    run(&mut app, "no");
    assert!(!app.state().quit);
    let effects = without_records(run(&mut app, "quit"));
    assert!(effects.is_empty());
    let effects = without_records(run(&mut app, "yes"));
    assert_eq!(
        effects,
        [Effect::Stop, Effect::Quit],
        "the robot is stopped before quitting"
    );
    assert!(app.state().quit);

    let (mut clean, _) = self::app();
    assert_eq!(without_records(run(&mut clean, "quit")), [Effect::Quit]);
}

#[test]
fn edits_are_validated_live_and_make_the_plan_stale() {
    let mut app = planned_app();
    run(&mut app, "select-step 1");
    run(&mut app, "insert-step pour(egg frying-pan");
    let inserted = &app.state().sequence[1];
    assert!(inserted.problem.is_some(), "{inserted:?}");
    assert!(app.state().plan.stale);
    // Approving a stale plan is refused.
    assert!(without_records(run(&mut app, "approve")).is_empty());
    run(&mut app, "edit-step pour( egg ,frying-pan )");
    assert_eq!(app.state().sequence[1].call, "pour(egg, frying-pan)");
    assert_eq!(app.state().sequence[1].problem, None);
    run(&mut app, "move-step-up");
    assert_eq!(app.state().sequence[0].call, "pour(egg, frying-pan)");
    run(&mut app, "delete-step");
    assert_eq!(app.state().sequence.len(), 2);
    assert!(app.state().session.unsaved);
    // Re-planning from step 2 starts from the state after step 1.
    run(&mut app, "select-step 2");
    let effects = without_records(run(&mut app, "replan"));
    match &effects[..] {
        [Effect::Plan(request)] => {
            assert_eq!(request.from_step, 1);
            assert_eq!(
                request.start.as_deref(),
                Some(&["(in butter frying-pan)".to_string()][..])
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn edit_without_text_opens_a_prompt_that_submits_the_same_command() {
    let mut app = planned_app();
    run(&mut app, "edit-step");
    assert!(matches!(
        &app.state().overlay,
        Overlay::Prompt { purpose: PromptPurpose::EditStep, input } if input.text == "pour(butter, frying-pan)"
    ));
    for _ in 0.."frying-pan)".len() {
        app.update(Message::Text(TextEdit::Backspace));
    }
    for c in "pot)".chars() {
        app.update(Message::Text(TextEdit::Insert(c)));
    }
    app.update(Message::Text(TextEdit::Submit));
    assert_eq!(app.state().overlay, Overlay::None);
    assert_eq!(app.state().sequence[0].call, "pour(butter, pot)");
}

#[test]
fn world_edits_toggle_and_move_facts() {
    let mut app = planned_app();
    run(&mut app, "toggle-fact (tap-open)");
    assert!(app.state().world.facts.contains("(tap-open)"));
    assert!(app.state().world.edited);
    run(&mut app, "toggle-fact (TAP-OPEN)");
    assert!(!app.state().world.facts.contains("(tap-open)"));
    run(&mut app, "move-object butter kitchen");
    assert!(app.state().world.facts.contains("(at butter kitchen)"));
    assert!(!app.state().world.facts.contains("(at butter stove)"));
    let effects = without_records(run(&mut app, "replan-from-state"));
    assert!(
        matches!(&effects[..], [Effect::Plan(r)] if r.start.as_ref().is_some_and(|s| s.contains(&"(at butter kitchen)".to_string())))
    );
    run(&mut app, "focus world");
    run(&mut app, "first");
    let before = app.state().world.facts.len();
    run(&mut app, "toggle-fact");
    assert_eq!(
        app.state().world.facts.len(),
        before - 1,
        "the selected fact is removed"
    );
}

#[test]
fn palette_completes_names_and_runs_commands() {
    let (mut app, _) = app();
    run(&mut app, "palette");
    for c in "swi".chars() {
        app.update(Message::Text(TextEdit::Insert(c)));
    }
    app.update(Message::Text(TextEdit::Complete));
    assert_eq!(
        app.state().overlay,
        Overlay::Palette(LineInput::with_text("switch-mode "))
    );
    for c in "whole".chars() {
        app.update(Message::Text(TextEdit::Insert(c)));
    }
    app.update(Message::Text(TextEdit::Submit));
    assert_eq!(app.state().plan.mode, PlanMode::Whole);
    run(&mut app, "palette");
    for c in "aprove".chars() {
        app.update(Message::Text(TextEdit::Insert(c)));
    }
    app.update(Message::Text(TextEdit::Submit));
    let message = app.state().message.clone().unwrap().1;
    assert!(message.contains("did you mean `approve`"), "{message}");
}

#[test]
fn focus_cycles_and_the_log_joins_only_when_shown() {
    let (mut app, _) = app();
    assert_eq!(app.state().focus, Pane::Plan);
    for expected in [Pane::World, Pane::Recognition, Pane::Recipe] {
        run(&mut app, "focus-next");
        assert_eq!(app.state().focus, expected);
    }
    run(&mut app, "toggle-log");
    run(&mut app, "focus-prev");
    assert_eq!(app.state().focus, Pane::Log);
}

#[test]
fn labelling_marks_unmarks_and_seeks_within_the_recording() {
    let (mut app, _) = app();
    app.update(Message::Report(Report::RecordingOpened(Ok(
        new_labelling_view(
            "rec.mcap",
            30.0,
            10.0,
            vec!["melted-butter".into(), "browned".into()],
        ),
    ))));
    assert_eq!(app.state().screen, Screen::Labelling);
    let effects = without_records(run(&mut app, "seek 12.5"));
    assert_eq!(effects, [Effect::LoadFrame { at: 12.5 }]);
    let effects = without_records(run(&mut app, "toggle-label"));
    assert_eq!(
        effects,
        [Effect::WriteLabel {
            state: "melted-butter".into(),
            at: 12.5,
            present: true
        }]
    );
    run(&mut app, "frame-next");
    run(&mut app, "frame-prev");
    let effects = without_records(run(&mut app, "toggle-label"));
    assert!(matches!(
        &effects[..],
        [Effect::WriteLabel { present: false, .. }]
    ));
    run(&mut app, "jump 100");
    assert_eq!(app.state().labelling.as_ref().unwrap().cursor, 30.0);
    run(&mut app, "next-label-state");
    run(&mut app, "toggle-label");
    let view = app.state().labelling.as_ref().unwrap();
    assert_eq!(view.labels.len(), 1);
    assert_eq!(view.labels[0].state, "browned");
    run(&mut app, "play-pause");
    run(&mut app, "seek 0");
    app.update(Message::Tick);
    assert!((app.state().labelling.as_ref().unwrap().cursor - 0.1).abs() < 1e-9);
    run(&mut app, "main-screen");
    assert_eq!(app.state().screen, Screen::Main);
}

#[test]
fn mark_change_uses_the_injected_clock() {
    let (mut app, clock) = app();
    clock.advance(42.5);
    let effects = without_records(run(&mut app, "mark-change"));
    assert_eq!(effects, [Effect::MarkChange { at: 42.5 }]);
    let journal: Vec<Effect> = run(&mut app, "help")
        .into_iter()
        .filter(|e| matches!(e, Effect::Record(_)))
        .collect();
    match &journal[..] {
        [Effect::Record(event)] => {
            assert_eq!(event.t, 42.5);
            assert_eq!(event.event, "command");
            assert_eq!(event.detail, serde_json::json!("help"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_failed_action_asks_to_replan_from_the_observed_state() {
    let mut app = planned_app();
    run(&mut app, "auto");
    app.update(Message::Report(Report::ActionFailed {
        step: 0,
        action: 0,
        reason: "the gripper slipped".into(),
    }));
    assert_eq!(app.state().exec, ExecMode::Manual);
    assert_eq!(app.state().plan.steps[0].status(), StepStatus::Failed);
    assert!(matches!(
        app.state().overlay,
        Overlay::Confirm(Question::ReplanAfterFailure { .. })
    ));
    let effects = without_records(run(&mut app, "yes"));
    assert!(matches!(&effects[..], [Effect::Plan(r)] if r.start.is_some()));
}

#[test]
fn save_carries_the_sequence_mode_and_edited_world_and_quit_asks_until_saved() {
    let mut app = planned_app();
    // A freshly planned session is unsaved (the conversion is new): save it first.
    let effects = without_records(run(&mut app, "save"));
    assert!(
        matches!(effects.as_slice(), [Effect::Save(_)]),
        "{effects:?}"
    );
    app.update(Message::Report(Report::Saved(Ok(
        "saved 2 functions".into()
    ))));
    assert_eq!(without_records(run(&mut app, "quit")), [Effect::Quit]);

    let mut app = planned_app();
    app.update(Message::Report(Report::Saved(Ok(
        "saved 2 functions".into()
    ))));
    // Switching the planning mode alone is a change worth asking about.
    run(&mut app, "switch-mode whole");
    assert!(without_records(run(&mut app, "quit")).is_empty());
    assert!(matches!(
        &app.state().overlay,
        Overlay::Confirm(Question::Quit { reason }) if reason.contains("unsaved")
    ));
    run(&mut app, "no");
    assert!(!app.state().quit);
    run(&mut app, "toggle-fact (at egg stove)");
    let effects = without_records(run(&mut app, "save"));
    let [Effect::Save(saved)] = effects.as_slice() else {
        panic!("{effects:?}");
    };
    assert_eq!(saved.mode, PlanMode::Whole);
    assert_eq!(saved.calls.len(), app.state().sequence.len());
    let world = saved
        .world
        .as_ref()
        .expect("the edited world state is saved");
    assert!(world.contains(&"(at egg stove)".to_string()), "{world:?}");
    // A failed save leaves the session unsaved.
    let full = std::io::Error::new(std::io::ErrorKind::StorageFull, "disk full");
    let unsaved = ServiceError::Save(SavedError::Io {
        path: "functions.txt".into(),
        source: full,
    });
    app.update(Message::Report(Report::Saved(Err(unsaved.into()))));
    assert!(without_records(run(&mut app, "quit")).is_empty());
}

#[test]
fn quitting_with_the_kitchen_not_safe_asks_and_journals_the_quit_only_when_it_happens() {
    let mut app = planned_app();
    app.update(Message::Report(Report::Saved(Ok("saved".into()))));
    // The burner is lit: the quit asks, and nothing says the session ended.
    app.update(Message::Report(Report::ActionDone {
        step: 0,
        action: 0,
        facts: vec![
            "(robot-at stove)".into(),
            "(arm-free arm1)".into(),
            "(arm-free arm2)".into(),
            "(stove-on frying-pan)".into(),
        ],
    }));
    let effects = run(&mut app, "quit");
    assert!(
        !effects
            .iter()
            .any(|e| matches!(e, Effect::Record(r) if r.event == "quit")),
        "{effects:?}"
    );
    match &app.state().overlay {
        Overlay::Confirm(Question::Quit { reason }) => {
            assert!(reason.contains("frying-pan is on"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    // Declined: still nothing. Accepted: the quit is journalled as it takes effect.
    assert!(
        !run(&mut app, "no")
            .iter()
            .any(|e| matches!(e, Effect::Record(r) if r.event == "quit"))
    );
    run(&mut app, "quit");
    let effects = run(&mut app, "yes");
    let quit = effects
        .iter()
        .position(|e| matches!(e, Effect::Record(r) if r.event == "quit"));
    assert!(quit.is_some(), "{effects:?}");
    assert_eq!(effects.last(), Some(&Effect::Quit));
}

#[test]
fn a_world_in_doubt_allows_only_the_safe_shutdown_until_the_operator_accepts_it() {
    let app = planned_app();
    let mut state = app.state().clone();
    state.world.doubt = Some("the journal lost events".into());
    let mut app = App::new(state, Arc::new(ManualClock::new()), Arc::new(ShapeChecker));
    for refused in ["plan", "approve", "replan-from-state"] {
        assert!(
            without_records(run(&mut app, refused)).is_empty(),
            "{refused} must not run on a world in doubt"
        );
    }
    let effects = without_records(run(&mut app, "safe-shutdown"));
    assert!(
        matches!(&effects[..], [Effect::PlanSafeShutdown { .. }]),
        "{effects:?}"
    );
    // Once the shutdown is planned, its actions may run.
    app.update(Message::Report(Report::SafeShutdownPlanned(Ok(PlanStep {
        function: "safe shutdown".into(),
        actions: vec![PlanAction {
            action: act("(turn-off-stove frying-pan arm1)"),
            filled_in: true,
            status: ActionStatus::Waiting,
        }],
        state_after: Vec::new(),
        explanation: None,
    }))));
    let effects = without_records(run(&mut app, "approve"));
    assert!(
        matches!(&effects[..], [Effect::Execute { .. }]),
        "{effects:?}"
    );
    // The operator's decision is journalled with the world it accepts.
    let mut app = App::new(
        {
            let mut state = planned_app().state().clone();
            state.world.doubt = Some("x".into());
            state
        },
        Arc::new(ManualClock::new()),
        Arc::new(ShapeChecker),
    );
    let effects = run(&mut app, "accept-world");
    assert!(
        effects.iter().any(
            |e| matches!(e, Effect::Record(r) if r.event == "accept-world"
            && r.detail["facts"].as_array().is_some_and(|f| !f.is_empty()))
        ),
        "{effects:?}"
    );
    assert_eq!(app.state().world.doubt, None);
    assert!(matches!(
        &without_records(run(&mut app, "plan"))[..],
        [Effect::Plan(_)]
    ));
}

/// The bundled session's recipe, planned, with its two probes.
fn egg_app() -> App {
    let (mut app, _) = app();
    let calls = [
        "pour(butter, frying-pan)",
        "heat(butter, melt)",
        "pour(egg, frying-pan)",
        "cook(egg, cooked-egg)",
    ];
    app.update(Message::Report(Report::Converted(Ok(Converted {
        backend: "offline".into(),
        model: String::new(),
        calls: calls.iter().map(|c| (c.to_string(), Some(1))).collect(),
        attempts: vec![vec![]],
        warnings: vec![],
    }))));
    app.update(Message::Report(Report::Planned(Ok(Planned {
        mode: PlanMode::Stepwise,
        from_step: 0,
        steps: calls
            .iter()
            .map(|c| waiting_step(c, &[(act("(move-to stove kitchen)"), false)], &[]))
            .collect(),
        initial_state: vec!["(robot-at stove)".into()],
    }))));
    let mut state = app.state().clone();
    state.session.probes = souschef::app::services::probe_entries(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up"),
    );
    App::new(state, Arc::new(ManualClock::new()), Arc::new(ShapeChecker))
}

fn retrained(effects: Vec<Effect>) -> Option<String> {
    without_records(effects).into_iter().find_map(|e| match e {
        Effect::Retrain { state } => Some(state),
        _ => None,
    })
}

fn message(app: &App) -> String {
    app.state()
        .message
        .clone()
        .map(|(_, m)| m)
        .unwrap_or_default()
}

#[test]
fn retrain_on_a_selected_step_retrains_the_probe_of_the_state_it_waits_on() {
    let mut app = egg_app();
    let probes = &app.state().session.probes;
    assert_eq!(probes.len(), 2, "{probes:?}");
    run(&mut app, "select-step 4");
    assert_eq!(
        retrained(run(&mut app, "retrain")),
        Some("cooked-egg".into())
    );
    assert!(
        message(&app).contains("`cooked-egg` (step 4)"),
        "{}",
        message(&app)
    );
    // One retrain at a time.
    assert_eq!(retrained(run(&mut app, "retrain")), None);
    assert!(
        message(&app).contains("being retrained"),
        "{}",
        message(&app)
    );
    app.update(Message::Report(Report::Retrained(Ok("retrained".into()))));

    run(&mut app, "select-step 2");
    assert_eq!(retrained(run(&mut app, "retrain")), Some("melt".into()));
    app.update(Message::Report(Report::Retrained(Ok("retrained".into()))));

    // A step that waits on no food state says so and retrains nothing.
    run(&mut app, "select-step 3");
    assert_eq!(retrained(run(&mut app, "retrain")), None);
    let (level, text) = app.state().message.clone().unwrap();
    assert_eq!(level, Level::Warn);
    assert!(
        text.starts_with("step 3 `pour(egg, frying-pan)` waits on no food state"),
        "{text}"
    );
}

#[test]
fn retrain_takes_the_state_by_its_key_or_its_probes_name() {
    let mut app = egg_app();
    run(&mut app, "select-step 1");
    assert_eq!(
        retrained(run(&mut app, "retrain cooked-egg")),
        Some("cooked-egg".into())
    );
    app.update(Message::Report(Report::Retrained(Ok("retrained".into()))));
    // Recordings made elsewhere name the melt by its probe's state.
    assert_eq!(
        retrained(run(&mut app, "retrain melted-butter")),
        Some("melt".into())
    );
    app.update(Message::Report(Report::Retrained(Ok("retrained".into()))));
    assert_eq!(retrained(run(&mut app, "retrain burnt-toast")), None);
    assert_eq!(
        message(&app),
        "session.toml [probes] has no probe for `burnt-toast` (it has cooked-egg, melt)"
    );
}

#[test]
fn retrain_on_a_step_whose_state_has_no_probe_says_which_state_it_looked_for() {
    let mut app = egg_app();
    run(&mut app, "select-step 4");
    run(&mut app, "edit-step cook(egg, sunny-side-up)");
    assert_eq!(retrained(run(&mut app, "retrain")), None);
    assert_eq!(
        message(&app),
        "step 4 `cook(egg, sunny-side-up)`: session.toml [probes] has no probe for \
         `sunny-side-up` (it has cooked-egg, melt)"
    );
}

#[test]
fn retrain_on_the_labelling_screen_retrains_the_state_being_labelled() {
    let mut app = egg_app();
    // The step selected on the main screen is not what the labelling screen retrains.
    run(&mut app, "select-step 4");
    app.update(Message::Report(Report::RecordingOpened(Ok(
        new_labelling_view(
            "rec.mcap",
            30.0,
            10.0,
            vec!["melted-butter".into(), "cooked-egg".into()],
        ),
    ))));
    assert_eq!(retrained(run(&mut app, "retrain")), Some("melt".into()));
    app.update(Message::Report(Report::Retrained(Ok("retrained".into()))));
    run(&mut app, "next-label-state");
    assert_eq!(
        retrained(run(&mut app, "retrain")),
        Some("cooked-egg".into())
    );
}

/// Runs every action of the planned app to its end, the last leaving `facts`.
fn cook_to_the_end(app: &mut App, facts: &[&str]) {
    while let Some((step, action)) = app.state().plan.current() {
        run(app, "approve");
        let last = app.state().plan.current().is_some_and(|at| {
            at == (step, action)
                && step + 1 == app.state().plan.steps.len()
                && action + 1 == app.state().plan.steps[step].actions.len()
        });
        let after: &[&str] = if last { facts } else { &["(robot-at stove)"] };
        done(app, step, action, after);
    }
}

const SAFE_END: [&str; 3] = ["(arm-free arm1)", "(arm-free arm2)", "(robot-at stove)"];

#[test]
fn the_end_of_a_recipe_checks_off_each_part_of_the_end_condition() {
    let mut app = planned_app();
    cook_to_the_end(&mut app, &SAFE_END);
    assert_eq!(app.state().plan.current(), None);
    let (level, text) = app.state().message.clone().unwrap();
    assert_eq!(level, Level::Info);
    assert_eq!(
        text,
        "the recipe is done and the end condition holds: ✓ burners off  ✓ tap closed  ✓ hands free"
    );
    // Approving again says the same, not that nothing is left to approve.
    run(&mut app, "approve");
    assert_eq!(app.state().message.clone().unwrap().1, text);
}

#[test]
fn the_end_of_a_recipe_says_which_part_of_the_end_condition_does_not_hold() {
    let mut app = planned_app();
    cook_to_the_end(
        &mut app,
        &[
            "(arm-free arm2)",
            "(holding arm1 spatula)",
            "(stove-on frying-pan)",
        ],
    );
    let (level, text) = app.state().message.clone().unwrap();
    assert_eq!(level, Level::Warn);
    assert_eq!(
        text,
        "every action of the plan is done, but the end condition does not hold: \
         ✗ burners off (the burner under the frying-pan is on)  ✓ tap closed  \
         ✗ hands free (arm1 holds spatula); safe-shutdown plans the rest"
    );
}

#[test]
fn quitting_after_a_finished_cook_of_the_saved_sequence_asks_nothing() {
    // The session opened with this sequence saved; converting gave it back.
    let mut app = planned_app_saved(&["pour(butter, frying-pan)", "heat(butter, melted-butter)"]);
    assert!(!app.state().session.unsaved);
    cook_to_the_end(&mut app, &SAFE_END);
    assert!(!app.state().session.unsaved);
    assert_eq!(without_records(run(&mut app, "quit")), [Effect::Quit]);
}

#[test]
fn an_undone_edit_leaves_nothing_unsaved() {
    let mut app = planned_app_saved(&["pour(butter, frying-pan)", "heat(butter, melted-butter)"]);
    run(&mut app, "select-step 2");
    run(&mut app, "edit-step heat(butter, melt)");
    assert!(app.state().session.unsaved);
    run(&mut app, "edit-step heat(butter, melted-butter)");
    assert!(!app.state().session.unsaved);
    run(&mut app, "switch-mode");
    assert!(app.state().session.unsaved);
    run(&mut app, "switch-mode");
    assert!(!app.state().session.unsaved);
}
