//! `souschef train`, `souschef eval recognize`, `souschef bench encoder`, `souschef model`.

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct TrainArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

#[derive(clap::Args)]
pub struct EvalRecognizeArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Frames per second of an image encoder, end to end.
    Encoder {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
}

#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Download and register an ONNX encoder.
    Fetch {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        rest: Vec<String>,
    },
}

pub fn run_train(_args: TrainArgs) -> anyhow::Result<ExitCode> {
    super::not_built("train")
}

pub fn run_eval(_args: EvalRecognizeArgs) -> anyhow::Result<ExitCode> {
    super::not_built("eval recognize")
}

pub fn run_bench(_command: BenchCommand) -> anyhow::Result<ExitCode> {
    super::not_built("bench encoder")
}

pub fn run_model(_command: ModelCommand) -> anyhow::Result<ExitCode> {
    super::not_built("model fetch")
}
