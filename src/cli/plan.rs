//! `souschef plan`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct PlanArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run(_args: PlanArgs) -> anyhow::Result<ExitCode> {
    super::not_built("plan")
}
