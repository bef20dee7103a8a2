//! The operator console: ratatui views over the application state, the keymap, and the
//! terminal event loop. It only draws the state and turns keys and clicks into
//! commands; everything else happens in the application core.

pub mod bench;
pub mod draw;
pub mod input;

pub mod keymap;
pub mod keys;
pub mod layout;
pub mod picture;
pub mod sample;
pub mod terminal;

pub mod theme;
pub mod wrap;

pub use draw::{Ui, draw};
pub use keymap::Keymap;
pub use theme::Theme;
