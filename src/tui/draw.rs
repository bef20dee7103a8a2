//! Drawing: every pane, the status bar and the overlays, from the state alone. Nothing
//! here changes the application state.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span, Text};
use ratatui::widgets::{
    Axis, Block, BorderType, Borders, Chart, Clear, Dataset, GraphType, List, ListItem, ListState,
    Paragraph, Wrap,
};

use super::keymap::Keymap;
use super::layout::main_layout;
use super::picture::Pictures;
use super::theme::Theme;
use super::wrap::{truncate, wrap, wrapped_row};
use crate::app::command::{Command, Pane, complete};
use crate::app::state::{
    ActionStatus, AppState, ExecMode, LabellingView, Level, Overlay, Screen, StepStatus, WorkStatus,
};
use crate::app::world::group_facts;

/// What drawing needs besides the state: keys for hints and help, styles, pictures.
pub struct Ui {
    pub keymap: Keymap,
    pub theme: Theme,
    pub pictures: Pictures,
}

impl Ui {
    /// The default keymap, the theme `NO_COLOR` asks for, halfblock pictures.
    pub fn new(keymap: Keymap, theme: Theme) -> Self {
        Ui {
            keymap,
            theme,
            pictures: Pictures::halfblocks(),
        }
    }

    fn key(&self, screen: Screen, command: &Command) -> String {
        self.keymap
            .key_for(screen, command)
            .map_or_else(|| format!(":{command}"), |k| k.to_string())
    }
}

/// Draws the whole screen.
pub fn draw(frame: &mut Frame, state: &AppState, ui: &mut Ui) {
    let area = frame.area();
    match state.screen {
        Screen::Main => draw_main(frame, state, ui, area),
        Screen::Labelling => draw_labelling(frame, state, ui, area),
    }
    match &state.overlay {
        Overlay::Help => draw_help(frame, state, ui, area),
        Overlay::Palette(_) => draw_completions(frame, state, ui, area),
        Overlay::Confirm(question) => draw_question(frame, ui, &question.text(), area),
        Overlay::Detail(detail) => draw_detail(frame, ui, detail, area),
        Overlay::None | Overlay::Prompt { .. } => {}
    }
}

fn pane_block<'a>(state: &AppState, ui: &Ui, pane: Pane, title: Line<'a>) -> Block<'a> {
    let focused = state.focus == pane && state.screen == Screen::Main;
    Block::default()
        .borders(Borders::ALL)
        .border_type(if focused {
            BorderType::Thick
        } else {
            BorderType::Plain
        })
        .border_style(if focused {
            ui.theme.border_focused
        } else {
            ui.theme.border
        })
        .title(title)
}

fn title<'a>(ui: &Ui, name: &'a str, extra: Vec<Span<'a>>) -> Line<'a> {
    let mut spans = vec![Span::styled(format!(" {name} "), ui.theme.title)];
    for span in extra {
        spans.push(Span::styled("· ", ui.theme.dim));
        spans.push(span);
        spans.push(Span::raw(" "));
    }
    Line::from(spans)
}

fn draw_main(frame: &mut Frame, state: &AppState, ui: &mut Ui, area: Rect) {
    let layout = main_layout(area, state);
    for (pane, rect) in &layout.panes {
        match pane {
            Pane::Recipe => draw_recipe(frame, state, ui, *rect),
            Pane::Conversion => draw_conversion(frame, state, ui, *rect),
            Pane::Plan => draw_plan(frame, state, ui, *rect),
            Pane::World => draw_world(frame, state, ui, *rect),
            Pane::Recognition => draw_recognition(frame, state, ui, *rect),
            Pane::Log => draw_log(frame, state, ui, *rect),
        }
    }
    draw_message_line(frame, state, ui, layout.message);
    draw_status(frame, state, ui, layout.status);
}

fn selected_section(state: &AppState) -> Option<usize> {
    state.sequence.get(state.selected_step)?.section
}

fn draw_recipe(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let highlight = selected_section(state);
    let lines: Vec<Line> = if state.recipe.lines.is_empty() {
        vec![Line::styled("no recipe in this session", t.dim)]
    } else {
        state
            .recipe
            .lines
            .iter()
            .skip(state.recipe_scroll)
            .map(|line| {
                let number = line
                    .section
                    .map_or_else(|| "   ".to_string(), |n| format!("{n:>2} "));
                let style = if line.section.is_some() && line.section == highlight {
                    t.selected
                } else {
                    t.text
                };
                Line::from(vec![
                    Span::styled(number, t.dim),
                    Span::styled(line.text.clone(), style),
                ])
            })
            .collect()
    };
    let name = if state.recipe.title.is_empty() {
        Pane::Recipe.title().to_string()
    } else {
        format!("{}: {}", Pane::Recipe.title(), state.recipe.title)
    };
    let block = pane_block(state, ui, Pane::Recipe, title(ui, &name, vec![]));
    frame.render_widget(
        Paragraph::new(lines)
            .block(block)
            .wrap(Wrap { trim: false }),
        area,
    );
}

fn work_status_span<'a>(ui: &Ui, status: &WorkStatus) -> Option<Span<'a>> {
    let t = &ui.theme;
    match status {
        WorkStatus::NotStarted => None,
        WorkStatus::Running => Some(Span::styled("running…", t.running)),
        WorkStatus::Done => None,
        WorkStatus::Failed(_) => Some(Span::styled("failed", t.failed)),
    }
}

fn draw_conversion(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

/// What the panes say of a function whose goal already holds when it is reached.
const GOAL_HOLDS: &str = "= its goal already holds here: nothing to do";

/// True for a function step (not the end) that was planned with no action because its
/// goal already held.
fn goal_already_holds(state: &AppState, index: usize) -> bool {
    // A stale plan's steps need not be the sequence's any more.
    let is_function = index < state.sequence.len() && !state.plan.stale;
    state
        .plan
        .steps
        .get(index)
        .is_some_and(|s| is_function && s.explanation.is_none() && s.actions.is_empty())
}

fn step_symbol(status: StepStatus) -> &'static str {
    match status {
        StepStatus::Waiting => "·",
        StepStatus::Running => "▶",
        StepStatus::Done => "✓",
        StepStatus::Failed => "✗",
        StepStatus::Unplanned => "?",
    }
}

fn draw_plan(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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
                &action.text,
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

fn draw_world(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
    let t = &ui.theme;
    let world = &state.world;
    let removed: std::collections::BTreeSet<String> = world.removed().cloned().collect();
    let added: std::collections::BTreeSet<&String> = world.added().collect();
    let mut extra = Vec::new();
    if !added.is_empty() || !removed.is_empty() {
        extra.push(Span::styled(
            format!("+{} -{}", added.len(), removed.len()),
            t.dim,
        ));
    }
    if world.edited {
        extra.push(Span::styled("edited", t.warn));
    }
    let block = pane_block(
        state,
        ui,
        Pane::World,
        title(ui, Pane::World.title(), extra),
    );
    let mut items: Vec<ListItem> = Vec::new();
    let mut selected_row = None;
    let mut fact_index = 0;
    let width = usize::from(area.width.saturating_sub(2));
    if world.facts.is_empty() {
        items.push(ListItem::new(Line::styled(
            "no world state yet: it comes with the plan",
            t.dim,
        )));
    }
    for group in group_facts(&world.facts, &removed) {
        let place = group
            .place
            .as_ref()
            .map(|p| format!(" @ {p}"))
            .unwrap_or_default();
        let heading = format!("{}{place}", group.subject);
        items.push(ListItem::new(wrapped_row(
            "", t.title, &heading, t.title, width,
        )));
        for fact in &group.facts {
            let (mark, style) = if removed.contains(fact) {
                ("-", t.removed)
            } else {
                if fact_index == state.selected_fact {
                    selected_row = Some(items.len());
                }
                fact_index += 1;
                if added.contains(fact) {
                    ("+", t.added)
                } else {
                    (" ", t.text)
                }
            };
            let prefix = format!(" {mark} ");
            items.push(ListItem::new(wrapped_row(
                &prefix, style, fact, style, width,
            )));
        }
    }
    let focused = state.focus == Pane::World;
    let mut list_state = ListState::default().with_selected(selected_row.filter(|_| focused));
    let list = List::new(items).block(block).highlight_style(t.selected);
    frame.render_stateful_widget(list, area, &mut list_state);
}

fn draw_recognition(frame: &mut Frame, state: &AppState, ui: &mut Ui, area: Rect) {
    let r = &state.recognition;
    let t = ui.theme.clone();
    let mut extra = Vec::new();
    if r.fps > 0.0 {
        extra.push(Span::styled(format!("{:.1} fps", r.fps), t.dim));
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
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let Some(target) = &r.target else {
        let text = if r.samples.is_empty() {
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
        Span::styled(target.clone(), t.title),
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
    let [chart, picture] =
        Layout::horizontal([Constraint::Fill(1), Constraint::Length(picture_width)]).areas(body);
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

fn draw_confidence_chart(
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
    ];
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .bounds([t0, t1])
                .labels([format!("{t0:.0}s"), format!("{t1:.0}s")])
                .style(t.dim),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, 1.0])
                .labels(["0", "1"])
                .style(t.dim),
        )
        .legend_position(None);
    frame.render_widget(chart, area);
}

fn draw_log(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

fn draw_message_line(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

fn input_line<'a>(prompt: &str, text: &str, cursor: usize, t: &Theme) -> Line<'a> {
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

fn draw_status(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

fn popup(area: Rect, width: u16, height: u16) -> Rect {
    let width = width.min(area.width);
    let height = height.min(area.height);
    Rect::new(
        area.x + (area.width - width) / 2,
        area.y + (area.height - height) / 2,
        width,
        height,
    )
}

fn draw_help(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

fn draw_completions(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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

fn draw_question(frame: &mut Frame, ui: &Ui, text: &str, area: Rect) {
    let t = &ui.theme;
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
    let rect = popup(area, width, lines + 2);
    frame.render_widget(Clear, rect);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_type(BorderType::Double)
        .border_style(t.warn)
        .title(Line::styled(" Question ", t.title));
    frame.render_widget(body.block(block), rect);
}

fn draw_detail(frame: &mut Frame, ui: &Ui, detail: &crate::app::state::Detail, area: Rect) {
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

fn draw_labelling(frame: &mut Frame, state: &AppState, ui: &mut Ui, area: Rect) {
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

fn draw_timeline_screen(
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
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .bounds([0.0, duration])
                .labels(["0s".to_string(), format!("{duration:.0}s")])
                .style(t.dim),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, 1.0])
                .labels(["0", "1"])
                .style(t.dim),
        )
        .legend_position(None);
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
