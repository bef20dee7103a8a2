//! The scripted headless runner: the same application core driven by a script of
//! command names instead of a terminal.
