//! The plan pane: each step with its actions, the filled-in ones marked.

use super::*;

/// What the panes say of a function whose goal already holds when it is reached.
pub(super) const GOAL_HOLDS: &str = "= its goal already holds here: nothing to do";

/// True for a function step (not the end) that was planned with no action because its
/// goal already held.
pub(super) fn goal_already_holds(state: &AppState, index: usize) -> bool {
    // A stale plan's steps need not be the sequence's any more.
    let is_function = index < state.sequence.len() && !state.plan.stale;
    state
        .plan
        .steps
        .get(index)
        .is_some_and(|s| is_function && s.explanation.is_none() && s.actions.is_empty())
}

pub(super) fn step_symbol(status: StepStatus) -> &'static str {
    match status {
        StepStatus::Waiting => "·",
        StepStatus::Running => "▶",
        StepStatus::Done => "✓",
        StepStatus::Failed => "✗",
        StepStatus::Unplanned => "?",
    }
}

pub(super) fn draw_plan(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let plan = &state.plan;
    let mode = match plan.mode {
        crate::app::command::PlanMode::Stepwise => "step by step",
        crate::app::command::PlanMode::Whole => "whole recipe",
    };
    let mut extra = vec![Span::styled(mode, t.dim)];
    if !plan.steps.is_empty() {
        let filled = plan
            .steps
            .iter()
            .flat_map(|s| &s.actions)
            .filter(|a| a.filled_in)
            .count();
        extra.push(Span::styled(
            format!("{} actions, {filled} filled in", plan.total_actions()),
            t.dim,
        ));
    }
    if plan.stale {
        extra.push(Span::styled("stale: re-plan", t.warn));
    }
    extra.extend(work_status_span(ui, &plan.status));
    let block = pane_block(state, ui, Pane::Plan, title(ui, Pane::Plan.title(), extra));
    let current = plan.current();
    let width = usize::from(area.width.saturating_sub(2));
    let mut items: Vec<ListItem> = Vec::new();
    let mut selected_row = None;
    if plan.steps.is_empty() {
        let hint = match (&plan.status, state.sequence.is_empty()) {
            (WorkStatus::Running, _) => "planning…".to_string(),
            (WorkStatus::Failed(error), _) => format!("planning failed: {error}"),
            (_, true) => "no plan yet: convert the recipe first".to_string(),
            (_, false) => format!(
                "no plan yet: press {} to plan",
                ui.key(Screen::Main, &Command::Plan)
            ),
        };
        items.push(ListItem::new(wrapped_row("", t.dim, &hint, t.dim, width)));
    }
    for (s, step) in plan.steps.iter().enumerate() {
        if s == state.selected_step {
            selected_row = Some(items.len());
        }
        let status = step.status();
        let style = match status {
            StepStatus::Done => t.done,
            StepStatus::Running => t.running,
            StepStatus::Failed | StepStatus::Unplanned => t.failed,
            StepStatus::Waiting => t.title,
        };
        let holds = goal_already_holds(state, s);
        let symbol = if holds { "=" } else { step_symbol(status) };
        let prefix = format!("{symbol} {:>2} ", s + 1);
        items.push(ListItem::new(wrapped_row(
            &prefix,
            style,
            &step.function,
            style,
            width,
        )));
        if let Some(explanation) = &step.explanation {
            let text = format!("no plan: {explanation}");
            items.push(ListItem::new(wrapped_row(
                "     ", t.error, &text, t.error, width,
            )));
        } else if holds {
            items.push(ListItem::new(wrapped_row(
                "     ", t.dim, GOAL_HOLDS, t.dim, width,
            )));
        }
        for (a, action) in step.actions.iter().enumerate() {
            let is_current = current == Some((s, a));
            let marker = if is_current { "▶" } else { " " };
            let state_mark = match action.status {
                ActionStatus::Done => "✓",
                ActionStatus::Running => "●",
                ActionStatus::Failed => "✗",
                ActionStatus::Waiting => " ",
            };
            let fill = if action.filled_in { "+" } else { " " };
            let mut style = if action.filled_in {
                t.filled_in
            } else {
                t.function_action
            };
            if action.status == ActionStatus::Failed {
                style = t.failed;
            } else if is_current {
                style = style.patch(t.current);
            }
            let prefix = format!("  {marker}{state_mark} {fill}");
            items.push(ListItem::new(wrapped_row(
                &prefix,
                style,
                &action.action.to_string(),
                style,
                width,
            )));
        }
    }
    let focused = state.focus == Pane::Plan;
    let mut list_state = ListState::default().with_selected(selected_row);
    let list = List::new(items).block(block).highlight_style(if focused {
        t.selected
    } else {
        Style::default()
    });
    frame.render_stateful_widget(list, area, &mut list_state);
}
