//! Where a known recipe's function sequence is kept in the repository, for the planning
//! tests and the recipe-planning benchmark.

use std::path::PathBuf;

/// The function sequence of a known recipe: a prompt example, or else a bundled
/// session's.
pub fn functions_file(recipe: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let example = root
        .join("prompts/examples")
        .join(format!("{recipe}.functions"));
    if example.exists() {
        example
    } else {
        root.join("sessions").join(recipe).join("functions.txt")
    }
}
