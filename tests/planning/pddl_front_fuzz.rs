//! Property test over the PDDL front end: mutated fixture files (and random token
//! soup) never make the parser, checker, grounder or validator panic, and every
//! diagnostic points inside the file it names.

use std::path::PathBuf;

use proptest::prelude::*;
use souschef::pddl;

const PAIRS: &[(&str, &str)] = &[
    ("gripper/domain.pddl", "gripper/p2.pddl"),
    ("blocks/domain.pddl", "blocks/p1.pddl"),
    ("lift/domain.pddl", "lift/p2.pddl"),
    ("lights/domain.pddl", "lights/p1.pddl"),
    ("roads/domain.pddl", "roads/p2.pddl"),
    ("unsolvable/domain.pddl", "unsolvable/p2.pddl"),
];

const TOKENS: &[&str] = &[
    "(",
    ")",
    "(and",
    "(or",
    "(not",
    "(forall (?x)",
    "(exists (?y - t)",
    "(when",
    "(imply",
    "(=",
    "?x",
    "?y",
    "- object",
    "- (either a b)",
    ":action",
    ":parameters",
    ":precondition",
    ":effect",
    ":types",
    ":constants",
    ":predicates",
    ":init",
    ":goal",
    "(increase (total-cost) 3)",
    "(:metric minimize (total-cost))",
    ";",
    "\n",
    " ",
    "é",
    "?",
    "-",
    "1.5",
    "(= (f a) 2)",
];

fn read(name: &str) -> String {
    std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/pddl")
            .join(name),
    )
    .unwrap()
}

#[derive(Debug, Clone)]
enum Edit {
    Delete(f64, usize),
    Insert(f64, usize),
    Duplicate(f64, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0f64, 1..40usize).prop_map(|(at, n)| Edit::Delete(at, n)),
        (0.0..1.0f64, 0..TOKENS.len()).prop_map(|(at, t)| Edit::Insert(at, t)),
        (0.0..1.0f64, 1..80usize).prop_map(|(at, n)| Edit::Duplicate(at, n)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for e in edits {
        let at = |f: f64, len: usize| ((f * len as f64) as usize).min(len);
        match *e {
            Edit::Delete(f, n) => {
                let i = at(f, chars.len());
                let j = (i + n).min(chars.len());
                chars.drain(i..j);
            }
            Edit::Insert(f, t) => {
                let i = at(f, chars.len());
                chars.splice(i..i, TOKENS[t].chars());
            }
            Edit::Duplicate(f, n) => {
                let i = at(f, chars.len());
                let j = (i + n).min(chars.len());
                let copy: Vec<char> = chars[i..j].to_vec();
                chars.splice(j..j, copy);
            }
        }
    }
    chars.into_iter().collect()
}

fn assert_located(diags: &pddl::Diagnostics, file: &str, text: &str) {
    let lines = text.split('\n').count();
    for d in &diags.0 {
        assert_eq!(d.file, file);
        assert!(
            d.line >= 1 && d.line <= lines,
            "line {} of {lines}: {d}",
            d.line
        );
        assert!(d.column >= 1 && d.width >= 1);
        assert!(
            d.to_string()
                .starts_with(&format!("{file}:{}:{}: error: ", d.line, d.column))
        );
    }
}

/// Runs the whole front end; panics are the failure this test looks for.
fn exercise(domain_text: &str, problem_text: &str) {
    let domain = pddl::parse_domain(domain_text, "d.pddl");
    let problem = pddl::parse_problem(problem_text, "p.pddl");
    if let Err(d) = &domain {
        assert_located(d, "d.pddl", domain_text);
    }
    if let Err(d) = &problem {
        assert_located(d, "p.pddl", problem_text);
    }
    if let (Ok(d), Ok(p)) = (&domain, &problem) {
        match pddl::check(d, Some(p)) {
            Ok(()) => {
                if let Ok(g) = pddl::ground(d, p) {
                    assert!(
                        g.task
                            .goal
                            .iter()
                            .all(|&f| (f as usize) < g.task.num_facts())
                    );
                }
                let _ = pddl::explain_unreachable(d, p);
                let _ = pddl::validate(d, p, &[]);
            }
            Err(diags) => {
                for diag in &diags.0 {
                    assert!(diag.file == "d.pddl" || diag.file == "p.pddl");
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_fixtures_never_panic(pair in 0..PAIRS.len(), on_domain in any::<bool>(), edits in prop::collection::vec(edit(), 1..6)) {
        let (d, p) = PAIRS[pair];
        let (mut domain, mut problem) = (read(d), read(p));
        if on_domain {
            domain = apply(&domain, &edits);
        } else {
            problem = apply(&problem, &edits);
        }
        exercise(&domain, &problem);
    }

    #[test]
    fn token_soup_never_panics(tokens in prop::collection::vec(0..TOKENS.len(), 0..60)) {
        let text: String = tokens.iter().map(|&t| TOKENS[t]).collect::<Vec<_>>().join(" ");
        exercise(&format!("(define (domain d) {text})"), &format!("(define (problem p) (:domain d) {text})"));
        let _ = pddl::parse_plan(&text, "plan");
    }
}
