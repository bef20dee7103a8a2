//! The syntax tree of PDDL domains and problems. Every name carries its span so that
//! later passes (checker, grounder, validator) can point at the source.

use std::fmt;
use std::sync::Arc;

use super::source::{SourceFile, Span};

/// A name as written, in lower case, with where it is. Variables keep their `?`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Name {
    pub text: String,
    pub span: Span,
}

impl Name {
    /// The lower-case text.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A name with its type: a parameter, object, constant, or a type with its parent.
/// `types` has one entry, or several for `(either a b)`; an untyped name gets `object`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypedName {
    pub name: Name,
    pub types: Vec<Name>,
}

/// An argument of an atom: a `?variable` or a constant/object name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Term {
    Variable(Name),
    Constant(Name),
}

impl Term {
    /// The name, with `?` for variables.
    pub fn name(&self) -> &Name {
        match self {
            Term::Variable(n) | Term::Constant(n) => n,
        }
    }
}

impl fmt::Display for Term {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name().text)
    }
}

/// `(predicate term ...)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Atom {
    pub predicate: Name,
    pub args: Vec<Term>,
    pub span: Span,
}

impl fmt::Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        write!(f, ")")
    }
}

/// A goal description: a precondition, an effect condition or a goal.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Condition {
    Atom(Atom),
    /// `(= a b)`.
    Equal(Term, Term, Span),
    Not(Box<Condition>, Span),
    /// `(and ...)`; `()` is the empty conjunction.
    And(Vec<Condition>, Span),
    Or(Vec<Condition>, Span),
    Imply(Box<Condition>, Box<Condition>, Span),
    Exists(Vec<TypedName>, Box<Condition>, Span),
    Forall(Vec<TypedName>, Box<Condition>, Span),
}

impl Condition {
    /// Where the condition is written.
    pub fn span(&self) -> Span {
        match self {
            Condition::Atom(a) => a.span,
            Condition::Equal(_, _, s)
            | Condition::Not(_, s)
            | Condition::And(_, s)
            | Condition::Or(_, s)
            | Condition::Imply(_, _, s)
            | Condition::Exists(_, _, s)
            | Condition::Forall(_, _, s) => *s,
        }
    }
}

fn write_params(f: &mut fmt::Formatter<'_>, params: &[TypedName]) -> fmt::Result {
    write!(f, "(")?;
    for (i, p) in params.iter().enumerate() {
        if i > 0 {
            write!(f, " ")?;
        }
        write!(f, "{}", p.name)?;
        match p.types.as_slice() {
            [t] => write!(f, " - {t}")?,
            types => {
                write!(f, " - (either")?;
                for t in types {
                    write!(f, " {t}")?;
                }
                write!(f, ")")?;
            }
        }
    }
    write!(f, ")")
}

fn write_all<T: fmt::Display>(f: &mut fmt::Formatter<'_>, head: &str, items: &[T]) -> fmt::Result {
    write!(f, "({head}")?;
    for item in items {
        write!(f, " {item}")?;
    }
    write!(f, ")")
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Atom(a) => write!(f, "{a}"),
            Condition::Equal(a, b, _) => write!(f, "(= {a} {b})"),
            Condition::Not(c, _) => write!(f, "(not {c})"),
            Condition::And(cs, _) => write_all(f, "and", cs),
            Condition::Or(cs, _) => write_all(f, "or", cs),
            Condition::Imply(a, b, _) => write!(f, "(imply {a} {b})"),
            Condition::Exists(ps, c, _) => {
                write!(f, "(exists ")?;
                write_params(f, ps)?;
                write!(f, " {c})")
            }
            Condition::Forall(ps, c, _) => {
                write!(f, "(forall ")?;
                write_params(f, ps)?;
                write!(f, " {c})")
            }
        }
    }
}

/// `(name term ...)` naming a numeric fluent, e.g. `(road-length ?from ?to)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FunctionTerm {
    pub name: Name,
    pub args: Vec<Term>,
    pub span: Span,
}

impl fmt::Display for FunctionTerm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_all(f, &self.name.text, &self.args)
    }
}

/// The amount of an `(increase (total-cost) ...)` effect.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CostValue {
    Number(u32, Span),
    /// A static numeric fluent whose value the problem's `:init` gives.
    Fluent(FunctionTerm),
}

/// An action effect.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Effect {
    And(Vec<Effect>, Span),
    Add(Atom),
    Delete(Atom, Span),
    Forall(Vec<TypedName>, Box<Effect>, Span),
    When(Condition, Box<Effect>, Span),
    /// `(increase (total-cost) value)`.
    IncreaseCost(CostValue, Span),
}

impl Effect {
    /// Where the effect is written.
    pub fn span(&self) -> Span {
        match self {
            Effect::Add(a) => a.span,
            Effect::And(_, s)
            | Effect::Delete(_, s)
            | Effect::Forall(_, _, s)
            | Effect::When(_, _, s)
            | Effect::IncreaseCost(_, s) => *s,
        }
    }
}

/// A predicate or function declaration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signature {
    pub name: Name,
    pub params: Vec<TypedName>,
}

/// An action schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Action {
    pub name: Name,
    pub params: Vec<TypedName>,
    /// `None` when the action has no `:precondition`.
    pub precondition: Option<Condition>,
    /// `None` when the action has no `:effect`.
    pub effect: Option<Effect>,
    pub span: Span,
}

/// A derived predicate's rule, `(:derived (head ?x ...) condition)`: the head holds
/// in every state where the condition does, and only there (negation as failure).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DerivedRule {
    pub head: Signature,
    pub condition: Condition,
    pub span: Span,
}

/// A parsed domain file.
#[derive(Debug, Clone)]
pub struct Domain {
    pub source: Arc<SourceFile>,
    pub name: Name,
    pub requirements: Vec<Name>,
    /// Declared types with their parents (`object` when none is given).
    pub types: Vec<TypedName>,
    pub constants: Vec<TypedName>,
    pub predicates: Vec<Signature>,
    pub functions: Vec<Signature>,
    pub actions: Vec<Action>,
    /// Rules of derived predicates (axioms), in file order.
    pub derived: Vec<DerivedRule>,
}

impl Domain {
    /// The action schema of that (lower-case) name.
    pub fn action(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|a| a.name.text == name)
    }

    /// True when `name` is a derived predicate (the head of some rule).
    pub(crate) fn is_derived(&self, name: &str) -> bool {
        self.derived.iter().any(|r| r.head.name.text == name)
    }

    /// The predicate declaration of that (lower-case) name.
    pub fn predicate(&self, name: &str) -> Option<&Signature> {
        self.predicates.iter().find(|p| p.name.text == name)
    }
}

/// The value of a numeric fluent in `:init`, e.g. `(= (road-length a b) 5)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FluentValue {
    pub function: FunctionTerm,
    pub value: u32,
    pub span: Span,
}

/// The optimisation criterion; only minimising `(total-cost)` is supported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    MinimizeTotalCost(Span),
}

/// A parsed problem file.
#[derive(Debug, Clone)]
pub struct Problem {
    pub source: Arc<SourceFile>,
    pub name: Name,
    pub domain_name: Name,
    pub requirements: Vec<Name>,
    pub objects: Vec<TypedName>,
    /// Initial atoms; their arguments are all constants.
    pub init: Vec<Atom>,
    /// Atoms the `:init` states to be false, `(not (p a))`; false anyway under the
    /// closed-world assumption.
    pub negative_init: Vec<Atom>,
    pub fluent_values: Vec<FluentValue>,
    pub goal: Condition,
    pub metric: Option<Metric>,
}
