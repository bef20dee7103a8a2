//! The world state as the operator reads it: facts grouped by the object they are
//! about, the groups ordered by the spot where that object is.

use std::collections::{BTreeMap, BTreeSet};

/// A group of facts about one object (or the robot, or the kitchen itself).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FactGroup {
    /// The object, `robot` or `kitchen`.
    pub subject: String,
    /// Where the object is, when the facts say so (`stove`, `in frying-pan`, `arm1`).
    pub place: Option<String>,
    /// The facts, true now or removed by the last step, in order.
    pub facts: Vec<String>,
}

fn words(fact: &str) -> Vec<&str> {
    fact.trim_start_matches('(')
        .trim_end_matches(')')
        .split_whitespace()
        .collect()
}

fn subject_of(fact: &str) -> String {
    let w = words(fact);
    match w.as_slice() {
        ["robot-at", ..] | ["arm-free", ..] | ["holding", ..] => "robot".to_string(),
        ["tap-open"] => "kitchen".to_string(),
        [_, first, ..] => first.to_string(),
        _ => "kitchen".to_string(),
    }
}

/// What keeps the kitchen in `facts` from the end condition (burners off, tap closed,
/// hands free), in the operator's words; empty when it is safe to leave.
pub(crate) fn unsafe_conditions(facts: &BTreeSet<String>) -> Vec<String> {
    unsafe_conditions_of(&crate::recipe::goals::end_condition(), facts)
}

/// What keeps each of `literals` from holding in `facts`, in words.
fn unsafe_conditions_of(
    literals: &[crate::recipe::Literal],
    facts: &BTreeSet<String>,
) -> Vec<String> {
    literals
        .iter()
        .filter(|literal| !literal.holds_in(|atom| facts.contains(&atom.to_string())))
        .map(|literal| {
            let args: Vec<&str> = literal.atom.args.iter().map(String::as_str).collect();
            match (literal.atom.predicate.as_str(), args.as_slice()) {
                ("arm-free", [arm]) => {
                    let held = facts.iter().find_map(|fact| match words(fact).as_slice() {
                        ["holding", holder, object] if holder == arm => Some(object.to_string()),
                        _ => None,
                    });
                    match held {
                        Some(object) => format!("{arm} holds {object}"),
                        None => format!("{arm} is not free"),
                    }
                }
                ("stove-on", [vessel]) => format!("the burner under the {vessel} is on"),
                ("tap-open", []) => "the tap is open".to_string(),
                _ => format!("{literal} does not hold"),
            }
        })
        .collect()
}

/// One part of the end condition as the operator checks it, e.g. "burners off", and
/// what keeps it from holding (empty when it holds).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct EndCheck {
    pub label: String,
    pub failing: Vec<String>,
}

impl EndCheck {
    /// True when this part of the end condition holds.
    pub fn holds(&self) -> bool {
        self.failing.is_empty()
    }
}

/// The end condition in the parts an operator checks (burners off, tap closed, hands
/// free), in that order, each with what keeps it from holding in `facts`.
pub(crate) fn end_checks(facts: &BTreeSet<String>) -> Vec<EndCheck> {
    let mut checks: Vec<EndCheck> = Vec::new();
    for literal in crate::recipe::goals::end_condition() {
        let label = match literal.atom.predicate.as_str() {
            "stove-on" => "burners off".to_string(),
            "tap-open" => "tap closed".to_string(),
            "arm-free" => "hands free".to_string(),
            _ => literal.to_string(),
        };
        let failing = unsafe_conditions_of(std::slice::from_ref(&literal), facts);
        match checks.iter_mut().find(|c| c.label == label) {
            Some(check) => check.failing.extend(failing),
            None => checks.push(EndCheck { label, failing }),
        }
    }
    let order = |c: &EndCheck| match c.label.as_str() {
        "burners off" => 0,
        "tap closed" => 1,
        "hands free" => 2,
        _ => 3,
    };
    checks.sort_by_key(order);
    checks
}

/// Groups facts by subject; `removed` facts are listed in their group too, so a
/// vanished fact shows where it was. Groups of objects at a spot come first, by spot.
pub(crate) fn group_facts(facts: &BTreeSet<String>, removed: &BTreeSet<String>) -> Vec<FactGroup> {
    let mut places: BTreeMap<String, String> = BTreeMap::new();
    for fact in facts {
        match words(fact).as_slice() {
            ["at", object, spot] => {
                places.insert(object.to_string(), spot.to_string());
            }
            ["in", object, vessel] => {
                places.insert(object.to_string(), format!("in {vessel}"));
            }
            ["holding", arm, object] => {
                places.insert(object.to_string(), format!("held by {arm}"));
            }
            ["robot-at", spot] => {
                places.insert("robot".to_string(), spot.to_string());
            }
            _ => {}
        }
    }
    let mut groups: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for fact in facts.iter().chain(removed.iter()) {
        groups
            .entry(subject_of(fact))
            .or_default()
            .push(fact.clone());
    }
    let spot_of = |subject: &str| -> String {
        // Follow `in vessel` to the vessel's spot, so contents sit next to their vessel.
        let mut place = places.get(subject).cloned().unwrap_or_default();
        for _ in 0..4 {
            match place.strip_prefix("in ") {
                Some(vessel) => place = places.get(vessel).cloned().unwrap_or_default(),
                None => break,
            }
        }
        place
    };
    let mut out: Vec<FactGroup> = groups
        .into_iter()
        .map(|(subject, mut facts)| {
            facts.sort();
            FactGroup {
                place: places.get(&subject).cloned(),
                subject,
                facts,
            }
        })
        .collect();
    out.sort_by_key(|g| {
        let rank = match g.subject.as_str() {
            "robot" => 0,
            "kitchen" => 2,
            _ => 1,
        };
        let spot = spot_of(&g.subject);
        (rank, spot.is_empty(), spot, g.subject.clone())
    });
    out
}

/// The facts true now, in the order the world pane lists them.
pub(crate) fn display_order(facts: &BTreeSet<String>) -> Vec<String> {
    group_facts(facts, &BTreeSet::new())
        .into_iter()
        .flat_map(|g| g.facts)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsafe_conditions_name_what_keeps_the_kitchen_from_its_end() {
        let facts: BTreeSet<String> = [
            "(arm-free arm2)",
            "(holding arm1 small-bowl)",
            "(stove-on frying-pan)",
            "(tap-open)",
        ]
        .iter()
        .map(ToString::to_string)
        .collect();
        assert_eq!(
            unsafe_conditions(&facts),
            [
                "arm1 holds small-bowl",
                "the burner under the frying-pan is on",
                "the tap is open"
            ]
        );
        let safe: BTreeSet<String> = ["(arm-free arm1)", "(arm-free arm2)"]
            .iter()
            .map(ToString::to_string)
            .collect();
        assert!(unsafe_conditions(&safe).is_empty());
    }

    fn set(facts: &[&str]) -> BTreeSet<String> {
        facts.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn facts_group_by_object_and_contents_sit_by_their_vessel() {
        let facts = set(&[
            "(robot-at stove)",
            "(arm-free arm1)",
            "(at frying-pan stove)",
            "(in butter frying-pan)",
            "(at egg-bowl kitchen)",
            "(stove-on frying-pan)",
            "(tap-open)",
        ]);
        let groups = group_facts(&facts, &set(&["(at butter kitchen)"]));
        let subjects: Vec<&str> = groups.iter().map(|g| g.subject.as_str()).collect();
        assert_eq!(
            subjects,
            ["robot", "egg-bowl", "butter", "frying-pan", "kitchen"]
        );
        let pan = groups.iter().find(|g| g.subject == "frying-pan").unwrap();
        assert_eq!(
            pan.facts,
            ["(at frying-pan stove)", "(stove-on frying-pan)"]
        );
        let butter = groups.iter().find(|g| g.subject == "butter").unwrap();
        assert_eq!(butter.place.as_deref(), Some("in frying-pan"));
        assert!(butter.facts.contains(&"(at butter kitchen)".to_string()));
        assert_eq!(display_order(&facts).len(), facts.len());
    }
}
