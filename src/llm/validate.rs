//! Judging a reply: the sequence reader's checks (function names with did-you-mean,
//! arity, argument kinds against the scene), whether each step's goal can be reached at
//! all from the scene (relaxed reachability in the kitchen domain, with the planner's
//! explanation), and warnings on patterns that parse but are likely wrong.

use std::collections::{BTreeMap, BTreeSet};

use crate::pddl;
use crate::recipe::function::{CookingFunction, Kind};
use crate::recipe::goals::function_goal;
use crate::recipe::sequence::{FunctionCall, NoteKind, analyse_sequence};
use crate::recipe::{Scene, bundled, compile};

use super::convert::{Checked, Validator};

/// Checks replies against a scene (or only the catalogue without one).
#[derive(Debug, Clone)]
pub(crate) struct SceneValidator {
    scene: Option<Scene>,
    source: String,
}

impl SceneValidator {
    /// A validator for `scene`; `source` prefixes positions in the messages (`reply`).
    pub fn new(scene: Option<Scene>, source: &str) -> Self {
        SceneValidator {
            scene,
            source: source.to_string(),
        }
    }
}

impl Validator for SceneValidator {
    fn check(&self, reply: &str) -> Checked {
        let report = analyse_sequence(reply, &self.source, self.scene.as_ref());
        let calls = &report.sequence.calls;
        let mut errors: Vec<String> = report.errors.iter().map(|e| e.to_string()).collect();
        let mut warnings: Vec<String> = report
            .sequence
            .notes
            .iter()
            .filter(|n| n.kind != NoteKind::Fence)
            .map(|n| format!("{}:{n}", self.source))
            .collect();
        warnings.extend(suspicious_patterns(calls, self.scene.as_ref()));
        if errors.is_empty()
            && let Some(scene) = &self.scene
        {
            let burners: Vec<String> = scene
                .burner_problems(calls)
                .into_iter()
                .map(|(span, message)| format!("{}:{span}: {message}", self.source))
                .collect();
            if burners.is_empty() {
                let extended = report.sequence.extend_scene(scene);
                errors.extend(unreachable_steps(calls, &extended));
            } else {
                errors.extend(burners);
            }
        }
        Checked {
            functions: calls.iter().map(|c| c.to_string()).collect(),
            errors,
            warnings,
        }
    }
}

/// Warnings for calls that parse but contradict what the earlier calls set up: `cook`
/// (frying pan only) of something in the pot, `boil` (pot only) of something in the
/// pan, and heating something that was never put into a vessel.
pub(crate) fn suspicious_patterns(calls: &[FunctionCall], scene: Option<&Scene>) -> Vec<String> {
    let mut location: BTreeMap<String, String> = BTreeMap::new();
    if let Some(scene) = scene {
        for atom in &scene.init {
            if atom.predicate == "in" && atom.args.len() == 2 {
                location.insert(atom.args[0].clone(), atom.args[1].clone());
            }
        }
    }
    let mut warnings = Vec::new();
    for (index, call) in calls.iter().enumerate() {
        let step = index + 1;
        let what = call.arg(0);
        let inside = location.get(what).map(String::as_str);
        match call.function {
            CookingFunction::Pour => {
                location.insert(what.to_string(), call.arg(1).to_string());
            }
            CookingFunction::Mix => {
                location.insert(call.arg(2).to_string(), call.arg(3).to_string());
            }
            CookingFunction::Cook if inside == Some("pot") => warnings.push(format!(
                "step {step} `{call}`: {what} is in the pot, but `cook` works in the frying \
                 pan; boiling in the pot is `boil`"
            )),
            CookingFunction::Boil if inside == Some("frying-pan") => warnings.push(format!(
                "step {step} `{call}`: {what} is in the frying pan, but `boil` works in the pot"
            )),
            CookingFunction::Heat
            | CookingFunction::Cook
            | CookingFunction::Boil
            | CookingFunction::StirFry
                if inside.is_none() && what != "water" =>
            {
                warnings.push(format!(
                    "step {step} `{call}`: {what} was never put into a vessel (a `pour` \
                     before it is missing?)"
                ));
            }
            _ => {}
        }
        if let Some(kind) = scene.and_then(|s| s.kind_of(call.arg(2)))
            && matches!(
                call.function,
                CookingFunction::Stir | CookingFunction::StirFry
            )
            && kind == Kind::Vessel
        {
            warnings.push(format!("step {step} `{call}`: the tool is a vessel"));
        }
    }
    warnings
}

/// Errors for steps whose goal cannot be reached from the scene even with every action
/// of the kitchen domain, each with what blocks it.
pub(crate) fn unreachable_steps(calls: &[FunctionCall], scene: &Scene) -> Vec<String> {
    let mut goal_of_step: Vec<(usize, crate::recipe::Literal)> = Vec::new();
    for (index, call) in calls.iter().enumerate() {
        for literal in function_goal(call) {
            if literal.positive {
                goal_of_step.push((index, literal));
            }
        }
    }
    if goal_of_step.is_empty() {
        return Vec::new();
    }
    let goal: Vec<crate::recipe::Literal> = goal_of_step.iter().map(|(_, l)| l.clone()).collect();
    let state: BTreeSet<_> = scene.init.iter().cloned().collect();
    let text = compile::problem_text("reachability", scene, &state, &goal);
    let parsed = pddl::parse_domain(bundled::DOMAIN, "kitchen/domain.pddl").and_then(|domain| {
        pddl::parse_problem(&text, "reachability").map(|problem| (domain, problem))
    });
    let (domain, problem) = match parsed {
        Ok(pair) => pair,
        Err(diagnostics) => {
            return vec![format!(
                "the steps could not be checked against the kitchen domain: {diagnostics}"
            )];
        }
    };
    let unreachable = match pddl::explain_unreachable(&domain, &problem) {
        Ok(unreachable) => unreachable,
        Err(err) => {
            return vec![format!(
                "the steps could not be checked against the kitchen domain: {err}"
            )];
        }
    };
    let mut errors = Vec::new();
    for missing in unreachable {
        let atom = missing.goal.to_string();
        let steps: Vec<usize> = goal_of_step
            .iter()
            .filter(|(_, l)| l.atom.to_string() == atom)
            .map(|(i, _)| *i)
            .collect();
        let blocked: Vec<String> = missing
            .achievers
            .iter()
            .map(|a| {
                if a.blocked.is_empty() {
                    format!("{} (its preconditions never hold together)", a.action)
                } else {
                    format!("{} needs {}", a.action, a.blocked.join(", "))
                }
            })
            .collect();
        let why = if blocked.is_empty() {
            "no action of the kitchen can make it true".to_string()
        } else {
            blocked.join("; ")
        };
        for index in steps {
            errors.push(format!(
                "step {} `{}`: its goal {atom} cannot be reached from the scene: {why}",
                index + 1,
                calls[index]
            ));
        }
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(recipe: &str) -> Scene {
        Scene::parse(bundled::scene_text(recipe, "person-set").unwrap(), recipe).unwrap()
    }

    #[test]
    fn the_annotated_sequence_validates() {
        let validator = SceneValidator::new(Some(scene("sauteed-broccoli")), "reply");
        let text = "boil(water, boiled-water)\npour(broccoli, pot)\nboil(broccoli, three-minutes)\n\
                    turn-off-stove(pot)\npour(butter, frying-pan)\nheat(butter, melt)\n\
                    pour(broccoli, frying-pan)\nstir-fry(broccoli, twenty-seconds, spatula)\n";
        let checked = validator.check(text);
        assert_eq!(checked.errors, Vec::<String>::new());
        assert_eq!(checked.warnings, Vec::<String>::new());
        assert_eq!(checked.functions.len(), 8);
    }

    #[test]
    fn the_papers_faults_are_caught() {
        let validator = SceneValidator::new(Some(scene("sauteed-broccoli")), "reply");
        let checked = validator.check(
            "Here is the sequence:\n```\nboil(water, boiled-water)\npour(broccoli, pot)\n\
             cook(broccoli, three-minutes)\nstir-fry(broccoli, twenty-seconds, pan)\n```\n",
        );
        assert!(
            checked.errors.iter().any(|e| e.contains("`pan`")),
            "{:?}",
            checked.errors
        );
        assert!(
            checked
                .warnings
                .iter()
                .any(|w| w.contains("is in the pot, but `cook`")),
            "{:?}",
            checked.warnings
        );
        assert!(
            checked
                .warnings
                .iter()
                .any(|w| w.contains("Here is the sequence"))
        );
    }

    #[test]
    fn an_unreachable_goal_is_explained() {
        // The poached-egg scene has no frying pan on the stove: nothing can stand there.
        let mut scene = scene("poached-egg");
        scene
            .init
            .retain(|a| !(a.predicate == "at" && a.args.first().is_some_and(|o| o == "spoon")));
        let validator = SceneValidator::new(Some(scene), "reply");
        let checked = validator.check("stir(water, vortexed-water, spoon)\n");
        assert!(
            checked
                .errors
                .iter()
                .any(|e| e.contains("step 1") && e.contains("cannot be reached")),
            "{:?}",
            checked.errors
        );
    }
}
