//! The world pane: the facts of the kitchen, grouped by object.

use super::*;

pub(super) fn draw_world(frame: &mut Frame, state: &AppState, ui: &Ui, area: Rect) {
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
