//! Turns terminal events into application messages: keys through the keymap (or into
//! the open prompt), mouse clicks and wheel turns into focus and scroll commands.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEventKind,
};
use ratatui::layout::Rect;

use super::keymap::Keymap;
use super::keys::Key;
use super::layout::main_layout;
use crate::app::command::Command;
use crate::app::effect::Message;
use crate::app::state::{AppState, Overlay, Screen, TextEdit};

/// The messages a terminal event stands for (none for releases, unbound keys, resizes).
pub fn messages(event: &Event, state: &AppState, keymap: &Keymap, size: Rect) -> Vec<Message> {
    match event {
        Event::Key(key) if key.kind != KeyEventKind::Release => key_messages(key, state, keymap),
        Event::Mouse(mouse) if state.screen == Screen::Main => {
            let layout = main_layout(size, state);
            let Some(pane) = layout.pane_at(mouse.column, mouse.row) else {
                return vec![];
            };
            let focus = Message::Command(Command::Focus(pane));
            match mouse.kind {
                MouseEventKind::Down(MouseButton::Left) => vec![focus],
                MouseEventKind::ScrollDown => vec![focus, Message::Command(Command::Down)],
                MouseEventKind::ScrollUp => vec![focus, Message::Command(Command::Up)],
                _ => vec![],
            }
        }
        _ => vec![],
    }
}

fn key_messages(event: &KeyEvent, state: &AppState, keymap: &Keymap) -> Vec<Message> {
    let key = Key::from_event(event);
    let typing = matches!(state.overlay, Overlay::Palette(_) | Overlay::Prompt { .. });
    if typing {
        if key.is_some_and(|k| keymap.stop_keys_while_typing().contains(&k)) {
            return vec![Message::Command(Command::Stop)];
        }
        return text_edit(event).map(Message::Text).into_iter().collect();
    }
    match key.and_then(|k| keymap.command(state.screen, &k)) {
        Some(command) => vec![Message::Command(command.clone())],
        None => vec![],
    }
}

fn text_edit(event: &KeyEvent) -> Option<TextEdit> {
    let ctrl = event.modifiers.contains(KeyModifiers::CONTROL);
    Some(match event.code {
        KeyCode::Char('c') if ctrl => TextEdit::Cancel,
        KeyCode::Char('a') if ctrl => TextEdit::Home,
        KeyCode::Char('e') if ctrl => TextEdit::End,
        KeyCode::Char('u') if ctrl => TextEdit::Clear,
        KeyCode::Char(c) if !ctrl => TextEdit::Insert(c),
        KeyCode::Backspace => TextEdit::Backspace,
        KeyCode::Delete => TextEdit::Delete,
        KeyCode::Left => TextEdit::Left,
        KeyCode::Right => TextEdit::Right,
        KeyCode::Home => TextEdit::Home,
        KeyCode::End => TextEdit::End,
        KeyCode::Tab => TextEdit::Complete,
        KeyCode::Enter => TextEdit::Submit,
        KeyCode::Esc => TextEdit::Cancel,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::state::LineInput;
    use crossterm::event::{KeyEvent, MouseEvent};

    fn key(code: KeyCode, modifiers: KeyModifiers) -> Event {
        Event::Key(KeyEvent::new(code, modifiers))
    }

    #[test]
    fn keys_map_through_the_keymap_and_stop_works_while_typing() {
        let keymap = Keymap::default_keymap();
        let size = Rect::new(0, 0, 80, 24);
        let mut state = AppState::default();
        let a = key(KeyCode::Char('a'), KeyModifiers::NONE);
        assert_eq!(
            messages(&a, &state, &keymap, size),
            [Message::Command(Command::Approve)]
        );
        state.overlay = Overlay::Palette(LineInput::default());
        assert_eq!(
            messages(&a, &state, &keymap, size),
            [Message::Text(TextEdit::Insert('a'))]
        );
        let ctrl_space = key(KeyCode::Char(' '), KeyModifiers::CONTROL);
        assert_eq!(
            messages(&ctrl_space, &state, &keymap, size),
            [Message::Command(Command::Stop)]
        );
        // ctrl-u clears the line while typing, whatever the keymap binds it to.
        let ctrl_u = key(KeyCode::Char('u'), KeyModifiers::CONTROL);
        assert_eq!(
            messages(&ctrl_u, &state, &keymap, size),
            [Message::Text(TextEdit::Clear)]
        );
    }

    #[test]
    fn wheel_over_a_pane_focuses_and_scrolls_it() {
        let keymap = Keymap::default_keymap();
        let size = Rect::new(0, 0, 80, 24);
        let state = AppState::default();
        let wheel = Event::Mouse(MouseEvent {
            kind: MouseEventKind::ScrollDown,
            column: 1,
            row: 1,
            modifiers: KeyModifiers::NONE,
        });
        assert_eq!(
            messages(&wheel, &state, &keymap, size),
            [
                Message::Command(Command::Focus(crate::app::command::Pane::Recipe)),
                Message::Command(Command::Down)
            ]
        );
    }
}
