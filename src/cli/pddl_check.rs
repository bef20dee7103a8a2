//! `souschef pddl check` and `souschef pddl validate`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CheckArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

#[derive(clap::Args)]
pub struct ValidateArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run_check(_args: CheckArgs) -> anyhow::Result<ExitCode> {
    super::not_built("pddl check")
}

pub fn run_validate(_args: ValidateArgs) -> anyhow::Result<ExitCode> {
    super::not_built("pddl validate")
}
