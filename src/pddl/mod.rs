//! The PDDL language and a general classical planner; it knows nothing about cooking.
//!
//! The pipeline keeps the language front end, the task representation and the search
//! apart: `syntax` (lexer, parser, spans, diagnostics) -> `check` (types, arity, names)
//! -> `ground` (relaxed-reachability grounding into a compact [`task::Task`]) ->
//! `search` (A*, greedy and lazy best-first) over `heuristic` (h_max, h_add, h_FF,
//! LM-cut). `validate` checks a plan against the lifted domain; `plan` reads and writes
//! plans in the IPC format.

pub mod task;
