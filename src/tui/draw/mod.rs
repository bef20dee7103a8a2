//! Drawing: every pane, the status bar and the overlays, from the state alone. Nothing
//! here changes the application state.

mod conversion;
mod labelling;
mod log;
mod overlays;
mod plan;
mod recipe;
mod recognition;
mod status;
mod world;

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
    ActionStatus, AppState, ExecMode, LabellingView, Level, Overlay, Question, Screen, StepStatus,
    WorkStatus,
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
use conversion::*;
use labelling::*;
use log::*;
use overlays::*;
use plan::*;
use recipe::*;
use recognition::*;
use status::*;
use world::*;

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
        Overlay::Confirm(question) => {
            // A question by eye shows the vessel it asks about.
            let picture = match question {
                Question::ConfirmState { .. } => state.recognition.crop.as_deref(),
                _ => None,
            };
            draw_question(frame, ui, &question.text(), picture, area)
        }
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

fn work_status_span<'a>(ui: &Ui, status: &WorkStatus) -> Option<Span<'a>> {
    let t = &ui.theme;
    match status {
        WorkStatus::NotStarted => None,
        WorkStatus::Running => Some(Span::styled("running…", t.running)),
        WorkStatus::Done => None,
        WorkStatus::Failed(_) => Some(Span::styled("failed", t.failed)),
    }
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

/// A chart of probabilities over seconds from `t0` to `t1`: the recognition pane's
/// curve and the labelling timeline share its axes.
fn probability_chart<'a>(datasets: Vec<Dataset<'a>>, t: &Theme, t0: f64, t1: f64) -> Chart<'a> {
    Chart::new(datasets)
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
        .legend_position(None)
}
