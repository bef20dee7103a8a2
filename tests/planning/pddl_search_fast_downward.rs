//! Optimal plan costs of `astar-lmcut` against Fast Downward's `astar(lmcut())` on the
//! small STRIPS problems under `tests/pddl/` (Fast Downward's LM-cut rejects
//! conditional effects, so those are left out). Skipped with a note when Fast Downward
//! (PyPI `up-fast-downward`) is not installed, unless `SOUSCHEF_REQUIRE_PEERS=1`.

use std::path::{Path, PathBuf};
use std::process::Command;

use souschef::pddl::{self, PlanStep};

const PROBLEMS: &[(&str, &str)] = &[
    ("gripper", "p1.pddl"),
    ("gripper", "p2.pddl"),
    ("blocks", "p1.pddl"),
    ("blocks", "p2.pddl"),
    ("lights", "p1.pddl"),
    ("roads", "p1.pddl"),
    ("roads", "p2.pddl"),
    ("ipc/blocks", "probBLOCKS-4-0.pddl"),
    ("ipc/gripper", "prob01.pddl"),
    ("ipc/logistics00", "probLOGISTICS-4-0.pddl"),
];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl")
}

/// The `fast-downward.py` driver shipped inside the `up_fast_downward` package.
fn fast_downward() -> Option<PathBuf> {
    let output = Command::new("python3")
        .args([
            "-c",
            "import importlib.util as u; s = u.find_spec('up_fast_downward'); \
             print(s.submodule_search_locations[0] if s else '')",
        ])
        .output()
        .ok()?;
    let package = String::from_utf8_lossy(&output.stdout).trim().to_string();
    let driver = Path::new(&package).join("downward/fast-downward.py");
    (!package.is_empty() && driver.is_file()).then_some(driver)
}

fn fd_optimal_cost(driver: &Path, domain: &Path, problem: &Path) -> u64 {
    fd_cost_with(driver, domain, problem, "astar(lmcut())")
}

/// The cost of the plan Fast Downward finds with `search`.
fn fd_cost_with(driver: &Path, domain: &Path, problem: &Path, search: &str) -> u64 {
    let work = tempfile::tempdir().expect("temp dir");
    let output = Command::new("python3")
        .arg(driver)
        .arg(domain)
        .arg(problem)
        .args(["--search", search])
        .current_dir(work.path())
        .output()
        .expect("fast downward runs");
    let plan = std::fs::read_to_string(work.path().join("sas_plan")).unwrap_or_else(|_| {
        panic!(
            "fast downward found no plan for {}: {}",
            problem.display(),
            String::from_utf8_lossy(&output.stdout)
        )
    });
    let cost_line = plan
        .lines()
        .find(|l| l.starts_with("; cost = "))
        .expect("cost line");
    cost_line["; cost = ".len()..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .expect("a number")
}

#[test]
fn astar_lmcut_finds_the_same_optimal_costs_as_fast_downward() {
    let Some(driver) = fast_downward() else {
        assert!(
            std::env::var("SOUSCHEF_REQUIRE_PEERS").as_deref() != Ok("1"),
            "Fast Downward (up-fast-downward) is required but missing"
        );
        eprintln!("note: Fast Downward not installed; skipping the optimal-cost comparison");
        return;
    };
    for &(domain_dir, problem) in PROBLEMS {
        let domain = dir().join(domain_dir).join("domain.pddl");
        let problem = dir().join(domain_dir).join(problem);
        let theirs = fd_optimal_cost(&driver, &domain, &problem);
        assert_eq!(
            our_optimal_cost(&domain, &problem),
            theirs,
            "optimal cost on {}",
            problem.display()
        );
    }
}

/// Axiom problems of the IPC corpus. Fast Downward's LM-cut refuses axioms, so its
/// blind A* (exact, and quick at these sizes) gives the optimal cost instead.
const AXIOM_PROBLEMS: &[(&str, &str)] = &[
    ("philosophers", "p01-phil2.pddl"),
    ("psr-middle", "p01-s17-n2-l2-f30.pddl"),
    ("psr-large", "p01-s29-n2-l5-f30.pddl"),
    ("optical-telegraphs", "p01-opt2.pddl"),
];

#[test]
fn astar_lmcut_with_derived_predicates_finds_fast_downwards_optimal_costs() {
    let Some(driver) = fast_downward() else {
        assert!(
            std::env::var("SOUSCHEF_REQUIRE_PEERS").as_deref() != Ok("1"),
            "Fast Downward (up-fast-downward) is required but missing"
        );
        eprintln!("note: Fast Downward not installed; skipping the axiom cost comparison");
        return;
    };
    for &(domain_dir, problem) in AXIOM_PROBLEMS {
        let folder = dir().join("corpus").join(domain_dir);
        let (domain, problem) = (folder.join("domain.pddl"), folder.join(problem));
        let theirs = fd_cost_with(&driver, &domain, &problem, "astar(blind())");
        assert_eq!(
            our_optimal_cost(&domain, &problem),
            theirs,
            "optimal cost on {}",
            problem.display()
        );
    }
}

/// The cost, checked by the validator, of the plan `astar-lmcut` finds.
fn our_optimal_cost(domain: &Path, problem: &Path) -> u64 {
    {
        let output = Command::new(env!("CARGO_BIN_EXE_souschef"))
            .args(["pddl", "solve"])
            .arg(domain)
            .arg(problem)
            .args(["--search", "astar-lmcut"])
            .output()
            .expect("the binary runs");
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let text = String::from_utf8_lossy(&output.stdout);
        let steps: Vec<PlanStep> = pddl::parse_plan(&text, "stdout").expect("plan parses");
        let (d, p) = pddl::load_files(domain, problem).expect("fixtures load");
        pddl::validate(&d, &p, &steps)
            .expect("our plan is valid")
            .cost
    }
}
