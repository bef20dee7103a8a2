//! What a new session is made of: a scene written into the session directory (copied
//! from a bundled scene or a file, or written from the recipe's cooking functions when
//! no scene fits), and the bundled probes for the food states the recipe waits on, so
//! that the directory opens and cooks wherever it is moved.

use std::collections::{BTreeMap, BTreeSet};

use crate::recipe::function::{CookingFunction, Kind};
use crate::recipe::scene::constant_kind;
use crate::recipe::sequence::FunctionCall;
use crate::recipe::{Atom, Scene, offline};

/// The file name of the scene inside a new session.
pub const SCENE_FILE: &str = "scene.pddl";

/// A probe shipped with souschef: the file text and what it recognises.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BundledProbe {
    /// The file name (`melted-butter.json`), also the name it gets in `probes/`.
    pub file: &'static str,
    /// The probe file's text.
    pub text: &'static str,
    /// The state it was trained on (`melted-butter`).
    pub state: &'static str,
    /// Whose state it is.
    pub ingredient: &'static str,
    /// The vessel whose camera it watches.
    pub vessel: &'static str,
}

/// The probes of the bundled sessions, trained on the simulated kitchen's cameras.
pub(crate) const BUNDLED_PROBES: [BundledProbe; 3] = [
    BundledProbe {
        file: "melted-butter.json",
        text: include_str!("../../sessions/butter-sunny-side-up/probes/melted-butter.json"),
        state: "melted-butter",
        ingredient: "butter",
        vessel: "frying-pan",
    },
    BundledProbe {
        file: "cooked-egg.json",
        text: include_str!("../../sessions/butter-sunny-side-up/probes/cooked-egg.json"),
        state: "cooked-egg",
        ingredient: "egg",
        vessel: "frying-pan",
    },
    BundledProbe {
        file: "boiled-water.json",
        text: include_str!("../../sessions/sauteed-broccoli/probes/boiled-water.json"),
        state: "boiled-water",
        ingredient: "water",
        vessel: "pot",
    },
];

/// A food state a recipe waits on: the function that waits, whose state it is, and the
/// vessel it happens in (whose camera would watch it).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct WaitedState {
    /// The state as the functions name it (`melt`).
    pub state: String,
    /// The ingredient.
    pub ingredient: String,
    /// The vessel, when the functions say where the ingredient is.
    pub vessel: Option<String>,
}

/// The food states `calls` wait on, in order, each once.
pub fn waited_states(calls: &[FunctionCall]) -> Vec<WaitedState> {
    // Where each ingredient is, as far as the functions say.
    let mut location: BTreeMap<String, String> = BTreeMap::new();
    let mut out: Vec<WaitedState> = Vec::new();
    for call in calls {
        let (ingredient, state, vessel) = match call.function {
            CookingFunction::Pour => {
                location.insert(call.arg(0).to_string(), call.arg(1).to_string());
                continue;
            }
            CookingFunction::Mix => {
                location.insert(call.arg(2).to_string(), call.arg(3).to_string());
                continue;
            }
            CookingFunction::Cook => (call.arg(0), call.arg(1), Some("frying-pan".to_string())),
            CookingFunction::Boil => (call.arg(0), call.arg(1), Some("pot".to_string())),
            CookingFunction::Heat | CookingFunction::Stir | CookingFunction::StirFry => {
                (call.arg(0), call.arg(1), location.get(call.arg(0)).cloned())
            }
            _ => continue,
        };
        let waited = WaitedState {
            state: state.to_string(),
            ingredient: ingredient.to_string(),
            vessel,
        };
        if !out.contains(&waited) {
            out.push(waited);
        }
    }
    out
}

/// The words of a state name that say what happens, without the ingredient's own words
/// and word endings: `melted-butter` of butter and `melt` both give {`melt`}.
fn state_words(state: &str, ingredient: &str) -> BTreeSet<String> {
    let own: BTreeSet<&str> = ingredient.split('-').collect();
    state
        .split('-')
        .filter(|w| !w.is_empty() && !own.contains(w))
        .map(|word| {
            for ending in ["ing", "ed"] {
                if let Some(stem) = word.strip_suffix(ending)
                    && stem.len() >= 3
                {
                    return stem.to_string();
                }
            }
            word.to_string()
        })
        .collect()
}

/// The bundled probe that recognises `waited`, if one does: same ingredient, same
/// vessel's camera, and a state name that says the same change.
pub fn bundled_probe_for(waited: &WaitedState) -> Option<&'static BundledProbe> {
    BUNDLED_PROBES.iter().find(|probe| {
        let words = state_words(&waited.state, &waited.ingredient);
        probe.ingredient == waited.ingredient
            && waited.vessel.as_deref() == Some(probe.vessel)
            && !words.is_empty()
            && words == state_words(probe.state, probe.ingredient)
    })
}

/// A scene written from a recipe.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenScene {
    /// The scene file's text, with comments that say how it was made.
    pub text: String,
    /// The scene.
    pub scene: Scene,
    /// Sentences of the recipe the offline converter could not read (their objects may
    /// be missing from the scene).
    pub unmapped: Vec<String>,
}

/// Why no scene could be written from a recipe.
#[derive(Debug, thiserror::Error)]
pub enum SceneFromRecipeError {
    /// The converter found no cooking function, so nothing says what the kitchen needs.
    #[error(
        "no cooking function found in the recipe, so nothing says what the kitchen needs{}",
        unmapped_list(.unmapped)
    )]
    NoFunctions {
        /// What the converter said about each sentence.
        unmapped: Vec<String>,
    },
}

fn unmapped_list(unmapped: &[String]) -> String {
    if unmapped.is_empty() {
        String::new()
    } else {
        format!(": {}", unmapped.join("; "))
    }
}

/// Writes the `all-in-kitchen` scene of a recipe that has no scene of its own: every
/// object its cooking functions name stands on the worktop (the `kitchen` spot) and the
/// robot fetches it. Of the two kinds of scene this one assumes nothing about what the
/// operator set out by the stove, so it fits any recipe; plans are longer for it.
pub fn scene_from_recipe(name: &str, recipe: &str) -> Result<WrittenScene, SceneFromRecipeError> {
    let conversion = offline::convert(recipe, None);
    let unmapped: Vec<String> = conversion
        .unmapped
        .iter()
        .map(ToString::to_string)
        .collect();
    if conversion.calls.is_empty() {
        return Err(SceneFromRecipeError::NoFunctions { unmapped });
    }
    let mut scene = Scene::new(&format!("{name}-all-in-kitchen"));
    let mut placed: Vec<String> = Vec::new();
    let mut mixtures: BTreeSet<String> = BTreeSet::new();
    let mut uses_water = false;
    for call in &conversion.calls {
        for (index, param) in call.function.params().iter().enumerate() {
            let arg = call.arg(index);
            if arg.is_empty() {
                continue;
            }
            if arg == "water" {
                uses_water = true;
            }
            let kind = match param.kind {
                Kind::Mixture => {
                    mixtures.insert(arg.to_string());
                    Kind::Mixture
                }
                Kind::Ingredient if mixtures.contains(arg) => Kind::Mixture,
                other => other,
            };
            if constant_kind(arg).is_none() {
                scene.add_object(arg, kind);
            }
            let stands = matches!(kind, Kind::Ingredient | Kind::Vessel | Kind::Tool);
            if stands && arg != "water" && !placed.iter().any(|p| p == arg) {
                placed.push(arg.to_string());
            }
        }
    }
    let mut init = vec![
        Atom::new("robot-at", &["stove"]),
        Atom::new("arm-free", &["arm1"]),
        Atom::new("arm-free", &["arm2"]),
        Atom::new("has-burner", &["pot"]),
        Atom::new("has-burner", &["frying-pan"]),
    ];
    if uses_water {
        init.push(Atom::new("at", &["measuring-cup", "kitchen"]));
    }
    for object in &placed {
        init.push(Atom::new("at", &[object, "kitchen"]));
    }
    scene.init = init;
    let header = format!(
        "; Scene `all-in-kitchen` for the recipe `{name}`, written by `souschef session new`\n\
         ; from the recipe's cooking functions, because no bundled scene is written for it.\n\
         ; Everything the recipe names stands on the worktop (the kitchen spot) and the robot\n\
         ; fetches it, so the scene assumes nothing about what was set out by the stove. Each\n\
         ; ingredient stands in its own container, which the robot holds to pour it; water\n\
         ; comes from the tap in the measuring cup. The robot starts at the stove with both\n\
         ; arms free, the tap closed and both burners off; the cooktop has a burner under the\n\
         ; pot and one under the frying pan (has-burner). Edit this file to describe the\n\
         ; kitchen as it is.\n"
    );
    let text = format!("{header}{}", scene.to_problem(&scene.name, &[]));
    Ok(WrittenScene {
        text,
        scene,
        unmapped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recipe::parse_sequence;

    fn calls(text: &str) -> Vec<FunctionCall> {
        parse_sequence(text, "f", None).unwrap().calls
    }

    #[test]
    fn bundled_probes_match_the_states_they_know_and_no_others() {
        let states = waited_states(&calls(
            "pour(butter, frying-pan)\nheat(butter, melt)\npour(egg, frying-pan)\n\
             cook(egg, cooked-egg)\nboil(water, boiled-water)\nheat(butter, thirty-seconds)\n\
             pour(milk, pot)\nheat(milk, melt)\n",
        ));
        let matched: Vec<(String, Option<&str>)> = states
            .iter()
            .map(|w| (w.state.clone(), bundled_probe_for(w).map(|p| p.file)))
            .collect();
        assert_eq!(
            matched,
            [
                ("melt".to_string(), Some("melted-butter.json")),
                ("cooked-egg".to_string(), Some("cooked-egg.json")),
                ("boiled-water".to_string(), Some("boiled-water.json")),
                // A duration is no food state; milk is not butter.
                ("thirty-seconds".to_string(), None),
                ("melt".to_string(), None),
            ]
        );
        // Butter melting in the pot is not what the frying pan's camera was trained on.
        let in_pot = waited_states(&calls("pour(butter, pot)\nheat(butter, melted)\n"));
        assert_eq!(bundled_probe_for(&in_pot[0]), None);
        let boiling = waited_states(&calls("boil(water, boiling)\n"));
        assert_eq!(
            bundled_probe_for(&boiling[0]).map(|p| p.file),
            Some("boiled-water.json")
        );
    }

    #[test]
    fn every_bundled_probe_says_what_its_catalogue_entry_says() {
        for probe in BUNDLED_PROBES {
            let value: serde_json::Value = serde_json::from_str(probe.text).unwrap();
            assert_eq!(value["state"], probe.state, "{}", probe.file);
            assert_eq!(value["ingredient"], probe.ingredient, "{}", probe.file);
            assert_eq!(value["vessel"], probe.vessel, "{}", probe.file);
        }
    }

    #[test]
    fn a_scene_written_from_a_recipe_holds_what_its_functions_name() {
        let written = scene_from_recipe(
            "broccoli-in-butter",
            "Melt the butter in the frying pan.\n\
             Add the broccoli and stir-fry it with the spatula until tender.\n",
        )
        .unwrap();
        let reread = Scene::parse(&written.text, SCENE_FILE).unwrap();
        assert_eq!(reread, written.scene);
        for (object, kind) in [
            ("butter", Kind::Ingredient),
            ("broccoli", Kind::Ingredient),
            ("spatula", Kind::Tool),
        ] {
            assert_eq!(reread.kind_of(object), Some(kind), "{object}");
            let at = Atom::new("at", &[object, "kitchen"]);
            assert!(reread.init.contains(&at), "{at} in {:?}", reread.init);
        }
        assert!(
            reread
                .init
                .contains(&Atom::new("at", &["frying-pan", "kitchen"]))
        );
        let at_stove = |a: &Atom| a.predicate == "at" && a.args[1] == "stove";
        assert!(!reread.init.iter().any(at_stove), "{:?}", reread.init);
        let err = scene_from_recipe("x", "Sing a song.\n").unwrap_err();
        assert!(err.to_string().contains("no cooking function"), "{err}");
    }
}
