//! The kitchen domain, every bundled scene turned into a step problem, and every
//! compiled whole-recipe task are accepted by souschef's PDDL front end.

use std::collections::BTreeSet;
use std::path::PathBuf;

use souschef::pddl::{check, parse_domain, parse_problem};
use souschef::recipe::bundled::{self, RECIPES, SCENE_NAMES};
use souschef::recipe::compile::{compile_whole_recipe, problem_text};
use souschef::recipe::{Atom, Literal, Scene, compile_goals, parse_sequence};

fn functions_file(recipe: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let example = root
        .join("prompts/examples")
        .join(format!("{recipe}.functions"));
    if example.exists() {
        example
    } else {
        root.join("sessions").join(recipe).join("functions.txt")
    }
}

#[test]
fn the_domain_declares_seventeen_actions_and_its_requirements() {
    let domain = parse_domain(bundled::DOMAIN, "domain.pddl").unwrap();
    check(&domain, None).unwrap();
    assert_eq!(domain.actions.len(), 17);
    let text = bundled::DOMAIN;
    for requirement in [":typing", ":negative-preconditions", ":equality"] {
        assert!(text.contains(requirement), "{requirement} is not declared");
    }
}

#[test]
fn step_problems_and_whole_recipe_tasks_check() {
    let domain = parse_domain(bundled::DOMAIN, "domain.pddl").unwrap();
    for recipe in RECIPES {
        let text = std::fs::read_to_string(functions_file(recipe)).unwrap();
        for scene_name in SCENE_NAMES {
            let scene =
                Scene::parse(bundled::scene_text(recipe, scene_name).unwrap(), "s").unwrap();
            let seq = parse_sequence(&text, "f", Some(&scene)).unwrap();
            let steps = compile_goals(&seq);
            let state: BTreeSet<Atom> = scene.init.iter().cloned().collect();
            for step in &steps {
                let goal: Vec<Literal> = step.literals().cloned().collect();
                let problem_text = problem_text("step", &scene, &state, &goal);
                let problem = parse_problem(&problem_text, "step.pddl")
                    .unwrap_or_else(|d| panic!("{recipe}/{scene_name}: {d}\n{problem_text}"));
                check(&domain, Some(&problem)).unwrap_or_else(|d| panic!("{recipe}: {d}"));
            }
            let whole =
                compile_whole_recipe(bundled::DOMAIN, "domain.pddl", &scene, &state, &steps)
                    .unwrap();
            let compiled = parse_domain(&whole.domain, "whole-domain.pddl")
                .unwrap_or_else(|d| panic!("{recipe}/{scene_name}: {d}\n{}", whole.domain));
            let problem = parse_problem(&whole.problem, "whole.pddl").unwrap();
            check(&compiled, Some(&problem))
                .unwrap_or_else(|d| panic!("{recipe}/{scene_name}: {d}"));
            // every function has a realising copy next to the fill-in actions
            for k in 0..seq.calls.len() {
                let names: Vec<&str> = compiled.actions.iter().map(|a| a.name.as_str()).collect();
                assert!(
                    names.iter().any(|n| n.starts_with(&format!("step-{k}-"))),
                    "{recipe}"
                );
            }
        }
    }
}
