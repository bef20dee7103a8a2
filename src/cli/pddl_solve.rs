//! `souschef pddl solve`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct SolveArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run(_args: SolveArgs) -> anyhow::Result<ExitCode> {
    super::not_built("pddl solve")
}
