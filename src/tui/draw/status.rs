//! The message line and the status bar.

use super::*;

pub(super) fn draw_message_line(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let line = match &state.overlay {
        Overlay::Palette(input) => input_line(":", &input.text, input.cursor, t),
        Overlay::Prompt { purpose, input } => input_line(
            &format!("{}: ", purpose.label()),
            &input.text,
            input.cursor,
            t,
        ),
        _ => match &state.message {
            Some((level, text)) => {
                let style = match level {
                    Level::Info => t.text,
                    Level::Warn => t.warn,
                    Level::Error => t.error,
                };
                // One line only: a cut message says which key shows it whole.
                let key = ui.key(state.screen, &Command::Details);
                let hint = format!(" ({key}: all of it)");
                let width = usize::from(area.width);
                let (shown, cut) = truncate(text, width);
                if cut {
                    let room = width.saturating_sub(hint.chars().count());
                    let (shown, _) = truncate(text, room);
                    Line::from(vec![Span::styled(shown, style), Span::styled(hint, t.dim)])
                } else {
                    Line::styled(shown, style)
                }
            }
            None => Line::default(),
        },
    };
    frame.render_widget(Paragraph::new(line), area);
}

pub(super) fn input_line<'a>(prompt: &str, text: &str, cursor: usize, t: &Theme) -> Line<'a> {
    let (before, after): (String, String) = {
        let chars: Vec<char> = text.chars().collect();
        let cursor = cursor.min(chars.len());
        (
            chars[..cursor].iter().collect(),
            chars[cursor..].iter().collect(),
        )
    };
    let mut after_chars = after.chars();
    let at = after_chars
        .next()
        .map_or(" ".to_string(), |c| c.to_string());
    Line::from(vec![
        Span::styled(prompt.to_string(), t.key),
        Span::raw(before),
        Span::styled(at, t.selected),
        Span::raw(after_chars.collect::<String>()),
    ])
}

pub(super) fn draw_status(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let screen = state.screen;
    let session = if state.session.name.is_empty() {
        "no session".to_string()
    } else {
        state.session.name.clone()
    };
    let unsaved = if state.session.unsaved { "*" } else { "" };
    let robot = &state.robot;
    let connection = match robot.connection {
        crate::app::state::Connection::Connected => "connected",
        crate::app::state::Connection::Connecting => "connecting",
        crate::app::state::Connection::Disconnected => "disconnected",
        // The kitchen starts at the first approval; "disconnected" before then reads
        // as a fault.
        crate::app::state::Connection::NotStarted => "kitchen not started",
    };
    let backend = if robot.backend.is_empty() {
        "robot"
    } else {
        robot.backend.as_str()
    };
    let moving = if robot.moving { " moving" } else { "" };
    let exec_style = if matches!(state.exec, ExecMode::Stopped | ExecMode::Stopping) {
        t.stop
    } else {
        t.status_bar
    };
    let mut spans = vec![
        Span::styled(format!(" {session}{unsaved} "), t.status_bar),
        Span::styled(format!("│ {backend} {connection}{moving} "), t.status_bar),
        Span::styled(format!("│ {} ", state.exec.name()), exec_style),
        Span::styled("│", t.status_bar),
    ];
    let hints: &[Command] = match screen {
        Screen::Main => &[
            Command::Stop,
            Command::Approve,
            Command::Convert,
            Command::Plan,
            Command::Help,
            Command::Palette,
            Command::Quit,
        ],
        Screen::Labelling => &[
            Command::Stop,
            Command::PlayPause,
            Command::ToggleLabel,
            Command::MainScreen,
            Command::Help,
        ],
    };
    for command in hints {
        if let Some(key) = ui.keymap.key_for(screen, command) {
            spans.push(Span::styled(format!(" {key}"), t.key));
            spans.push(Span::styled(format!(" {}", command.name()), t.status_bar));
        }
    }
    let used: usize = spans.iter().map(|s| s.width()).sum();
    let pad = (area.width as usize).saturating_sub(used);
    spans.push(Span::styled(" ".repeat(pad), t.status_bar));
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}
