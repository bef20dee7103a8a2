//! The console: the application core driven by messages, headless scripts, pane snapshots and the real binary in tmux.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../bundled_session/mod.rs"]
mod bundled_session;

mod console_app;
mod console_headless;
mod console_retrain;
mod console_save;
mod console_snapshots;
mod console_tmux;

/// A ground action written in PDDL form, as the fake kitchens plan them.
fn act(text: &str) -> souschef::robot::GroundAction {
    souschef::robot::GroundAction::parse(text).expect("an action in PDDL form")
}

/// The plan the fake kitchens give: butter poured into the pan, then heated until it
/// melts, each with the actions the planner fills in.
fn butter_steps() -> Vec<souschef::app::state::PlanStep> {
    use souschef::app::update::waiting_step;
    vec![
        waiting_step(
            "pour(butter, frying-pan)",
            &[
                (act("(hold butter arm1 stove)"), true),
                (act("(pour butter frying-pan arm1 stove)"), false),
            ],
            &["(in butter frying-pan)"],
        ),
        waiting_step(
            "heat(butter, melted-butter)",
            &[
                (act("(turn-on-stove frying-pan arm1)"), true),
                (act("(heat butter frying-pan melted-butter)"), false),
            ],
            &["(heated butter melted-butter)"],
        ),
    ]
}
