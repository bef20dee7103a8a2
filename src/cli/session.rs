//! `souschef session`, `souschef recording` and `souschef label`.

use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum SessionCommand {
    /// Scaffold a new session directory.
    New {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
    /// Report what a session directory lacks or contradicts.
    Check {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
}

#[derive(clap::Subcommand)]
pub enum RecordingCommand {
    /// Topics, schemas, counts, duration and labels of a recording.
    Info {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
    /// Write a topic's frames as image files.
    Export {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
}

#[derive(clap::Args)]
pub struct LabelArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run_session(_command: SessionCommand) -> anyhow::Result<ExitCode> {
    super::not_built("session")
}

pub fn run_recording(_command: RecordingCommand) -> anyhow::Result<ExitCode> {
    super::not_built("recording")
}

pub fn run_label(_args: LabelArgs) -> anyhow::Result<ExitCode> {
    super::not_built("label")
}
