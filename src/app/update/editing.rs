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
                let section = current.section;
                self.remember_sequence(format!("edit of step {}", i + 1));
                self.state.sequence[i] = App::unchecked(&text, section);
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

    /// Inserts a call after the selected step (or before it, as vim's `O` does).
    pub(super) fn insert_step(&mut self, text: Option<String>, after: bool) {
        match text {
            None => {
                self.state.overlay = Overlay::Prompt {
                    purpose: if after {
                        PromptPurpose::InsertStep
                    } else {
                        PromptPurpose::InsertStepBefore
                    },
                    input: LineInput::default(),
                };
            }
            Some(text) => {
                let len = self.state.sequence.len();
                let selected = self.state.selected_step.min(len);
                let at = match (len, after) {
                    (0, _) => 0,
                    (_, true) => (selected + 1).min(len),
                    (_, false) => selected,
                };
                self.remember_sequence(format!("insertion of step {}", at + 1));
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
        self.remember_sequence(format!("deletion of step {}", i + 1));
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
        self.remember_sequence(format!("move of step {}", i + 1));
        self.state.sequence.swap(i, j as usize);
        self.state.selected_step = j as usize;
        self.sequence_edited();
    }

    /// Why the kitchen cannot have `fact`, as the checker of the scene sees it.
    fn check_fact(&self, fact: &str) -> Result<(), ServiceError> {
        let calls: Vec<String> = self.state.sequence.iter().map(|s| s.call.clone()).collect();
        self.checker.check_fact(fact, &calls)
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
        let adding = !self.state.world.facts.contains(&fact);
        if adding && let Err(problem) = self.check_fact(&fact) {
            return self.warn(format!("{fact} not added: {problem}"));
        }
        let verb = if adding { "added" } else { "removed" };
        self.remember_world(format!("{verb} {fact}"));
        let world = &mut self.state.world;
        let mut facts = world.facts.clone();
        if adding {
            facts.insert(fact.clone());
        } else {
            facts.remove(&fact);
        }
        world.advance(facts);
        world.edited = true;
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
        let (object, spot) = (object.to_ascii_lowercase(), spot.to_ascii_lowercase());
        let fact = format!("(at {object} {spot})");
        if let Err(problem) = self.check_fact(&fact) {
            return self.warn(format!("{object} not moved: {problem}"));
        }
        self.remember_world(format!("move of {object} to {spot}"));
        let world = &mut self.state.world;
        let at_prefix = format!("(at {object} ");
        let mut facts: Vec<String> = world
            .facts
            .iter()
            .filter(|f| !f.starts_with(&at_prefix))
            .filter(|f| !(f.starts_with("(holding ") && f.ends_with(&format!(" {object})"))))
            .cloned()
            .collect();
        facts.push(fact);
        world.advance(facts);
        world.edited = true;
        self.say(format!("moved {object} to {spot}"));
        self.sequence_edited();
    }
}

/// A fact in canonical form `(pred arg ...)`: lower case, single spaces.
pub(crate) fn normalize_fact(text: &str) -> Result<String, String> {
    let trimmed = text.trim();
    if !(trimmed.starts_with('(') && trimmed.ends_with(')')) {
        return Err(format!(
            "`{trimmed}` is not a fact: write it as (predicate arg ...)"
        ));
    }
    crate::recipe::Atom::parse(trimmed)
        .map(|atom| atom.to_string())
        .ok_or_else(|| format!("`{trimmed}` is not a ground fact"))
}
