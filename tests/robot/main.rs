//! The robot: the simulator, the rosbridge client, stopping, and whole recipes cooked headless.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../bundled_session/mod.rs"]
mod bundled_session;

mod robot_end_to_end;
mod robot_rosbridge;
mod robot_rosbridge_run;
mod robot_sim_cli;
mod robot_stop;
