//! The operator's edits through `update`: undo and redo, the questions asked before work
//! is thrown away, the detail view, selection bounds and checked world edits.

use std::sync::Arc;

use super::*;
use crate::app::ManualClock;
use crate::app::command::PlanMode;
use crate::app::services::{Failure, ServiceError};
use crate::app::state::{Detail, LogEntry, RecipeView, TimelineLabel};

/// A failed conversion or plan, for tests where why it failed does not matter.
fn no_scene() -> Failure {
    ServiceError::NoScene {
        session: "r".into(),
    }
    .into()
}

/// A ground action written in PDDL form.
fn act(text: &str) -> GroundAction {
    GroundAction::parse(text).expect("an action in PDDL form")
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

fn calls(app: &App) -> Vec<&str> {
    app.state()
        .sequence
        .iter()
        .map(|s| s.call.as_str())
        .collect()
}

fn app_with(checker: Arc<dyn CallChecker>, saved: &[&str]) -> App {
    let mut state = AppState {
        recipe: RecipeView::from_text("r", "Melt the butter.\nFry the egg.\n"),
        ..AppState::default()
    };
    state.session.saved.calls = saved.iter().map(|c| c.to_string()).collect();
    let mut app = App::new(state, Arc::new(ManualClock::new()), checker);
    run(&mut app, "convert");
    app.update(Message::Report(Report::Converted(Ok(Converted {
        backend: "offline".into(),
        model: String::new(),
        calls: vec![
            ("pour(butter, frying-pan)".into(), Some(1)),
            ("heat(butter, melt)".into(), Some(1)),
            ("pour(egg, frying-pan)".into(), Some(2)),
        ],
        attempts: vec![vec![]],
        warnings: vec![],
    }))));
    app
}

const SAVED: [&str; 3] = [
    "pour(butter, frying-pan)",
    "heat(butter, melt)",
    "pour(egg, frying-pan)",
];

fn converted_app() -> App {
    app_with(Arc::new(ShapeChecker), &SAVED)
}

/// A plan for the three steps (the second with no action: its goal already held) and
/// the end, planned from the facts given.
fn plan(app: &mut App, facts: &[&str]) {
    let effects = without_records(run(app, "plan"));
    assert!(matches!(&effects[..], [Effect::Plan(_)]), "{effects:?}");
    let steps = vec![
        waiting_step(
            "pour(butter, frying-pan)",
            &[
                (act("(hold butter arm1 stove)"), true),
                (act("(pour butter)"), false),
            ],
            &["(in butter frying-pan)"],
        ),
        waiting_step("heat(butter, melt)", &[], &["(in butter frying-pan)"]),
        waiting_step("pour(egg, frying-pan)", &[(act("(pour egg)"), false)], &[]),
        waiting_step("end", &[(act("(turn-off-stove frying-pan)"), true)], &[]),
    ];
    app.update(Message::Report(Report::Planned(Ok(Planned {
        mode: PlanMode::Stepwise,
        from_step: 0,
        steps,
        initial_state: facts.iter().map(|f| f.to_string()).collect(),
    }))));
}

fn question(app: &App) -> Option<&Question> {
    match &app.state().overlay {
        Overlay::Confirm(question) => Some(question),
        _ => None,
    }
}

fn detail(app: &App) -> &Detail {
    match &app.state().overlay {
        Overlay::Detail(detail) => detail,
        other => panic!("no detail view open: {other:?}"),
    }
}

#[test]
fn every_sequence_edit_undoes_and_redoes_in_order() {
    let mut app = converted_app();
    run(&mut app, "select-step 2");
    run(&mut app, "delete-step");
    run(&mut app, "insert-step stir(egg, mixed-egg, spatula)");
    run(&mut app, "move-step-up");
    run(&mut app, "edit-step cook(egg, cooked-egg)");
    assert_eq!(
        calls(&app),
        [
            "pour(butter, frying-pan)",
            "cook(egg, cooked-egg)",
            "pour(egg, frying-pan)"
        ]
    );
    for _ in 0..4 {
        run(&mut app, "undo");
    }
    assert_eq!(calls(&app), SAVED);
    assert!(
        !app.state().session.unsaved,
        "undoing every edit leaves nothing unsaved"
    );
    assert_eq!(
        app.state().selected_step,
        1,
        "the selection comes back with the step"
    );
    run(&mut app, "undo");
    assert!(
        app.state()
            .message
            .as_ref()
            .unwrap()
            .1
            .contains("nothing to undo")
    );
    run(&mut app, "redo");
    assert_eq!(
        calls(&app),
        ["pour(butter, frying-pan)", "pour(egg, frying-pan)"]
    );
    // A new edit after an undo drops what could have been redone.
    run(&mut app, "insert-step heat(butter, melt)");
    run(&mut app, "redo");
    assert!(
        app.state()
            .message
            .as_ref()
            .unwrap()
            .1
            .contains("nothing to redo")
    );
}

#[test]
fn insert_before_puts_the_call_at_the_selected_place() {
    let mut app = converted_app();
    run(&mut app, "select-step 2");
    run(&mut app, "insert-step-before cook(egg, cooked-egg)");
    assert_eq!(calls(&app)[1], "cook(egg, cooked-egg)");
    assert_eq!(app.state().selected_step, 1);
    run(&mut app, "insert-step cook(butter, melt)");
    assert_eq!(calls(&app)[2], "cook(butter, melt)");
    // Without text it asks, and the prompt says where the call goes.
    run(&mut app, "insert-step-before");
    assert!(matches!(
        app.state().overlay,
        Overlay::Prompt {
            purpose: PromptPurpose::InsertStepBefore,
            ..
        }
    ));
}

#[test]
fn converting_again_asks_before_it_replaces_edits_and_undo_brings_them_back() {
    let mut app = converted_app();
    // Nothing edited, nothing run: no question.
    let effects = without_records(run(&mut app, "convert"));
    assert!(
        matches!(&effects[..], [Effect::Convert { .. }]),
        "{effects:?}"
    );
    app.update(Message::Report(Report::Converted(Err(no_scene()))));
    run(&mut app, "delete-step");
    let effects = without_records(run(&mut app, "convert"));
    assert!(effects.is_empty(), "{effects:?}");
    assert!(matches!(question(&app), Some(Question::Reconvert { .. })));
    run(&mut app, "no");
    assert_eq!(calls(&app).len(), 2, "no keeps the edited sequence");
    run(&mut app, "convert");
    let effects = without_records(run(&mut app, "yes"));
    assert!(
        matches!(&effects[..], [Effect::Convert { .. }]),
        "{effects:?}"
    );
    app.update(Message::Report(Report::Converted(Ok(Converted {
        backend: "offline".into(),
        model: String::new(),
        calls: vec![("boil(water, boiled-water)".into(), None)],
        attempts: vec![vec![]],
        warnings: vec![],
    }))));
    assert_eq!(calls(&app), ["boil(water, boiled-water)"]);
    run(&mut app, "undo");
    assert_eq!(calls(&app), ["heat(butter, melt)", "pour(egg, frying-pan)"]);
}

#[test]
fn planning_from_step_one_after_actions_ran_asks_first() {
    let mut app = converted_app();
    plan(&mut app, &["(arm-free arm1)"]);
    run(&mut app, "approve");
    app.update(Message::Report(Report::ActionDone {
        step: 0,
        action: 0,
        facts: vec!["(holding arm1 butter)".into()],
    }));
    let effects = without_records(run(&mut app, "plan"));
    assert!(effects.is_empty(), "{effects:?}");
    assert_eq!(question(&app), Some(&Question::PlanFromStart { done: 1 }));
    run(&mut app, "no");
    // The re-plan from the state the kitchen is in needs no question.
    let effects = without_records(run(&mut app, "replan-from-state"));
    assert!(
        matches!(&effects[..], [Effect::Plan(r)] if r.start.is_some()),
        "{effects:?}"
    );
    app.update(Message::Report(Report::Planned(Err(no_scene()))));
    run(&mut app, "plan");
    let effects = without_records(run(&mut app, "yes"));
    assert!(
        matches!(&effects[..], [Effect::Plan(r)] if r.from_step == 0 && r.start.is_none()),
        "{effects:?}"
    );
}

#[test]
fn world_edits_undo_until_the_robot_changes_the_world() {
    let mut app = converted_app();
    plan(&mut app, &["(arm-free arm1)", "(at butter kitchen)"]);
    run(&mut app, "toggle-fact (tap-open)");
    run(&mut app, "toggle-fact (arm-free arm1)");
    assert!(app.state().world.facts.contains("(tap-open)"));
    assert!(!app.state().world.facts.contains("(arm-free arm1)"));
    run(&mut app, "undo");
    assert!(app.state().world.facts.contains("(arm-free arm1)"));
    run(&mut app, "undo");
    assert!(!app.state().world.facts.contains("(tap-open)"));
    assert!(!app.state().world.edited, "undone to the planned world");
    run(&mut app, "redo");
    assert!(app.state().world.facts.contains("(tap-open)"));
    // Once an action changed the world, an old edit would show a kitchen not there.
    run(&mut app, "toggle-fact (tap-open)");
    run(&mut app, "replan-from-state");
    app.update(Message::Report(Report::Planned(Ok(Planned {
        mode: PlanMode::Stepwise,
        from_step: 0,
        steps: vec![waiting_step("end", &[(act("(close-tap)"), true)], &[])],
        initial_state: vec!["(arm-free arm1)".into()],
    }))));
    run(&mut app, "approve");
    app.update(Message::Report(Report::ActionDone {
        step: 0,
        action: 0,
        facts: vec!["(arm-free arm1)".into(), "(arm-free arm2)".into()],
    }));
    let before = app.state().world.facts.clone();
    run(&mut app, "undo");
    assert_eq!(app.state().world.facts, before);
}

fn labelling_app() -> App {
    let mut app = converted_app();
    let mut view = new_labelling_view("rec-1", 60.0, 10.0, vec!["melted-butter".into()]);
    view.labels.push(TimelineLabel {
        state: "melted-butter".into(),
        at: 30.0,
    });
    app.update(Message::Report(Report::RecordingOpened(Ok(view))));
    app
}

fn labels(app: &App) -> Vec<(String, f64)> {
    let view = app.state().labelling.as_ref().unwrap();
    view.labels
        .iter()
        .map(|l| (l.state.clone(), l.at))
        .collect()
}

fn written(effects: &[Effect]) -> Vec<(f64, bool)> {
    effects
        .iter()
        .filter_map(|e| match e {
            Effect::WriteLabel { at, present, .. } => Some((*at, *present)),
            _ => None,
        })
        .collect()
}

#[test]
fn moving_a_label_asks_and_every_label_edit_undoes_on_disk_too() {
    let mut app = labelling_app();
    run(&mut app, "seek 42");
    let effects = run(&mut app, "toggle-label");
    assert!(
        written(&effects).is_empty(),
        "nothing written before the answer"
    );
    assert!(matches!(
        question(&app),
        Some(Question::MoveLabel { from, to, .. }) if *from == 30.0 && *to == 42.0
    ));
    let effects = run(&mut app, "no");
    assert!(written(&effects).is_empty());
    assert_eq!(labels(&app), [("melted-butter".to_string(), 30.0)]);
    run(&mut app, "toggle-label");
    let effects = run(&mut app, "yes");
    assert_eq!(written(&effects), [(42.0, true)]);
    assert_eq!(labels(&app), [("melted-butter".to_string(), 42.0)]);
    // Unmarking at the label removes it without a question; undo puts each back.
    let effects = run(&mut app, "toggle-label");
    assert_eq!(written(&effects), [(42.0, false)]);
    assert!(labels(&app).is_empty());
    let effects = run(&mut app, "undo");
    assert_eq!(written(&effects), [(42.0, true)]);
    let effects = run(&mut app, "undo");
    assert_eq!(written(&effects), [(30.0, true)]);
    assert_eq!(labels(&app), [("melted-butter".to_string(), 30.0)]);
    let effects = run(&mut app, "redo");
    assert_eq!(written(&effects), [(42.0, true)]);
}

#[test]
fn last_selects_the_last_line_of_the_focused_pane() {
    let mut app = converted_app();
    run(&mut app, "focus conversion");
    run(&mut app, "last");
    assert_eq!(
        app.state().selected_step,
        2,
        "no empty row past the last step"
    );
    plan(&mut app, &["(arm-free arm1)"]);
    run(&mut app, "focus plan");
    run(&mut app, "last");
    assert_eq!(app.state().selected_step, 3, "the plan's end step");
    run(&mut app, "focus conversion");
    run(&mut app, "down");
    assert_eq!(app.state().selected_step, 2);
}

#[test]
fn details_show_a_step_whole_and_scroll_and_close() {
    let mut app = converted_app();
    let explanation = format!(
        "(cooked egg cooked-egg) is unreachable: {}",
        "no egg ".repeat(40)
    );
    app.update(Message::Report(Report::Planned(Ok(Planned {
        mode: PlanMode::Stepwise,
        from_step: 0,
        steps: vec![PlanStep {
            function: "pour(butter, frying-pan)".into(),
            actions: vec![],
            state_after: vec![],
            explanation: Some(explanation.clone()),
        }],
        initial_state: vec![],
    }))));
    run(&mut app, "focus plan");
    run(&mut app, "details");
    assert!(detail(&app).text.contains(&explanation));
    run(&mut app, "down");
    run(&mut app, "down");
    assert_eq!(
        detail(&app).scroll,
        2,
        "the moving keys scroll the detail view"
    );
    run(&mut app, "close");
    assert_eq!(app.state().overlay, Overlay::None);
    // Another command closes it and runs.
    run(&mut app, "details");
    run(&mut app, "focus world");
    assert_eq!(app.state().overlay, Overlay::None);
    assert_eq!(app.state().focus, Pane::World);
}

#[test]
fn the_log_selects_an_entry_and_details_show_it_whole() {
    let mut app = converted_app();
    let long = "conversion failed: no cooking function found: recipe:3:1: ".repeat(5);
    app.state.log = vec![
        LogEntry {
            at: 1.0,
            level: Level::Error,
            text: long.clone(),
        },
        LogEntry {
            at: 2.0,
            level: Level::Info,
            text: "newest".into(),
        },
    ];
    run(&mut app, "focus-next");
    run(&mut app, "toggle-log");
    run(&mut app, "focus log");
    run(&mut app, "details");
    assert_eq!(detail(&app).text, "newest");
    run(&mut app, "close");
    run(&mut app, "up");
    run(&mut app, "details");
    assert_eq!(detail(&app).text, long, "up selects the older entry");
    run(&mut app, "close");
    run(&mut app, "first");
    run(&mut app, "last");
    assert_eq!(app.state().log_scroll, 0, "last is the newest entry");
}

#[test]
fn a_step_whose_goal_already_holds_is_kept_and_said_so() {
    let mut app = converted_app();
    plan(&mut app, &["(arm-free arm1)"]);
    assert_eq!(
        app.state().plan.steps.len(),
        4,
        "one plan step per function, then the end"
    );
    run(&mut app, "focus plan");
    run(&mut app, "select-step 2");
    run(&mut app, "details");
    assert!(
        detail(&app).text.contains("already holds"),
        "{:?}",
        detail(&app)
    );
    run(&mut app, "close");
    run(&mut app, "select-step 1");
    run(&mut app, "details");
    assert!(!detail(&app).text.contains("already holds"));
}

/// A checker that knows the bundled butter recipe's kitchen.
fn scene_checker() -> Arc<dyn CallChecker> {
    let text = crate::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
    let scene = crate::recipe::Scene::parse(text, "scene.pddl").unwrap();
    Arc::new(crate::app::services::SceneChecker { scene })
}

#[test]
fn world_edits_the_kitchen_cannot_have_are_refused_where_they_are_typed() {
    let mut app = app_with(scene_checker(), &SAVED);
    plan(&mut app, &["(arm-free arm1)", "(at egg kitchen)"]);
    let before = app.state().world.facts.clone();
    let message = |app: &App| app.state().message.clone().unwrap().1;
    run(&mut app, "move-object spaghetti stove");
    assert!(
        message(&app).contains("no object `spaghetti`"),
        "{}",
        message(&app)
    );
    run(&mut app, "move-object egg attic");
    assert!(message(&app).contains("`attic`"), "{}", message(&app));
    run(&mut app, "move-object egg butter");
    assert!(message(&app).contains("wants a spot"), "{}", message(&app));
    run(&mut app, "toggle-fact (boiling egg)");
    assert!(
        message(&app).contains("no predicate `boiling`"),
        "{}",
        message(&app)
    );
    run(&mut app, "toggle-fact (tap-open egg)");
    assert!(
        message(&app).contains("takes 0 arguments"),
        "{}",
        message(&app)
    );
    assert_eq!(
        app.state().world.facts,
        before,
        "nothing refused was applied"
    );
    assert!(!app.state().world.edited);
    // What the kitchen can have goes through, and so does removing any fact.
    run(&mut app, "move-object egg stove");
    assert!(app.state().world.facts.contains("(at egg stove)"));
    run(&mut app, "toggle-fact (arm-free arm1)");
    assert!(!app.state().world.facts.contains("(arm-free arm1)"));
    // A state the recipe names is an object of its kitchen.
    run(&mut app, "toggle-fact (heated butter melt)");
    assert!(
        app.state().world.facts.contains("(heated butter melt)"),
        "{}",
        message(&app)
    );
}

#[test]
fn the_chart_marks_the_reading_that_declared_the_change() {
    let mut app = converted_app();
    app.update(Message::Report(Report::Watching {
        target: act("(heat butter frying-pan melt)"),
        encoder: "builtin".into(),
        probe: Some("melt".into()),
        threshold: 0.5,
    }));
    // An arm over the pan for two frames: the pane says since when the view has not
    // been counted, and stops saying so once the food is back in view.
    for (t, p, familiar) in [(0.8, 0.9, false), (0.9, 0.95, false)] {
        app.update(Message::Report(Report::Confidence {
            t,
            p,
            familiar,
            fps: 10.0,
            camera_fps: 10.0,
        }));
    }
    assert_eq!(app.state().recognition.unfamiliar_since, Some(0.8));
    // The chart draws those frames apart: their p did not count.
    assert_eq!(
        Vec::from(app.state().recognition.not_counted.clone()),
        [(0.8, 0.9), (0.9, 0.95)]
    );
    for (t, p) in [(1.0, 0.1), (1.1, 0.7), (1.2, 0.9)] {
        app.update(Message::Report(Report::Confidence {
            t,
            p,
            familiar: true,
            fps: 10.0,
            camera_fps: 10.0,
        }));
    }
    assert_eq!(app.state().recognition.unfamiliar_since, None);
    app.update(Message::Report(Report::ChangeDetected { t: 1.2 }));
    let r = &app.state().recognition;
    assert_eq!(r.trigger, Some((1.2, 0.9)));
    assert_eq!(r.camera_fps, 10.0);
    // A new watch starts a new curve with no mark.
    app.update(Message::Report(Report::Watching {
        target: act("(cook egg frying-pan cooked-egg)"),
        encoder: "builtin".into(),
        probe: Some("cooked-egg".into()),
        threshold: 0.5,
    }));
    assert_eq!(app.state().recognition.trigger, None);
    assert!(app.state().recognition.not_counted.is_empty());
}

#[test]
fn a_timed_step_counts_down_until_its_action_is_done() {
    let mut app = converted_app();
    plan(&mut app, &["(arm-free arm1)"]);
    app.update(Message::Report(Report::Timing {
        target: "(pour egg)".into(),
        seconds: 180.0,
        until: 190.0,
    }));
    let timer = app.state().recognition.timer.clone().expect("a countdown");
    assert_eq!(timer.left(70.0), 120.0);
    assert_eq!(timer.left(300.0), 0.0);
    assert_eq!(crate::app::state::clock_text(timer.left(70.0)), "2:00");
    assert_eq!(crate::app::state::clock_text(3725.2), "1:02:06");
    // Another action finishing leaves the countdown; its own ends it.
    app.update(Message::Report(Report::ActionDone {
        step: 0,
        action: 0,
        facts: vec![],
    }));
    assert!(app.state().recognition.timer.is_some());
    app.update(Message::Report(Report::ActionDone {
        step: 2,
        action: 0,
        facts: vec![],
    }));
    assert!(app.state().recognition.timer.is_none());
}
