//! `souschef pddl check` and `souschef pddl validate`.
//!
//! Diagnostics go to stderr with exit code 2; `check` prints `ok` with counts, and
//! `validate` prints `valid, cost N` (exit 0) or `invalid: ...` with the first failing
//! step or goal literal (exit 1).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use souschef::pddl::{self, Domain, GroundError, Problem};

use super::EXIT_BAD_INPUT;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The domain file.
    domain: PathBuf,
    /// A problem file; when given, the pair is also grounded.
    problem: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct ValidateArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// The plan file in IPC format.
    plan: PathBuf,
}

/// Why a command stopped early: the message is printed and the code returned.
struct Stop(String, u8);

fn read(path: &Path) -> Result<String, Stop> {
    std::fs::read_to_string(path).map_err(|e| {
        Stop(
            format!("error: cannot read {}: {e}", path.display()),
            EXIT_BAD_INPUT,
        )
    })
}

fn load(domain: &Path, problem: Option<&Path>) -> Result<(Domain, Option<Problem>), Stop> {
    let bad = |d: pddl::Diagnostics| Stop(d.to_string().trim_end().to_string(), EXIT_BAD_INPUT);
    let d = pddl::parse_domain(&read(domain)?, &domain.display().to_string()).map_err(bad)?;
    let p = match problem {
        Some(path) => {
            Some(pddl::parse_problem(&read(path)?, &path.display().to_string()).map_err(bad)?)
        }
        None => None,
    };
    pddl::check(&d, p.as_ref()).map_err(bad)?;
    Ok((d, p))
}

fn finish(outcome: Result<String, Stop>) -> anyhow::Result<ExitCode> {
    match outcome {
        Ok(text) => {
            println!("{text}");
            Ok(ExitCode::SUCCESS)
        }
        Err(Stop(text, code)) => {
            if code == EXIT_BAD_INPUT {
                eprintln!("{text}");
            } else {
                println!("{text}");
            }
            Ok(ExitCode::from(code))
        }
    }
}

fn check(args: &CheckArgs) -> Result<String, Stop> {
    let (domain, problem) = load(&args.domain, args.problem.as_deref())?;
    let mut text = format!(
        "ok: {} types, {} predicates, {} actions",
        domain.types.len(),
        domain.predicates.len(),
        domain.actions.len()
    );
    if let Some(problem) = problem {
        let grounded = pddl::ground(&domain, &problem).map_err(|e| {
            let code = if matches!(
                e,
                GroundError::TooComplex { .. } | GroundError::TooLarge { .. }
            ) {
                1
            } else {
                EXIT_BAD_INPUT
            };
            Stop(e.to_string(), code)
        })?;
        let task = &grounded.task;
        let actions = task.operators.iter().filter(|o| !o.auxiliary).count();
        text.push_str(&format!(
            "; {} objects, {} reachable facts, {} ground actions",
            grounded.num_objects,
            task.num_facts(),
            actions
        ));
    }
    Ok(text)
}

fn validate(args: &ValidateArgs) -> Result<String, Stop> {
    let (domain, problem) = load(&args.domain, Some(&args.problem))?;
    let problem = problem.ok_or_else(|| Stop("error: no problem".into(), EXIT_BAD_INPUT))?;
    let plan_text = read(&args.plan)?;
    let steps = pddl::parse_plan(&plan_text, &args.plan.display().to_string())
        .map_err(|d| Stop(d.to_string().trim_end().to_string(), EXIT_BAD_INPUT))?;
    match pddl::validate(&domain, &problem, &steps) {
        Ok(valid) => Ok(format!("valid, cost {}", valid.cost)),
        Err(failure) => Err(Stop(format!("invalid: {failure}"), 1)),
    }
}

pub fn run_check(args: CheckArgs) -> anyhow::Result<ExitCode> {
    finish(check(&args))
}

pub fn run_validate(args: ValidateArgs) -> anyhow::Result<ExitCode> {
    finish(validate(&args))
}
