//! souschef: supervise a cooking robot that cooks from a recipe written in plain language.
//!
//! The library is the application core; it knows nothing of terminals. The binary's
//! drivers (the console, the headless script runner and the command-line subcommands)
//! sit on top of it. Dependencies point downwards only:
//! drivers -> `app` -> (`recipe`, `llm`, `vision`, `session`, `robot`) -> `pddl`.

pub mod app;
pub mod headless;
pub mod llm;
pub mod pddl;
pub mod recipe;
pub mod robot;
pub mod session;
pub mod tui;
pub mod vision;
