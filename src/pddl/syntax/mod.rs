//! The PDDL language front end: source files and diagnostics, the s-expression reader,
//! the syntax tree and the parser. Nothing here knows about planning; the checker and
//! the grounder work on the tree it produces.

pub mod ast;
pub mod parser;
pub mod reader;
pub mod source;

pub use ast::*;
pub use parser::{SUPPORTED_REQUIREMENTS, parse_domain, parse_problem};
pub use source::{Diagnostic, Diagnostics, SourceFile, Span};
