//! The parser: s-expression tree -> [`Domain`] / [`Problem`]. The first error stops it;
//! each says what was expected and what was found, at the offending symbol.

use std::sync::Arc;

use super::ast::*;
use super::reader::{self, List, SExpr, Symbol};
use super::source::{Diagnostic, Diagnostics, SourceFile, Span};

/// Requirements the planner handles.
pub const SUPPORTED_REQUIREMENTS: &[&str] = &[
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":action-costs",
    ":negation",
    ":derived-predicates",
];

/// Requirements of the PDDL family that the planner does not handle.
const UNSUPPORTED_REQUIREMENTS: &[&str] = &[
    ":numeric-fluents",
    ":fluents",
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":preferences",
    ":constraints",
];

type PResult<T> = Result<T, Diagnostic>;

/// Parses a domain file; `file` names it in diagnostics.
pub fn parse_domain(text: &str, file: &str) -> Result<Domain, Diagnostics> {
    let src = SourceFile::new(text, file);
    let tree = reader::read(&src)?;
    let parser = Parser { src: &src };
    let define = parser.single_define(&tree, "domain")?;
    Ok(parser.domain(define)?)
}

/// Parses a problem file; `file` names it in diagnostics.
pub fn parse_problem(text: &str, file: &str) -> Result<Problem, Diagnostics> {
    let src = SourceFile::new(text, file);
    let tree = reader::read(&src)?;
    let parser = Parser { src: &src };
    let define = parser.single_define(&tree, "problem")?;
    Ok(parser.problem(define)?)
}

/// Walks the items of one list, producing "expected X, found Y" errors.
struct Items<'a> {
    list: &'a List,
    pos: usize,
}

impl<'a> Items<'a> {
    fn new(list: &'a List) -> Self {
        Items { list, pos: 0 }
    }

    fn peek(&self) -> Option<&'a SExpr> {
        self.list.items.get(self.pos)
    }

    fn next(&mut self) -> Option<&'a SExpr> {
        let item = self.list.items.get(self.pos);
        self.pos += usize::from(item.is_some());
        item
    }

    fn is_done(&self) -> bool {
        self.pos >= self.list.items.len()
    }

    fn rest(&mut self) -> &'a [SExpr] {
        let rest = &self.list.items[self.pos.min(self.list.items.len())..];
        self.pos = self.list.items.len();
        rest
    }
}

struct Parser<'s> {
    src: &'s Arc<SourceFile>,
}

fn is_valid_name(text: &str) -> bool {
    let mut chars = text.chars();
    chars.next().is_some_and(|c| c.is_alphabetic())
        && chars.all(|c| c.is_alphanumeric() || c == '-' || c == '_')
}

impl<'s> Parser<'s> {
    fn err(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.src.error(span, message)
    }

    fn expected(&self, what: &str, found: Option<&SExpr>, items: &Items) -> Diagnostic {
        match found {
            Some(item) => self.err(
                item.head_span(),
                format!("expected {what}, found {}", item.describe()),
            ),
            None => self.err(items.list.close, format!("expected {what}, found `)`")),
        }
    }

    fn symbol<'a>(&self, items: &mut Items<'a>, what: &str) -> PResult<&'a Symbol> {
        match items.next() {
            Some(SExpr::Symbol(s)) => Ok(s),
            other => Err(self.expected(what, other, items)),
        }
    }

    fn list<'a>(&self, items: &mut Items<'a>, what: &str) -> PResult<&'a List> {
        match items.next() {
            Some(SExpr::List(l)) => Ok(l),
            other => Err(self.expected(what, other, items)),
        }
    }

    fn end(&self, items: &Items) -> PResult<()> {
        match items.peek() {
            None => Ok(()),
            Some(item) => Err(self.err(
                item.head_span(),
                format!("expected `)`, found {}", item.describe()),
            )),
        }
    }

    fn keyword(&self, items: &mut Items, word: &str) -> PResult<Span> {
        let what = format!("`{word}`");
        match items.next() {
            Some(SExpr::Symbol(s)) if s.lower == word => Ok(s.span),
            other => Err(self.expected(&what, other, items)),
        }
    }

    fn name_of(&self, s: &Symbol, what: &str) -> PResult<Name> {
        if is_valid_name(&s.lower) {
            Ok(Name {
                text: s.lower.clone(),
                span: s.span,
            })
        } else {
            Err(self.err(s.span, format!("expected {what}, found `{}`", s.text)))
        }
    }

    fn name(&self, items: &mut Items, what: &str) -> PResult<Name> {
        let s = self.symbol(items, what)?;
        self.name_of(s, what)
    }

    fn variable_of(&self, s: &Symbol, what: &str) -> PResult<Name> {
        match s.lower.strip_prefix('?') {
            Some(rest) if is_valid_name(rest) => Ok(Name {
                text: s.lower.clone(),
                span: s.span,
            }),
            _ => Err(self.err(s.span, format!("expected {what}, found `{}`", s.text))),
        }
    }

    fn single_define<'a>(&self, tree: &'a [SExpr], kind: &str) -> PResult<&'a List> {
        let what = format!("`(define ({kind} ...) ...)`");
        match tree {
            [] => {
                let end = self.src.text().len();
                Err(self.err(
                    Span::new(end, end),
                    format!("expected {what}, found end of file"),
                ))
            }
            [SExpr::List(define), rest @ ..] => {
                if let Some(extra) = rest.first() {
                    return Err(self.err(
                        extra.head_span(),
                        format!("expected end of file, found {}", extra.describe()),
                    ));
                }
                Ok(define)
            }
            [first, ..] => Err(self.err(
                first.head_span(),
                format!("expected {what}, found {}", first.describe()),
            )),
        }
    }

    /// `(define (KIND name)` -> name; leaves `items` after the header.
    fn header(&self, items: &mut Items, kind: &str) -> PResult<Name> {
        self.keyword(items, "define")?;
        let head = self.list(items, &format!("`({kind} NAME)`"))?;
        let mut head_items = Items::new(head);
        self.keyword(&mut head_items, kind)?;
        let name = self.name(&mut head_items, &format!("a {kind} name"))?;
        self.end(&head_items)?;
        Ok(name)
    }

    /// The `:keyword` that opens a section list.
    fn section_keyword<'a>(&self, items: &mut Items<'a>, what: &str) -> PResult<&'a Symbol> {
        match items.next() {
            Some(SExpr::Symbol(s)) if s.lower.starts_with(':') => Ok(s),
            other => Err(self.expected(what, other, items)),
        }
    }

    fn domain(&self, define: &List) -> PResult<Domain> {
        let mut items = Items::new(define);
        let name = self.header(&mut items, "domain")?;
        let mut domain = Domain {
            source: Arc::clone(self.src),
            name,
            requirements: Vec::new(),
            types: Vec::new(),
            constants: Vec::new(),
            predicates: Vec::new(),
            functions: Vec::new(),
            actions: Vec::new(),
            derived: Vec::new(),
        };
        const SECTIONS: &str = "a domain section (`:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action` or `:derived`)";
        while let Some(item) = items.next() {
            let SExpr::List(section) = item else {
                return Err(self.err(
                    item.head_span(),
                    format!("expected `(` opening {SECTIONS}, found {}", item.describe()),
                ));
            };
            let mut s = Items::new(section);
            let key = self.section_keyword(&mut s, SECTIONS)?;
            match key.lower.as_str() {
                ":requirements" => domain.requirements.extend(self.requirements(&mut s)?),
                ":types" => domain
                    .types
                    .extend(self.typed_list(&mut s, false, "a type name")?),
                ":constants" => {
                    domain
                        .constants
                        .extend(self.typed_list(&mut s, false, "a constant name")?)
                }
                ":predicates" => {
                    while !s.is_done() {
                        domain
                            .predicates
                            .push(self.signature(&mut s, "a predicate")?);
                    }
                }
                ":functions" => domain.functions.extend(self.functions(&mut s)?),
                ":action" => domain.actions.push(self.action(&mut s, section.span())?),
                ":derived" => {
                    let head = self.signature(&mut s, "the derived predicate")?;
                    let body = s
                        .next()
                        .ok_or_else(|| self.expected("a condition", None, &s))?;
                    let condition = self.condition(body, 0)?;
                    self.end(&s)?;
                    domain.derived.push(DerivedRule {
                        head,
                        condition,
                        span: section.span(),
                    });
                }
                ":durative-action" => {
                    return Err(self.err(
                        key.span,
                        format!("`{}` is not supported by this planner", key.text),
                    ));
                }
                _ => {
                    return Err(self.err(
                        key.span,
                        format!("expected {SECTIONS}, found `{}`", key.text),
                    ));
                }
            }
        }
        Ok(domain)
    }

    fn requirements(&self, items: &mut Items) -> PResult<Vec<Name>> {
        let mut out = Vec::new();
        while let Some(item) = items.next() {
            let SExpr::Symbol(s) = item else {
                return Err(self.expected("a requirement such as `:strips`", Some(item), items));
            };
            let req = s.lower.as_str();
            if SUPPORTED_REQUIREMENTS.contains(&req) {
                out.push(Name {
                    text: req.to_string(),
                    span: s.span,
                });
            } else if UNSUPPORTED_REQUIREMENTS.contains(&req) {
                return Err(self.err(
                    s.span,
                    format!(
                        "requirement `{}` is not supported (supported: {})",
                        s.text,
                        SUPPORTED_REQUIREMENTS.join(" ")
                    ),
                ));
            } else {
                return Err(self.err(
                    s.span,
                    format!(
                        "expected a requirement such as `:strips`, found `{}`",
                        s.text
                    ),
                ));
            }
        }
        Ok(out)
    }

    /// `a b - t c - (either u v) d` -> names with types; variables when `variables`.
    fn typed_list(
        &self,
        items: &mut Items,
        variables: bool,
        what: &str,
    ) -> PResult<Vec<TypedName>> {
        let mut out: Vec<TypedName> = Vec::new();
        let mut pending: Vec<Name> = Vec::new();
        while let Some(item) = items.next() {
            let SExpr::Symbol(s) = item else {
                return Err(self.expected(what, Some(item), items));
            };
            if s.lower == "-" {
                if pending.is_empty() {
                    return Err(self.err(s.span, format!("expected {what}, found `-`")));
                }
                let types = self.type_spec(items)?;
                out.extend(pending.drain(..).map(|name| TypedName {
                    name,
                    types: types.clone(),
                }));
            } else if variables {
                pending.push(self.variable_of(s, what)?);
            } else {
                pending.push(self.name_of(s, what)?);
            }
        }
        out.extend(pending.into_iter().map(|name| TypedName {
            types: vec![Name {
                text: "object".into(),
                span: name.span,
            }],
            name,
        }));
        Ok(out)
    }

    fn type_spec(&self, items: &mut Items) -> PResult<Vec<Name>> {
        const WHAT: &str = "a type name or `(either ...)`";
        match items.next() {
            Some(SExpr::Symbol(s)) => Ok(vec![self.name_of(s, WHAT)?]),
            Some(SExpr::List(l)) => {
                let mut e = Items::new(l);
                self.keyword(&mut e, "either")?;
                let mut types = Vec::new();
                while !e.is_done() {
                    types.push(self.name(&mut e, "a type name")?);
                }
                if types.is_empty() {
                    return Err(self.err(l.close, "expected a type name, found `)`"));
                }
                Ok(types)
            }
            None => Err(self.expected(WHAT, None, items)),
        }
    }

    fn signature(&self, items: &mut Items, what: &str) -> PResult<Signature> {
        let list = self.list(items, &format!("`(` opening {what}"))?;
        let mut s = Items::new(list);
        let name = self.name(&mut s, &format!("{what} name"))?;
        let params = self.typed_list(&mut s, true, "a `?variable`")?;
        Ok(Signature { name, params })
    }

    fn functions(&self, items: &mut Items) -> PResult<Vec<Signature>> {
        let mut out = Vec::new();
        while !items.is_done() {
            out.push(self.signature(items, "a function")?);
            if let Some(SExpr::Symbol(s)) = items.peek()
                && s.lower == "-"
            {
                items.next();
                let ty = self.symbol(items, "`number`")?;
                if ty.lower != "number" {
                    return Err(self.err(
                        ty.span,
                        format!(
                            "expected `number`, found `{}` (only numeric fluents are supported)",
                            ty.text
                        ),
                    ));
                }
            }
        }
        Ok(out)
    }

    fn action(&self, items: &mut Items, span: Span) -> PResult<Action> {
        let name = self.name(items, "an action name")?;
        let mut action = Action {
            name,
            params: Vec::new(),
            precondition: None,
            effect: None,
            span,
        };
        let mut seen: Vec<&str> = Vec::new();
        while !items.is_done() {
            let key = self.section_keyword(items, "`:parameters`, `:precondition` or `:effect`")?;
            if seen.contains(&key.lower.as_str()) {
                return Err(self.err(
                    key.span,
                    format!(
                        "expected each action part once, found a second `{}`",
                        key.text
                    ),
                ));
            }
            match key.lower.as_str() {
                ":parameters" => {
                    let list = self.list(items, "`(` opening the parameter list")?;
                    action.params =
                        self.typed_list(&mut Items::new(list), true, "a `?variable`")?;
                }
                ":precondition" => {
                    let item = items
                        .next()
                        .ok_or_else(|| self.expected("a precondition", None, items))?;
                    action.precondition = Some(self.condition(item, 0)?);
                }
                ":effect" => {
                    let item = items
                        .next()
                        .ok_or_else(|| self.expected("an effect", None, items))?;
                    action.effect = Some(self.effect(item, 0)?);
                }
                _ => {
                    return Err(self.err(
                        key.span,
                        format!(
                            "expected `:parameters`, `:precondition` or `:effect`, found `{}`",
                            key.text
                        ),
                    ));
                }
            }
            seen.push(&key.lower);
        }
        Ok(action)
    }

    fn term_of(&self, item: &SExpr, items: &Items) -> PResult<Term> {
        const WHAT: &str = "a `?variable` or an object name";
        match item {
            SExpr::Symbol(s) if s.lower.starts_with('?') => {
                Ok(Term::Variable(self.variable_of(s, WHAT)?))
            }
            SExpr::Symbol(s) => Ok(Term::Constant(self.name_of(s, WHAT)?)),
            other => Err(self.expected(WHAT, Some(other), items)),
        }
    }

    fn terms(&self, items: &mut Items) -> PResult<Vec<Term>> {
        let mut out = Vec::new();
        while let Some(item) = items.next() {
            out.push(self.term_of(item, items)?);
        }
        Ok(out)
    }

    /// `(pred t ...)` whose head has already been read as `head`.
    fn atom_rest(&self, head: &Symbol, items: &mut Items, span: Span) -> PResult<Atom> {
        let predicate = self.name_of(head, "a predicate name")?;
        Ok(Atom {
            predicate,
            args: self.terms(items)?,
            span,
        })
    }

    fn depth_check(&self, depth: usize, span: Span) -> PResult<()> {
        if depth > reader::MAX_DEPTH {
            return Err(self.err(
                span,
                "expected a shallower formula, found one nested too deeply",
            ));
        }
        Ok(())
    }

    fn condition(&self, item: &SExpr, depth: usize) -> PResult<Condition> {
        self.depth_check(depth, item.head_span())?;
        let SExpr::List(list) = item else {
            return Err(self.err(
                item.head_span(),
                format!(
                    "expected `(` opening a condition, found {}",
                    item.describe()
                ),
            ));
        };
        let span = list.span();
        let mut items = Items::new(list);
        let Some(first) = items.next() else {
            return Ok(Condition::And(Vec::new(), span));
        };
        let SExpr::Symbol(head) = first else {
            return Err(self.expected(
                "a predicate name or a connective such as `and`",
                Some(first),
                &items,
            ));
        };
        let sub = |parser: &Self, items: &mut Items| -> PResult<Condition> {
            let item = items
                .next()
                .ok_or_else(|| parser.expected("a condition", None, items))?;
            parser.condition(item, depth + 1)
        };
        Ok(match head.lower.as_str() {
            "and" | "or" => {
                let parts = items
                    .rest()
                    .iter()
                    .map(|c| self.condition(c, depth + 1))
                    .collect::<PResult<Vec<_>>>()?;
                if head.lower == "and" {
                    Condition::And(parts, span)
                } else {
                    Condition::Or(parts, span)
                }
            }
            "not" => {
                let inner = sub(self, &mut items)?;
                self.end(&items)?;
                Condition::Not(Box::new(inner), span)
            }
            "imply" => {
                let a = sub(self, &mut items)?;
                let b = sub(self, &mut items)?;
                self.end(&items)?;
                Condition::Imply(Box::new(a), Box::new(b), span)
            }
            "exists" | "forall" => {
                let vars = self.list(&mut items, "`(` opening the quantified variables")?;
                let vars = self.typed_list(&mut Items::new(vars), true, "a `?variable`")?;
                let body = sub(self, &mut items)?;
                self.end(&items)?;
                if head.lower == "exists" {
                    Condition::Exists(vars, Box::new(body), span)
                } else {
                    Condition::Forall(vars, Box::new(body), span)
                }
            }
            "=" => {
                let mut terms = Vec::new();
                for _ in 0..2 {
                    let t = items.next().ok_or_else(|| {
                        self.expected("a `?variable` or an object name", None, &items)
                    })?;
                    terms.push(self.term_of(t, &items)?);
                }
                self.end(&items)?;
                let b = terms.pop();
                let a = terms.pop();
                match (a, b) {
                    (Some(a), Some(b)) => Condition::Equal(a, b, span),
                    _ => return Err(self.err(span, "expected two terms after `=`")),
                }
            }
            "<" | ">" | "<=" | ">=" => {
                return Err(self.err(head.span, format!("expected a predicate name, found `{}` (numeric conditions are not supported)", head.text)));
            }
            _ => Condition::Atom(self.atom_rest(head, &mut items, span)?),
        })
    }

    fn effect(&self, item: &SExpr, depth: usize) -> PResult<Effect> {
        self.depth_check(depth, item.head_span())?;
        let SExpr::List(list) = item else {
            return Err(self.err(
                item.head_span(),
                format!("expected `(` opening an effect, found {}", item.describe()),
            ));
        };
        let span = list.span();
        let mut items = Items::new(list);
        let Some(first) = items.next() else {
            return Ok(Effect::And(Vec::new(), span));
        };
        let SExpr::Symbol(head) = first else {
            return Err(self.expected(
                "a predicate name or `and`, `not`, `forall`, `when`, `increase`",
                Some(first),
                &items,
            ));
        };
        Ok(match head.lower.as_str() {
            "and" => Effect::And(
                items
                    .rest()
                    .iter()
                    .map(|e| self.effect(e, depth + 1))
                    .collect::<PResult<Vec<_>>>()?,
                span,
            ),
            "not" => {
                let inner = self.list(&mut items, "`(` opening the atom to delete")?;
                let mut inner_items = Items::new(inner);
                let pred = self.symbol(&mut inner_items, "a predicate name")?;
                let atom = self.atom_rest(pred, &mut inner_items, inner.span())?;
                self.end(&items)?;
                Effect::Delete(atom, span)
            }
            "forall" => {
                let vars = self.list(&mut items, "`(` opening the quantified variables")?;
                let vars = self.typed_list(&mut Items::new(vars), true, "a `?variable`")?;
                let body = items
                    .next()
                    .ok_or_else(|| self.expected("an effect", None, &items))?;
                let body = self.effect(body, depth + 1)?;
                self.end(&items)?;
                Effect::Forall(vars, Box::new(body), span)
            }
            "when" => {
                let cond = items
                    .next()
                    .ok_or_else(|| self.expected("a condition", None, &items))?;
                let cond = self.condition(cond, depth + 1)?;
                let body = items
                    .next()
                    .ok_or_else(|| self.expected("an effect", None, &items))?;
                let body = self.effect(body, depth + 1)?;
                self.end(&items)?;
                Effect::When(cond, Box::new(body), span)
            }
            "increase" => {
                let target = self.list(&mut items, "`(total-cost)`")?;
                let mut t = Items::new(target);
                self.keyword(&mut t, "total-cost").map_err(|_| {
                    self.err(
                        target.span(),
                        format!(
                            "expected `(total-cost)`, found `{}`",
                            self.src.slice(target.span())
                        ),
                    )
                })?;
                self.end(&t)?;
                let value = self.cost_value(&mut items)?;
                self.end(&items)?;
                Effect::IncreaseCost(value, span)
            }
            "decrease" | "assign" | "scale-up" | "scale-down" => {
                return Err(self.err(head.span, format!("expected an atom or `increase (total-cost)`, found `{}` (numeric effects other than action costs are not supported)", head.text)));
            }
            _ => Effect::Add(self.atom_rest(head, &mut items, span)?),
        })
    }

    fn number(&self, s: &Symbol) -> PResult<u32> {
        let value: Option<f64> = s.lower.parse().ok();
        match value {
            Some(v) if v >= 0.0 && v.fract() == 0.0 && v <= f64::from(u32::MAX) => Ok(v as u32),
            _ => Err(self.err(
                s.span,
                format!("expected a non-negative integer, found `{}`", s.text),
            )),
        }
    }

    fn cost_value(&self, items: &mut Items) -> PResult<CostValue> {
        const WHAT: &str = "a non-negative integer or a function term such as `(distance ?a ?b)`";
        match items.next() {
            Some(SExpr::Symbol(s)) => Ok(CostValue::Number(self.number(s)?, s.span)),
            Some(SExpr::List(l)) => Ok(CostValue::Fluent(self.function_term(l)?)),
            None => Err(self.expected(WHAT, None, items)),
        }
    }

    fn function_term(&self, list: &List) -> PResult<FunctionTerm> {
        let mut items = Items::new(list);
        let name = self.name(&mut items, "a function name")?;
        Ok(FunctionTerm {
            name,
            args: self.terms(&mut items)?,
            span: list.span(),
        })
    }

    fn problem(&self, define: &List) -> PResult<Problem> {
        let mut items = Items::new(define);
        let name = self.header(&mut items, "problem")?;
        let domain_list = self.list(&mut items, "`(:domain NAME)`")?;
        let mut d = Items::new(domain_list);
        self.keyword(&mut d, ":domain")?;
        let domain_name = self.name(&mut d, "a domain name")?;
        self.end(&d)?;
        let mut problem = Problem {
            source: Arc::clone(self.src),
            name,
            domain_name,
            requirements: Vec::new(),
            objects: Vec::new(),
            init: Vec::new(),
            negative_init: Vec::new(),
            fluent_values: Vec::new(),
            goal: Condition::And(Vec::new(), Span::default()),
            metric: None,
        };
        let mut has_goal = false;
        const SECTIONS: &str =
            "a problem section (`:requirements`, `:objects`, `:init`, `:goal` or `:metric`)";
        while let Some(item) = items.next() {
            let SExpr::List(section) = item else {
                return Err(self.err(
                    item.head_span(),
                    format!("expected `(` opening {SECTIONS}, found {}", item.describe()),
                ));
            };
            let mut s = Items::new(section);
            let key = self.section_keyword(&mut s, SECTIONS)?;
            match key.lower.as_str() {
                ":requirements" => problem.requirements.extend(self.requirements(&mut s)?),
                ":objects" => {
                    problem
                        .objects
                        .extend(self.typed_list(&mut s, false, "an object name")?)
                }
                ":init" => self.init(&mut s, &mut problem)?,
                ":goal" => {
                    let goal = s
                        .next()
                        .ok_or_else(|| self.expected("a goal condition", None, &s))?;
                    problem.goal = self.condition(goal, 0)?;
                    self.end(&s)?;
                    has_goal = true;
                }
                ":metric" => {
                    let dir = self.symbol(&mut s, "`minimize`")?;
                    if dir.lower != "minimize" {
                        return Err(self.err(
                            dir.span,
                            format!("expected `minimize`, found `{}`", dir.text),
                        ));
                    }
                    let target = self.list(&mut s, "`(total-cost)`")?;
                    let text = self.src.slice(target.span());
                    let mut t = Items::new(target);
                    let ok = matches!(t.next(), Some(SExpr::Symbol(k)) if k.lower == "total-cost")
                        && t.is_done();
                    if !ok {
                        return Err(self.err(target.span(), format!("expected `(total-cost)`, found `{text}` (only total cost can be minimised)")));
                    }
                    self.end(&s)?;
                    problem.metric = Some(Metric::MinimizeTotalCost(section.span()));
                }
                _ => {
                    return Err(self.err(
                        key.span,
                        format!("expected {SECTIONS}, found `{}`", key.text),
                    ));
                }
            }
        }
        if !has_goal {
            return Err(self.err(define.close, "expected a `(:goal ...)` section, found `)`"));
        }
        Ok(problem)
    }

    fn ground_atom(&self, atom: &Atom) -> PResult<()> {
        match atom.args.iter().find(|t| matches!(t, Term::Variable(_))) {
            Some(Term::Variable(v)) => Err(self.err(
                v.span,
                format!("expected an object name, found `{}`", v.text),
            )),
            _ => Ok(()),
        }
    }

    fn init(&self, items: &mut Items, problem: &mut Problem) -> PResult<()> {
        while let Some(item) = items.next() {
            let SExpr::List(list) = item else {
                return Err(self.expected("`(` opening an initial atom", Some(item), items));
            };
            let mut a = Items::new(list);
            let head = self.symbol(&mut a, "a predicate name or `=`")?;
            if head.lower == "=" {
                let f = self.list(&mut a, "a function term such as `(distance a b)`")?;
                let function = self.function_term(f)?;
                let value = self.symbol(&mut a, "a non-negative integer")?;
                let value = self.number(value)?;
                self.end(&a)?;
                problem.fluent_values.push(FluentValue {
                    function,
                    value,
                    span: list.span(),
                });
            } else if head.lower == "not" {
                // `(not (p a))` states what the closed world assumes anyway; it is kept
                // only so that the checker can refuse an atom stated both ways.
                let inner = self.list(&mut a, "`(` opening the negated initial atom")?;
                let mut inner_items = Items::new(inner);
                let pred = self.symbol(&mut inner_items, "a predicate name")?;
                let atom = self.atom_rest(pred, &mut inner_items, inner.span())?;
                self.end(&a)?;
                self.ground_atom(&atom)?;
                problem.negative_init.push(atom);
            } else {
                let atom = self.atom_rest(head, &mut a, list.span())?;
                self.ground_atom(&atom)?;
                problem.init.push(atom);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRIPPER: &str = "
; a gripper-like domain
(define (domain Gripper)
  (:requirements :strips :typing)
  (:types room ball - object gripper)
  (:constants left right - gripper)
  (:predicates (at-robby ?r - room) (at ?b - ball ?r - room)
               (free ?g - gripper) (carry ?o - ball ?g - gripper))
  (:action move :parameters (?from ?to - room)
    :precondition (at-robby ?from)
    :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick :parameters (?o - ball ?r - room ?g - gripper)
    :precondition (and (at ?o ?r) (at-robby ?r) (free ?g))
    :effect (and (carry ?o ?g) (not (at ?o ?r)) (not (free ?g)))))";

    #[test]
    fn parses_a_typed_domain_in_lower_case() {
        let d = parse_domain(GRIPPER, "g.pddl").unwrap();
        assert_eq!(d.name.text, "gripper");
        assert_eq!(d.types.len(), 3);
        assert_eq!(d.types[2].name.text, "gripper");
        assert_eq!(d.types[2].types[0].text, "object");
        assert_eq!(d.constants[1].types[0].text, "gripper");
        assert_eq!(d.predicates.len(), 4);
        let pick = d.action("pick").unwrap();
        assert_eq!(pick.params.len(), 3);
        assert_eq!(pick.params[2].types[0].text, "gripper");
        let Some(Condition::And(pre, _)) = &pick.precondition else {
            panic!("conjunction expected")
        };
        assert_eq!(pre.len(), 3);
        assert_eq!(pre[0].to_string(), "(at ?o ?r)");
    }

    #[test]
    fn parses_adl_costs_and_problems() {
        let d = parse_domain(
            "(define (domain d) (:requirements :adl :action-costs)
              (:predicates (p ?x) (q ?x ?y))
              (:functions (total-cost) - number (len ?x ?y) - number)
              (:action a :parameters (?x - (either t u))
               :precondition (and (or (p ?x) (not (= ?x c))) (imply (p ?x) (exists (?y) (q ?x ?y))) (forall (?y) (p ?y)))
               :effect (and (forall (?y) (when (q ?x ?y) (not (p ?y)))) (increase (total-cost) (len ?x ?x)) (increase (total-cost) 2))))",
            "d.pddl",
        )
        .unwrap();
        assert_eq!(d.functions.len(), 2);
        let a = &d.actions[0];
        assert_eq!(a.params[0].types.len(), 2);
        let text = a.precondition.as_ref().unwrap().to_string();
        assert_eq!(
            text,
            "(and (or (p ?x) (not (= ?x c))) (imply (p ?x) (exists (?y - object) (q ?x ?y))) (forall (?y - object) (p ?y)))"
        );
        let Some(Effect::And(effects, _)) = &a.effect else {
            panic!()
        };
        assert!(
            matches!(&effects[1], Effect::IncreaseCost(CostValue::Fluent(f), _) if f.to_string() == "(len ?x ?x)")
        );
        assert!(matches!(
            &effects[2],
            Effect::IncreaseCost(CostValue::Number(2, _), _)
        ));

        let p = parse_problem(
            "(define (problem P1) (:domain D) (:objects a b - t c)
              (:init (p a) (= (len a b) 7)) (:goal (and (p a) (not (p b)))) (:metric minimize (total-cost)))",
            "p.pddl",
        )
        .unwrap();
        assert_eq!(p.objects.len(), 3);
        assert_eq!(p.objects[2].types[0].text, "object");
        assert_eq!(p.init.len(), 1);
        assert_eq!(p.fluent_values[0].value, 7);
        assert!(p.metric.is_some());
    }

    fn domain_error(text: &str) -> String {
        parse_domain(text, "bad.pddl").unwrap_err().first_headline()
    }

    #[test]
    fn syntax_errors_say_what_was_expected_and_found() {
        assert_eq!(
            domain_error("(define (domain d) (:predicates (p ?x)) (:action a :parameters (x)))"),
            "bad.pddl:1:65: error: expected a `?variable`, found `x`"
        );
        assert_eq!(
            domain_error("(define (problem d))"),
            "bad.pddl:1:10: error: expected `domain`, found `problem`"
        );
        assert_eq!(
            domain_error("(define (domain d) (:requirements :strips :durative-actions))"),
            format!(
                "bad.pddl:1:43: error: requirement `:durative-actions` is not supported (supported: {})",
                SUPPORTED_REQUIREMENTS.join(" ")
            )
        );
        assert_eq!(
            domain_error("(define (domain d) (:action a :effect (not p)))"),
            "bad.pddl:1:44: error: expected `(` opening the atom to delete, found `p`"
        );
        assert_eq!(
            domain_error("(define (domain d) (:action a :precondition (not (p) (q))))"),
            "bad.pddl:1:54: error: expected `)`, found `(`"
        );
        assert_eq!(
            domain_error("(define (domain d) (:types a - ))"),
            "bad.pddl:1:32: error: expected a type name or `(either ...)`, found `)`"
        );
    }

    #[test]
    fn problem_needs_a_goal_and_ground_init() {
        let err =
            parse_problem("(define (problem p) (:domain d) (:init (p ?x)))", "p.pddl").unwrap_err();
        assert_eq!(
            err.first_headline(),
            "p.pddl:1:43: error: expected an object name, found `?x`"
        );
        let err = parse_problem("(define (problem p) (:domain d) (:init))", "p.pddl").unwrap_err();
        assert_eq!(
            err.first_headline(),
            "p.pddl:1:40: error: expected a `(:goal ...)` section, found `)`"
        );
    }
}
