//! The labelling screen: a recording's frame, its timeline and its labels.

use super::*;

pub(super) fn draw_labelling(frame: &mut Frame, state: &AppState, ui: &mut Ui, area: Rect) {
    let [body, message, status] = Layout::vertical([
        Constraint::Fill(1),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(area);
    let t = ui.theme.clone();
    match &state.labelling {
        None => {
            let block = Block::default().borders(Borders::ALL).title(" Labelling ");
            frame.render_widget(
                Paragraph::new(Line::styled("no recording open", t.dim)).block(block),
                body,
            );
        }
        Some(view) => draw_timeline_screen(frame, view, ui, &t, body),
    }
    draw_message_line(frame, state, ui, message);
    draw_status(frame, state, ui, status);
}

pub(super) fn draw_timeline_screen(
    frame: &mut Frame,
    view: &LabellingView,
    ui: &mut Ui,
    t: &Theme,
    body: Rect,
) {
    let playing = if view.playing {
        "▶ playing"
    } else {
        "❚❚ paused"
    };
    let state_name = view.state().unwrap_or("(no state)");
    let header = Line::from(vec![
        Span::styled(format!(" {} ", view.recording), t.title),
        Span::styled(
            format!(
                "{:.2} s / {:.2} s · {playing} ×{} · labelling ",
                view.cursor, view.duration, view.speed
            ),
            t.dim,
        ),
        Span::styled(state_name.to_string(), t.key),
        Span::raw(" "),
    ]);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(t.border_focused)
        .title(header);
    let inner = block.inner(body);
    frame.render_widget(block, body);
    let timeline_height = (inner.height / 3).clamp(5, 12);
    let [picture, timeline, labels] = Layout::vertical([
        Constraint::Fill(1),
        Constraint::Length(timeline_height),
        Constraint::Length(1),
    ])
    .areas(inner);
    match &view.frame {
        Some(frame_picture) => {
            if !ui.pictures.draw(frame, frame_picture, picture) {
                frame.render_widget(Paragraph::new("(frame unreadable)"), picture);
            }
        }
        None => frame.render_widget(
            Paragraph::new(Line::styled("loading frame…", t.dim)),
            picture,
        ),
    }
    let duration = view.duration.max(1e-3);
    let cursor = [(view.cursor, 0.0), (view.cursor, 1.0)];
    let marks: Vec<Vec<(f64, f64)>> = view
        .labels
        .iter()
        .map(|l| vec![(l.at, 0.0), (l.at, 1.0)])
        .collect();
    let mut datasets = vec![
        Dataset::default()
            .name("cursor")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(t.current)
            .data(&cursor),
    ];
    if !view.confidence.is_empty() {
        datasets.push(
            Dataset::default()
                .name("p")
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(t.confidence)
                .data(&view.confidence),
        );
    }
    for mark in &marks {
        datasets.push(
            Dataset::default()
                .marker(Marker::Block)
                .graph_type(GraphType::Line)
                .style(t.change)
                .data(mark),
        );
    }
    let chart = probability_chart(datasets, t, 0.0, duration);
    frame.render_widget(chart, timeline);
    let mut spans = vec![Span::styled("labels: ", t.dim)];
    if view.labels.is_empty() {
        spans.push(Span::styled("none", t.dim));
    }
    for label in &view.labels {
        spans.push(Span::styled(
            format!("{} @ {:.2} s  ", label.state, label.at),
            t.change,
        ));
    }
    frame.render_widget(Paragraph::new(Line::from(spans)), labels);
}
