//! The operator console: ratatui views over the application state, keymap loading and
//! the terminal event loop. It only draws the state and maps keys to commands.
