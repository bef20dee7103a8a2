//! Cross-checks the kitchen domain and the whole-recipe compilation with Fast Downward
//! (the PyPI package `up-fast-downward`): every bundled recipe under both scenes has an
//! whole-recipe plan (greedy search) that realises each function once, in order. Skips with a
//! note when the peer is missing, unless SOUSCHEF_REQUIRE_PEERS=1.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use souschef::recipe::bundled::{self, RECIPES, SCENE_NAMES};
use souschef::recipe::compile::{Translated, compile_whole_recipe};
use souschef::recipe::{Atom, Scene, compile_goals, parse_sequence};

use crate::functions_file;

fn fast_downward() -> Option<PathBuf> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import importlib.util, os; s = importlib.util.find_spec('up_fast_downward'); \
             print(os.path.join(os.path.dirname(s.origin), 'downward', 'fast-downward.py'))",
        ])
        .output()
        .ok()?;
    let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    (out.status.success() && path.exists()).then_some(path)
}

fn peer_or_skip() -> Option<PathBuf> {
    let found = fast_downward();
    if found.is_none() {
        assert!(
            std::env::var("SOUSCHEF_REQUIRE_PEERS").as_deref() != Ok("1"),
            "Fast Downward (up-fast-downward) is required but missing"
        );
        eprintln!("note: Fast Downward not installed; skipping the cross-check");
    }
    found
}

fn solve(fd: &Path, dir: &Path, domain: &str, problem: &str) -> Vec<(String, Vec<String>)> {
    std::fs::write(dir.join("domain.pddl"), domain).unwrap();
    std::fs::write(dir.join("problem.pddl"), problem).unwrap();
    let status = Command::new("python3")
        .arg(fd)
        .current_dir(dir)
        .args([
            "domain.pddl",
            "problem.pddl",
            "--search",
            "eager_greedy([ff()])",
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stdout)
    );
    let plan = std::fs::read_to_string(dir.join("sas_plan")).unwrap();
    plan.lines()
        .filter(|l| l.starts_with('('))
        .map(|l| {
            let words: Vec<String> = l
                .trim_matches(['(', ')'])
                .split_whitespace()
                .map(String::from)
                .collect();
            (words[0].clone(), words[1..].to_vec())
        })
        .collect()
}

#[test]
fn whole_recipe_tasks_are_solved_in_recipe_order() {
    let Some(fd) = peer_or_skip() else { return };
    let tmp = tempfile::tempdir().unwrap();
    for recipe in RECIPES {
        let text = std::fs::read_to_string(functions_file(recipe)).unwrap();
        for scene_name in SCENE_NAMES {
            let scene =
                Scene::parse(bundled::scene_text(recipe, scene_name).unwrap(), "s").unwrap();
            let seq = parse_sequence(&text, "f", Some(&scene)).unwrap();
            let steps = compile_goals(&seq);
            let state: BTreeSet<Atom> = scene.init.iter().cloned().collect();
            let task = compile_whole_recipe(bundled::DOMAIN, "domain.pddl", &scene, &state, &steps)
                .unwrap();
            let dir = tmp.path().join(format!("{recipe}.{scene_name}"));
            std::fs::create_dir_all(&dir).unwrap();
            let plan = solve(&fd, &dir, &task.domain, &task.problem);
            let mut realised = Vec::new();
            let mut actions = 0;
            for (name, args) in &plan {
                match task.translate(name, args) {
                    Translated::Realise { step, .. } => {
                        realised.push(step);
                        actions += 1;
                    }
                    Translated::Skip { step } => realised.push(step),
                    Translated::FillIn { .. } => actions += 1,
                }
            }
            let expected: Vec<usize> = (0..seq.calls.len()).collect();
            assert_eq!(realised, expected, "{recipe}/{scene_name}");
            eprintln!("{recipe}/{scene_name}: {actions} actions (Fast Downward, greedy)");
        }
    }
}
