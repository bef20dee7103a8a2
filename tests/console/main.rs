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
