//! The overlays: help, palette completions, questions and the detail view.

use super::*;

pub(super) fn draw_help(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let help = ui.keymap.help(state.screen);
    let key_width = help
        .iter()
        .map(|l| l.keys.join(", ").chars().count())
        .max()
        .unwrap_or(0)
        .min(18);
    let command_width = help
        .iter()
        .map(|l| l.command.chars().count())
        .max()
        .unwrap_or(0);
    let outer = area.inner(ratatui::layout::Margin::new(1, 1));
    let width = outer.width.min(110);
    let doc_width =
        usize::from(width.saturating_sub(2)).saturating_sub(key_width + command_width + 4);
    let mut lines: Vec<Line> = Vec::new();
    // Stop keys that print (space) type into the palette and prompts instead.
    let typing_stop: Vec<String> = ui
        .keymap
        .stop_keys_while_typing()
        .iter()
        .map(ToString::to_string)
        .collect();
    if !typing_stop.is_empty() {
        let note = format!(
            "While typing in the palette or a prompt, space types a space: {} stops the robot there.",
            typing_stop.join(", ")
        );
        lines.extend(wrapped_row(
            "",
            t.dim,
            &note,
            t.warn,
            usize::from(width.saturating_sub(2)),
        ));
    }
    for l in &help {
        let keys = format!("{:>key_width$}  ", l.keys.join(", "));
        let command = format!("{:<command_width$}  ", l.command);
        for (i, part) in wrap(l.doc, doc_width.max(20)).into_iter().enumerate() {
            if i == 0 {
                lines.push(Line::from(vec![
                    Span::styled(keys.clone(), t.key),
                    Span::styled(command.clone(), t.title),
                    Span::styled(part, t.text),
                ]));
            } else {
                let indent = " ".repeat(key_width + command_width + 4);
                lines.push(Line::from(vec![
                    Span::raw(indent),
                    Span::styled(part, t.text),
                ]));
            }
        }
    }
    let lines: Vec<Line> = lines.into_iter().skip(state.help_scroll).collect();
    let rect = popup(outer, width, lines.len() as u16 + 2);
    frame.render_widget(Clear, rect);
    let files = ui.keymap.files.join(" + ");
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(t.border_focused)
        .title(Line::styled(
            format!(" Keys on the {} screen ", state.screen.name()),
            t.title,
        ))
        .title_bottom(Line::styled(format!(" {files} · esc closes "), t.dim));
    frame.render_widget(Paragraph::new(Text::from(lines)).block(block), rect);
}

pub(super) fn draw_completions(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let Overlay::Palette(input) = &state.overlay else {
        return;
    };
    let t = &ui.theme;
    let word = input.text.split_whitespace().next().unwrap_or("");
    let typed_argument = input.text.trim_start().contains(' ');
    let matches = complete(word);
    let lines: Vec<Line> = matches
        .iter()
        .take(if typed_argument { 1 } else { 8 })
        .map(|spec| {
            let arg = match spec.arg {
                crate::app::command::ArgKind::None => String::new(),
                crate::app::command::ArgKind::Optional(what) => format!(" [{what}]"),
                crate::app::command::ArgKind::Required(what) => format!(" <{what}>"),
            };
            Line::from(vec![
                Span::styled(format!("{}{arg}", spec.name), t.key),
                Span::styled(format!("  {}", spec.doc), t.dim),
            ])
        })
        .collect();
    if lines.is_empty() {
        return;
    }
    let height = lines.len() as u16 + 2;
    let width = area.width.min(90);
    let rect = Rect::new(
        area.x,
        area.y + area.height.saturating_sub(height + 2),
        width,
        height.min(area.height),
    );
    frame.render_widget(Clear, rect);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(t.border)
        .title(Line::styled(" commands (tab completes) ", t.dim));
    frame.render_widget(Paragraph::new(lines).block(block), rect);
}

pub(super) fn draw_question(
    frame: &mut Frame,
    ui: &mut Ui,
    text: &str,
    picture: Option<&crate::app::state::Picture>,
    area: Rect,
) {
    let t = ui.theme.clone();
    let width = 60.min(area.width.saturating_sub(4)).max(20);
    let body = Paragraph::new(vec![
        Line::styled(text.to_string(), t.title),
        Line::default(),
        Line::from(vec![
            Span::styled(ui.key(Screen::Main, &Command::Yes), t.key),
            Span::raw(" yes   "),
            Span::styled(ui.key(Screen::Main, &Command::No), t.key),
            Span::raw(" no"),
        ]),
    ])
    .wrap(Wrap { trim: true });
    let inner_width = usize::from(width.saturating_sub(2)).max(1);
    let lines = (wrap(text, inner_width).len() + 2) as u16;
    // The picture takes what the screen has left above the text, up to 12 rows.
    let picture_rows = match picture {
        Some(_) => area.height.saturating_sub(lines + 4).min(12),
        None => 0,
    };
    let picture_rows = if picture_rows >= 4 {
        picture_rows + 1
    } else {
        0
    };
    let rect = popup(area, width, lines + 2 + picture_rows);
    frame.render_widget(Clear, rect);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_type(BorderType::Double)
        .border_style(t.warn)
        .title(Line::styled(" Question ", t.title));
    let inner = block.inner(rect);
    frame.render_widget(block, rect);
    let [picture_area, text_area] =
        Layout::vertical([Constraint::Length(picture_rows), Constraint::Fill(1)]).areas(inner);
    if let Some(picture) = picture.filter(|_| picture_rows > 0) {
        let rows = picture_area.height.saturating_sub(1);
        // Half blocks: a cell is two pixels tall, so a square picture is twice as wide.
        let cols = (rows * 2 * picture.width.max(1) as u16 / picture.height.max(1) as u16)
            .clamp(1, picture_area.width);
        let [_, centre, _] = Layout::horizontal([
            Constraint::Fill(1),
            Constraint::Length(cols),
            Constraint::Fill(1),
        ])
        .areas(Rect {
            height: rows,
            ..picture_area
        });
        if !ui.pictures.draw(frame, picture, centre) {
            frame.render_widget(Paragraph::new("(picture unreadable)"), centre);
        }
    }
    frame.render_widget(body, text_area);
}

pub(super) fn draw_detail(
    frame: &mut Frame,
    ui: &Ui,
    detail: &crate::app::state::Detail,
    area: Rect,
) {
    let t = &ui.theme;
    let outer = area.inner(ratatui::layout::Margin::new(2, 1));
    let width = outer.width.min(120);
    let inner_width = usize::from(width.saturating_sub(2)).max(1);
    let lines = wrap(&detail.text, inner_width);
    let room = usize::from(outer.height.saturating_sub(2)).max(1);
    let last_start = lines.len().saturating_sub(room);
    let start = detail.scroll.min(last_start);
    let height = lines.len().min(room) as u16 + 2;
    let rect = popup(outer, width, height);
    let shown: Vec<Line> = lines
        .iter()
        .skip(start)
        .take(room)
        .map(|l| Line::styled(l.clone(), t.text))
        .collect();
    let position = if lines.len() > room {
        format!(
            " lines {}-{} of {} · ",
            start + 1,
            start + shown.len(),
            lines.len()
        )
    } else {
        " ".to_string()
    };
    let close = ui.key(Screen::Main, &Command::Close);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(t.border_focused)
        .title(Line::styled(format!(" {} ", detail.title), t.title))
        .title_bottom(Line::styled(format!("{position}{close} closes "), t.dim));
    frame.render_widget(Clear, rect);
    frame.render_widget(Paragraph::new(shown).block(block), rect);
}
