//! The bundled recipes: every annotated sequence reads cleanly against both of its
//! scenes, and its goals are the design's.

use std::path::PathBuf;

use souschef::recipe::bundled::{self, RECIPES, SCENE_NAMES};
use souschef::recipe::{Scene, compile_goals, parse_sequence};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The annotated sequence file of a bundled recipe.
fn functions_file(recipe: &str) -> PathBuf {
    let example = root()
        .join("prompts/examples")
        .join(format!("{recipe}.functions"));
    if example.exists() {
        example
    } else {
        root().join("sessions").join(recipe).join("functions.txt")
    }
}

#[test]
fn every_recipe_reads_against_both_scenes() {
    for recipe in RECIPES {
        let path = functions_file(recipe);
        let text = std::fs::read_to_string(&path).unwrap();
        for scene_name in SCENE_NAMES {
            let scene =
                Scene::parse(bundled::scene_text(recipe, scene_name).unwrap(), "s").unwrap();
            let seq = parse_sequence(&text, &path.display().to_string(), Some(&scene))
                .unwrap_or_else(|e| panic!("{recipe} {scene_name}: {e:?}"));
            assert!(seq.notes.is_empty(), "{recipe}: {:?}", seq.notes);
            assert!(
                seq.new_objects.is_empty(),
                "{recipe}/{scene_name}: the scene should declare {:?}",
                seq.new_objects
            );
            let steps = compile_goals(&seq);
            assert_eq!(steps.len(), seq.calls.len() + 1);
        }
    }
}

#[test]
fn recipe_texts_are_short_lines_next_to_their_sequences() {
    for recipe in RECIPES {
        let functions = functions_file(recipe);
        let text_file = if functions.extension().is_some_and(|e| e == "functions") {
            functions.with_extension("md")
        } else {
            functions.with_file_name("recipe.md")
        };
        let text = std::fs::read_to_string(&text_file).unwrap();
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        assert!(
            (2..=4).contains(&lines.len()),
            "{recipe}: {} lines",
            lines.len()
        );
        assert!(
            lines.iter().all(|l| l.len() < 100),
            "{recipe}: a line is too long"
        );
    }
}

#[test]
fn poached_egg_goals_match_the_design() {
    let text = std::fs::read_to_string(functions_file("poached-egg")).unwrap();
    let seq = parse_sequence(&text, "poached-egg.functions", None).unwrap();
    let steps = compile_goals(&seq);
    let goal: Vec<String> = steps[1].literals().map(|l| l.to_string()).collect();
    assert_eq!(
        goal,
        ["(heat-level pot low)", "(arm-free arm1)", "(arm-free arm2)"]
    );
    assert_eq!(steps.last().unwrap().kind.to_string(), "end");
}
