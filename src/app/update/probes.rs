//! Which probe a retrain is for: the state named, labelled, watched or selected.

use super::*;

impl App {
    pub(super) fn retrain(&mut self, state: Option<String>, out: &mut Vec<Effect>) {
        if let Some(busy) = &self.state.recognition.retraining {
            let text = format!("the probe of `{busy}` is being retrained: wait for it to finish");
            return self.warn(text);
        }
        match self.retrain_target(state) {
            Ok((key, why)) => {
                self.say(format!(
                    "retraining the probe of `{key}` ({why}) from its labelled recordings"
                ));
                self.state.recognition.retraining = Some(key.clone());
                out.push(Effect::Retrain { state: key });
            }
            Err(problem) => self.warn(problem),
        }
    }

    /// The `[probes]` key to retrain, with where it came from: the state named, else on
    /// the labelling screen the state being labelled, else the watched step's, the
    /// selected step's, or the one watched last (whose recording was just marked).
    pub(super) fn retrain_target(&self, named: Option<String>) -> Result<(String, String), String> {
        let probes = &self.state.session.probes;
        if let Some(state) = named {
            return probe_key(probes, None, &state).map(|key| (key, "named".to_string()));
        }
        if self.state.screen == Screen::Labelling {
            let Some(state) = self.state.labelling.as_ref().and_then(|v| v.state()) else {
                return Err("no recording is open to label: name the state (retrain STATE)".into());
            };
            return probe_key(probes, None, state)
                .map(|key| (key, "the state being labelled".to_string()))
                .map_err(|e| format!("the state being labelled: {e}"));
        }
        let r = &self.state.recognition;
        if let Some((ingredient, state)) = r.target.as_ref().and_then(action_food_state) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, "the watched step".to_string()));
        }
        // The sequence is what the operator edits; a plan made before an edit is stale.
        let index = self.state.selected_step;
        let selected = self
            .state
            .sequence
            .get(index)
            .map(|s| s.call.as_str())
            .or_else(|| {
                self.state
                    .plan
                    .steps
                    .get(index)
                    .map(|s| s.function.as_str())
            });
        let Some(call) = selected else {
            return Err(
                "no step is selected: select a heat/boil/cook/stir step, or name the \
                 state (retrain STATE)"
                    .into(),
            );
        };
        if let Some((ingredient, state)) = awaited_food_state(call) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, format!("step {}", index + 1)))
                .map_err(|e| format!("step {} `{call}`: {e}", index + 1));
        }
        if let Some((ingredient, state)) = r.last_target.as_ref().and_then(action_food_state) {
            return probe_key(probes, Some(&ingredient), &state)
                .map(|key| (key, "the step watched last".to_string()));
        }
        Err(format!(
            "step {} `{call}` waits on no food state: select a heat/boil/cook/stir step, or \
             name the state (retrain STATE)",
            index + 1
        ))
    }
}

/// The (ingredient, state) a ground action waits on; none for actions the robot ends
/// by itself.
fn action_food_state(action: &crate::robot::GroundAction) -> Option<(String, String)> {
    let state = action.target_state()?.to_string();
    Some((action.ingredient()?.to_string(), state))
}

/// The (ingredient, state) a step or action waits on: of a ground action `(heat butter
/// frying-pan melt)`, or of a cooking-function call `heat(butter, melt)` read by the
/// recipe's own reader; none for steps the robot ends by itself.
pub fn awaited_food_state(text: &str) -> Option<(String, String)> {
    let text = text.trim();
    if text.starts_with('(') {
        return action_food_state(&crate::robot::GroundAction::parse(text)?);
    }
    let report = crate::recipe::sequence::analyse_sequence(text, "step", None);
    let [call] = &report.sequence.calls[..] else {
        return None;
    };
    if !report.errors.is_empty() {
        return None;
    }
    let params = call.function.params();
    // Only a target state is awaited: a heat level (set-stove) is set, not waited on.
    let state = params.iter().position(|p| p.kind == Kind::State)?;
    let ingredient = params.iter().position(|p| p.kind.is_a(Kind::Ingredient))?;
    Some((
        call.arg(ingredient).to_string(),
        call.arg(state).to_string(),
    ))
}

/// The `[probes]` key of the probe that recognises `state` (of `ingredient`, when
/// known). Recordings made elsewhere label a state with the probe's own name
/// (`melted-butter` for `melt`), so that name is accepted too.
pub fn probe_key(
    probes: &[ProbeEntry],
    ingredient: Option<&str>,
    state: &str,
) -> Result<String, String> {
    let named: Vec<&ProbeEntry> = probes
        .iter()
        .filter(|p| p.key == state || p.trained_state.as_deref() == Some(state))
        .collect();
    if named.is_empty() {
        let known: Vec<&str> = probes.iter().map(|p| p.key.as_str()).collect();
        return Err(if known.is_empty() {
            format!(
                "session.toml names no probes: add `{state} = \"probes/{state}.json\"` under [probes]"
            )
        } else {
            format!(
                "session.toml [probes] has no probe for `{state}` (it has {})",
                known.join(", ")
            )
        });
    }
    let fits = |p: &&&ProbeEntry| match ingredient {
        Some(ingredient) => {
            p.ingredients.is_empty() || p.ingredients.iter().any(|i| i == ingredient)
        }
        None => true,
    };
    let chosen = named
        .iter()
        .filter(fits)
        .min_by_key(|p| p.key != state)
        .ok_or_else(|| {
            let whose: Vec<&str> = named
                .iter()
                .flat_map(|p| p.ingredients.iter().map(String::as_str))
                .collect();
            format!(
                "the probe of `{state}` recognises it of {}, not of {}",
                whose.join(", "),
                ingredient.unwrap_or_default()
            )
        })?;
    Ok(chosen.key.clone())
}
