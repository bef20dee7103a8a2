//! Recipe conversion: the offline converter, the LLM backends against local servers, and the bundled recipes.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../llm_common/mod.rs"]
mod llm_common;

mod convert_eval;
mod llm_backends;
mod llm_cli;
mod llm_conversion;
mod llm_offline;
mod recipe_bundled;
