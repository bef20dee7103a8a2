//! `souschef plan` end to end: text and JSON output, problem files, exit codes.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn plan(args: &[&str]) -> (i32, String, String) {
    // run from another directory: the embedded domain and scenes must still be found
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_souschef"))
        .arg("plan")
        .args(args)
        .current_dir(dir.path())
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn example(name: &str) -> String {
    root()
        .join("prompts/examples")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn text_marks_filled_in_actions_and_totals() {
    let (code, out, err) = plan(&[&example("sunny-side-up.functions")]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "1. pour(salad-oil, frying-pan)");
    assert_eq!(lines[1], "   + (hold salad-oil arm1 stove)");
    assert_eq!(lines[2], "     (pour salad-oil frying-pan arm1 stove)");
    assert!(
        out.contains("5. end\n   + (turn-off-stove middle frying-pan arm1)"),
        "{out}"
    );
    assert_eq!(
        *lines.last().unwrap(),
        "10 actions (6 filled in) in 5 steps; mode stepwise, scene sunny-side-up-person-set"
    );
}

#[test]
fn json_has_the_documented_shape() {
    let functions = root().join("sessions/sauteed-broccoli/functions.txt");
    let (code, out, err) = plan(&[
        functions.to_str().unwrap(),
        "--scene",
        "all-in-kitchen",
        "--mode",
        "whole",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["mode"], "whole");
    assert_eq!(v["scene"], "sauteed-broccoli-all-in-kitchen");
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 9);
    assert_eq!(steps[0]["function"], "boil(water, boiled-water)");
    assert_eq!(steps[0]["goal"][0], "(boiled water boiled-water)");
    assert_eq!(steps[8]["function"], "end");
    let total: usize = steps
        .iter()
        .map(|s| s["actions"].as_array().unwrap().len())
        .sum();
    assert_eq!(v["total_actions"].as_u64().unwrap() as usize, total);
    let first = &steps[0]["actions"][0];
    assert!(
        first["name"].is_string() && first["args"].is_array() && first["filled_in"].is_boolean()
    );
    assert!(
        steps[0]["state_after"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a == "(robot-at stove)")
    );
}

#[test]
fn problem_out_writes_standalone_step_problems() {
    let out_dir = tempfile::tempdir().unwrap();
    let dir = out_dir.path().to_str().unwrap();
    let (code, _, err) = plan(&[&example("poached-egg.functions"), "--problem-out", dir]);
    assert_eq!(code, 0, "{err}");
    let domain = std::fs::read_to_string(out_dir.path().join("domain.pddl")).unwrap();
    assert!(domain.contains("(define (domain kitchen)"));
    for k in 1..=6 {
        let p = std::fs::read_to_string(out_dir.path().join(format!("step-{k:02}.pddl"))).unwrap();
        assert!(p.contains(":goal"), "step {k}");
    }
    let second = std::fs::read_to_string(out_dir.path().join("step-02.pddl")).unwrap();
    assert!(
        second.contains("(boiled water boiled-water)"),
        "the state after step 1"
    );
    assert!(second.contains("(heat-level pot low)"));
}

#[test]
fn bad_input_exits_2_with_positions() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.functions");
    std::fs::write(
        &bad,
        "pour(egg, frying-pan)\nsitr-fry(egg, done, spatula)\n",
    )
    .unwrap();
    let (code, _, err) = plan(&[bad.to_str().unwrap(), "--scene", "sunny-side-up.person-set"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.functions:2:1: unknown function `sitr-fry`; did you mean `stir-fry`?"),
        "{err}"
    );
    let (code, _, err) = plan(&[
        &example("poached-egg.functions"),
        "--scene",
        "kitchen-table",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown scene"), "{err}");
    let (code, _, _) = plan(&["missing.functions"]);
    assert_eq!(code, 2);
}

#[test]
fn a_step_without_a_plan_exits_1_with_the_explanation() {
    let dir = tempfile::tempdir().unwrap();
    let scene_text = std::fs::read_to_string(
        root().join("pddl/kitchen/scenes/sauteed-broccoli.person-set.pddl"),
    )
    .unwrap()
    .replace("(at broccoli stove)", "");
    let scene = dir.path().join("no-broccoli.pddl");
    std::fs::write(&scene, scene_text).unwrap();
    let functions = root().join("sessions/sauteed-broccoli/functions.txt");
    let (code, _, err) = plan(&[
        functions.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("step 2 `pour(broccoli, pot)` cannot be planned"),
        "{err}"
    );
    assert!(err.contains("(in broccoli pot) is unreachable"), "{err}");
}

/// A scene as an operator writes it by hand: an empty goal, a burner only under the
/// frying pan.
const HAND_WRITTEN_SCENE: &str = "; my kitchen\n(define (problem my-kitchen)\n  (:domain kitchen)\n  \
    (:objects egg butter - ingredient bowl - vessel)\n  (:init (robot-at stove) (arm-free arm1) \
    (arm-free arm2)\n    (has-burner frying-pan)\n    (in butter bowl) (at bowl kitchen) (at egg kitchen) \
    (at frying-pan stove))\n  (:goal (and)))\n";

#[test]
fn a_hand_written_scene_file_is_planned_in_and_a_missing_burner_is_explained() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("my-kitchen.pddl");
    std::fs::write(&scene, HAND_WRITTEN_SCENE).unwrap();
    let fried = dir.path().join("fried.txt");
    std::fs::write(
        &fried,
        "pour(butter, frying-pan)\nheat(butter, melt)\npour(egg, frying-pan)\ncook(egg, cooked-egg)\n",
    )
    .unwrap();
    let scene_arg = scene.display().to_string();
    let (code, out, err) = plan(&[&fried.display().to_string(), "--scene", &scene_arg]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(cook egg cooked-egg)"), "{out}");
    assert!(out.contains(&format!("scene {scene_arg}")), "{out}");
    let boiled = dir.path().join("boiled.txt");
    std::fs::write(&boiled, "pour(egg, pot)\nboil(egg, three-minutes)\n").unwrap();
    let (code, _, err) = plan(&[&boiled.display().to_string(), "--scene", &scene_arg]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("boiled.txt:2:1:") && err.contains("add the fact (has-burner pot)"),
        "{err}"
    );
}
