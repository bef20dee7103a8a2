//! A mid-session state (the butter being heated, one step without a plan, a live
//! confidence curve and a crop) for snapshot tests and rendering benchmarks.

use std::sync::Arc;

use crate::app::command::PlanMode;
use crate::app::state::{
    ActionStatus, AppState, Attempt, Connection, ExecMode, Level, Picture, PlanStep, RecipeView,
    SequenceStep, WorkStatus,
};
use crate::app::update::waiting_step;
use crate::robot::GroundAction;

/// A colour gradient picture of the given size.
pub fn gradient(width: u32, height: u32, generation: u64) -> Picture {
    let mut rgb = Vec::with_capacity((width * height * 3) as usize);
    for y in 0..height {
        for x in 0..width {
            rgb.extend([(x * 255 / width) as u8, (y * 255 / height) as u8, 90]);
        }
    }
    Picture {
        width,
        height,
        rgb,
        generation,
    }
}

/// The sample plan: done, running, waiting and unplanned steps.
pub fn steps() -> Vec<PlanStep> {
    let mut pour = waiting_step(
        "pour(butter, frying-pan)",
        &[
            (
                GroundAction::new("hold", &["butter", "arm1", "stove"]),
                true,
            ),
            (
                GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]),
                false,
            ),
            (
                GroundAction::new("place", &["butter", "arm1", "stove"]),
                true,
            ),
        ],
        &["(robot-at stove)", "(in butter frying-pan)"],
    );
    for action in &mut pour.actions {
        action.status = ActionStatus::Done;
    }
    let mut heat = waiting_step(
        "heat(butter, melt)",
        &[
            (
                GroundAction::new("turn-on-stove", &["frying-pan", "arm1"]),
                true,
            ),
            (
                GroundAction::new("heat", &["butter", "frying-pan", "melt"]),
                false,
            ),
        ],
        &["(heated butter melt)"],
    );
    heat.actions[0].status = ActionStatus::Done;
    heat.actions[1].status = ActionStatus::Running;
    let pour_egg = waiting_step(
        "pour(egg, frying-pan)",
        &[
            (GroundAction::new("hold", &["egg", "arm1", "stove"]), true),
            (
                GroundAction::new("pour", &["egg", "frying-pan", "arm1", "stove"]),
                false,
            ),
        ],
        &[],
    );
    let mut cook = waiting_step("cook(egg, cooked-egg)", &[], &[]);
    cook.explanation = Some("(cooked egg cooked-egg) is unreachable: no egg at any spot".into());
    vec![pour, heat, pour_egg, cook]
}

/// A session in the middle of the heat step.
pub fn sample_state() -> AppState {
    let mut state = AppState {
        recipe: RecipeView::from_text(
            "butter-sunny-side-up",
            "Put the butter in the frying pan and heat it until it melts.\n\n\
             Add the egg and fry it until it is done.\n",
        ),
        ..AppState::default()
    };
    state.session.name = "butter-sunny-side-up".into();
    state.session.unsaved = true;
    state.conversion.status = WorkStatus::Done;
    state.conversion.backend = "offline".into();
    state.conversion.model = "rules".into();
    state.conversion.attempts = vec![
        Attempt {
            errors: vec!["1:1: unknown function `melt`".into()],
        },
        Attempt { errors: vec![] },
    ];
    state.conversion.warnings = vec!["`fry` read as cook".into()];
    state.sequence = [
        ("pour(butter, frying-pan)", Some(1), None),
        ("heat(butter, melt)", Some(1), None),
        ("pour(egg, frying-pan)", Some(2), None),
        (
            "cook(egg, cooked-egg)",
            Some(2),
            Some("`egg` is not an object of the scene"),
        ),
    ]
    .into_iter()
    .map(|(call, section, problem)| SequenceStep {
        call: call.into(),
        section,
        problem: problem.map(str::to_string),
    })
    .collect();
    state.selected_step = 1;
    state.plan.mode = PlanMode::Stepwise;
    state.plan.status = WorkStatus::Done;
    state.plan.steps = steps();
    state.world.before = [
        "(robot-at stove)",
        "(arm-free arm1)",
        "(arm-free arm2)",
        "(at frying-pan stove)",
        "(in butter frying-pan)",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    state.world.facts = [
        "(robot-at stove)",
        "(arm-free arm1)",
        "(arm-free arm2)",
        "(at frying-pan stove)",
        "(in butter frying-pan)",
        "(stove-on frying-pan)",
        "(heat-level frying-pan middle)",
        "(at egg stove)",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    state.world.before.insert("(at spatula kitchen)".into());
    let r = &mut state.recognition;
    r.target = GroundAction::parse("(heat butter frying-pan melt)");
    r.encoder = "builtin".into();
    r.probe = Some("melt".into());
    r.threshold = 0.5;
    r.fps = 10.0;
    r.camera_fps = 10.0;
    // The detection ends the watch: the curve stops at the frame that declared it.
    for i in 0..=123 {
        let t = f64::from(i) * 0.1;
        let p = 1.0 / (1.0 + (-(t - 12.0)).exp());
        // An arm over the pan for a second: its frames are drawn as not counted.
        r.push(t, p, !(40..50).contains(&i));
    }
    r.change_at = Some(12.3);
    r.trigger = r.samples.back().copied();
    r.crop = Some(Arc::new(gradient(32, 24, 1)));
    state.robot.backend = "sim".into();
    state.robot.connection = Connection::Connected;
    state.robot.moving = true;
    state.exec = ExecMode::Manual;
    state.message = Some((Level::Info, "planned: 9 actions, 5 filled in".into()));
    state
}
