//! Golden tests of recipe planning: all five bundled recipes plan under both scenes in
//! both modes, every plan validates (the planner checks each step's plan with the
//! validator and fails otherwise), step-by-step plan lengths are the paper's, the
//! whole-recipe mode is never longer and keeps heat levels, and the filled-in actions
//! are the ones the paper describes.

use std::collections::BTreeSet;

use souschef::recipe::plan::{Kitchen, Mode, PlanConfig, PlanError, RecipePlan};
use souschef::recipe::{Atom, Scene, StepGoal, bundled, compile_goals, parse_sequence};

use crate::functions_file;

fn setup(recipe: &str, scene_name: &str) -> (Scene, Vec<StepGoal>, BTreeSet<Atom>) {
    let text = std::fs::read_to_string(functions_file(recipe)).unwrap();
    let scene = Scene::parse(bundled::scene_text(recipe, scene_name).unwrap(), "s").unwrap();
    let seq = parse_sequence(&text, "f", Some(&scene)).unwrap();
    let scene = seq.extend_scene(&scene);
    let state = scene.init.iter().cloned().collect();
    (scene, compile_goals(&seq), state)
}

fn plan(recipe: &str, scene_name: &str, mode: Mode) -> RecipePlan {
    let kitchen = Kitchen::bundled().unwrap();
    let (scene, steps, state) = setup(recipe, scene_name);
    let config = PlanConfig::default();
    let result = match mode {
        Mode::Stepwise => kitchen.plan_stepwise(&scene, &steps, 0, &state, &config),
        Mode::Whole => kitchen.plan_whole(&scene, &steps, 0, &state, &config),
    };
    result.unwrap_or_else(|e| panic!("{recipe}/{scene_name}/{mode}: {e}"))
}

fn names(plan: &RecipePlan, step: usize) -> Vec<String> {
    plan.steps[step]
        .actions
        .iter()
        .map(|a| a.to_string())
        .collect()
}

/// (recipe, person-set length, all-in-kitchen length) of the authors' stored plans.
const PAPER: [(&str, usize, usize); 3] = [
    ("sunny-side-up", 10, 18),
    ("poached-egg", 20, 29),
    ("scrambled-egg", 25, 31),
];

#[test]
fn stepwise_plans_have_the_papers_lengths() {
    for (recipe, person_set, all_in_kitchen) in PAPER {
        assert_eq!(
            plan(recipe, "person-set", Mode::Stepwise).total_actions(),
            person_set,
            "{recipe}"
        );
        assert_eq!(
            plan(recipe, "all-in-kitchen", Mode::Stepwise).total_actions(),
            all_in_kitchen,
            "{recipe}"
        );
    }
    // the two new recipes' stored person-set plans have 10 and 19 actions
    assert_eq!(
        plan("butter-sunny-side-up", "person-set", Mode::Stepwise).total_actions(),
        10
    );
    assert_eq!(
        plan("sauteed-broccoli", "person-set", Mode::Stepwise).total_actions(),
        19
    );
}

#[test]
fn every_recipe_plans_in_both_modes_and_realises_each_function_once() {
    for recipe in bundled::RECIPES {
        for scene in bundled::SCENE_NAMES {
            let stepwise = plan(recipe, scene, Mode::Stepwise);
            let whole = plan(recipe, scene, Mode::Whole);
            for p in [&stepwise, &whole] {
                let last = p.steps.len() - 1;
                assert_eq!(p.steps[last].kind.to_string(), "end");
                for (i, step) in p.steps[..last].iter().enumerate() {
                    let realising = step.actions.iter().filter(|a| !a.filled_in).count();
                    assert_eq!(realising, 1, "{recipe}/{scene}/{} step {i}", p.mode);
                }
                assert!(p.steps[last].actions.iter().all(|a| a.filled_in));
                let end = &p.steps[last].state_after;
                assert!(
                    !end.iter()
                        .any(|a| a.predicate == "stove-on" || a.predicate == "tap-open")
                );
            }
            assert!(
                whole.total_actions() <= stepwise.total_actions(),
                "{recipe}/{scene}: whole {} > stepwise {}",
                whole.total_actions(),
                stepwise.total_actions()
            );
            if scene == "all-in-kitchen" {
                assert!(whole.total_actions() < stepwise.total_actions(), "{recipe}");
            }
        }
    }
}

#[test]
fn poached_egg_fetches_water_from_the_sink() {
    let p = plan("poached-egg", "person-set", Mode::Stepwise);
    let first = &p.steps[0];
    let filled: Vec<String> = first
        .actions
        .iter()
        .filter(|a| a.filled_in)
        .map(|a| a.name.clone())
        .collect();
    assert_eq!(
        filled,
        [
            "move-to",
            "hold",
            "move-to",
            "open-tap",
            "fetch-water",
            "close-tap",
            "move-to",
            "transfer",
            "place",
            "turn-on-stove"
        ]
    );
    let all = names(&p, 0);
    assert_eq!(all[1], "(hold measuring-cup arm1 kitchen)");
    assert_eq!(all[7], "(transfer water measuring-cup pot arm1 stove)");
    assert_eq!(all.last().unwrap(), "(boil water boiled-water)");
    assert!(!first.actions.last().unwrap().filled_in);
}

#[test]
fn the_butter_sunny_side_up_plan_is_the_one_the_robot_ran() {
    let p = plan("butter-sunny-side-up", "person-set", Mode::Stepwise);
    let all: Vec<String> = p.actions().map(|a| a.name.clone()).collect();
    assert_eq!(
        all,
        [
            "hold",
            "transfer",
            "place",
            "turn-on-stove",
            "heat",
            "hold",
            "transfer",
            "place",
            "cook",
            "turn-off-stove"
        ]
    );
}

fn level_before_last_boil(p: &RecipePlan) -> Option<String> {
    // the last function (boil egg) ends with its boil action: the level it boiled at
    let k = p.steps.len() - 2;
    p.steps[k]
        .state_after
        .iter()
        .find(|a| a.predicate == "heat-level" && a.args[0] == "pot")
        .map(|a| a.args[1].clone())
}

#[test]
fn whole_recipe_planning_keeps_the_low_heat_that_stepwise_loses() {
    let stepwise = plan("poached-egg", "all-in-kitchen", Mode::Stepwise);
    let whole = plan("poached-egg", "all-in-kitchen", Mode::Whole);
    assert_eq!(level_before_last_boil(&stepwise).as_deref(), Some("middle"));
    assert_eq!(level_before_last_boil(&whole).as_deref(), Some("low"));
    let relights = |p: &RecipePlan| p.actions().filter(|a| a.name == "turn-on-stove").count();
    assert!(relights(&stepwise) > relights(&whole));
    assert_eq!(relights(&whole), 1);
}

#[test]
fn replanning_from_a_step_continues_the_plan() {
    let kitchen = Kitchen::bundled().unwrap();
    let (scene, steps, state) = setup("scrambled-egg", "all-in-kitchen");
    let config = PlanConfig::default();
    let full = kitchen
        .plan_stepwise(&scene, &steps, 0, &state, &config)
        .unwrap();
    let at = full.state_before(3).unwrap().clone();
    let rest = kitchen
        .plan_stepwise(&scene, &steps, 3, &at, &config)
        .unwrap();
    assert_eq!(rest.first_step, 3);
    assert_eq!(rest.steps, full.steps[3..].to_vec());
    // a state the caller gives: the wooden spatula is gone
    let mut edited = at.clone();
    edited.retain(|a| a.to_string() != "(at wooden-spatula kitchen)");
    let err = kitchen
        .plan_stepwise(&scene, &steps, 3, &edited, &config)
        .unwrap_err();
    match &err {
        PlanError::NoPlan { step, .. } => assert_eq!(*step, 5),
        other => panic!("{other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains(
            "(stir-fried egg-mixture whole-mixture-tender wooden-spatula) is unreachable"
        ),
        "{text}"
    );
    assert!(text.contains("(holding ?a1 wooden-spatula)"), "{text}");
}

#[test]
fn an_ingredient_at_no_spot_is_explained() {
    let kitchen = Kitchen::bundled().unwrap();
    let (scene, steps, mut state) = setup("sauteed-broccoli", "person-set");
    state.retain(|a| a.to_string() != "(at broccoli stove)");
    let err = kitchen
        .plan_stepwise(&scene, &steps, 0, &state, &PlanConfig::default())
        .unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("step 2 `pour(broccoli, pot)` cannot be planned"),
        "{text}"
    );
    assert!(text.contains("(in broccoli pot) is unreachable"), "{text}");
    assert!(text.contains("(holding ?a broccoli)"), "{text}");
}

#[test]
fn a_state_given_without_the_scenes_burners_still_plans_in_that_kitchen() {
    let kitchen = Kitchen::bundled().unwrap();
    let (scene, steps, state) = setup("poached-egg", "person-set");
    let config = PlanConfig::default();
    let mut bare = state.clone();
    bare.retain(|a| a.predicate != "has-burner");
    assert!(bare.len() < state.len());
    for mode in [Mode::Stepwise, Mode::Whole] {
        let run = |s: &BTreeSet<Atom>| match mode {
            Mode::Stepwise => kitchen.plan_stepwise(&scene, &steps, 0, s, &config),
            Mode::Whole => kitchen.plan_whole(&scene, &steps, 0, s, &config),
        };
        let full = run(&state).unwrap();
        let from_bare = run(&bare).unwrap_or_else(|e| panic!("{mode}: {e}"));
        assert_eq!(from_bare.steps, full.steps, "{mode}");
    }
    // A scene without the fact has no burner to light.
    let mut no_burners = scene.clone();
    no_burners.init.retain(|a| a.predicate != "has-burner");
    let err = kitchen
        .plan_stepwise(&no_burners, &steps, 0, &bare, &config)
        .unwrap_err();
    assert!(err.to_string().contains("has-burner"), "{err}");
}
