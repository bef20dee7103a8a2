//! `souschef pddl solve`: parse, ground and search, print the plan in IPC format.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;

use souschef::pddl;
use souschef::pddl::search::{Algorithm, Outcome, Pruning, SearchConfig, solve_reporting_plans};

use super::EXIT_BAD_INPUT;

#[derive(clap::Args)]
pub struct SolveArgs {
    /// The domain file.
    domain: PathBuf,
    /// The problem file.
    problem: PathBuf,
    /// Search and heuristic: astar-lmcut and astar-hmax are optimal; gbfs-ff and
    /// lazy-ff are greedy and much faster on large tasks; anytime-lama (the one to
    /// pick when a good plan matters more than an optimal one) finds a greedy plan
    /// fast, guided by landmarks and h_FF as LAMA is, then cheaper ones until the time
    /// limit, writing each to --plan-file as it is found; anytime-ff does the same
    /// with h_FF alone. Without --time-limit an anytime search goes on until it proves
    /// its plan optimal.
    #[arg(long, default_value = "astar-lmcut", value_parser = parse_algorithm)]
    search: Algorithm,
    /// Also write the plan (same text as printed) to this file.
    #[arg(long, value_name = "PATH")]
    plan_file: Option<PathBuf>,
    /// Wall-clock limit for the whole run (parsing, grounding and search), in seconds.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    time_limit: Option<Duration>,
    /// Limit on the process's memory for the whole run, in megabytes: grounding stops
    /// when the resident size reaches it, the search when its own data fills what is left.
    #[arg(long, value_name = "MB")]
    memory_limit: Option<u64>,
    /// Partial-order reduction of the optimal searches: stubborn-sets expands only a
    /// strong stubborn set of the applicable actions (plans stay optimal); none
    /// expands them all.
    #[arg(long, value_enum, default_value = "stubborn-sets")]
    pruning: PruningArg,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PruningArg {
    None,
    StubbornSets,
}

fn parse_algorithm(name: &str) -> Result<Algorithm, String> {
    name.parse()
        .map_err(|e: pddl::search::SearchError| e.to_string())
}

fn parse_seconds(text: &str) -> Result<Duration, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(Duration::from_secs_f64(s)),
        _ => Err(format!("`{text}` is not a number of seconds")),
    }
}

pub fn run(args: SolveArgs) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let memory_limit = args.memory_limit.map(|mb| mb.saturating_mul(1 << 20));
    // One budget for the whole run: parsing, grounding and search share the limits.
    let budget = pddl::Budget::new(args.time_limit, memory_limit);
    let loaded = pddl::load_files(&args.domain, &args.problem).map_err(|e| e.to_string());
    let grounded = match loaded.and_then(|(domain, problem)| {
        if let Some(limit) = budget.check() {
            return Err(format!(
                "no plan: {limit} while parsing and checking, after {:.2} s",
                budget.elapsed().as_secs_f64()
            ));
        }
        pddl::ground_within(&domain, &problem, &budget).map_err(|e| match e {
            e @ pddl::GroundError::LimitReached { .. } => format!("no plan: {e}"),
            e => e.to_string(),
        })
    }) {
        Ok(grounded) => grounded,
        Err(message) => {
            eprintln!("{message}");
            let code = if message.starts_with("no plan:") {
                1
            } else {
                EXIT_BAD_INPUT
            };
            return Ok(ExitCode::from(code));
        }
    };
    let task = &grounded.task;
    let axioms = &grounded.axioms;
    if axioms.is_empty() {
        eprintln!(
            "grounded: {} facts, {} operators in {:.3} s",
            task.num_facts(),
            task.operators.len(),
            start.elapsed().as_secs_f64()
        );
    } else {
        eprintln!(
            "grounded: {} facts, {} operators, {} axioms deriving {} facts in {} strata in {:.3} s",
            task.num_facts(),
            task.operators.len(),
            axioms.rules().len(),
            axioms.num_derived(),
            axioms.num_strata(),
            start.elapsed().as_secs_f64()
        );
    }
    if let Some(limit) = budget.check() {
        eprintln!(
            "no plan: {limit} after grounding ({} facts, {} operators), before the search started",
            task.num_facts(),
            task.operators.len()
        );
        return Ok(ExitCode::from(1));
    }
    let search_memory =
        memory_limit.map(|limit| limit.saturating_sub(pddl::limits::resident_bytes().unwrap_or(0)));
    let config = SearchConfig {
        algorithm: args.search,
        time_limit: budget.remaining(),
        memory_limit: search_memory,
        cancel: None,
        cost_bound: None,
        pruning: match args.pruning {
            PruningArg::None => Pruning::None,
            PruningArg::StubbornSets => Pruning::StubbornSets,
        },
    };
    // An anytime search may run for long (without a time limit, until it proves its
    // plan optimal): each better plan is announced and written to the plan file as
    // soon as it is found, so that stopping the run early keeps the best one.
    let mut early_write: Option<anyhow::Error> = None;
    let mut on_plan = |ops: &[souschef::pddl::task::OpId], cost: u64| {
        eprintln!(
            "{}: plan of cost {cost} found after {:.3} s",
            args.search,
            start.elapsed().as_secs_f64()
        );
        if let Some(path) = &args.plan_file
            && early_write.is_none()
        {
            let text =
                pddl::format_plan(&pddl::plan::steps_of(task, ops), cost, task.has_cost_metric);
            if let Err(e) = souschef::session::fs::write_atomic(path, text.as_bytes()) {
                early_write = Some(
                    anyhow::Error::new(e)
                        .context(format!("cannot write the plan to {}", path.display())),
                );
            }
        }
    };
    let result = solve_reporting_plans(task, axioms, &config, &mut on_plan);
    if let Some(e) = early_write {
        return Err(e);
    }
    let peak = peak_rss_bytes().unwrap_or(result.stats.peak_memory_bytes);
    eprintln!(
        "{}: {}, peak memory {:.1} MB, total time {:.3} s",
        args.search,
        result.stats,
        peak as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    match result.outcome {
        Outcome::Plan { ops, cost } => {
            let text = pddl::format_plan(
                &pddl::plan::steps_of(task, &ops),
                cost,
                task.has_cost_metric,
            );
            print!("{text}");
            std::io::stdout().flush()?;
            if let Some(path) = &args.plan_file {
                souschef::session::fs::write_atomic(path, text.as_bytes())
                    .with_context(|| format!("cannot write the plan to {}", path.display()))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Outcome::Unsolvable => {
            eprintln!("no plan: the task is proven unsolvable");
            Ok(ExitCode::from(1))
        }
        Outcome::LimitReached(limit) => {
            eprintln!("no plan: {limit} before the search was decided");
            Ok(ExitCode::from(1))
        }
    }
}

/// The process's peak resident memory, where the system reports it.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
