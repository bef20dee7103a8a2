//! What a clause names: its ingredients, vessels and tools, resolved against the kitchen and the last mentions.

use crate::recipe::clause::{Frame, Mention, Slot};
use crate::recipe::function::Kind;
use crate::recipe::scene::BURNER_VESSELS;

use super::{Problem, Reader, is_burner_vessel, verb_word};

impl Reader<'_> {
    /// The ingredients named in `slot`; "it"/"them" stand for the last mentioned.
    pub(super) fn ingredients_in(&self, frame: &Frame, slot: Slot) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for mention in frame.in_slot(slot) {
            match mention {
                Mention::Object { name, kind, .. }
                    if matches!(kind, Kind::Ingredient | Kind::Mixture) =>
                {
                    let _ = kind;
                    if !out.contains(name) {
                        out.push(name.clone());
                    }
                }
                Mention::Pronoun { plural, .. } => {
                    let group = if *plural && self.last_group.len() > 1 {
                        self.last_group.clone()
                    } else {
                        self.last_ingredient.iter().cloned().collect()
                    };
                    for name in group {
                        if !out.contains(&name) {
                            out.push(name);
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The vessels named in `slot`; with `pronoun_is_vessel`, "it" is the last vessel.
    pub(super) fn vessels_in(
        &self,
        frame: &Frame,
        slot: Slot,
        pronoun_is_vessel: bool,
    ) -> Vec<String> {
        let mut out = Vec::new();
        for mention in frame.in_slot(slot) {
            match mention {
                Mention::Object { name, kind, .. } if *kind == Kind::Vessel => {
                    out.push(name.clone())
                }
                Mention::Pronoun { .. } if pronoun_is_vessel => {
                    out.extend(self.last_vessel.clone())
                }
                _ => {}
            }
        }
        out
    }

    pub(super) fn tools_in(&self, frame: &Frame) -> Vec<String> {
        frame
            .mentions
            .iter()
            .filter_map(|(_, m)| match m {
                Mention::Object { name, kind, .. } if *kind == Kind::Tool => Some(name.clone()),
                _ => None,
            })
            .collect()
    }

    /// The ingredients a clause acts on: those named, else the last mentioned one.
    pub(super) fn patients(&self, frame: &Frame) -> Vec<String> {
        let named = self.ingredients_in(frame, Slot::Object);
        if !named.is_empty() {
            return named;
        }
        self.last_ingredient.iter().cloned().collect()
    }

    pub(super) fn need_patients(&self, frame: &Frame) -> Result<Vec<String>, Problem> {
        let patients = self.patients(frame);
        if patients.is_empty() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` names no ingredient and none came before; name it ({})",
                    verb_word(frame),
                    self.kitchen_has(Kind::Ingredient)
                ),
            ));
        }
        Ok(patients)
    }

    pub(super) fn problem(&self, frame: &Frame, reason: String) -> Problem {
        Problem {
            span: frame.verb.as_ref().map_or(frame.span, |v| v.span),
            reason,
        }
    }

    /// The vessel a clause heats in: named, else where the ingredient is (on a burner),
    /// else the last vessel on a burner, else `default`.
    pub(super) fn heating_vessel(
        &self,
        frame: &Frame,
        ingredient: &str,
        default: &str,
    ) -> Result<String, Problem> {
        if let Some(vessel) = self.vessels_in(frame, Slot::Into, true).first() {
            if !is_burner_vessel(vessel) {
                return Err(self.problem(
                    frame,
                    format!(
                        "the {vessel} has no burner under it: heating happens in the {}",
                        BURNER_VESSELS.join(" or the ")
                    ),
                ));
            }
            return Ok(vessel.clone());
        }
        if let Some(vessel) = self
            .location
            .get(ingredient)
            .filter(|v| is_burner_vessel(v))
        {
            return Ok(vessel.clone());
        }
        if let Some(vessel) = self.last_vessel.as_ref().filter(|v| is_burner_vessel(v)) {
            return Ok(vessel.clone());
        }
        Ok(default.to_string())
    }
}
