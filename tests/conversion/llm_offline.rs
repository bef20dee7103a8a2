//! The offline rule-based converter on the five bundled recipes (exactly their annotated
//! sequences, with their scenes and without) and on rephrasings of them.

use std::path::Path;

use souschef::recipe::offline;
use souschef::recipe::{Scene, bundled, parse_sequence};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// (name, recipe text, annotated sequence text) of the five bundled recipes.
fn bundled_recipes() -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for name in ["sunny-side-up", "poached-egg", "scrambled-egg"] {
        let dir = root().join("prompts/examples");
        out.push((
            name.to_string(),
            std::fs::read_to_string(dir.join(format!("{name}.md"))).unwrap(),
            std::fs::read_to_string(dir.join(format!("{name}.functions"))).unwrap(),
        ));
    }
    for name in ["butter-sunny-side-up", "sauteed-broccoli"] {
        let dir = root().join("sessions").join(name);
        out.push((
            name.to_string(),
            std::fs::read_to_string(dir.join("recipe.md")).unwrap(),
            std::fs::read_to_string(dir.join("functions.txt")).unwrap(),
        ));
    }
    out
}

fn lines(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

fn converted(recipe: &str, scene: Option<&Scene>) -> Vec<String> {
    let out = offline::convert(recipe, scene);
    assert!(out.unmapped.is_empty(), "unmapped: {:?}", out.unmapped);
    out.calls.iter().map(|c| c.to_string()).collect()
}

#[test]
fn converts_the_five_bundled_recipes_exactly_with_their_scenes() {
    for (name, recipe, expected) in bundled_recipes() {
        for scene_name in bundled::SCENE_NAMES {
            let text = bundled::scene_text(&name, scene_name).unwrap();
            let scene = Scene::parse(text, scene_name).unwrap();
            let got = converted(&recipe, Some(&scene));
            assert_eq!(got, lines(&expected), "{name} with scene {scene_name}");
            let parsed = parse_sequence(&got.join("\n"), &name, Some(&scene));
            assert!(parsed.is_ok(), "{name}: {parsed:?}");
        }
    }
}

#[test]
fn converts_the_five_bundled_recipes_exactly_without_a_scene() {
    for (name, recipe, expected) in bundled_recipes() {
        assert_eq!(converted(&recipe, None), lines(&expected), "{name}");
    }
}

const REPHRASINGS: &[(&str, &str)] = &[
    (
        "butter-sunny-side-up",
        "Melt the butter in a skillet.\nCrack an egg into it and cook until done.",
    ),
    (
        "butter-sunny-side-up",
        "First, put butter into the pan; heat it until melted. Then add the eggs and fry them until cooked.",
    ),
    (
        "sauteed-broccoli",
        "Bring water to a boil in the pot, add the broccoli and boil it for 3 minutes.\n\
         Turn off the burner under the pot.\n\
         Melt the butter in the frying pan.\n\
         When the butter is melted, transfer the broccoli to the pan and stir-fry it with the spatula for 20 seconds.",
    ),
    (
        "sauteed-broccoli",
        "Boil the water in a saucepan, then cook the broccoli florets in it for three minutes. \
         After 3 min switch off the pot's burner and melt butter in a frying pan. \
         Once melted, put the broccoli into the pan and saute for 20 s.",
    ),
    (
        "poached-egg",
        "Heat the water in the pot until it boils and lower the heat.\n\
         Swirl the water with a spoon.\n\
         Add the egg and boil it for 3 min.",
    ),
    (
        "sunny-side-up",
        "Put salad oil in the frying pan and heat it for half a minute.\nAdd the egg and cook it until done.",
    ),
    (
        "scrambled-egg",
        "Beat the egg with the milk in a bowl using a whisk.\n\
         Melt butter in the pan.\n\
         Pour the egg mixture into the pan and heat it until the edges are set.\n\
         Stir-fry it with the wooden spatula until soft.",
    ),
];

#[test]
fn converts_rephrasings_to_the_same_sequences() {
    let expected: std::collections::BTreeMap<String, String> = bundled_recipes()
        .into_iter()
        .map(|(name, _, functions)| (name, functions))
        .collect();
    for (name, recipe) in REPHRASINGS {
        let scene = Scene::parse(bundled::scene_text(name, "person-set").unwrap(), name).unwrap();
        assert_eq!(
            converted(recipe, Some(&scene)),
            lines(&expected[*name]),
            "{name}: {recipe}"
        );
    }
}

#[test]
fn names_every_sentence_it_cannot_map() {
    let recipe = "Melt the butter in the frying pan.\n\
                  Season generously with salt and pepper.\n\
                  Add the egg and fry it until it is done. Serve at once.";
    let out = offline::convert(recipe, None);
    let got: Vec<String> = out.calls.iter().map(|c| c.to_string()).collect();
    assert_eq!(
        got,
        [
            "pour(butter, frying-pan)",
            "heat(butter, melt)",
            "pour(egg, frying-pan)",
            "cook(egg, cooked-egg)"
        ]
    );
    let unmapped: Vec<(usize, usize, &str)> = out
        .unmapped
        .iter()
        .map(|u| (u.span.line, u.span.column, u.text.as_str()))
        .collect();
    assert_eq!(
        unmapped,
        [
            (2, 1, "Season generously with salt and pepper"),
            (3, 42, "Serve at once")
        ]
    );
    assert!(
        out.unmapped[0].reason.contains("\"season\""),
        "{}",
        out.unmapped[0]
    );
}

#[test]
fn presents_itself_as_rule_based() {
    assert_eq!(offline::NAME, "rule-based");
    assert!(offline::DESCRIPTION.contains("no language model"));
}

#[test]
fn every_call_points_at_the_recipe_line_it_came_from() {
    // Three sentences on three lines; implicit steps (the pours) belong to the sentence
    // that needed them.
    let recipe =
        std::fs::read_to_string(root().join("sessions/sauteed-broccoli/recipe.md")).unwrap();
    let out = offline::convert(&recipe, None);
    let got: Vec<(String, usize)> = out
        .calls
        .iter()
        .map(|c| (c.to_string(), c.span.line))
        .collect();
    let want = [
        ("boil(water, boiled-water)", 1),
        ("pour(broccoli, pot)", 1),
        ("boil(broccoli, three-minutes)", 1),
        ("turn-off-stove(pot)", 2),
        ("pour(butter, frying-pan)", 2),
        ("heat(butter, melt)", 2),
        ("pour(broccoli, frying-pan)", 3),
        ("stir-fry(broccoli, twenty-seconds, spatula)", 3),
    ];
    let want: Vec<(String, usize)> = want.iter().map(|(c, l)| (c.to_string(), *l)).collect();
    assert_eq!(got, want);
    // Two sentences on one line: the second one's calls start at its own column.
    let out = offline::convert("Melt butter in the pan. Fry the egg until done.", None);
    let columns: Vec<(usize, usize)> = out
        .calls
        .iter()
        .map(|c| (c.span.line, c.span.column))
        .collect();
    assert_eq!(columns, [(1, 1), (1, 1), (1, 25), (1, 25)]);
}
