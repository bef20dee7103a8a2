//! The first stage of reading a recipe: words with their positions, and the recipe cut
//! into sentences. Markdown headings, list markers (`1)`, `2.`, `Step 3:`, `-`),
//! ingredient lists and code fences are recognised here; prose wrapped over several
//! lines is joined back into its sentences, and a line of a list or a fragment without
//! a full stop is a sentence of its own.

use super::Span;
use super::lexicon::normalise;

/// A word or a punctuation mark of the recipe.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    /// The word, normalised (lower case, accents folded); or the punctuation mark.
    pub text: String,
    /// Where it starts in the recipe.
    pub span: Span,
    /// True for punctuation (`,`, `;`, `:`, `(`, `)`).
    pub punct: bool,
    /// How many characters it takes in the recipe.
    pub width: usize,
}

/// What a sentence of the recipe is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SentenceKind {
    /// A step (or anything else written as running text).
    Step,
    /// A heading: the recipe's title or a section name.
    Heading,
    /// A line of an ingredient list.
    IngredientLine,
}

/// A sentence with its words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sentence {
    /// What it is.
    pub kind: SentenceKind,
    /// Where it starts.
    pub span: Span,
    /// Its words and punctuation, in order.
    pub tokens: Vec<Token>,
    /// The text as written (lines joined by a space).
    pub text: String,
}

/// Cuts a recipe into sentences.
pub fn sentences(recipe: &str) -> Vec<Sentence> {
    let mut cutter = Cutter::default();
    let mut in_fence = false;
    for (index, line) in recipe.lines().enumerate() {
        let number = index + 1;
        let trimmed = line.trim();
        if trimmed.starts_with("```") || trimmed.starts_with("~~~") {
            in_fence = !in_fence;
            cutter.flush();
            continue;
        }
        if in_fence {
            continue;
        }
        if trimmed.is_empty() {
            cutter.flush();
            continue;
        }
        cutter.line(number, line);
    }
    cutter.flush();
    cutter.out
}

#[derive(Default)]
struct Cutter {
    out: Vec<Sentence>,
    current: Vec<Token>,
    /// The sentence's text, a piece per line: (line, first column, text).
    pieces: Vec<(usize, usize, String)>,
    start: Option<Span>,
    in_ingredients: bool,
    /// The current sentence is open at the end of the previous line (no full stop).
    open: bool,
}

/// How a line begins.
#[derive(Debug, PartialEq, Eq)]
enum Lead {
    Plain,
    Heading,
    ListItem,
    /// `Step 2` alone on its line.
    StepLabel,
}

impl Cutter {
    fn flush(&mut self) {
        if let Some(span) = self.start.take()
            && self
                .current
                .iter()
                .any(|t| !t.punct && t.text.chars().any(char::is_alphabetic))
        {
            self.out.push(Sentence {
                kind: if self.in_ingredients {
                    SentenceKind::IngredientLine
                } else {
                    SentenceKind::Step
                },
                span,
                tokens: std::mem::take(&mut self.current),
                text: self
                    .pieces
                    .iter()
                    .map(|(_, _, p)| p.trim())
                    .collect::<Vec<_>>()
                    .join(" "),
            });
        }
        self.current.clear();
        self.pieces.clear();
        self.open = false;
    }

    fn line(&mut self, number: usize, line: &str) {
        let (lead, rest_at) = line_lead(line);
        let rest = line[rest_at..].trim_end();
        let bare = rest.trim_matches(|c: char| c == '*' || c == '_' || c.is_whitespace());
        if lead == Lead::StepLabel || bare.is_empty() {
            self.flush();
            return;
        }
        let words = bare.split_whitespace().count();
        let heading = lead == Lead::Heading
            || (bare.ends_with(':') && words <= 6)
            || (rest.trim().starts_with("**") && rest.trim().ends_with("**") && words <= 6);
        if heading {
            self.flush();
            let column = column_of(line, rest_at + (rest.len() - rest.trim_start().len()));
            let span = Span::new(number, column);
            let lower = bare.to_lowercase();
            self.in_ingredients = [
                "ingredient",
                "you will need",
                "you'll need",
                "what you need",
                "shopping",
                "equipment",
                "you need",
            ]
            .iter()
            .any(|w| lower.contains(w));
            self.out.push(Sentence {
                kind: SentenceKind::Heading,
                span,
                tokens: tokenize(number, line, rest_at),
                text: bare.trim_end_matches(':').to_string(),
            });
            return;
        }
        let continues = self.open
            && lead == Lead::Plain
            && !self.in_ingredients
            && rest
                .trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_lowercase());
        if !continues {
            self.flush();
        }
        for token in tokenize(number, line, rest_at) {
            let ends = token.punct && matches!(token.text.as_str(), "." | "!" | "?");
            if ends {
                self.flush();
                continue;
            }
            if self.start.is_none() {
                self.start = Some(token.span);
            }
            self.push_text(line, &token, number);
            self.current.push(token);
        }
        if self.in_ingredients {
            self.flush();
        }
        self.open = self.start.is_some();
    }

    /// Keeps the sentence's text as written, from its first token to `token`.
    fn push_text(&mut self, line: &str, token: &Token, number: usize) {
        let first = match self.pieces.last() {
            Some((l, first, _)) if *l == number => *first,
            _ => token.span.column,
        };
        let chars: Vec<char> = line.chars().collect();
        let end = (token.span.column - 1 + token.width).min(chars.len());
        let piece: String = chars[(first - 1).min(end)..end].iter().collect();
        match self.pieces.last_mut() {
            Some(last) if last.0 == number => *last = (number, first, piece),
            _ => self.pieces.push((number, first, piece)),
        }
    }
}

/// The kind of a line's beginning and the byte offset where its content starts.
fn line_lead(line: &str) -> (Lead, usize) {
    let mut at = line.len() - line.trim_start().len();
    let mut lead = Lead::Plain;
    loop {
        let rest = &line[at..];
        if let Some(stripped) = rest.strip_prefix('#') {
            let hashes = stripped.trim_start_matches('#');
            at += rest.len() - hashes.len();
            at += hashes.len() - hashes.trim_start().len();
            return (Lead::Heading, at);
        }
        let mut moved = false;
        for bullet in ["- ", "* ", "• ", "+ ", "> ", "– ", "— "] {
            if rest.starts_with(bullet) {
                at += bullet.len();
                at += line[at..].len() - line[at..].trim_start().len();
                lead = Lead::ListItem;
                moved = true;
                break;
            }
        }
        if moved {
            continue;
        }
        let lower = rest.to_lowercase();
        let bold = rest.len() - rest.trim_start_matches('*').len();
        let label = &lower[bold..];
        let after_step = label
            .strip_prefix("step")
            .map(|s| s.trim_start_matches(' '));
        let numbered = after_step.unwrap_or(label);
        let open_paren = usize::from(after_step.is_none() && numbered.starts_with('('));
        let digits = numbered[open_paren..].len()
            - numbered[open_paren..]
                .trim_start_matches(|c: char| c.is_ascii_digit())
                .len();
        if digits > 0 {
            let consumed_label = label.len() - numbered.len() + open_paren + digits;
            let after = &label[consumed_label..];
            let mark = after
                .chars()
                .next()
                .filter(|c| matches!(c, '.' | ')' | ':' | '-'));
            let after_mark = &after[mark.map_or(0, char::len_utf8)..];
            let after_mark = after_mark.trim_start_matches('*');
            let ends = after_mark.is_empty();
            let spaced = after_mark.starts_with(char::is_whitespace);
            if after_step.is_some() && (ends || mark.is_some() || spaced) {
                let skip = bold + consumed_label + mark.map_or(0, char::len_utf8);
                let stars = label[consumed_label + mark.map_or(0, char::len_utf8)..].len()
                    - after_mark.len();
                at += skip + stars;
                at += line[at..].len() - line[at..].trim_start().len();
                if line[at..].trim_matches(['*', ' ']).is_empty() {
                    return (Lead::StepLabel, at);
                }
                return (Lead::ListItem, at);
            }
            if mark.is_some()
                && (spaced || ends)
                && !(mark == Some('.') && after_mark.starts_with(|c: char| c.is_ascii_digit()))
            {
                at += bold + consumed_label + 1;
                at += line[at..].len() - line[at..].trim_start().len();
                return (Lead::ListItem, at);
            }
        }
        return (lead, at);
    }
}

fn column_of(line: &str, byte: usize) -> usize {
    line[..byte.min(line.len())].chars().count() + 1
}

/// The words and punctuation of `line` from byte `from`, contractions opened
/// ("it's" -> it is, "you'll" -> you will) and possessives dropped ("pot's" -> pot).
pub(crate) fn tokenize(number: usize, line: &str, from: usize) -> Vec<Token> {
    let mut out = Vec::new();
    let chars: Vec<(usize, char)> = line.char_indices().filter(|(b, _)| *b >= from).collect();
    let mut i = 0;
    while i < chars.len() {
        let (byte, c) = chars[i];
        let column = column_of(line, byte);
        if is_word_char(c) {
            let mut j = i;
            while j < chars.len() {
                let (_, d) = chars[j];
                let next = chars.get(j + 1).map(|(_, n)| *n);
                let prev = if j > 0 { Some(chars[j - 1].1) } else { None };
                let inner = matches!(d, '\'' | '’' | '-' | '/')
                    && next.is_some_and(char::is_alphanumeric)
                    && prev.is_some_and(char::is_alphanumeric);
                let decimal = d == '.'
                    && prev.is_some_and(|p| p.is_ascii_digit())
                    && next.is_some_and(|n| n.is_ascii_digit());
                if is_word_char(d) || inner || decimal {
                    j += 1;
                } else {
                    break;
                }
            }
            let end = chars.get(j).map_or(line.len(), |(b, _)| *b);
            let word = normalise(&line[byte..end]);
            push_word(&mut out, &word, Span::new(number, column), j - i);
            i = j;
            continue;
        }
        if matches!(c, ',' | ';' | ':' | '.' | '!' | '?' | '(' | ')' | '&') {
            let text = match c {
                '(' | ')' => ",".to_string(),
                '&' => "and".to_string(),
                other => other.to_string(),
            };
            out.push(Token {
                punct: c != '&',
                text,
                span: Span::new(number, column),
                width: 1,
            });
        }
        i += 1;
    }
    out
}

fn is_word_char(c: char) -> bool {
    c.is_alphanumeric()
}

fn push_word(out: &mut Vec<Token>, word: &str, span: Span, width: usize) {
    let word_token = |text: &str| Token {
        text: text.to_string(),
        span,
        punct: false,
        width,
    };
    if word.is_empty() {
        return;
    }
    let opened: &[&str] = match word {
        "it's" => &["it", "is"],
        "that's" => &["that", "is"],
        "what's" => &["what", "is"],
        "there's" => &["there", "is"],
        "here's" => &["here", "is"],
        "let's" => &["let's"],
        _ => &[],
    };
    if !opened.is_empty() {
        out.extend(opened.iter().map(|w| word_token(w)));
        return;
    }
    for (suffix, expansion) in [
        ("n't", "not"),
        ("'ll", "will"),
        ("'re", "are"),
        ("'ve", "have"),
        ("'m", "am"),
        ("'d", "would"),
    ] {
        if let Some(stem) = word.strip_suffix(suffix) {
            let stem = if stem == "wo" { "will" } else { stem };
            out.push(word_token(stem));
            out.push(word_token(expansion));
            return;
        }
    }
    let word = word.strip_suffix("'s").unwrap_or(word);
    out.push(word_token(word));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(recipe: &str) -> Vec<(SentenceKind, String, Span)> {
        sentences(recipe)
            .into_iter()
            .map(|s| (s.kind, s.text, s.span))
            .collect()
    }

    fn words(s: &Sentence) -> Vec<&str> {
        s.tokens.iter().map(|t| t.text.as_str()).collect()
    }

    #[test]
    fn list_markers_are_not_words() {
        let got = sentences("1) Melt the butter.\n2. Add the egg\nStep 3: Fry it.\n(4) Serve");
        let first: Vec<&str> = got.iter().map(|s| words(s)[0]).collect();
        assert_eq!(first, ["melt", "add", "fry", "serve"]);
        assert_eq!(got[0].span, Span::new(1, 4));
        assert_eq!(got[2].span, Span::new(3, 9));
    }

    #[test]
    fn wrapped_prose_is_joined_and_fragments_stay_apart() {
        let got = texts(
            "Pour the oil into the pan and warm\nit for a minute. Crack the egg.\nAdd salt\nFry it",
        );
        assert_eq!(got.len(), 4);
        assert_eq!(
            got[0].1,
            "Pour the oil into the pan and warm it for a minute"
        );
        assert_eq!(got[1].2, Span::new(2, 18));
        assert_eq!(got[2].1, "Add salt");
        assert_eq!(got[3].1, "Fry it");
    }

    #[test]
    fn headings_and_ingredient_lists_are_told_apart() {
        let got = texts(
            "# Eggs\n\n## Ingredients\n- 2 eggs\n- butter\n\nMethod:\n1. Melt the butter.\nStep 2\nAdd the eggs.",
        );
        let kinds: Vec<SentenceKind> = got.iter().map(|g| g.0).collect();
        use SentenceKind::*;
        assert_eq!(
            kinds,
            [
                Heading,
                Heading,
                IngredientLine,
                IngredientLine,
                Heading,
                Step,
                Step
            ]
        );
        assert_eq!(got[2].1, "2 eggs");
    }

    #[test]
    fn contractions_and_possessives_are_opened() {
        let got = sentences("You'll want the pot's burner on; it's done.");
        assert_eq!(
            words(&got[0]),
            [
                "you", "will", "want", "the", "pot", "burner", "on", ";", "it", "is", "done"
            ]
        );
    }

    #[test]
    fn decimals_and_ranges_stay_one_word() {
        let got = sentences("Cook for 1.5 minutes, or 2-3 minutes.");
        assert_eq!(words(&got[0])[2], "1.5");
        assert!(words(&got[0]).contains(&"2-3"));
    }
}
