//! The calls the reader emits and the kitchen it keeps track of while it reads.

use crate::recipe::clause::Frame;
use crate::recipe::function::{CookingFunction, Kind};

use super::{Pending, Reader, is_burner_vessel};

impl Reader<'_> {
    pub(super) fn emit(&mut self, function: CookingFunction, args: &[&str]) {
        self.calls.push(Pending {
            function,
            args: args.iter().map(|a| a.to_string()).collect(),
            span: self.span,
            text: self.text.clone(),
        });
    }

    /// A vessel's burner is now known to be the one used: stove calls waiting for a
    /// vessel take it.
    pub(super) fn burner_known(&mut self, vessel: &str) {
        if !is_burner_vessel(vessel) {
            return;
        }
        let mut lit = false;
        for call in &mut self.calls {
            if let Some(last) = call.args.last_mut()
                && last.is_empty()
            {
                *last = vessel.to_string();
                lit = call.function != CookingFunction::TurnOffStove;
            }
        }
        if lit {
            self.lit.insert(vessel.to_string());
        }
    }

    /// Pours `ingredient` into `vessel` unless it is there; water is fetched by the
    /// planner, never poured unless the recipe says so.
    pub(super) fn ensure_in(&mut self, ingredient: &str, vessel: &str) {
        if self.location.get(ingredient).is_some_and(|v| v == vessel) {
            return;
        }
        if ingredient == "water" && !self.location.contains_key(ingredient) {
            self.location
                .insert(ingredient.to_string(), vessel.to_string());
            return;
        }
        self.emit(CookingFunction::Pour, &[ingredient, vessel]);
        self.put_into(ingredient, vessel);
    }

    pub(super) fn put_into(&mut self, ingredient: &str, vessel: &str) {
        self.location
            .insert(ingredient.to_string(), vessel.to_string());
        self.heated.remove(ingredient);
        self.burner_known(vessel);
    }

    /// The heat named in passing, as a `set-stove` of `vessel`.
    pub(super) fn apply_level(&mut self, frame: &Frame, vessel: &str) {
        if let Some(level) = frame.level
            && is_burner_vessel(vessel)
        {
            self.emit(CookingFunction::SetStove, &[level.name(), vessel]);
            self.lit.insert(vessel.to_string());
            self.last_hot = Some(vessel.to_string());
        }
    }

    pub(super) fn heated_in(&mut self, ingredient: &str, vessel: &str) {
        self.heated.insert(ingredient.to_string());
        self.lit.insert(vessel.to_string());
        self.last_hot = Some(vessel.to_string());
        self.last_vessel = Some(vessel.to_string());
        self.set_last(ingredient);
        self.burner_known(vessel);
    }

    pub(super) fn set_last(&mut self, ingredient: &str) {
        self.last_ingredient = Some(ingredient.to_string());
        self.last_group = vec![ingredient.to_string()];
    }

    /// The state a clause ends in: its duration, "to the boil", the words after
    /// "until", else `default`.
    pub(super) fn state(
        &self,
        frame: &Frame,
        ingredient: &str,
        default: Option<String>,
    ) -> Option<String> {
        if let Some(duration) = &frame.duration {
            return Some(duration.clone());
        }
        if frame.to_the_boil {
            return Some(format!("boiled-{ingredient}"));
        }
        if let Some(until) = &frame.until {
            let words: Vec<&str> = until
                .iter()
                .map(String::as_str)
                .filter(|w| {
                    self.nouns
                        .at(&[w], 0)
                        .is_none_or(|(name, _, _)| name != ingredient)
                })
                .collect();
            return Some(self.lexicon.state_of(
                &words,
                ingredient,
                self.kinds.get(ingredient) == Some(&Kind::Mixture),
            ));
        }
        default
    }
}
