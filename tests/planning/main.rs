//! The PDDL engine and kitchen planning: parsing, checking, grounding, search and validation, against the bundled domains, the IPC corpus and Fast Downward.
//! One test binary per area, so that the suite links a few binaries, not one per file.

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

/// The function sequence of a known recipe: a prompt example, or else a bundled
/// session's.
fn functions_file(recipe: &str) -> std::path::PathBuf {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let example = root
        .join("prompts/examples")
        .join(format!("{recipe}.functions"));
    if example.exists() {
        example
    } else {
        root.join("sessions").join(recipe).join("functions.txt")
    }
}
