//! `souschef run` (and `souschef` with no subcommand): the console or the headless runner.

use std::process::ExitCode;

#[derive(clap::Args, Default)]
pub struct RunArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run(_args: RunArgs) -> anyhow::Result<ExitCode> {
    super::not_built("run")
}
