//! The verbs of the offline converter, each read into cooking-function calls.

use crate::recipe::clause::{Frame, Mention, Slot};
use crate::recipe::function::{CookingFunction, Kind};
use crate::recipe::lexicon::{Level, Meaning};
use crate::recipe::scene::BURNER_VESSELS;

use super::{Problem, Reader, Step, Unmapped, is_burner_vessel, verb_word};

impl Reader<'_> {
    pub(super) fn put(&mut self, frame: &Frame) -> Step {
        let mut patients = self.ingredients_in(frame, Slot::Object);
        if self.with_ingredient_verb(Meaning::Put) {
            for extra in self.ingredients_in(frame, Slot::With) {
                if !patients.contains(&extra) {
                    patients.push(extra);
                }
            }
        }
        let object_vessels = self.vessels_in(frame, Slot::Object, false);
        if let Some(vessel) = object_vessels.first() {
            // "Put the pot of water on the stove": the planner moves vessels; what the
            // phrase says the vessel holds is remembered.
            for ingredient in &patients {
                self.location.insert(ingredient.clone(), vessel.clone());
            }
            self.last_vessel = Some(vessel.clone());
            if let Some(last) = patients.last() {
                self.set_last(last);
            }
            let vessel = vessel.clone();
            self.apply_level(frame, &vessel);
            self.out.skipped.push(Unmapped {
                span: frame.span,
                text: self.text.clone(),
                reason: format!(
                    "placing the {vessel} is left to the planner (it moves vessels itself)"
                ),
            });
            return Ok(());
        }
        if patients.is_empty() {
            patients = self.patients(frame);
        }
        if patients.is_empty() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` names nothing to put in; {}",
                    verb_word(frame),
                    self.kitchen_has(Kind::Ingredient)
                ),
            ));
        }
        // "Into the water": into the vessel the water is in.
        let into_contents = self
            .ingredients_in(frame, Slot::Into)
            .into_iter()
            .find_map(|i| {
                self.location
                    .get(&i)
                    .cloned()
                    .or_else(|| (i == "water").then(|| "pot".to_string()))
            });
        let vessel = self
            .vessels_in(frame, Slot::Into, true)
            .first()
            .cloned()
            .or(into_contents)
            .or_else(|| self.last_vessel.clone())
            .ok_or_else(|| {
                self.problem(
                    frame,
                    format!(
                        "`{}` says into what nowhere in the recipe so far; name the vessel ({})",
                        verb_word(frame),
                        self.kitchen_has(Kind::Vessel)
                    ),
                )
            })?;
        for ingredient in &patients {
            if self.location.get(ingredient).is_some_and(|v| *v == vessel) {
                continue;
            }
            self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
            self.put_into(ingredient, &vessel);
        }
        self.apply_level(frame, &vessel);
        self.last_group = patients.clone();
        self.last_ingredient = patients.last().cloned();
        self.last_vessel = Some(vessel);
        Ok(())
    }

    pub(super) fn fill(&mut self, frame: &Frame) -> Step {
        let vessel = self
            .vessels_in(frame, Slot::Object, true)
            .first()
            .cloned()
            .or_else(|| self.vessels_in(frame, Slot::Into, true).first().cloned())
            .or_else(|| self.last_vessel.clone())
            .ok_or_else(|| self.problem(frame, "`fill` names no vessel".to_string()))?;
        let mut what = self.ingredients_in(frame, Slot::With);
        if what.is_empty() {
            what.push("water".to_string());
        }
        for ingredient in &what {
            if self.location.get(ingredient).is_some_and(|v| *v == vessel) {
                continue;
            }
            self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
            self.put_into(ingredient, &vessel);
        }
        self.apply_level(frame, &vessel);
        self.last_group = what.clone();
        self.last_ingredient = what.last().cloned();
        self.last_vessel = Some(vessel);
        Ok(())
    }

    /// heat, melt, let/leave ... until: heating an ingredient (boiling when it is
    /// brought to the boil in the pot); heating an empty vessel lights its burner.
    pub(super) fn heat(&mut self, frame: &Frame, default_state: Option<&str>) -> Step {
        let named = self.ingredients_in(frame, Slot::Object);
        let vessels = self.vessels_in(frame, Slot::Object, false);
        if named.is_empty() && !vessels.is_empty() {
            return self.light(frame, &vessels[0]);
        }
        if named.is_empty()
            && (frame.has_particle("off") || frame.has_particle("on") && frame.until.is_none())
            && default_state.is_none()
        {
            return self.stove(frame);
        }
        if named.is_empty()
            && frame.level.is_some()
            && frame.until.is_none()
            && frame.duration.is_none()
            && default_state.is_none()
            && !frame.waiting
        {
            // "Heat to low": the level alone.
            return self.stove(frame);
        }
        let patients = self.need_patients(frame)?;
        for ingredient in patients {
            let default = default_state
                .map(str::to_string)
                .unwrap_or_else(|| format!("heated-{ingredient}"));
            let state = self
                .state(frame, &ingredient, Some(default))
                .unwrap_or_default();
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            self.ensure_in(&ingredient, &vessel);
            self.apply_level(frame, &vessel);
            let function = if vessel == "pot" && state == format!("boiled-{ingredient}") {
                CookingFunction::Boil
            } else {
                CookingFunction::Heat
            };
            self.emit(function, &[&ingredient, &state]);
            self.heated_in(&ingredient, &vessel);
        }
        Ok(())
    }

    /// Lights the burner of an empty vessel ("heat the pan over medium heat").
    pub(super) fn light(&mut self, frame: &Frame, vessel: &str) -> Step {
        if !is_burner_vessel(vessel) {
            return Err(self.problem(
                frame,
                format!(
                    "the {vessel} has no burner under it: only the {} stand on the stove",
                    BURNER_VESSELS.join(" and the ")
                ),
            ));
        }
        if !self.lit.contains(vessel) {
            self.emit(CookingFunction::TurnOnStove, &[vessel]);
        }
        self.lit.insert(vessel.to_string());
        self.apply_level(frame, vessel);
        self.last_hot = Some(vessel.to_string());
        self.last_vessel = Some(vessel.to_string());
        self.burner_known(vessel);
        Ok(())
    }

    pub(super) fn preheat(&mut self, frame: &Frame) -> Step {
        let vessel = self
            .vessels_in(frame, Slot::Object, true)
            .first()
            .cloned()
            .or_else(|| self.last_vessel.clone().filter(|v| is_burner_vessel(v)))
            .unwrap_or_else(|| "frying-pan".to_string());
        self.light(frame, &vessel)
    }

    pub(super) fn cook(&mut self, frame: &Frame) -> Step {
        let patients = self.need_patients(frame)?;
        let with_tool = !self.tools_in(frame).is_empty() || frame.stirring;
        let frying = frame
            .verb
            .as_ref()
            .is_some_and(|v| v.meaning == Meaning::Fry);
        for ingredient in patients {
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            if vessel == "pot" {
                self.boil_in_pot(frame, &ingredient)?;
                continue;
            }
            if with_tool && (frying || frame.stirring || !self.tools_in(frame).is_empty()) {
                self.stir_fry_one(frame, &ingredient, &vessel)?;
                continue;
            }
            let state = self
                .state(frame, &ingredient, Some(format!("cooked-{ingredient}")))
                .unwrap_or_default();
            self.ensure_in(&ingredient, &vessel);
            self.apply_level(frame, &vessel);
            self.emit(CookingFunction::Cook, &[&ingredient, &state]);
            self.heated_in(&ingredient, &vessel);
        }
        Ok(())
    }

    pub(super) fn boil(&mut self, frame: &Frame) -> Step {
        if let Some(vessel) = self.vessels_in(frame, Slot::Into, true).first()
            && vessel != "pot"
        {
            return Err(self.problem(
                frame,
                format!("boiling happens in the pot, not in the {vessel}; write `cook` or `fry` for the pan"),
            ));
        }
        let mut patients = self.ingredients_in(frame, Slot::Object);
        if patients.is_empty() {
            // "Bring the pot to a boil", "Bring to a boil": what the pot holds, the last
            // thing mentioned when it is in the pot or nowhere yet, else water.
            let in_pot: Vec<String> = self
                .location
                .iter()
                .filter(|(_, v)| *v == "pot")
                .map(|(i, _)| i.clone())
                .collect();
            let last = self
                .last_ingredient
                .clone()
                .filter(|i| self.location.get(i).is_none_or(|v| v == "pot"));
            patients.push(
                last.or_else(|| in_pot.last().cloned())
                    .unwrap_or_else(|| "water".to_string()),
            );
        }
        for ingredient in patients {
            self.boil_in_pot(frame, &ingredient)?;
        }
        Ok(())
    }

    pub(super) fn boil_in_pot(&mut self, frame: &Frame, ingredient: &str) -> Step {
        let state = self
            .state(frame, ingredient, Some(format!("boiled-{ingredient}")))
            .unwrap_or_default();
        self.ensure_in(ingredient, "pot");
        self.apply_level(frame, "pot");
        self.emit(CookingFunction::Boil, &[ingredient, &state]);
        self.heated_in(ingredient, "pot");
        Ok(())
    }

    pub(super) fn tool(&self, frame: &Frame, preferred: &[&str]) -> Result<String, Problem> {
        if let Some(tool) = self.tools_in(frame).first() {
            return Ok(tool.clone());
        }
        let implied = frame.verb.as_ref().and_then(|v| v.tool.clone());
        implied
            .iter()
            .map(String::as_str)
            .chain(preferred.iter().copied())
            .find(|t| self.kinds.get(*t) == Some(&Kind::Tool))
            .map(str::to_string)
            .or_else(|| self.nouns.names_of(Kind::Tool).first().cloned())
            .ok_or_else(|| {
                self.problem(
                    frame,
                    format!(
                        "`{}` needs a tool and the kitchen has none; add one to the scene",
                        verb_word(frame)
                    ),
                )
            })
    }

    pub(super) fn stir(&mut self, frame: &Frame, swirl: bool) -> Step {
        let patients = self.need_patients(frame)?;
        let tool = self.tool(
            frame,
            &["spoon", "wooden-spatula", "spatula", "wooden-spoon"],
        )?;
        for ingredient in patients {
            let default = if swirl {
                format!("vortexed-{ingredient}")
            } else {
                format!("stirred-{ingredient}")
            };
            let state = self
                .state(frame, &ingredient, Some(default))
                .unwrap_or_default();
            if let Some(vessel) = self.location.get(&ingredient).cloned() {
                self.apply_level(frame, &vessel);
            }
            self.emit(CookingFunction::Stir, &[&ingredient, &state, &tool]);
            self.set_last(&ingredient);
        }
        Ok(())
    }

    pub(super) fn stir_fry(&mut self, frame: &Frame) -> Step {
        let patients = self.need_patients(frame)?;
        for ingredient in patients {
            let vessel = self.heating_vessel(frame, &ingredient, "frying-pan")?;
            self.stir_fry_one(frame, &ingredient, &vessel)?;
        }
        Ok(())
    }

    pub(super) fn stir_fry_one(&mut self, frame: &Frame, ingredient: &str, vessel: &str) -> Step {
        let tool = self.tool(frame, &["spatula", "wooden-spatula", "spoon"])?;
        let state = self
            .state(frame, ingredient, Some(format!("stir-fried-{ingredient}")))
            .unwrap_or_default();
        self.ensure_in(ingredient, vessel);
        self.apply_level(frame, vessel);
        self.emit(CookingFunction::StirFry, &[ingredient, &state, &tool]);
        self.heated_in(ingredient, vessel);
        Ok(())
    }

    pub(super) fn mix(&mut self, frame: &Frame) -> Step {
        let mut ingredients = self.ingredients_in(frame, Slot::Object);
        for extra in self.ingredients_in(frame, Slot::With) {
            if !ingredients.contains(&extra) {
                ingredients.push(extra);
            }
        }
        let vessel = self
            .vessels_in(frame, Slot::Into, true)
            .first()
            .cloned()
            .or_else(|| {
                ingredients
                    .iter()
                    .find_map(|i| self.location.get(i).cloned())
                    .filter(|v| !is_burner_vessel(v))
            })
            .or_else(|| self.last_vessel.clone().filter(|v| !is_burner_vessel(v)))
            .or_else(|| {
                ["bowl", "small-bowl"]
                    .iter()
                    .find(|v| self.kinds.get(**v) == Some(&Kind::Vessel))
                    .map(|v| v.to_string())
            })
            .or_else(|| {
                self.nouns
                    .names_of(Kind::Vessel)
                    .into_iter()
                    .find(|v| !is_burner_vessel(v))
            })
            .ok_or_else(|| {
                self.problem(frame, "no bowl to mix in; add one to the scene".to_string())
            })?;
        if ingredients.len() < 2 {
            // "Whisk them", "mix in the milk": what the vessel holds.
            let mut held: Vec<String> = self
                .location
                .iter()
                .filter(|(i, v)| **v == vessel && !ingredients.contains(i))
                .map(|(i, _)| i.clone())
                .collect();
            // Keep the order the recipe put them in.
            held.sort_by_key(|i| self.pour_order(i));
            ingredients.splice(0..0, held);
        }
        let [first, second] = ingredients.as_slice() else {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` mixes two ingredients, and the recipe names {} here ({}); name both \
                     (\"whisk the egg and the milk\")",
                    verb_word(frame),
                    ingredients.len(),
                    if ingredients.is_empty() {
                        "none".to_string()
                    } else {
                        ingredients.join(", ")
                    }
                ),
            ));
        };
        let (first, second) = (first.clone(), second.clone());
        let product = frame
            .in_slot(Slot::Product)
            .find_map(|m| match m {
                Mention::Object { name, kind, .. } if *kind == Kind::Mixture => Some(name.clone()),
                _ => None,
            })
            .or_else(|| frame.product_words.clone())
            .unwrap_or_else(|| format!("{first}-mixture"));
        let tool = self.tool(frame, &["whisk", "spoon"])?;
        for ingredient in [&first, &second] {
            if self.location.get(ingredient).is_some_and(|v| *v != vessel) {
                self.emit(CookingFunction::Pour, &[ingredient, &vessel]);
                self.put_into(ingredient, &vessel);
            }
        }
        self.emit(
            CookingFunction::Mix,
            &[&first, &second, &product, &vessel, &tool],
        );
        self.kinds.insert(product.clone(), Kind::Mixture);
        self.location.remove(&first);
        self.location.remove(&second);
        self.location.insert(product.clone(), vessel.clone());
        self.last_mixture = Some(product.clone());
        self.set_last(&product);
        self.last_vessel = Some(vessel);
        Ok(())
    }

    /// When an ingredient was last poured, for ordering what a vessel holds.
    pub(super) fn pour_order(&self, ingredient: &str) -> usize {
        self.calls
            .iter()
            .rposition(|c| c.function == CookingFunction::Pour && c.args[0] == ingredient)
            .unwrap_or(0)
    }

    /// turn on/off/up/down, lower, raise, set, remove from the heat.
    pub(super) fn stove(&mut self, frame: &Frame) -> Step {
        let meaning = frame.verb.as_ref().map(|v| v.meaning);
        let off = meaning == Some(Meaning::TurnOff)
            || (frame.has_particle("off") && meaning != Some(Meaning::Remove))
            || meaning == Some(Meaning::Remove);
        if meaning == Some(Meaning::Remove)
            && !(frame.names_burner()
                || frame.has_particle("off")
                || frame.in_slot(Slot::From).next().is_some())
        {
            return Err(Problem {
                span: frame.span,
                reason: self.unknown_verb(&verb_word(frame)),
            });
        }
        let level = match (frame.level, meaning) {
            (Some(level), _) => Some(level),
            (None, Some(Meaning::Lower)) => Some(Level::Low),
            (None, Some(Meaning::Raise)) => Some(Level::High),
            (None, _) if frame.has_particle("down") => Some(Level::Low),
            (None, _) if frame.has_particle("up") => Some(Level::High),
            _ => None,
        };
        let on = meaning == Some(Meaning::TurnOn) || frame.has_particle("on");
        if !off && !on && level.is_none() {
            return Err(self.problem(
                frame,
                format!(
                    "`{}` says neither on, off nor a heat level; write \"turn the stove on\", \
                     \"off\", or \"to low/medium/high\"",
                    verb_word(frame)
                ),
            ));
        }
        let named = [Slot::Object, Slot::Into, Slot::From, Slot::Other]
            .iter()
            .find_map(|slot| {
                self.vessels_in(frame, *slot, *slot == Slot::Object)
                    .first()
                    .cloned()
            });
        if let Some(vessel) = &named
            && !is_burner_vessel(vessel)
        {
            return Err(self.problem(
                frame,
                format!(
                    "the {vessel} has no burner under it: the burners are under the {}",
                    BURNER_VESSELS.join(" and the ")
                ),
            ));
        }
        let lit_one = || -> Option<String> {
            self.last_hot
                .clone()
                .filter(|v| self.lit.contains(v))
                .or_else(|| {
                    (self.lit.len() == 1)
                        .then(|| self.lit.iter().next().cloned())
                        .flatten()
                })
        };
        let last_burner = self.last_vessel.clone().filter(|v| is_burner_vessel(v));
        let vessel = if off {
            named
                .or_else(lit_one)
                .or(last_burner)
                .or_else(|| self.last_hot.clone())
        } else if on && level.is_none() {
            named.or(last_burner)
        } else {
            named.or_else(lit_one).or(last_burner)
        };
        let vessel_text = vessel.clone().unwrap_or_default();
        if off {
            self.emit(CookingFunction::TurnOffStove, &[&vessel_text]);
            if let Some(v) = &vessel {
                self.lit.remove(v);
                self.last_hot = Some(v.clone());
            }
            return Ok(());
        }
        let already_lit = vessel.as_ref().is_some_and(|v| self.lit.contains(v));
        if on && !already_lit {
            self.emit(CookingFunction::TurnOnStove, &[&vessel_text]);
        }
        if let Some(level) = level {
            self.emit(CookingFunction::SetStove, &[level.name(), &vessel_text]);
        }
        if let Some(v) = &vessel {
            self.lit.insert(v.clone());
            self.last_hot = Some(v.clone());
        }
        Ok(())
    }

    /// "When/once ...": when it names a state that heating brings about and nothing has
    /// heated its ingredient yet, the heating is a step of its own; "after 5 minutes"
    /// is the duration of the heating of what was just put into a hot vessel.
    pub(super) fn condition(&mut self, frame: &Frame) {
        let words: Vec<&str> = frame.words.iter().map(String::as_str).collect();
        let subject = self
            .ingredients_in(frame, Slot::Object)
            .into_iter()
            .next()
            .or_else(|| self.last_ingredient.clone());
        self.mention(frame);
        let Some(ingredient) = subject else {
            return;
        };
        if self.heated.contains(&ingredient) {
            return;
        }
        let vessel = match self.location.get(&ingredient) {
            Some(v) if is_burner_vessel(v) => v.clone(),
            None if ingredient == "water" => "pot".to_string(),
            _ => return,
        };
        let state = if let Some(duration) = &frame.duration {
            if !self.lit.contains(&vessel) {
                return;
            }
            duration.clone()
        } else if self.lexicon.signs_heat(&words) {
            let rest: Vec<&str> = words
                .iter()
                .skip(1)
                .copied()
                .filter(|w| self.nouns.at(&[w], 0).is_none())
                .collect();
            self.lexicon.state_of(
                &rest,
                &ingredient,
                self.kinds.get(&ingredient) == Some(&Kind::Mixture),
            )
        } else {
            return;
        };
        if vessel == "pot" {
            self.ensure_in(&ingredient, "pot");
            self.emit(CookingFunction::Boil, &[&ingredient, &state]);
        } else if frame.duration.is_some() {
            self.emit(CookingFunction::Cook, &[&ingredient, &state]);
        } else {
            self.emit(CookingFunction::Heat, &[&ingredient, &state]);
        }
        self.heated_in(&ingredient, &vessel);
    }
}
