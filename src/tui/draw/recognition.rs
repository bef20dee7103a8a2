//! The recognition pane: the confidence curve, the watched view and the countdown of a timed step.

use super::*;

/// How the chart marks a sample whose frame did not count (it looked unlike the
/// training frames), and the symbol that marker draws, for the header's key. Not the
/// threshold's dots nor the curve's braille.
const NOT_COUNTED_MARKER: Marker = Marker::Bar;
const NOT_COUNTED_SYMBOL: &str = "▄";

pub(super) fn draw_recognition(frame: &mut Frame, state: &AppState, ui: &mut Ui, area: Rect) {
    let r = &state.recognition;
    let t = ui.theme.clone();
    let mut extra = Vec::new();
    if r.target.is_some() && r.camera_fps > 0.0 {
        extra.push(Span::styled(
            format!("camera {:.1} fps", r.camera_fps),
            t.dim,
        ));
    }
    if r.target.is_some() && r.fps > 0.0 {
        extra.push(Span::styled(format!("recognised {:.1}/s", r.fps), t.dim));
    }
    if r.target.is_some()
        && let Some(since) = r.unfamiliar_since
    {
        // An arm, steam or a lid over the food: the operator sees why nothing is
        // declared, and for how long.
        extra.push(Span::styled(
            format!(
                "view unlike training for {:.0} s: not counted",
                (state.now - since).max(0.0)
            ),
            t.warn,
        ));
    } else if !r.not_counted.is_empty() {
        // The key to the chart's marks for the frames the detector set aside.
        extra.push(Span::styled(
            format!("{NOT_COUNTED_SYMBOL} not counted"),
            t.warn,
        ));
    }
    if let Some(state) = &r.retraining {
        extra.push(Span::styled(format!("retraining {state}"), t.warn));
    }
    let block = pane_block(
        state,
        ui,
        Pane::Recognition,
        title(ui, Pane::Recognition.title(), extra),
    );
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if let Some(timer) = &r.timer {
        let [countdown, rest] =
            Layout::vertical([Constraint::Length(3), Constraint::Fill(1)]).areas(inner);
        draw_countdown(frame, &t, timer, state.now, countdown);
        inner = rest;
    }
    let Some(target) = &r.target else {
        let asked_by_eye = matches!(
            state.overlay,
            Overlay::Confirm(Question::ConfirmState { .. })
        );
        let text = if asked_by_eye {
            "no probe watches this step: judge it by eye".to_string()
        } else if r.timer.is_some() {
            "a timed step: it ends when the time is up".to_string()
        } else if r.samples.is_empty() {
            "not watching: recognition runs during heat, boil, cook and stir steps".to_string()
        } else {
            "not watching now (last curve below)".to_string()
        };
        let [line, rest] =
            Layout::vertical([Constraint::Length(2), Constraint::Fill(1)]).areas(inner);
        frame.render_widget(
            Paragraph::new(Line::styled(text, t.dim)).wrap(Wrap { trim: true }),
            line,
        );
        if !r.samples.is_empty() {
            draw_confidence_chart(frame, &t, r, rest);
        }
        return;
    };
    let probe = r.probe.clone().unwrap_or_else(|| "no probe".to_string());
    let latest = r.samples.back().map(|&(_, p)| p);
    let mut header = vec![
        Span::styled(target.to_string(), t.title),
        Span::styled(format!("  {} / {probe}", r.encoder), t.dim),
    ];
    if let Some(p) = latest {
        header.push(Span::styled(format!("  p={p:.2}"), t.confidence));
    }
    if let Some(change) = r.change_at {
        header.push(Span::styled(
            format!("  changed at {change:.1} s"),
            t.change,
        ));
    }
    let [head, body] = Layout::vertical([Constraint::Length(1), Constraint::Fill(1)]).areas(inner);
    frame.render_widget(Paragraph::new(Line::from(header)), head);
    let picture_width = if body.width >= 40 {
        (body.height * 2).min(body.width / 3)
    } else {
        0
    };
    // A column between them keeps the chart's last points clear of the picture.
    let gap = u16::from(picture_width > 0);
    let [chart, _, picture] = Layout::horizontal([
        Constraint::Fill(1),
        Constraint::Length(gap),
        Constraint::Length(picture_width),
    ])
    .areas(body);
    draw_confidence_chart(frame, &t, r, chart);
    if picture_width > 0 {
        match &r.crop {
            Some(crop) => {
                if !ui.pictures.draw(frame, crop, picture) {
                    frame.render_widget(Paragraph::new("(crop unreadable)"), picture);
                }
            }
            None => frame.render_widget(
                Paragraph::new(Line::styled("no crop yet", t.dim)).wrap(Wrap { trim: true }),
                picture,
            ),
        }
    }
}

/// How long a timed step still waits, in words and as a bar.
pub(super) fn draw_countdown(
    frame: &mut Frame,
    t: &Theme,
    timer: &crate::app::state::TimerView,
    now: f64,
    area: Rect,
) {
    use crate::app::state::clock_text;
    let left = timer.left(now);
    let done = if timer.seconds > 0.0 {
        (1.0 - left / timer.seconds).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let [head, bar] = Layout::vertical([Constraint::Length(1), Constraint::Length(1)]).areas(area);
    frame.render_widget(
        Paragraph::new(Line::from(vec![
            Span::styled(timer.target.clone(), t.title),
            Span::styled(
                format!(
                    "  {} left of {}",
                    clock_text(left),
                    clock_text(timer.seconds)
                ),
                t.confidence,
            ),
        ])),
        head,
    );
    let filled = (f64::from(bar.width) * done).round() as usize;
    let empty = usize::from(bar.width).saturating_sub(filled);
    frame.render_widget(
        Paragraph::new(Line::from(vec![
            Span::styled("█".repeat(filled), t.confidence),
            Span::styled("░".repeat(empty), t.dim),
        ])),
        bar,
    );
}

pub(super) fn draw_confidence_chart(
    frame: &mut Frame,
    t: &Theme,
    r: &crate::app::state::RecognitionView,
    area: Rect,
) {
    let points: Vec<(f64, f64)> = r.samples.iter().copied().collect();
    let (t0, t1) = match (points.first(), points.last()) {
        (Some(&(a, _)), Some(&(b, _))) if b > a => (a.max(b - 120.0), b),
        (Some(&(a, _)), _) => (a, a + 1.0),
        _ => (0.0, 1.0),
    };
    let threshold = [(t0, r.threshold), (t1, r.threshold)];
    let change: Vec<(f64, f64)> = r
        .change_at
        .map(|c| vec![(c, 0.0), (c, 1.0)])
        .unwrap_or_default();
    let visible: Vec<(f64, f64)> = points.into_iter().filter(|&(x, _)| x >= t0).collect();
    let trigger: Vec<(f64, f64)> = r.trigger.into_iter().collect();
    let not_counted: Vec<(f64, f64)> = r
        .not_counted
        .iter()
        .copied()
        .filter(|&(x, _)| x >= t0)
        .collect();
    let datasets = vec![
        Dataset::default()
            .name("p")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(t.confidence)
            .data(&visible),
        Dataset::default()
            .name("threshold")
            .marker(Marker::Dot)
            .graph_type(GraphType::Line)
            .style(t.threshold)
            .data(&threshold),
        Dataset::default()
            .name("change")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(t.change)
            .data(&change),
        // Frames unlike the training frames: the detector set them aside, whatever p
        // they read.
        Dataset::default()
            .name("not counted")
            .marker(NOT_COUNTED_MARKER)
            .graph_type(GraphType::Scatter)
            .style(t.warn)
            .data(&not_counted),
        // The sample whose frame declared the change, drawn over the curve's end.
        Dataset::default()
            .name("trigger")
            .marker(Marker::Block)
            .graph_type(GraphType::Scatter)
            .style(t.change)
            .data(&trigger),
    ];
    let chart = probability_chart(datasets, t, t0, t1);
    frame.render_widget(chart, area);
}
