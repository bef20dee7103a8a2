//! `souschef sim`.

use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum SimCommand {
    /// Record a synthetic camera timeline with its ground-truth label.
    Record {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
    /// Record the timeline set the recognition evaluation uses.
    Dataset {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
}

pub fn run_sim(_command: SimCommand) -> anyhow::Result<ExitCode> {
    super::not_built("sim")
}
