//! The application core shared by the console, the headless runner and the CLI: state,
//! named commands, the executor, and slow work run as tasks that report back.
