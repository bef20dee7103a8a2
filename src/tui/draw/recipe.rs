//! The recipe pane: the recipe text by section, the selected step's section marked.

use super::*;

pub(super) fn selected_section(state: &AppState) -> Option<usize> {
    state.sequence.get(state.selected_step)?.section
}

pub(super) fn draw_recipe(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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
