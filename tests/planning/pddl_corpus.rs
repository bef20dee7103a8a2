//! Breadth: every domain/problem pair of the IPC corpus under `tests/pddl/corpus/` (one
//! folder per IPC domain, two problems each; see its SOURCES.md) parses, checks and
//! grounds. `SOUSCHEF_PDDL_CORPUS=DIR` walks another folder of the same layout instead.
//!
//! Grounding is bounded per pair by a number of action instances, not by time, so that
//! the outcome does not depend on the machine: a pair whose grounding needs more than
//! [`MAX_INSTANCES`] instances is grounded only up to that size (it must then stop with
//! the size error, never another one), and such pairs are listed and counted.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use souschef::pddl::{self, Budget, GroundError};

/// The per-pair size bound of this test (the planner itself allows far more).
const MAX_INSTANCES: usize = 100_000;

fn corpus_dir() -> PathBuf {
    match std::env::var_os("SOUSCHEF_PDDL_CORPUS") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl/corpus"),
    }
}

fn pddl_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "pddl"))
        .collect();
    files.sort();
    files
}

/// The pairs of one domain folder: `domain.pddl` with every other file, or, where each
/// problem has its own domain file (`domain_p01.pddl`, `p01-domain.pddl`, ...), the
/// domain files and the problem files matched in sorted order.
fn pairs_of(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let files = pddl_files(dir);
    let is_domain = |p: &PathBuf| {
        p.file_name()
            .is_some_and(|n| n.to_string_lossy().to_lowercase().contains("domain"))
    };
    let shared = dir.join("domain.pddl");
    if shared.exists() {
        return files
            .into_iter()
            .filter(|p| *p != shared)
            .map(|p| (shared.clone(), p))
            .collect();
    }
    let (domains, problems): (Vec<PathBuf>, Vec<PathBuf>) = files.into_iter().partition(is_domain);
    assert_eq!(
        domains.len(),
        problems.len(),
        "{}: domain and problem files do not pair up",
        dir.display()
    );
    domains.into_iter().zip(problems).collect()
}

fn all_pairs(root: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs.iter().flat_map(|d| pairs_of(d)).collect()
}

enum Outcome {
    Grounded { operators: usize },
    Capped,
    Failed(String),
}

fn walk(domain: &Path, problem: &Path) -> Outcome {
    let (d, p) = match pddl::load_files(domain, problem) {
        Ok(loaded) => loaded,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    let budget = Budget::unlimited().with_max_instances(MAX_INSTANCES);
    match pddl::ground_within(&d, &p, &budget) {
        Ok(g) => Outcome::Grounded {
            operators: g.task.operators.len(),
        },
        Err(GroundError::TooLarge { .. }) => Outcome::Capped,
        Err(e) => Outcome::Failed(e.to_string()),
    }
}

#[test]
fn every_corpus_pair_parses_checks_and_grounds() {
    let root = corpus_dir();
    let pairs = all_pairs(&root);
    assert!(
        pairs.len() >= 200,
        "expected the whole corpus, found {} pairs",
        pairs.len()
    );
    let next = Mutex::new(0usize);
    let results = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        *n += 1;
                        *n - 1
                    };
                    let Some((domain, problem)) = pairs.get(i) else {
                        break;
                    };
                    let outcome = walk(domain, problem);
                    results.lock().unwrap().push((problem.clone(), outcome));
                }
            });
        }
    });
    let results = results.into_inner().unwrap();
    let failures: Vec<String> = results
        .iter()
        .filter_map(|(p, o)| match o {
            Outcome::Failed(e) => Some(format!("{}: {e}", p.display())),
            _ => None,
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} pairs failed:\n{}",
        failures.len(),
        results.len(),
        failures.join("\n")
    );
    let capped: Vec<String> = results
        .iter()
        .filter(|(_, o)| matches!(o, Outcome::Capped))
        .map(|(p, _)| p.display().to_string())
        .collect();
    eprintln!(
        "{} pairs grounded fully, {} only up to {MAX_INSTANCES} action instances: {}",
        results.len() - capped.len(),
        capped.len(),
        capped.join(", ")
    );
    // Only a handful of the largest tasks may exceed the bound; the rest ground fully,
    // and a grounding that found no operator at all would be a grounder bug for IPC
    // problems, which are all solvable or at least non-trivial.
    assert!(capped.len() <= 5, "too many capped pairs: {capped:?}");
    let empty: Vec<String> = results
        .iter()
        .filter(|(_, o)| matches!(o, Outcome::Grounded { operators: 0 }))
        .map(|(p, _)| p.display().to_string())
        .collect();
    assert!(empty.is_empty(), "pairs without operators: {empty:?}");
}

/// The corpus domains written with `:derived` rules.
const AXIOM_DOMAINS: &[&str] = &[
    "optical-telegraphs",
    "philosophers",
    "psr-large",
    "psr-middle",
];

/// Each axiom pair grounds with its rules, and greedy search with `h_FF` (axioms as
/// zero-cost relaxed operators) finds, within a few seconds, a plan that the lifted
/// validator accepts. Every pair solves in well under a second on one core.
#[test]
fn every_axiom_pair_solves_with_a_validated_plan() {
    use souschef::pddl::search::{Algorithm, Outcome, SearchConfig, solve_with_axioms};
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl/corpus");
    let mut solved = 0;
    for name in AXIOM_DOMAINS {
        for (domain, problem) in pairs_of(&root.join(name)) {
            let (d, p) = pddl::load_files(&domain, &problem).expect("corpus pair loads");
            let g = pddl::ground(&d, &p).unwrap_or_else(|e| panic!("{}: {e}", problem.display()));
            assert!(
                !g.axioms.rules().is_empty(),
                "{}: no ground rules",
                problem.display()
            );
            let mut config = SearchConfig::new(Algorithm::GbfsFf);
            config.time_limit = Some(std::time::Duration::from_secs(10));
            let result = solve_with_axioms(&g.task, &g.axioms, &config);
            let Outcome::Plan { ops, cost } = result.outcome else {
                panic!("{}: no plan: {:?}", problem.display(), result.outcome);
            };
            let steps = pddl::plan::steps_of(&g.task, &ops);
            let valid = pddl::validate(&d, &p, &steps)
                .unwrap_or_else(|e| panic!("{}: invalid plan: {e}", problem.display()));
            assert_eq!(valid.cost, cost, "{}", problem.display());
            solved += 1;
        }
    }
    assert_eq!(solved, 8, "two problems for each of the four axiom domains");
}
