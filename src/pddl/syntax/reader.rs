//! The lexer and the s-expression reader: text -> nested lists of symbols with spans.
//!
//! PDDL is all parentheses and symbols, so the parser works on this tree rather than on
//! tokens; unbalanced parentheses are caught here, once, with a precise location.

use std::sync::Arc;

use super::source::{Diagnostic, SourceFile, Span};

/// Deepest nesting accepted; real PDDL stays far below, and the limit keeps recursion
/// in later passes bounded on hostile input.
pub(crate) const MAX_DEPTH: usize = 200;

/// A symbol: a name, a `?variable`, a `:keyword`, a number or an operator like `-` or `=`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Symbol {
    /// The text as written.
    pub text: String,
    /// The text in lower case, as PDDL names are case-insensitive.
    pub lower: String,
    pub span: Span,
}

/// A parenthesised list with the spans of its parentheses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct List {
    pub items: Vec<SExpr>,
    pub open: Span,
    pub close: Span,
}

impl List {
    /// From the opening to the closing parenthesis.
    pub fn span(&self) -> Span {
        self.open.to(self.close)
    }
}

/// A node of the s-expression tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SExpr {
    Symbol(Symbol),
    List(List),
}

impl SExpr {
    /// The whole node.
    pub fn span(&self) -> Span {
        match self {
            SExpr::Symbol(s) => s.span,
            SExpr::List(l) => l.span(),
        }
    }

    /// Where a "found ..." message points: the symbol, or a list's `(`.
    pub(crate) fn head_span(&self) -> Span {
        match self {
            SExpr::Symbol(s) => s.span,
            SExpr::List(l) => l.open,
        }
    }

    /// How the node is named in "found ..." messages.
    pub fn describe(&self) -> String {
        match self {
            SExpr::Symbol(s) => format!("`{}`", s.text),
            SExpr::List(_) => "`(`".to_string(),
        }
    }
}

fn is_symbol_char(c: char) -> bool {
    !(c.is_whitespace() || c == '(' || c == ')' || c == ';')
}

/// Reads every top-level s-expression of the file.
pub fn read(src: &Arc<SourceFile>) -> Result<Vec<SExpr>, Diagnostic> {
    let text = src.text();
    // Each open list: its items so far and the span of its `(`.
    let mut stack: Vec<(Vec<SExpr>, Span)> = Vec::new();
    let mut top: Vec<SExpr> = Vec::new();
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            ';' => while chars.next_if(|&(_, c)| c != '\n').is_some() {},
            '(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(src.error(
                        Span::new(i, i + 1),
                        format!("expected at most {MAX_DEPTH} nested lists, found more"),
                    ));
                }
                stack.push((Vec::new(), Span::new(i, i + 1)));
            }
            ')' => {
                let Some((items, open)) = stack.pop() else {
                    return Err(src.error(
                        Span::new(i, i + 1),
                        "expected `(` or end of file, found `)`",
                    ));
                };
                let list = SExpr::List(List {
                    items,
                    open,
                    close: Span::new(i, i + 1),
                });
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(list),
                    None => top.push(list),
                }
            }
            c if c.is_whitespace() => {}
            c if c.is_control() => {
                return Err(src.error(
                    Span::new(i, i + c.len_utf8()),
                    format!("expected a name or a parenthesis, found character {c:?}"),
                ));
            }
            _ => {
                let mut end = i + c.len_utf8();
                // `?` always starts a variable, so `(aircraft?a)` reads as two symbols,
                // as IPC files rely on.
                while let Some((j, c)) = chars.next_if(|&(_, c)| is_symbol_char(c) && c != '?') {
                    end = j + c.len_utf8();
                }
                let raw = &text[i..end];
                let symbol = SExpr::Symbol(Symbol {
                    text: raw.to_string(),
                    lower: raw.to_lowercase(),
                    span: Span::new(i, end),
                });
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(symbol),
                    None => top.push(symbol),
                }
            }
        }
    }
    if let Some((_, open)) = stack.last() {
        let (line, column) = src.line_column(open.start);
        let end = text.len();
        return Err(src.error(
            Span::new(end, end),
            format!("expected `)` to close the `(` at {line}:{column}, found end of file"),
        ));
    }
    Ok(top)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(text: &str) -> Result<Vec<SExpr>, Diagnostic> {
        read(&SourceFile::new(text, "t.pddl"))
    }

    #[test]
    fn reads_nested_lists_and_skips_comments() {
        let tree = read_str("(a (B?x) ; note (\n :k)").unwrap();
        let [SExpr::List(list)] = tree.as_slice() else {
            panic!("one list expected: {tree:?}")
        };
        assert_eq!(list.items.len(), 3);
        let SExpr::List(inner) = &list.items[1] else {
            panic!()
        };
        let SExpr::Symbol(b) = &inner.items[0] else {
            panic!()
        };
        assert_eq!((b.text.as_str(), b.lower.as_str()), ("B", "b"));
        assert_eq!(inner.items[1].describe(), "`?x`");
        assert_eq!(list.items[2].describe(), "`:k`");
    }

    #[test]
    fn unbalanced_parentheses_are_located() {
        let err = read_str("(a\n (b)").unwrap_err();
        assert_eq!(
            err.headline(),
            "t.pddl:2:5: error: expected `)` to close the `(` at 1:1, found end of file"
        );
        let err = read_str("(a))").unwrap_err();
        assert_eq!(
            err.headline(),
            "t.pddl:1:4: error: expected `(` or end of file, found `)`"
        );
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let text = "(".repeat(100_000);
        let err = read_str(&text).unwrap_err();
        assert!(err.message.contains("nested"), "{}", err.message);
    }
}
