//! A small reader for the s-expressions of scene files, keeping each form's position.

use super::Span;

/// A form of an s-expression: a word or a parenthesised list, with where it starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Sexpr {
    /// A word, lower-cased (PDDL names are case-insensitive).
    Atom(String, Span),
    /// A parenthesised list of forms.
    List(Vec<Sexpr>, Span),
}

impl Sexpr {
    /// Where the form starts.
    pub fn span(&self) -> Span {
        match self {
            Sexpr::Atom(_, s) | Sexpr::List(_, s) => *s,
        }
    }

    /// The word, if the form is one.
    pub fn atom(&self) -> Option<&str> {
        match self {
            Sexpr::Atom(w, _) => Some(w),
            Sexpr::List(..) => None,
        }
    }

    /// The items, if the form is a list.
    pub fn list(&self) -> Option<&[Sexpr]> {
        match self {
            Sexpr::List(items, _) => Some(items),
            Sexpr::Atom(..) => None,
        }
    }
}

/// Reads every top-level form of `text`; `;` starts a comment running to the end of
/// the line. An unbalanced parenthesis is reported at the position that shows it.
pub fn parse(text: &str) -> Result<Vec<Sexpr>, (Span, String)> {
    let mut stack: Vec<(Vec<Sexpr>, Span)> = vec![(Vec::new(), Span::new(1, 1))];
    let mut line = 1;
    let mut column = 1;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        let here = Span::new(line, column);
        match c {
            '\n' => {
                line += 1;
                column = 0;
            }
            ';' => {
                while chars.peek().is_some_and(|&n| n != '\n') {
                    chars.next();
                    column += 1;
                }
            }
            '(' => stack.push((Vec::new(), here)),
            ')' => {
                if stack.len() == 1 {
                    return Err((here, "`)` without a matching `(`".into()));
                }
                if let Some((items, start)) = stack.pop()
                    && let Some((parent, _)) = stack.last_mut()
                {
                    parent.push(Sexpr::List(items, start));
                }
            }
            c if c.is_whitespace() => {}
            _ => {
                let mut word = String::new();
                word.extend(c.to_lowercase());
                while let Some(&n) = chars.peek() {
                    if n.is_whitespace() || n == '(' || n == ')' || n == ';' {
                        break;
                    }
                    word.extend(n.to_lowercase());
                    chars.next();
                    column += 1;
                }
                if let Some((items, _)) = stack.last_mut() {
                    items.push(Sexpr::Atom(word, here));
                }
            }
        }
        column += 1;
    }
    if stack.len() > 1 {
        let (_, start) = &stack[stack.len() - 1];
        return Err((*start, "`(` is never closed".into()));
    }
    Ok(stack.pop().map(|(items, _)| items).unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_nested_lists_with_positions() {
        let forms = parse("; c\n(a (B c)\n  d)").unwrap();
        assert_eq!(forms.len(), 1);
        let items = forms[0].list().unwrap();
        assert_eq!(items[1].list().unwrap()[0].atom(), Some("b"));
        assert_eq!(items[2].span(), Span::new(3, 3));
        assert_eq!(forms[0].span(), Span::new(2, 1));
    }

    #[test]
    fn reports_unbalanced_parentheses() {
        assert_eq!(parse("(a\n (b)").unwrap_err().0, Span::new(1, 1));
        assert_eq!(parse("a)").unwrap_err().0, Span::new(1, 2));
    }
}
