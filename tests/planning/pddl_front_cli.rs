//! `souschef pddl check` and `souschef pddl validate` as a user runs them.

use std::path::PathBuf;
use std::process::{Command, Output};

fn souschef(args: &[&str]) -> Output {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl");
    Command::new(env!("CARGO_BIN_EXE_souschef"))
        .current_dir(root)
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn check_prints_counts_or_diagnostics() {
    let out = souschef(&["pddl", "check", "gripper/domain.pddl"]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(text(&out.stdout), "ok: 3 types, 4 predicates, 3 actions\n");
    let out = souschef(&["pddl", "check", "gripper/domain.pddl", "gripper/p2.pddl"]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(
        text(&out.stdout),
        "ok: 3 types, 4 predicates, 3 actions; 8 objects, 20 reachable facts, 34 ground actions\n"
    );
    let out = souschef(&["pddl", "check", "errors/parameter.pddl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert_eq!(
        text(&out.stderr),
        "errors/parameter.pddl:6:31: error: expected a `?variable`, found `to`\n\
         6 |     :parameters (?from - room to - room)\n  \
         |                               ^^\n"
    );
    let out = souschef(&["pddl", "check", "missing.pddl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).starts_with("error: cannot read missing.pddl"));
}

#[test]
fn validate_reports_cost_or_the_first_failure() {
    let out = souschef(&[
        "pddl",
        "validate",
        "gripper/domain.pddl",
        "gripper/p1.pddl",
        "gripper/p1.plan",
    ]);
    assert_eq!(
        (out.status.code(), text(&out.stdout)),
        (Some(0), "valid, cost 3\n".to_string())
    );
    let out = souschef(&[
        "pddl",
        "validate",
        "roads/domain.pddl",
        "roads/p1.pddl",
        "roads/p1.plan",
    ]);
    assert_eq!(
        (out.status.code(), text(&out.stdout)),
        (Some(0), "valid, cost 7\n".to_string())
    );
    let out = souschef(&[
        "pddl",
        "validate",
        "gripper/domain.pddl",
        "gripper/p1.pddl",
        "gripper/p1-wrong.plan",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stdout),
        "invalid: step 2 (drop ball1 roomb left): precondition (at-robby roomb) does not hold\n"
    );
    // a plan file that is not a plan is bad input
    let out = souschef(&[
        "pddl",
        "validate",
        "gripper/domain.pddl",
        "gripper/p1.pddl",
        "gripper/domain.pddl",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr)
            .contains("gripper/domain.pddl:2:9: error: expected an object name, found `(`"),
        "{}",
        text(&out.stderr)
    );
    let out = souschef(&["pddl", "validate", "gripper/domain.pddl", "gripper/p1.pddl"]);
    assert_eq!(out.status.code(), Some(2));
}
