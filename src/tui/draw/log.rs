//! The log pane: what happened, newest last, on the kitchen clock.

use super::*;

pub(super) fn draw_log(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let focused = state.focus == Pane::Log;
    let extra = vec![Span::styled("times: s on the kitchen clock", t.dim)];
    let mut block = pane_block(state, ui, Pane::Log, title(ui, Pane::Log.title(), extra));
    if state.log_scroll > 0 {
        block = block.title_bottom(Line::styled(
            format!(" {} newer below ", state.log_scroll),
            t.dim,
        ));
    }
    let inner = block.inner(area);
    let height = usize::from(inner.height);
    let width = usize::from(inner.width);
    // The selected entry is the lowest shown; older ones fill the pane above it, each
    // wrapped whole, so a scrolled log shows any entry completely.
    let Some(selected) = state.log.len().checked_sub(1 + state.log_scroll) else {
        frame.render_widget(Paragraph::new("").block(block), area);
        return;
    };
    let mut rows: Vec<Line> = Vec::new();
    for (i, entry) in state.log[..=selected].iter().enumerate().rev() {
        let mut style = match entry.level {
            Level::Info => t.text,
            Level::Warn => t.warn,
            Level::Error => t.error,
        };
        if focused && i == selected && state.log_scroll > 0 {
            style = style.patch(t.selected);
        }
        let prefix = format!("{:>7.1}s ", entry.at);
        let lines = wrapped_row(&prefix, t.dim, &entry.text, style, width);
        for line in lines.into_iter().rev() {
            rows.push(line);
        }
        if rows.len() >= height {
            break;
        }
    }
    rows.truncate(height);
    rows.reverse();
    frame.render_widget(Paragraph::new(rows).block(block), area);
}
