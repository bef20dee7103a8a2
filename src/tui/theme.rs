//! Styles of the console: a colour theme and, under `NO_COLOR`, a theme of modifiers
//! only (a colour reset would otherwise cancel the reverse and bold of a highlight).

use ratatui::style::{Color, Modifier, Style};

/// Every style the panes use.
#[derive(Debug, Clone, PartialEq)]
pub struct Theme {
    pub text: Style,
    pub dim: Style,
    pub title: Style,
    pub border: Style,
    pub border_focused: Style,
    pub selected: Style,
    /// Actions the planner filled in (the paper draws them in blue).
    pub filled_in: Style,
    /// Actions that realise a function.
    pub function_action: Style,
    pub current: Style,
    pub done: Style,
    pub running: Style,
    pub failed: Style,
    pub added: Style,
    pub removed: Style,
    pub warn: Style,
    pub error: Style,
    pub status_bar: Style,
    pub key: Style,
    pub confidence: Style,
    pub threshold: Style,
    pub change: Style,
    pub stop: Style,
}

impl Theme {
    /// The colour theme.
    pub fn color() -> Theme {
        let base = Style::default();
        Theme {
            text: base,
            dim: base.fg(Color::DarkGray),
            title: base.add_modifier(Modifier::BOLD),
            border: base.fg(Color::DarkGray),
            border_focused: base.fg(Color::Cyan).add_modifier(Modifier::BOLD),
            selected: base.add_modifier(Modifier::REVERSED),
            filled_in: base.fg(Color::LightBlue),
            function_action: base,
            current: base.fg(Color::Yellow).add_modifier(Modifier::BOLD),
            done: base.fg(Color::Green),
            running: base.fg(Color::Yellow).add_modifier(Modifier::BOLD),
            failed: base.fg(Color::Red).add_modifier(Modifier::BOLD),
            added: base.fg(Color::Green).add_modifier(Modifier::BOLD),
            removed: base.fg(Color::Red).add_modifier(Modifier::CROSSED_OUT),
            warn: base.fg(Color::Yellow),
            error: base.fg(Color::Red).add_modifier(Modifier::BOLD),
            status_bar: base.bg(Color::DarkGray).fg(Color::White),
            key: base.fg(Color::Cyan).add_modifier(Modifier::BOLD),
            confidence: base.fg(Color::LightGreen),
            threshold: base.fg(Color::Yellow),
            change: base.fg(Color::Magenta),
            stop: base
                .bg(Color::Red)
                .fg(Color::White)
                .add_modifier(Modifier::BOLD),
        }
    }

    /// The modifiers-only theme for `NO_COLOR` terminals.
    pub fn mono() -> Theme {
        let base = Style::default();
        let bold = base.add_modifier(Modifier::BOLD);
        Theme {
            text: base,
            dim: base.add_modifier(Modifier::DIM),
            title: bold,
            border: base,
            border_focused: bold,
            selected: base.add_modifier(Modifier::REVERSED),
            filled_in: base.add_modifier(Modifier::ITALIC),
            function_action: base,
            current: bold.add_modifier(Modifier::UNDERLINED),
            done: base.add_modifier(Modifier::DIM),
            running: bold,
            failed: bold.add_modifier(Modifier::UNDERLINED),
            added: bold,
            removed: base.add_modifier(Modifier::CROSSED_OUT),
            warn: bold,
            error: bold.add_modifier(Modifier::UNDERLINED),
            status_bar: base.add_modifier(Modifier::REVERSED),
            key: bold,
            confidence: base,
            threshold: base,
            change: bold,
            stop: bold.add_modifier(Modifier::REVERSED),
        }
    }

    /// The mono theme when `NO_COLOR` is set and not empty, else the colour one.
    pub fn from_env() -> Theme {
        if std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty()) {
            Theme::mono()
        } else {
            Theme::color()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mono_theme_sets_no_colour_anywhere() {
        let t = Theme::mono();
        let all = [
            t.text,
            t.dim,
            t.title,
            t.border,
            t.border_focused,
            t.selected,
            t.filled_in,
            t.function_action,
            t.current,
            t.done,
            t.running,
            t.failed,
            t.added,
            t.removed,
            t.warn,
            t.error,
            t.status_bar,
            t.key,
            t.confidence,
            t.threshold,
            t.change,
            t.stop,
        ];
        assert!(all.iter().all(|s| s.fg.is_none() && s.bg.is_none()));
        assert_ne!(
            t.filled_in, t.function_action,
            "filled-in actions must stand out"
        );
    }
}
