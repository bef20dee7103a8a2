//! Sessions: the layout, the journal and recordings, their commands, and crash safety.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../bundled_session/mod.rs"]
mod bundled_session;
#[path = "../session_common/mod.rs"]
mod session_common;

mod session_cli;
mod session_crash;
mod session_journal;
mod session_loader;
mod session_recording;
