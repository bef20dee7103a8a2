//! Keys as keymap files write them (`ctrl-c`, `shift-tab`, `G`, `space`, `f1`) and as
//! crossterm reports them, normalised so that both compare equal.

use std::fmt;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// A key with its modifiers, normalised: a character carries its case instead of SHIFT,
/// and shift-tab is `BackTab`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Key {
    pub code: KeyCodeOrd,
    pub ctrl: bool,
    pub alt: bool,
    pub shift: bool,
}

/// `KeyCode` restricted to the keys a keymap can name, with an order for maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum KeyCodeOrd {
    Char(char),
    F(u8),
    Enter,
    Esc,
    Tab,
    BackTab,
    Backspace,
    Delete,
    Insert,
    Up,
    Down,
    Left,
    Right,
    Home,
    End,
    PageUp,
    PageDown,
}

const NAMED: &[(&str, KeyCodeOrd)] = &[
    ("enter", KeyCodeOrd::Enter),
    ("return", KeyCodeOrd::Enter),
    ("esc", KeyCodeOrd::Esc),
    ("escape", KeyCodeOrd::Esc),
    ("tab", KeyCodeOrd::Tab),
    ("backtab", KeyCodeOrd::BackTab),
    ("backspace", KeyCodeOrd::Backspace),
    ("delete", KeyCodeOrd::Delete),
    ("del", KeyCodeOrd::Delete),
    ("insert", KeyCodeOrd::Insert),
    ("ins", KeyCodeOrd::Insert),
    ("up", KeyCodeOrd::Up),
    ("down", KeyCodeOrd::Down),
    ("left", KeyCodeOrd::Left),
    ("right", KeyCodeOrd::Right),
    ("home", KeyCodeOrd::Home),
    ("end", KeyCodeOrd::End),
    ("pageup", KeyCodeOrd::PageUp),
    ("pagedown", KeyCodeOrd::PageDown),
    ("space", KeyCodeOrd::Char(' ')),
    ("minus", KeyCodeOrd::Char('-')),
    ("plus", KeyCodeOrd::Char('+')),
];

impl Key {
    fn normalised(code: KeyCodeOrd, ctrl: bool, alt: bool, shift: bool) -> Key {
        let (code, shift) = match code {
            KeyCodeOrd::Char(c) if shift && c.is_ascii_lowercase() => {
                (KeyCodeOrd::Char(c.to_ascii_uppercase()), false)
            }
            KeyCodeOrd::Char(c) if c != ' ' => (KeyCodeOrd::Char(c), false),
            KeyCodeOrd::Tab if shift => (KeyCodeOrd::BackTab, false),
            KeyCodeOrd::BackTab => (KeyCodeOrd::BackTab, false),
            other => (other, shift),
        };
        // Ctrl with a letter is case-blind in terminals.
        let code = match code {
            KeyCodeOrd::Char(c) if ctrl => KeyCodeOrd::Char(c.to_ascii_lowercase()),
            other => other,
        };
        Key {
            code,
            ctrl,
            alt,
            shift,
        }
    }

    /// The key of a crossterm key event, if a keymap can name it.
    pub(crate) fn from_event(event: &KeyEvent) -> Option<Key> {
        let code = match event.code {
            KeyCode::Char(c) => KeyCodeOrd::Char(c),
            KeyCode::F(n) => KeyCodeOrd::F(n),
            KeyCode::Enter => KeyCodeOrd::Enter,
            KeyCode::Esc => KeyCodeOrd::Esc,
            KeyCode::Tab => KeyCodeOrd::Tab,
            KeyCode::BackTab => KeyCodeOrd::BackTab,
            KeyCode::Backspace => KeyCodeOrd::Backspace,
            KeyCode::Delete => KeyCodeOrd::Delete,
            KeyCode::Insert => KeyCodeOrd::Insert,
            KeyCode::Up => KeyCodeOrd::Up,
            KeyCode::Down => KeyCodeOrd::Down,
            KeyCode::Left => KeyCodeOrd::Left,
            KeyCode::Right => KeyCodeOrd::Right,
            KeyCode::Home => KeyCodeOrd::Home,
            KeyCode::End => KeyCodeOrd::End,
            KeyCode::PageUp => KeyCodeOrd::PageUp,
            KeyCode::PageDown => KeyCodeOrd::PageDown,
            _ => return None,
        };
        let m = event.modifiers;
        Some(Key::normalised(
            code,
            m.contains(KeyModifiers::CONTROL),
            m.contains(KeyModifiers::ALT),
            m.contains(KeyModifiers::SHIFT),
        ))
    }

    /// Reads a key as keymaps write it: modifiers `ctrl-`, `alt-`, `shift-` then a name
    /// or a single character. Names are case-blind; single characters keep their case.
    pub fn parse(text: &str) -> Result<Key, String> {
        if text.is_empty() {
            return Err("an empty key".to_string());
        }
        let (mut ctrl, mut alt, mut shift) = (false, false, false);
        let mut rest = text;
        loop {
            let lower = rest.to_ascii_lowercase();
            let (flag, len) = if lower.starts_with("ctrl-") {
                (&mut ctrl, 5)
            } else if lower.starts_with("alt-") {
                (&mut alt, 4)
            } else if lower.starts_with("shift-") {
                (&mut shift, 6)
            } else {
                break;
            };
            if rest.len() == len {
                break; // "ctrl-" alone: the '-' handling below rejects it.
            }
            *flag = true;
            rest = &rest[len..];
        }
        let mut chars = rest.chars();
        let code = match (chars.next(), chars.next()) {
            (Some(c), None) => KeyCodeOrd::Char(c),
            _ => {
                let lower = rest.to_ascii_lowercase();
                if let Some(&(_, code)) = NAMED.iter().find(|(name, _)| *name == lower) {
                    code
                } else if let Some(n) = lower
                    .strip_prefix('f')
                    .and_then(|n| n.parse::<u8>().ok())
                    .filter(|n| (1..=24).contains(n))
                {
                    KeyCodeOrd::F(n)
                } else {
                    return Err(format!("unknown key `{text}`"));
                }
            }
        };
        Ok(Key::normalised(code, ctrl, alt, shift))
    }

    /// True for a plain character that a text prompt would type.
    pub(crate) fn is_printable(&self) -> bool {
        matches!(self.code, KeyCodeOrd::Char(_)) && !self.ctrl && !self.alt
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.ctrl {
            f.write_str("ctrl-")?;
        }
        if self.alt {
            f.write_str("alt-")?;
        }
        if self.shift {
            f.write_str("shift-")?;
        }
        match self.code {
            KeyCodeOrd::Char(' ') => f.write_str("space"),
            KeyCodeOrd::Char(c) => write!(f, "{c}"),
            KeyCodeOrd::F(n) => write!(f, "f{n}"),
            other => {
                let name = NAMED
                    .iter()
                    .find(|(_, code)| *code == other)
                    .map_or("?", |(name, _)| name);
                f.write_str(name)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_and_reported_keys_agree() {
        let cases = [
            (
                "ctrl-c",
                KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL),
            ),
            ("G", KeyEvent::new(KeyCode::Char('G'), KeyModifiers::SHIFT)),
            (
                "shift-g",
                KeyEvent::new(KeyCode::Char('G'), KeyModifiers::SHIFT),
            ),
            (
                "shift-tab",
                KeyEvent::new(KeyCode::BackTab, KeyModifiers::SHIFT),
            ),
            ("?", KeyEvent::new(KeyCode::Char('?'), KeyModifiers::SHIFT)),
            (
                "space",
                KeyEvent::new(KeyCode::Char(' '), KeyModifiers::NONE),
            ),
            ("F5", KeyEvent::new(KeyCode::F(5), KeyModifiers::NONE)),
            ("shift-up", KeyEvent::new(KeyCode::Up, KeyModifiers::SHIFT)),
            ("-", KeyEvent::new(KeyCode::Char('-'), KeyModifiers::NONE)),
        ];
        for (text, event) in cases {
            assert_eq!(
                Key::parse(text),
                Ok(Key::from_event(&event).unwrap()),
                "{text}"
            );
        }
    }

    #[test]
    fn keys_print_in_the_form_they_are_read() {
        for text in [
            "ctrl-c", "G", "backtab", "space", "f5", "shift-up", "pagedown",
        ] {
            let key = Key::parse(text).unwrap();
            assert_eq!(Key::parse(&key.to_string()), Ok(key));
        }
    }

    #[test]
    fn unknown_keys_are_errors() {
        assert!(Key::parse("ctrl-").is_err());
        assert!(Key::parse("hyper-x").is_err());
        assert!(Key::parse("f99").is_err());
        assert!(Key::parse("").is_err());
    }
}
