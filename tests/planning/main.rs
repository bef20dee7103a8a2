//! The PDDL engine and kitchen planning: parsing, checking, grounding, search and validation, against the bundled domains, the IPC corpus and Fast Downward.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../recipe_files/mod.rs"]
mod recipe_files;
use recipe_files::functions_file;

mod kitchen_cli;
mod kitchen_domain;
mod kitchen_fast_downward;
mod kitchen_golden;
mod pddl_corpus;
mod pddl_front_cli;
mod pddl_front_errors;
mod pddl_front_fixtures;
mod pddl_front_fuzz;
mod pddl_search_fast_downward;
mod pddl_search_solve;
