//! Word wrapping for list rows and popups, which ratatui's `List` does not wrap: a long
//! message becomes several lines with a hanging indent instead of being cut.

use ratatui::style::Style;
use ratatui::text::{Line, Span};

/// Columns `text` takes on a terminal (ratatui's measure, so rows and spans agree).
fn columns(text: &str) -> usize {
    Span::raw(text).width()
}

fn char_columns(c: char) -> usize {
    let mut buf = [0; 4];
    columns(c.encode_utf8(&mut buf))
}

/// `text` broken into lines of at most `width` columns, at spaces where it can, inside
/// words where a word alone is wider. Line breaks in `text` are kept. Never empty.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut lines = Vec::new();
    for paragraph in text.split('\n') {
        let mut line = String::new();
        let mut line_width = 0;
        for word in paragraph.split(' ') {
            let word_width = columns(word);
            let gap = usize::from(line_width > 0);
            if line_width + gap + word_width <= width {
                if gap == 1 {
                    line.push(' ');
                }
                line.push_str(word);
                line_width += gap + word_width;
                continue;
            }
            if line_width > 0 {
                lines.push(std::mem::take(&mut line));
                line_width = 0;
            }
            // A word wider than the line is cut where the line ends.
            for c in word.chars() {
                let w = char_columns(c);
                if line_width + w > width && line_width > 0 {
                    lines.push(std::mem::take(&mut line));
                    line_width = 0;
                }
                line.push(c);
                line_width += w;
            }
        }
        lines.push(line);
    }
    lines
}

/// Lines for a list row: `prefix` then `text` wrapped to `width`, each further line
/// indented by the prefix's width, all in `style` (the prefix in `prefix_style`).
pub(crate) fn wrapped_row<'a>(
    prefix: &str,
    prefix_style: Style,
    text: &str,
    style: Style,
    width: usize,
) -> Vec<Line<'a>> {
    let indent = columns(prefix);
    let body = width.saturating_sub(indent).max(8);
    wrap(text, body)
        .into_iter()
        .enumerate()
        .map(|(i, part)| {
            let lead = if i == 0 {
                prefix.to_string()
            } else {
                " ".repeat(indent)
            };
            Line::from(vec![
                Span::styled(lead, prefix_style),
                Span::styled(part, style),
            ])
        })
        .collect()
}

/// `text` cut to `width` columns, ending in `…` when it was cut.
pub(crate) fn truncate(text: &str, width: usize) -> (String, bool) {
    if columns(text) <= width {
        return (text.to_string(), false);
    }
    let mut out = String::new();
    let mut used = 0;
    for c in text.chars() {
        let w = char_columns(c);
        if used + w + 1 > width {
            break;
        }
        out.push(c);
        used += w;
    }
    out.push('…');
    (out, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_move_to_the_next_line_and_nothing_is_lost() {
        let text = "step 2 has no plan: place needs (holding ?a pot) and nothing gives it";
        let lines = wrap(text, 20);
        assert!(lines.iter().all(|l| columns(l) <= 20), "{lines:?}");
        assert_eq!(lines.join(" "), text);
        assert_eq!(lines[0], "step 2 has no plan:");
    }

    #[test]
    fn a_word_wider_than_the_line_is_cut_inside() {
        let lines = wrap("a /very/long/path/to/a/recording.mcap b", 10);
        assert!(lines.iter().all(|l| columns(l) <= 10), "{lines:?}");
        assert_eq!(
            lines.concat().replace(' ', ""),
            "a/very/long/path/to/a/recording.mcapb"
        );
    }

    #[test]
    fn line_breaks_are_kept_and_empty_text_gives_one_line() {
        assert_eq!(wrap("one\ntwo", 80), ["one", "two"]);
        assert_eq!(wrap("", 5), [""]);
    }

    #[test]
    fn rows_hang_under_their_prefix() {
        let lines = wrapped_row(
            "  ! ",
            Style::default(),
            "aaa bbb ccc",
            Style::default(),
            11,
        );
        let text: Vec<String> = lines.iter().map(ToString::to_string).collect();
        assert_eq!(text, ["  ! aaa bbb", "    ccc"]);
    }

    #[test]
    fn truncation_says_it_cut() {
        assert_eq!(truncate("short", 10), ("short".to_string(), false));
        let (cut, was_cut) = truncate("a longer message", 8);
        assert!(was_cut);
        assert_eq!(cut, "a longe…");
        assert_eq!(columns(&cut), 8);
    }
}
