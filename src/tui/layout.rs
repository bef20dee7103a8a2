//! Where each pane goes for a terminal size. Drawing and mouse hit-testing use the same
//! function, so a click always lands on the pane that is drawn there.

use ratatui::layout::{Constraint, Layout, Rect};

use crate::app::command::Pane;
use crate::app::state::AppState;

/// The rectangles of the main screen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MainLayout {
    pub panes: Vec<(Pane, Rect)>,
    /// The line for messages, prompts and the palette.
    pub message: Rect,
    pub status: Rect,
}

impl MainLayout {
    /// The pane drawn at a cell, if any.
    pub(crate) fn pane_at(&self, column: u16, row: u16) -> Option<Pane> {
        self.panes
            .iter()
            .find(|(_, r)| {
                column >= r.x && column < r.x + r.width && row >= r.y && row < r.y + r.height
            })
            .map(|(pane, _)| *pane)
    }

    /// The rectangle of a pane, when it is shown.
    pub fn rect(&self, pane: Pane) -> Option<Rect> {
        self.panes.iter().find(|(p, _)| *p == pane).map(|(_, r)| *r)
    }
}

/// Lays the main screen out: two columns below 120 columns, three from there on; the
/// log under the panes when shown; a zoomed pane takes all the room.
pub(crate) fn main_layout(area: Rect, state: &AppState) -> MainLayout {
    let [body, message, status] = Layout::vertical([
        Constraint::Fill(1),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(area);
    if state.zoomed {
        return MainLayout {
            panes: vec![(state.focus, body)],
            message,
            status,
        };
    }
    let (body, log) = if state.show_log {
        let log_height = (body.height / 4).max(4);
        let [body, log] =
            Layout::vertical([Constraint::Fill(1), Constraint::Length(log_height)]).areas(body);
        (body, Some(log))
    } else {
        (body, None)
    };
    let mut panes = Vec::with_capacity(6);
    if body.width >= 120 {
        let [left, middle, right] = Layout::horizontal([
            Constraint::Percentage(28),
            Constraint::Percentage(36),
            Constraint::Fill(1),
        ])
        .areas(body);
        let [recipe, conversion] =
            Layout::vertical([Constraint::Percentage(45), Constraint::Fill(1)]).areas(left);
        let [world, recognition] =
            Layout::vertical([Constraint::Percentage(45), Constraint::Fill(1)]).areas(right);
        panes.extend([
            (Pane::Recipe, recipe),
            (Pane::Conversion, conversion),
            (Pane::Plan, middle),
            (Pane::World, world),
            (Pane::Recognition, recognition),
        ]);
    } else {
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(42), Constraint::Fill(1)]).areas(body);
        let [recipe, conversion] =
            Layout::vertical([Constraint::Percentage(45), Constraint::Fill(1)]).areas(left);
        let [plan, bottom] =
            Layout::vertical([Constraint::Percentage(55), Constraint::Fill(1)]).areas(right);
        let [world, recognition] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Fill(1)]).areas(bottom);
        panes.extend([
            (Pane::Recipe, recipe),
            (Pane::Conversion, conversion),
            (Pane::Plan, plan),
            (Pane::World, world),
            (Pane::Recognition, recognition),
        ]);
    }
    if let Some(log) = log {
        panes.push((Pane::Log, log));
    }
    MainLayout {
        panes,
        message,
        status,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panes_tile_the_body_without_overlap_at_80x24_and_200x60() {
        for (w, h) in [(80, 24), (200, 60)] {
            let mut state = AppState {
                show_log: true,
                ..AppState::default()
            };
            let layout = main_layout(Rect::new(0, 0, w, h), &state);
            let area: u32 = layout
                .panes
                .iter()
                .map(|(_, r)| u32::from(r.width) * u32::from(r.height))
                .sum();
            assert_eq!(area, u32::from(w) * u32::from(h - 2));
            assert_eq!(layout.panes.len(), 6);
            for (pane, rect) in &layout.panes {
                assert_eq!(layout.pane_at(rect.x, rect.y), Some(*pane));
            }
            state.zoomed = true;
            assert_eq!(main_layout(Rect::new(0, 0, w, h), &state).panes.len(), 1);
        }
    }
}
