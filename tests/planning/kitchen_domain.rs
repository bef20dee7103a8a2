//! The kitchen domain, every bundled scene turned into a step problem, and every
//! compiled whole-recipe task are accepted by souschef's PDDL front end.

use std::collections::BTreeSet;

use souschef::pddl::{check, parse_domain, parse_problem};
use souschef::recipe::bundled::{self, RECIPES, SCENE_NAMES};
use souschef::recipe::compile::{compile_whole_recipe, problem_text};
use souschef::recipe::{Atom, Literal, Scene, compile_goals, parse_sequence};

use crate::functions_file;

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

/// A kitchen with a bowl and a pot standing on the stove and the robot in front of it;
/// `goal` is the goal of the problem.
fn stove_problem(goal: &str) -> String {
    format!(
        "(define (problem burners) (:domain kitchen)
           (:objects bowl - vessel)
           (:init (robot-at stove) (arm-free arm1) (arm-free arm2)
                  (has-burner pot) (has-burner frying-pan)
                  (at bowl stove) (at pot stove))
           (:goal {goal}))"
    )
}

#[test]
fn a_burner_is_lit_only_under_a_vessel_that_has_one() {
    use souschef::pddl::search::{Algorithm, Outcome, SearchConfig, solve};
    use souschef::pddl::{PlanStep, Reason, ground, validate};

    let domain = parse_domain(bundled::DOMAIN, "domain.pddl").unwrap();
    // The validator rejects lighting a burner under the bowl, naming the missing fact,
    // and accepts the same under the pot.
    let bowl = parse_problem(&stove_problem("(stove-on bowl)"), "bowl.pddl").unwrap();
    let failure = validate(
        &domain,
        &bowl,
        &[PlanStep::new("turn-on-stove", &["bowl", "arm1"])],
    )
    .unwrap_err();
    assert_eq!(failure.step, Some(0));
    assert_eq!(failure.reason, Reason::Unmet("(has-burner bowl)".into()));
    let pot = parse_problem(&stove_problem("(stove-on pot)"), "pot.pddl").unwrap();
    validate(
        &domain,
        &pot,
        &[PlanStep::new("turn-on-stove", &["pot", "arm1"])],
    )
    .unwrap();

    // No planner finds a way to light one under the bowl: grounding leaves no such
    // operator, and the goal is proven unreachable.
    let grounded = ground(&domain, &bowl).unwrap();
    assert!(
        grounded
            .task
            .operators
            .iter()
            .all(|o| !(o.name == "turn-on-stove" && o.args[0] == "bowl")),
        "an operator lights a burner under the bowl"
    );
    for algorithm in Algorithm::ALL {
        let outcome = solve(&grounded.task, &SearchConfig::new(algorithm)).outcome;
        assert_eq!(outcome, Outcome::Unsolvable, "{algorithm}");
    }
    let grounded = ground(&domain, &pot).unwrap();
    let outcome = solve(&grounded.task, &SearchConfig::new(Algorithm::AstarLmcut)).outcome;
    assert!(
        matches!(outcome, Outcome::Plan { cost: 1, .. }),
        "{outcome:?}"
    );
}

#[test]
fn every_bundled_scene_says_which_vessels_have_a_burner() {
    for recipe in RECIPES {
        for scene_name in SCENE_NAMES {
            let scene =
                Scene::parse(bundled::scene_text(recipe, scene_name).unwrap(), "s").unwrap();
            let burners: BTreeSet<String> = scene
                .init
                .iter()
                .filter(|a| a.predicate == "has-burner")
                .map(|a| a.args[0].clone())
                .collect();
            assert_eq!(
                burners,
                BTreeSet::from(["frying-pan".to_string(), "pot".to_string()]),
                "{recipe}/{scene_name}"
            );
        }
    }
}
