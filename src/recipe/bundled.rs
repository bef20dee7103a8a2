//! The kitchen domain and the scenes shipped with souschef, embedded in the binary so
//! that they work from any working directory (a path given by the operator overrides
//! them).

/// The kitchen domain (`pddl/kitchen/domain.pddl`).
pub const DOMAIN: &str = include_str!("../../pddl/kitchen/domain.pddl");

/// The names of the bundled scenes.
pub const SCENE_NAMES: [&str; 2] = ["person-set", "all-in-kitchen"];

/// The bundled recipes that have scenes.
pub const RECIPES: [&str; 5] = [
    "sunny-side-up",
    "poached-egg",
    "scrambled-egg",
    "butter-sunny-side-up",
    "sauteed-broccoli",
];

macro_rules! scene_files {
    ($($recipe:literal),*) => {
        &[$(
            ($recipe, "person-set", include_str!(concat!("../../pddl/kitchen/scenes/", $recipe, ".person-set.pddl"))),
            ($recipe, "all-in-kitchen", include_str!(concat!("../../pddl/kitchen/scenes/", $recipe, ".all-in-kitchen.pddl"))),
        )*]
    };
}

const SCENES: &[(&str, &str, &str)] = scene_files!(
    "sunny-side-up",
    "poached-egg",
    "scrambled-egg",
    "butter-sunny-side-up",
    "sauteed-broccoli"
);

/// The text of the bundled scene `scene` for `recipe`, e.g. (`poached-egg`,
/// `all-in-kitchen`); the file is `pddl/kitchen/scenes/RECIPE.SCENE.pddl`.
pub fn scene_text(recipe: &str, scene: &str) -> Option<&'static str> {
    SCENES
        .iter()
        .find(|(r, s, _)| *r == recipe && *s == scene)
        .map(|(_, _, text)| *text)
}

/// The file name a bundled scene has in `pddl/kitchen/scenes/`.
pub fn scene_file_name(recipe: &str, scene: &str) -> String {
    format!("{recipe}.{scene}.pddl")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recipe::Scene;

    #[test]
    fn every_bundled_scene_parses() {
        for recipe in RECIPES {
            for scene in SCENE_NAMES {
                let text = scene_text(recipe, scene).unwrap();
                let parsed = Scene::parse(text, &scene_file_name(recipe, scene)).unwrap();
                assert_eq!(parsed.name, format!("{recipe}-{scene}"));
                assert!(
                    parsed
                        .init
                        .iter()
                        .any(|a| a.to_string() == "(robot-at stove)")
                );
            }
        }
        assert!(scene_text("omelette", "person-set").is_none());
    }
}
