//! `souschef pddl solve` end to end on the small domains under `tests/pddl/`: every
//! search on every solvable problem, each plan checked by the lifted validator; optimal
//! searches must agree on costs, unsolvable problems must be reported as proven.

use std::path::{Path, PathBuf};
use std::process::Command;

use souschef::pddl::{self, PlanStep};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl")
}

/// Solvable (domain dir, problem) pairs.
const SOLVABLE: &[(&str, &str)] = &[
    ("gripper", "p1.pddl"),
    ("gripper", "p2.pddl"),
    ("blocks", "p1.pddl"),
    ("blocks", "p2.pddl"),
    ("lift", "p1.pddl"),
    ("lift", "p2.pddl"),
    ("lights", "p1.pddl"),
    ("roads", "p1.pddl"),
    ("roads", "p2.pddl"),
    ("ipc/blocks", "probBLOCKS-4-0.pddl"),
    ("ipc/gripper", "prob01.pddl"),
    ("ipc/logistics00", "probLOGISTICS-4-0.pddl"),
    ("ipc/miconic-fulladl", "f1-0.pddl"),
];

const SEARCHES: [&str; 4] = ["astar-lmcut", "astar-hmax", "gbfs-ff", "lazy-ff"];

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn solve(domain: &Path, problem: &Path, extra: &[&str]) -> Run {
    let output = Command::new(env!("CARGO_BIN_EXE_souschef"))
        .args(["pddl", "solve"])
        .arg(domain)
        .arg(problem)
        .args(extra)
        .output()
        .expect("the binary runs");
    Run {
        code: output.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

/// Checks the printed plan with the validator and returns its cost.
fn validated_cost(domain: &Path, problem: &Path, stdout: &str) -> u64 {
    let steps: Vec<PlanStep> = pddl::parse_plan(stdout, "stdout").expect("the plan parses");
    let (d, p) = pddl::load_files(domain, problem).expect("fixtures load");
    let valid = pddl::validate(&d, &p, &steps)
        .unwrap_or_else(|e| panic!("invalid plan for {}: {e}\n{stdout}", problem.display()));
    let kind = if valid.general_cost {
        "general cost"
    } else {
        "unit cost"
    };
    let cost_line = format!("; cost = {} ({kind})", valid.cost);
    assert!(
        stdout.lines().any(|l| l == cost_line),
        "cost line `{cost_line}` missing in\n{stdout}"
    );
    valid.cost
}

#[test]
fn every_search_solves_every_small_problem_with_a_valid_plan() {
    for &(domain_dir, problem) in SOLVABLE {
        let domain = dir().join(domain_dir).join("domain.pddl");
        let problem = dir().join(domain_dir).join(problem);
        let mut optimal = None;
        for search in SEARCHES {
            let run = solve(
                &domain,
                &problem,
                &["--search", search, "--time-limit", "20"],
            );
            assert_eq!(
                run.code,
                0,
                "{search} on {}: {}",
                problem.display(),
                run.stderr
            );
            let cost = validated_cost(&domain, &problem, &run.stdout);
            assert!(
                run.stderr.contains("expanded ") && run.stderr.contains("peak memory"),
                "statistics line missing: {}",
                run.stderr
            );
            if search.starts_with("astar") {
                assert_eq!(
                    *optimal.get_or_insert(cost),
                    cost,
                    "optimal costs differ on {}",
                    problem.display()
                );
            } else if let Some(best) = optimal {
                assert!(
                    cost >= best,
                    "{search} beat the optimum on {}",
                    problem.display()
                );
            }
        }
    }
}

#[test]
fn action_costs_are_minimised_and_reported_as_general_cost() {
    let domain = dir().join("roads/domain.pddl");
    let problem = dir().join("roads/p1.pddl");
    let run = solve(&domain, &problem, &["--search", "astar-lmcut"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.contains("(general cost)"), "{}", run.stdout);
    let reference = std::fs::read_to_string(dir().join("roads/p1.plan")).expect("reference plan");
    let reference_steps = pddl::parse_plan(&reference, "p1.plan").expect("reference parses");
    let (d, p) = pddl::load_files(&domain, &problem).expect("fixtures load");
    let reference_cost = pddl::validate(&d, &p, &reference_steps)
        .expect("reference is valid")
        .cost;
    assert!(validated_cost(&domain, &problem, &run.stdout) <= reference_cost);
}

#[test]
fn unsolvable_problems_are_proven_so_and_exit_1() {
    for problem in ["p1.pddl", "p2.pddl"] {
        let domain = dir().join("unsolvable/domain.pddl");
        let problem = dir().join("unsolvable").join(problem);
        for search in SEARCHES {
            let run = solve(&domain, &problem, &["--search", search]);
            assert_eq!(run.code, 1, "{search}: {}", run.stderr);
            assert!(
                run.stderr.contains("proven unsolvable"),
                "{search}: {}",
                run.stderr
            );
            assert!(run.stdout.is_empty());
        }
    }
}

#[test]
fn the_plan_file_holds_the_printed_plan() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let plan_file = tmp.path().join("plan.txt");
    let domain = dir().join("gripper/domain.pddl");
    let problem = dir().join("gripper/p1.pddl");
    let run = solve(
        &domain,
        &problem,
        &[
            "--search",
            "gbfs-ff",
            "--plan-file",
            plan_file.to_str().unwrap(),
        ],
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(
        std::fs::read_to_string(&plan_file).expect("plan written"),
        run.stdout
    );
}

#[test]
fn anytime_searches_announce_cheaper_and_cheaper_plans_and_keep_the_best_on_file() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let plan_file = tmp.path().join("plan.txt");
    for search in ["anytime-ff", "anytime-lama"] {
        for &(domain_dir, problem) in SOLVABLE {
            let domain = dir().join(domain_dir).join("domain.pddl");
            let problem = dir().join(domain_dir).join(problem);
            let optimal = solve(&domain, &problem, &["--search", "astar-lmcut"]);
            let optimum = validated_cost(&domain, &problem, &optimal.stdout);
            let run = solve(
                &domain,
                &problem,
                &[
                    "--search",
                    search,
                    "--time-limit",
                    "2",
                    "--plan-file",
                    plan_file.to_str().unwrap(),
                ],
            );
            assert_eq!(
                run.code,
                0,
                "{search} on {}: {}",
                problem.display(),
                run.stderr
            );
            let cost = validated_cost(&domain, &problem, &run.stdout);
            assert!(
                cost >= optimum,
                "{search} beat the optimum on {}",
                problem.display()
            );
            let announced: Vec<u64> = run
                .stderr
                .lines()
                .filter_map(|l| l.strip_prefix(&format!("{search}: plan of cost ")))
                .map(|rest| rest.split(' ').next().unwrap().parse().unwrap())
                .collect();
            assert!(
                announced.windows(2).all(|w| w[1] < w[0]),
                "each announced plan is cheaper: {announced:?}"
            );
            assert_eq!(announced.last(), Some(&cost), "{}", run.stderr);
            assert_eq!(
                std::fs::read_to_string(&plan_file).expect("plan written"),
                run.stdout
            );
        }
    }
}

#[test]
fn limits_and_bad_input_give_the_documented_exit_codes() {
    let domain = dir().join("ipc/blocks/domain.pddl");
    let problem = dir().join("ipc/blocks/probBLOCKS-4-0.pddl");
    let run = solve(&domain, &problem, &["--time-limit", "0"]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("time limit reached"), "{}", run.stderr);

    let run = solve(&domain, &problem, &["--search", "astar-blind"]);
    assert_eq!(run.code, 2);
    assert!(
        run.stderr.contains("unknown search `astar-blind`"),
        "{}",
        run.stderr
    );

    let run = solve(&domain, &dir().join("missing.pddl"), &[]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("missing.pddl"), "{}", run.stderr);

    let run = solve(&dir().join("errors/unclosed.pddl"), &problem, &[]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("unclosed.pddl:"), "{}", run.stderr);
}
