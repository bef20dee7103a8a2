//! Command-line drivers. Each file owns the subcommands of one area and renders the
//! core's errors for a terminal; none of them holds logic the console also needs.
//!
//! Exit codes are shared by every subcommand: 0 success, 1 a well-formed request that
//! failed (no plan, invalid plan, a conversion that still fails), 2 bad input or usage.

mod convert;
mod pddl_check;
mod pddl_solve;
mod plan;
mod robot;
mod run;
mod session;
mod vision;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code for bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;

#[derive(Parser)]
#[command(
    name = "souschef",
    version,
    about = "Supervise a cooking robot that cooks from a plain-language recipe"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// PDDL tools: solve, check and validate with souschef's own planner.
    #[command(subcommand)]
    Pddl(PddlCommand),
    /// Plan a cooking-function sequence in the kitchen domain.
    Plan(plan::PlanArgs),
    /// Convert a recipe into cooking functions.
    Convert(convert::ConvertArgs),
    /// Train a food-state probe from labelled recordings.
    Train(vision::TrainArgs),
    /// Evaluate conversion or recognition against annotations.
    #[command(subcommand)]
    Eval(EvalCommand),
    /// Benchmarks that need the binary (encoders).
    #[command(subcommand)]
    Bench(vision::BenchCommand),
    /// Manage image-encoder models.
    #[command(subcommand)]
    Model(vision::ModelCommand),
    /// Create and check session directories.
    #[command(subcommand)]
    Session(session::SessionCommand),
    /// Inspect and export MCAP recordings.
    #[command(subcommand)]
    Recording(session::RecordingCommand),
    /// Add a state-change label to a recording.
    Label(session::LabelArgs),
    /// The simulated kitchen: record synthetic camera timelines.
    #[command(subcommand)]
    Sim(robot::SimCommand),
    /// Open the console on a session, or run a script headless.
    #[command(after_long_help = souschef::headless::SCRIPT_REFERENCE)]
    Run(run::RunArgs),
}

#[derive(Subcommand)]
enum PddlCommand {
    /// Find a plan for a domain and problem.
    Solve(pddl_solve::SolveArgs),
    /// Report diagnostics, or counts when the files are well formed.
    Check(pddl_check::CheckArgs),
    /// Check a plan step by step against a domain and problem.
    Validate(pddl_check::ValidateArgs),
}

#[derive(Subcommand)]
enum EvalCommand {
    /// Compare converted sequences with annotated ones.
    Convert(convert::EvalConvertArgs),
    /// Compare detected state changes with annotations.
    Recognize(vision::EvalRecognizeArgs),
}

/// Parses the command line and runs the chosen subcommand.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let code = if err.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = err.print();
            return ExitCode::from(code);
        }
    };
    let outcome = match cli.command {
        None => run::run(run::RunArgs::default()),
        Some(Command::Pddl(PddlCommand::Solve(args))) => pddl_solve::run(args),
        Some(Command::Pddl(PddlCommand::Check(args))) => pddl_check::run_check(args),
        Some(Command::Pddl(PddlCommand::Validate(args))) => pddl_check::run_validate(args),
        Some(Command::Plan(args)) => plan::run(args),
        Some(Command::Convert(args)) => convert::run(args),
        Some(Command::Train(args)) => vision::run_train(args),
        Some(Command::Eval(EvalCommand::Convert(args))) => convert::run_eval(args),
        Some(Command::Eval(EvalCommand::Recognize(args))) => vision::run_eval(args),
        Some(Command::Bench(command)) => vision::run_bench(command),
        Some(Command::Model(command)) => vision::run_model(command),
        Some(Command::Session(command)) => session::run_session(command),
        Some(Command::Recording(command)) => session::run_recording(command),
        Some(Command::Label(args)) => session::run_label(args),
        Some(Command::Sim(command)) => robot::run_sim(command),
        Some(Command::Run(args)) => run::run(args),
    };
    match outcome {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}
