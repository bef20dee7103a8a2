//! Editing the sequence and the world: steps typed, moved and deleted, facts toggled and objects moved, each validated live.

use super::*;

impl App {
    pub(super) fn mark_plan_stale(&mut self) {
        if !self.state.plan.steps.is_empty() {
            self.state.plan.stale = true;
        }
    }

    pub(super) fn unchecked(call: &str, section: Option<usize>) -> SequenceStep {
        SequenceStep {
            call: call.trim().to_string(),
            section,
            problem: None,
        }
    }

    /// Runs live validation over the whole sequence.
    pub(super) fn revalidate(&mut self) {
        let calls: Vec<String> = self.state.sequence.iter().map(|s| s.call.clone()).collect();
        let results = self.checker.check(&calls);
        for (step, result) in self.state.sequence.iter_mut().zip(results) {
            match result {
                Ok(canonical) => {
                    step.call = canonical;
                    step.problem = None;
                }
                Err(problem) => step.problem = Some(problem),
            }
        }
    }

    pub(super) fn sequence_edited(&mut self) {
        self.revalidate();
        self.mark_plan_stale();
    }

    pub(super) fn edit_step(&mut self, text: Option<String>) {
        let Some(current) = self.state.sequence.get(self.state.selected_step) else {
            self.warn("no step selected to edit");
            return;
        };
        match text {
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::EditStep,
                    input: LineInput::with_text(&current.call),
                };
            }
            Some(text) => {
                let i = self.state.selected_step;
                self.state.sequence[i] = App::unchecked(&text, current.section);
                self.sequence_edited();
                self.report_problem(i);
            }
        }
    }

    pub(super) fn report_problem(&mut self, index: usize) {
        let Some(step) = self.state.sequence.get(index).cloned() else {
            return;
        };
        match &step.problem {
            Some(problem) => self.warn(format!("step {}: {problem}", index + 1)),
            None => self.say(format!("step {}: {}", index + 1, step.call)),
        }
    }

    pub(super) fn insert_step(&mut self, text: Option<String>) {
        match text {
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::InsertStep,
                    input: LineInput::default(),
                };
            }
            Some(text) => {
                let at = if self.state.sequence.is_empty() {
                    0
                } else {
                    (self.state.selected_step + 1).min(self.state.sequence.len())
                };
                self.state.sequence.insert(at, App::unchecked(&text, None));
                self.state.selected_step = at;
                self.sequence_edited();
                self.report_problem(at);
            }
        }
    }

    pub(super) fn delete_step(&mut self) {
        let i = self.state.selected_step;
        if i >= self.state.sequence.len() {
            self.warn("no step selected to delete");
            return;
        }
        let removed = self.state.sequence.remove(i);
        self.say(format!("deleted step {}: {}", i + 1, removed.call));
        self.state.selected_step = i.min(self.state.sequence.len().saturating_sub(1));
        self.sequence_edited();
    }

    pub(super) fn move_step(&mut self, delta: isize) {
        let i = self.state.selected_step;
        let j = i as isize + delta;
        if i >= self.state.sequence.len() || j < 0 || j as usize >= self.state.sequence.len() {
            return;
        }
        self.state.sequence.swap(i, j as usize);
        self.state.selected_step = j as usize;
        self.sequence_edited();
    }

    pub(super) fn selected_fact(&self) -> Option<String> {
        crate::app::world::display_order(&self.state.world.facts)
            .into_iter()
            .nth(self.state.selected_fact)
    }

    pub(super) fn toggle_fact(&mut self, fact: Option<String>) {
        let fact = match fact {
            Some(text) => text,
            None if self.state.focus == Pane::World => match self.selected_fact() {
                Some(fact) => fact,
                None => return,
            },
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::ToggleFact,
                    input: LineInput::with_text("("),
                };
                return;
            }
        };
        let fact = match normalize_fact(&fact) {
            Ok(fact) => fact,
            Err(problem) => return self.warn(problem),
        };
        let world = &mut self.state.world;
        let mut facts = world.facts.clone();
        let added = facts.insert(fact.clone());
        if !added {
            facts.remove(&fact);
        }
        world.advance(facts);
        world.edited = true;
        let verb = if added { "added" } else { "removed" };
        self.say(format!("{verb} {fact}; re-plan from the state to use it"));
        self.sequence_edited();
    }

    pub(super) fn move_object(&mut self, text: Option<String>) {
        let Some(text) = text else {
            self.state.overlay = Overlay::Prompt {
                purpose: PromptPurpose::MoveObject,
                input: LineInput::default(),
            };
            return;
        };
        let words: Vec<&str> = text.split_whitespace().collect();
        let [object, spot] = words[..] else {
            return self.warn(format!("move-object wants `object spot`, got `{text}`"));
        };
        let world = &mut self.state.world;
        let at_prefix = format!("(at {object} ");
        let mut facts: Vec<String> = world
            .facts
            .iter()
            .filter(|f| !f.starts_with(&at_prefix))
            .filter(|f| !(f.starts_with("(holding ") && f.ends_with(&format!(" {object})"))))
            .cloned()
            .collect();
        facts.push(format!("(at {object} {spot})"));
        world.advance(facts);
        world.edited = true;
        self.say(format!("moved {object} to {spot}"));
        self.sequence_edited();
    }
}

/// A fact in canonical form `(pred arg ...)`: lower case, single spaces.
pub fn normalize_fact(text: &str) -> Result<String, String> {
    let trimmed = text.trim();
    let inner = trimmed
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(|| format!("`{trimmed}` is not a fact: write it as (predicate arg ...)"))?;
    let words: Vec<String> = inner
        .split_whitespace()
        .map(str::to_ascii_lowercase)
        .collect();
    if words.is_empty()
        || words
            .iter()
            .any(|w| w.contains(['(', ')']) || w.starts_with('?'))
    {
        return Err(format!("`{trimmed}` is not a ground fact"));
    }
    Ok(format!("({})", words.join(" ")))
}
