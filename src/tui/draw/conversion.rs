//! The conversion pane: the cooking functions, their problems and the converter's attempts.

use super::*;

pub(super) fn draw_conversion(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let c = &state.conversion;
    let mut extra = Vec::new();
    if !c.backend.is_empty() {
        let model = if c.model.is_empty() {
            c.backend.clone()
        } else {
            format!("{} · {}", c.backend, c.model)
        };
        extra.push(Span::styled(model, t.dim));
    }
    extra.extend(work_status_span(ui, &c.status));
    let block = pane_block(
        state,
        ui,
        Pane::Conversion,
        title(ui, Pane::Conversion.title(), extra),
    );
    let width = usize::from(area.width.saturating_sub(2));
    let mut items: Vec<ListItem> = Vec::new();
    let mut selected_row = None;
    if state.sequence.is_empty() {
        let hint = match &c.status {
            WorkStatus::Running => "converting…".to_string(),
            WorkStatus::Failed(error) => format!("conversion failed: {error}"),
            _ => format!(
                "no conversion yet: press {} to convert",
                ui.key(Screen::Main, &Command::Convert)
            ),
        };
        items.push(ListItem::new(wrapped_row("", t.dim, &hint, t.dim, width)));
    }
    for (i, step) in state.sequence.iter().enumerate() {
        if i == state.selected_step {
            selected_row = Some(items.len());
        }
        let holds = goal_already_holds(state, i);
        let mark = if step.problem.is_some() {
            "!"
        } else if holds {
            "="
        } else {
            " "
        };
        let mut spans = vec![
            Span::styled(format!("{mark}{:>2} ", i + 1), t.dim),
            Span::styled(
                step.call.clone(),
                if step.problem.is_some() {
                    t.error
                } else {
                    t.text
                },
            ),
        ];
        if let Some(section) = step.section {
            spans.push(Span::styled(format!("  §{section}"), t.dim));
        }
        let mut lines = vec![Line::from(spans)];
        if let Some(problem) = &step.problem {
            lines.extend(wrapped_row("     ", t.error, problem, t.error, width));
        } else if holds {
            lines.extend(wrapped_row("     ", t.dim, GOAL_HOLDS, t.dim, width));
        }
        items.push(ListItem::new(lines));
    }
    let attempts = c.attempts.len();
    if attempts > 0 {
        let failed: usize = c.attempts.iter().filter(|a| !a.errors.is_empty()).count();
        items.push(ListItem::new(Line::styled(
            format!(
                "{attempts} attempt{}, {failed} rejected",
                if attempts == 1 { "" } else { "s" }
            ),
            t.dim,
        )));
        for (n, attempt) in c.attempts.iter().enumerate() {
            for error in &attempt.errors {
                let prefix = format!("  #{}: ", n + 1);
                items.push(ListItem::new(wrapped_row(
                    &prefix, t.warn, error, t.warn, width,
                )));
            }
        }
    }
    for warning in &c.warnings {
        items.push(ListItem::new(wrapped_row(
            "warning: ",
            t.warn,
            warning,
            t.warn,
            width,
        )));
    }
    let mut list_state = ListState::default().with_selected(selected_row);
    let focused = state.focus == Pane::Conversion;
    let list =
        List::new(items)
            .block(block)
            .highlight_style(if focused { t.selected } else { t.title });
    frame.render_stateful_widget(list, area, &mut list_state);
}
