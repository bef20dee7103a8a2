//! The small domains under `tests/pddl/` (and the IPC copies under `tests/pddl/ipc/`):
//! parsing, checking, grounding, explanations and the validator, and a cross-check that
//! every random walk through the grounded task is a plan prefix the lifted validator
//! accepts, ending in the same atoms.

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use souschef::pddl::task::FactKind;
use souschef::pddl::{
    self, Domain, GroundAtom, GroundedTask, PlanStep, Problem, Reason, ValidationFailure,
};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl")
}

fn load(domain: &str, problem: &str) -> (Domain, Problem) {
    pddl::load_files(&dir().join(domain), &dir().join(problem)).unwrap()
}

fn steps(lines: &[&str]) -> Vec<PlanStep> {
    lines
        .iter()
        .map(|l| {
            let words: Vec<&str> = l.trim_matches(['(', ')']).split_whitespace().collect();
            PlanStep::new(words[0], &words[1..])
        })
        .collect()
}

/// Runs the plan on the grounded task: every step must have an applicable operator of
/// that name; returns whether the goal holds at the end (auxiliary goal operators are
/// tried last) and the plan cost.
fn simulate(g: &GroundedTask, plan: &[PlanStep]) -> (bool, u64) {
    let task = &g.task;
    let mut state = task.initial.clone();
    let mut cost = 0;
    for step in plan {
        let op = task
            .operators
            .iter()
            .find(|o| {
                !o.auxiliary
                    && o.name == step.action
                    && o.args == step.args
                    && o.is_applicable(&state)
            })
            .unwrap_or_else(|| panic!("no applicable operator for {step}"));
        state = op.apply(&state);
        cost += u64::from(op.cost);
    }
    if task.is_goal(&state) {
        return (true, cost);
    }
    let reached = task
        .operators
        .iter()
        .filter(|o| o.auxiliary && o.is_applicable(&state))
        .any(|o| task.is_goal(&o.apply(&state)));
    (reached, cost)
}

fn solved(domain: &str, problem: &str, plan: &[&str], cost: u64) {
    let (d, p) = load(domain, problem);
    let g = pddl::ground(&d, &p).unwrap();
    let plan = steps(plan);
    assert_eq!(simulate(&g, &plan), (true, cost), "{problem}");
    let valid = pddl::validate(&d, &p, &plan).unwrap();
    assert_eq!(valid.cost, cost);
    assert_eq!(valid.general_cost, p.metric.is_some());
}

#[test]
fn gripper_plans_ground_and_validate() {
    solved(
        "gripper/domain.pddl",
        "gripper/p1.pddl",
        &[
            "pick ball1 rooma left",
            "move rooma roomb",
            "drop ball1 roomb left",
        ],
        3,
    );
    solved(
        "gripper/domain.pddl",
        "gripper/p2.pddl",
        &[
            "pick ball1 rooma left",
            "pick ball2 rooma right",
            "move rooma roomb",
            "drop ball1 roomb left",
            "drop ball2 roomb right",
            "move roomb rooma",
            "pick ball3 rooma left",
            "pick ball4 rooma right",
            "move rooma roomb",
            "drop ball3 roomb left",
            "drop ball4 roomb right",
        ],
        11,
    );
    let (d, p) = load("gripper/domain.pddl", "gripper/p2.pddl");
    let g = pddl::ground(&d, &p).unwrap();
    assert_eq!((g.task.num_facts(), g.task.operators.len()), (20, 34));
}

#[test]
fn blocks_plans_in_any_case() {
    solved(
        "blocks/domain.pddl",
        "blocks/p1.pddl",
        &[
            "unstack a b",
            "put-down a",
            "unstack b c",
            "stack b a",
            "pick-up c",
            "stack c b",
        ],
        6,
    );
    solved(
        "blocks/domain.pddl",
        "blocks/p2.pddl",
        &[
            "unstack a b",
            "put-down a",
            "unstack c d",
            "stack c b",
            "pick-up a",
            "stack a d",
        ],
        6,
    );
}

#[test]
fn lift_uses_conditional_effects_and_quantified_goals() {
    let plan = [
        "move f0 f1",
        "stop f1",
        "move f1 f2",
        "stop f2",
        "move f2 f0",
        "stop f0",
    ];
    solved("lift/domain.pddl", "lift/p1.pddl", &plan, 6);
    let plan = [
        "stop f0",
        "move f0 f3",
        "stop f3",
        "move f3 f1",
        "stop f1",
        "move f1 f3",
        "stop f3",
    ];
    solved("lift/domain.pddl", "lift/p2.pddl", &plan, 7);
    // The vip rides alone: with alice on board the lift may not stop where bob waits.
    let (d, p) = load("lift/domain.pddl", "lift/p2.pddl");
    let err = pddl::validate(&d, &p, &steps(&["stop f0", "move f0 f1", "stop f1"])).unwrap_err();
    assert_eq!(err.step, Some(2));
    assert!(
        matches!(&err.reason, Reason::Unmet(text) if text.contains("(vip alice)")),
        "{err}"
    );
    // The grounded task agrees: no applicable stop at f1 in that state.
    let g = pddl::ground(&d, &p).unwrap();
    let t = &g.task;
    let mut state = t.initial.clone();
    for line in ["(stop f0)", "(move f0 f1)"] {
        let op = t
            .operators
            .iter()
            .find(|o| o.ipc_line() == line && o.is_applicable(&state))
            .unwrap();
        state = op.apply(&state);
    }
    assert!(
        !t.operators
            .iter()
            .any(|o| o.ipc_line() == "(stop f1)" && o.is_applicable(&state))
    );
}

#[test]
fn lights_compile_negative_preconditions() {
    solved(
        "lights/domain.pddl",
        "lights/p1.pddl",
        &["swap l2 l1", "light l3 l2"],
        2,
    );
    let (d, p) = load("lights/domain.pddl", "lights/p1.pddl");
    let g = pddl::ground(&d, &p).unwrap();
    let complements = g
        .task
        .facts
        .iter()
        .filter(|f| matches!(f.kind, FactKind::Complement(_)))
        .count();
    assert_eq!(complements, 3, "one complement per lamp");
    // (light l1 l2) needs l2 dark, which it is not at first
    let err = pddl::validate(&d, &p, &steps(&["light l1 l2"])).unwrap_err();
    assert_eq!(
        err.to_string(),
        "step 1 (light l1 l2): precondition (not (lit l2)) does not hold"
    );
}

#[test]
fn roads_costs_come_from_fluents() {
    solved(
        "roads/domain.pddl",
        "roads/p1.pddl",
        &["load parcel a", "drive a b", "drive b c", "unload parcel c"],
        7,
    );
    solved(
        "roads/domain.pddl",
        "roads/p1.pddl",
        &["load parcel a", "drive a c", "unload parcel c"],
        12,
    );
    solved(
        "roads/domain.pddl",
        "roads/p2.pddl",
        &[
            "load p depot",
            "drive depot x",
            "load q x",
            "drive x y",
            "unload p y",
            "drive y x",
            "drive x depot",
            "unload q depot",
        ],
        14,
    );
    let (d, p) = load("roads/domain.pddl", "roads/p1.pddl");
    let g = pddl::ground(&d, &p).unwrap();
    assert!(g.task.has_cost_metric);
    let drive_ac = g
        .task
        .operators
        .iter()
        .find(|o| o.ipc_line() == "(drive a c)")
        .unwrap();
    assert_eq!(drive_ac.cost, 10);
}

#[test]
fn unsolvable_problems_are_explained_or_left_to_search() {
    let (d, p) = load("unsolvable/domain.pddl", "unsolvable/p1.pddl");
    let why = pddl::explain_unreachable(&d, &p).unwrap();
    assert_eq!(why.len(), 1);
    assert_eq!(why[0].goal, GroundAtom::new("at", &["treasury"]));
    assert_eq!(why[0].achievers.len(), 1);
    assert_eq!(why[0].achievers[0].action, "(walk ?a treasury)");
    assert_eq!(
        why[0].achievers[0].blocked,
        vec!["(door ?a treasury)".to_string()]
    );
    let g = pddl::ground(&d, &p).unwrap();
    let goal = g.task.goal[0];
    assert!(!g.task.initial.contains(goal));
    assert!(g.task.operators.iter().all(|o| !o.add.contains(&goal)));
    // p2 is relaxed-reachable (each door alone can be opened): nothing to explain,
    // and a plan opening one door fails on the other.
    let (d, p) = load("unsolvable/domain.pddl", "unsolvable/p2.pddl");
    assert!(pddl::explain_unreachable(&d, &p).unwrap().is_empty());
    let err = pddl::validate(&d, &p, &steps(&["take k hall", "unlock k hall left"])).unwrap_err();
    assert_eq!(
        err,
        ValidationFailure {
            step: None,
            action: String::new(),
            reason: Reason::GoalUnmet("(door hall right)".into())
        }
    );
}

/// Random walks through the grounded task must be accepted step by step by the lifted
/// validator, which then sees exactly the same atoms (checked through the goal: the
/// final state's atoms, as a goal, must validate).
fn random_walks(domain: &str, problem: &str, walks: usize, length: usize) {
    let (d, p) = load(domain, problem);
    let g = pddl::ground(&d, &p).unwrap();
    let task = &g.task;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..walks {
        let mut state = task.initial.clone();
        let mut plan = Vec::new();
        for _ in 0..length {
            let applicable: Vec<_> = task
                .operators
                .iter()
                .filter(|o| !o.auxiliary && o.is_applicable(&state))
                .collect();
            if applicable.is_empty() {
                break;
            }
            let op = applicable[rng.random_range(0..applicable.len())];
            state = op.apply(&state);
            plan.push(PlanStep::from_operator(op));
        }
        // Complements agree with their atoms along the way.
        for (i, f) in task.facts.iter().enumerate() {
            if let FactKind::Complement(a) = f.kind {
                assert_ne!(
                    state.contains(i as u32),
                    state.contains(a),
                    "{f} out of step in {problem}"
                );
            }
        }
        // The final atoms (plus static ones) as a goal: the validator must accept.
        let mut atoms: Vec<String> = g
            .atoms_of_state(&state)
            .iter()
            .map(ToString::to_string)
            .collect();
        for f in task.facts.iter().filter(|f| f.kind == FactKind::Atom) {
            let atom = GroundAtom {
                predicate: f.predicate.clone(),
                args: f.args.clone(),
            };
            if !atoms.contains(&atom.to_string()) {
                atoms.push(format!("(not {atom})"));
            }
        }
        let goal = format!("(and {})", atoms.join(" "));
        let text = p.source.text();
        let start = text.to_lowercase().find("(:goal").unwrap();
        let end = start + matching_paren(&text[start..]);
        let mut walked = text.to_string();
        walked.replace_range(start..end, &format!("(:goal {goal})"));
        let walked = pddl::parse_problem(&walked, "walked.pddl").unwrap();
        let result = pddl::validate(&d, &walked, &plan);
        assert!(
            result.is_ok(),
            "{problem}: {:?} after {:?}",
            result,
            plan.iter().map(ToString::to_string).collect::<Vec<_>>()
        );
    }
}

fn matching_paren(text: &str) -> usize {
    let mut depth = 0;
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
    }
    text.len()
}

#[test]
fn random_walks_agree_with_the_validator_on_the_small_domains() {
    for (d, p) in [
        ("gripper/domain.pddl", "gripper/p2.pddl"),
        ("blocks/domain.pddl", "blocks/p2.pddl"),
        ("lift/domain.pddl", "lift/p2.pddl"),
        ("lights/domain.pddl", "lights/p1.pddl"),
        ("roads/domain.pddl", "roads/p2.pddl"),
        ("unsolvable/domain.pddl", "unsolvable/p2.pddl"),
    ] {
        random_walks(d, p, 20, 15);
    }
}

#[test]
fn random_walks_agree_with_the_validator_on_ipc_problems() {
    for (d, p) in [
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl"),
        ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl"),
        (
            "ipc/logistics00/domain.pddl",
            "ipc/logistics00/probLOGISTICS-4-0.pddl",
        ),
        (
            "ipc/miconic-fulladl/domain.pddl",
            "ipc/miconic-fulladl/f1-0.pddl",
        ),
    ] {
        random_walks(d, p, 10, 25);
    }
}

#[test]
fn ipc_problems_ground_to_the_expected_sizes() {
    // Operator counts agree with Fast Downward's translator before its mutex and
    // relevance pruning (gripper 34, logistics 78; blocks 40 with stack/unstack x x).
    for (d, p, facts, ops) in [
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl", 20, 34),
        (
            "ipc/blocks/domain.pddl",
            "ipc/blocks/probBLOCKS-4-0.pddl",
            29,
            40,
        ),
        (
            "ipc/logistics00/domain.pddl",
            "ipc/logistics00/probLOGISTICS-4-0.pddl",
            48,
            78,
        ),
    ] {
        let (d, p) = load(d, p);
        let g = pddl::ground(&d, &p).unwrap();
        assert_eq!(
            (g.task.num_facts(), g.task.operators.len()),
            (facts, ops),
            "{}",
            p.name
        );
    }
    let (d, p) = load(
        "ipc/miconic-fulladl/domain.pddl",
        "ipc/miconic-fulladl/f1-0.pddl",
    );
    let g = pddl::ground(&d, &p).unwrap();
    // one passenger, two floors: a stop at each floor, up and down (schema order)
    let lines: Vec<String> = g.task.operators.iter().map(|o| o.ipc_line()).collect();
    assert_eq!(
        lines,
        ["(stop f0)", "(stop f1)", "(up f0 f1)", "(down f1 f0)"]
    );
}
