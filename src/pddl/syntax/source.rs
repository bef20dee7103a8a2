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
    pub fn line_column(&self, offset: usize) -> (usize, usize) {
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
    pub fn line_text(&self, line: usize) -> &str {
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

    /// An error diagnostic pointing at `span`.
    pub fn error(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        let (line, column) = self.line_column(span.start);
        let source_line = self.line_text(line).to_string();
        let line_chars = source_line.chars().count();
        let covered = self.slice(span).chars().take_while(|&c| c != '\n').count();
        let width = covered.clamp(1, line_chars.saturating_sub(column - 1).max(1));
        Diagnostic {
            file: self.name.clone(),
            line,
            column,
            message: message.into(),
            source_line,
            width,
        }
    }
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
    /// The source line the error is on, for the snippet.
    pub source_line: String,
    /// How many characters the caret underlines.
    pub width: usize,
}

impl Diagnostic {
    /// The first line of the rendering: `file:line:column: error: message`.
    pub fn headline(&self) -> String {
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
            .take(self.column - 1)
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
    fn end_of_file_spans_still_render() {
        let src = SourceFile::new("(a", "p.pddl");
        let d = src.error(Span::new(2, 2), "expected `)`, found end of file");
        assert_eq!(d.line, 1);
        assert_eq!(d.column, 3);
        assert!(d.to_string().ends_with("  ^"));
    }
}
