//! Source files, byte spans and the diagnostics that point into them.

use std::fmt;
use std::sync::Arc;

/// A byte range `start..end` in one source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    /// The span from `start` to `end` (byte offsets).
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

/// The text of one PDDL file with its name and the offsets where its lines start.
#[derive(Debug)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// Wraps `text`, read from the file called `name`.
    pub fn new(text: &str, name: &str) -> Arc<Self> {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Arc::new(SourceFile {
            name: name.to_string(),
            text: text.to_string(),
            line_starts,
        })
    }

    /// The file name given when the source was read.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The text a span covers (empty when the span is out of range).
    pub fn slice(&self, span: Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub(crate) fn line_column(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |prefix| prefix.chars().count())
            + 1;
        (line, column)
    }

    /// The text of a 1-based line without its line break.
    pub(crate) fn line_text(&self, line: usize) -> &str {
        let Some(&start) = self.line_starts.get(line.wrapping_sub(1)) else {
            return "";
        };
        let end = self
            .line_starts
            .get(line)
            .map_or(self.text.len(), |&next| next);
        self.text
            .get(start..end)
            .unwrap_or("")
            .trim_end_matches(['\n', '\r'])
    }

    /// An error diagnostic pointing at `span`. The source line it shows is cut to a
    /// window around the column and its control characters are escaped, and long quoted
    /// names in the message are shortened, so that hostile input (one 50 MB line, a
    /// terminal escape sequence) still gives a short, printable error.
    pub fn error(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        let (line, column) = self.line_column(span.start);
        let full_line = self.line_text(line);
        let covered = self.slice(span).chars().take_while(|&c| c != '\n').count();
        let (source_line, caret_column, width) = window(full_line, column, covered);
        Diagnostic {
            file: escape(&self.name),
            line,
            column,
            message: shorten_quoted(&message.into()),
            source_line,
            caret_column,
            width,
        }
    }
}

/// Lines up to this many characters are shown whole; longer ones are cut to the
/// characters before and after the error column.
const WHOLE_LINE: usize = 160;
const CONTEXT_BEFORE: usize = 60;
const CONTEXT_AFTER: usize = 80;
/// Longest underline drawn.
const MAX_CARET: usize = 60;
/// Longest `quoted` name kept whole in a message.
const MAX_QUOTED: usize = 60;

/// Control characters as `\xNN` (tabs are kept: they keep the caret aligned).
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() && c != '\t' {
            out.extend(format!("\\x{:02x}", u32::from(c)).chars());
        } else {
            out.push(c);
        }
    }
    out
}

/// The part of `line` shown for an error at 1-based character `column` underlining
/// `covered` characters: the escaped text, the caret's 1-based column in it, and the
/// underline width.
fn window(line: &str, column: usize, covered: usize) -> (String, usize, usize) {
    let chars: Vec<char> = line.chars().collect();
    let at = (column - 1).min(chars.len());
    let (start, end) = if chars.len() <= WHOLE_LINE {
        (0, chars.len())
    } else {
        (
            at.saturating_sub(CONTEXT_BEFORE),
            chars
                .len()
                .min(at + covered.clamp(1, MAX_CARET) + CONTEXT_AFTER),
        )
    };
    let mut shown = String::new();
    if start > 0 {
        shown.push_str("...");
    }
    let mut caret = shown.chars().count();
    let mut width = 0;
    for (i, &c) in chars[start..end].iter().enumerate() {
        let piece = escape(&c.to_string());
        let n = piece.chars().count();
        if start + i < at {
            caret += n;
        } else if start + i < at + covered.clamp(1, MAX_CARET) {
            width += n;
        }
        shown.push_str(&piece);
    }
    if end < chars.len() {
        shown.push_str("...");
    }
    (shown, caret + 1, width.max(1))
}

/// Cuts every backquoted name longer than [`MAX_QUOTED`] characters in a message and
/// escapes control characters.
fn shorten_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(1024));
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        let n = part.chars().count();
        if i % 2 == 1 && n > MAX_QUOTED {
            let head: String = part.chars().take(MAX_QUOTED - 20).collect();
            out.push_str(&escape(&head));
            out.push_str(&format!("... ({n} characters)"));
        } else {
            out.push_str(&escape(part));
        }
    }
    out
}

/// One error found in a PDDL file: where it is, what is wrong, and the line it is on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What was expected and what was found, in one sentence without a final period.
    pub message: String,
    /// The source line the error is on, for the snippet: escaped, and cut to a window
    /// around the error (`...` marks a cut).
    pub source_line: String,
    /// 1-based column of the caret in `source_line`.
    pub caret_column: usize,
    /// How many characters the caret underlines.
    pub width: usize,
}

impl Diagnostic {
    /// The first line of the rendering: `file:line:column: error: message`.
    pub(crate) fn headline(&self) -> String {
        format!(
            "{}:{}:{}: error: {}",
            self.file, self.line, self.column, self.message
        )
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.headline())?;
        let number = self.line.to_string();
        let gutter = " ".repeat(number.len());
        writeln!(f, "{number} | {}", self.source_line)?;
        // Keep tabs so the caret lines up with the source line in a terminal.
        let pad: String = self
            .source_line
            .chars()
            .take(self.caret_column.saturating_sub(1))
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(f, "{gutter} | {pad}{}", "^".repeat(self.width))
    }
}

/// The errors found in one or two PDDL files, in the order they were found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The first diagnostic's headline, for short reports.
    pub fn first_headline(&self) -> String {
        self.0.first().map(Diagnostic::headline).unwrap_or_default()
    }

    /// The headlines of all diagnostics.
    pub fn headlines(&self) -> Vec<String> {
        self.0.iter().map(Diagnostic::headline).collect()
    }
}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters_from_one() {
        let src = SourceFile::new("ab\n  cé d\n", "f.pddl");
        assert_eq!(src.line_column(0), (1, 1));
        assert_eq!(src.line_column(3), (2, 1));
        // 'd' comes after a two-byte character
        let d = src.text().find('d').unwrap();
        assert_eq!(src.line_column(d), (2, 6));
        assert_eq!(src.line_text(2), "  cé d");
        assert_eq!(src.line_text(9), "");
    }

    #[test]
    fn rendering_shows_location_line_and_caret() {
        let src = SourceFile::new("(define\n  (domain foo)\n", "d.pddl");
        let start = src.text().find("foo").unwrap();
        let d = src.error(Span::new(start, start + 3), "expected `x`, found `foo`");
        assert_eq!(
            d.to_string(),
            "d.pddl:2:11: error: expected `x`, found `foo`\n2 |   (domain foo)\n  |           ^^^"
        );
    }

    #[test]
    fn long_lines_are_cut_to_a_window_and_control_bytes_escaped() {
        let mut text = "(".to_string() + &"a ".repeat(100_000);
        text.push_str("\u{1b}[31mbad");
        text.push_str(&" b".repeat(100_000));
        let src = SourceFile::new(&text, "big\u{7}.pddl");
        let start = text.find("bad").unwrap();
        let d = src.error(Span::new(start, start + 3), "expected `x`, found `bad`");
        let shown = d.to_string();
        assert!(shown.len() < 400, "{} bytes", shown.len());
        assert!(
            !shown.chars().any(|c| c.is_control() && c != '\n'),
            "{shown:?}"
        );
        assert!(d.headline().starts_with("big\\x07.pddl:1:"));
        assert_eq!(d.column, text[..start].chars().count() + 1);
        let lines: Vec<&str> = shown.lines().collect();
        assert!(lines[1].contains("a a \\x1b[31mbad b b"), "{}", lines[1]);
        assert!(lines[1].ends_with("..."));
        // The caret is under `bad` in the window.
        let caret = lines[2].find('^').unwrap();
        assert_eq!(&lines[1][caret..caret + 3], "bad");
        assert_eq!(lines[2].matches('^').count(), 3);
    }

    #[test]
    fn long_quoted_names_in_messages_are_shortened() {
        let name = "x".repeat(10_000);
        let src = SourceFile::new(&name, "f.pddl");
        let d = src.error(
            Span::new(0, name.len()),
            format!("expected a name, found `{name}`"),
        );
        assert!(d.message.len() < 120, "{}", d.message);
        assert!(
            d.message.ends_with("... (10000 characters)`"),
            "{}",
            d.message
        );
        assert!(d.to_string().len() < 400);
    }

    #[test]
    fn end_of_file_spans_still_render() {
        let src = SourceFile::new("(a", "p.pddl");
        let d = src.error(Span::new(2, 2), "expected `)`, found end of file");
        assert_eq!(d.line, 1);
        assert_eq!(d.column, 3);
        assert!(d.to_string().ends_with("  ^"));
    }
}
