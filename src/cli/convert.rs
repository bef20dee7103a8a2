//! `souschef convert` and `souschef eval convert`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct ConvertArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

#[derive(clap::Args)]
pub struct EvalConvertArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

pub fn run(_args: ConvertArgs) -> anyhow::Result<ExitCode> {
    super::not_built("convert")
}

pub fn run_eval(_args: EvalConvertArgs) -> anyhow::Result<ExitCode> {
    super::not_built("eval convert")
}
