//! The detail view: the selected line of the focused pane in full, for the messages that
//! panes and the status line have to cut.

use super::*;
use crate::app::state::Detail;

impl App {
    pub(super) fn open_details(&mut self) {
        let detail = if self.state.screen == Screen::Labelling {
            self.labelling_detail()
        } else {
            match self.state.focus {
                Pane::Recipe => self.recipe_detail(),
                Pane::Conversion => self.conversion_detail(),
                Pane::Plan => self.plan_detail(),
                Pane::World => self.world_detail(),
                Pane::Recognition => self.recognition_detail(),
                Pane::Log => self.log_detail(),
            }
        };
        match detail.or_else(|| self.message_detail()) {
            Some(detail) => self.state.overlay = Overlay::Detail(detail),
            None => self.warn("nothing selected to show"),
        }
    }

    fn message_detail(&self) -> Option<Detail> {
        let (level, text) = self.state.message.as_ref()?;
        Some(Detail {
            title: format!("last message ({})", level_name(*level)),
            text: text.clone(),
            scroll: 0,
        })
    }

    fn recipe_detail(&self) -> Option<Detail> {
        let recipe = &self.state.recipe;
        (!recipe.lines.is_empty()).then(|| Detail {
            title: format!("recipe: {}", recipe.title),
            text: recipe.text(),
            scroll: self.state.recipe_scroll,
        })
    }

    fn conversion_detail(&self) -> Option<Detail> {
        let c = &self.state.conversion;
        let mut text = String::new();
        let index = self.state.selected_step;
        if let Some(step) = self.state.sequence.get(index) {
            text.push_str(&format!("step {}: {}\n", index + 1, step.call));
            if let Some(section) = step.section {
                text.push_str(&format!("from recipe section {section}\n"));
            }
            if let Some(problem) = &step.problem {
                text.push_str(&format!("problem: {problem}\n"));
            }
            if let Some(note) = self.goal_note(index) {
                text.push_str(&format!("{note}\n"));
            }
            text.push('\n');
        }
        if let WorkStatus::Failed(error) = &c.status {
            text.push_str(&format!("conversion failed: {error}\n"));
        }
        if !c.backend.is_empty() {
            text.push_str(&format!("converter: {} {}\n", c.backend, c.model));
        }
        for (n, attempt) in c.attempts.iter().enumerate() {
            if attempt.errors.is_empty() {
                text.push_str(&format!("attempt {}: accepted\n", n + 1));
            }
            for error in &attempt.errors {
                text.push_str(&format!("attempt {}: {error}\n", n + 1));
            }
        }
        for warning in &c.warnings {
            text.push_str(&format!("warning: {warning}\n"));
        }
        (!text.is_empty()).then(|| Detail {
            title: "conversion".to_string(),
            text,
            scroll: 0,
        })
    }

    fn plan_detail(&self) -> Option<Detail> {
        let plan = &self.state.plan;
        if let WorkStatus::Failed(error) = &plan.status
            && plan.steps.is_empty()
        {
            return Some(Detail {
                title: "planning failed".to_string(),
                text: error.clone(),
                scroll: 0,
            });
        }
        let index = self.state.selected_step;
        let step = plan.steps.get(index)?;
        let mut text = format!("step {}: {}\n", index + 1, step.function);
        if let Some(explanation) = &step.explanation {
            text.push_str(&format!("\nno plan: {explanation}\n"));
        } else if let Some(note) = self.goal_note(index) {
            text.push_str(&format!("\n{note}\n"));
        }
        if !step.actions.is_empty() {
            text.push_str("\nactions (+ filled in by the planner):\n");
        }
        for action in &step.actions {
            let fill = if action.filled_in { "+" } else { " " };
            let status = format!("{:?}", action.status).to_lowercase();
            text.push_str(&format!("  {fill} {}  [{status}]\n", action.action));
        }
        if !step.state_after.is_empty() {
            text.push_str("\nstate after the step:\n");
            for fact in &step.state_after {
                text.push_str(&format!("  {fact}\n"));
            }
        }
        Some(Detail {
            title: format!("plan step {}", index + 1),
            text,
            scroll: 0,
        })
    }

    fn world_detail(&self) -> Option<Detail> {
        let world = &self.state.world;
        if world.facts.is_empty() && world.doubt.is_none() {
            return None;
        }
        let mut text = String::new();
        if let Some(doubt) = &world.doubt {
            text.push_str(&format!("in doubt: {doubt}\n\n"));
        }
        for fact in crate::app::world::display_order(&world.facts) {
            let mark = if world.before.contains(&fact) {
                " "
            } else {
                "+"
            };
            text.push_str(&format!("{mark} {fact}\n"));
        }
        for fact in world.removed() {
            text.push_str(&format!("- {fact}\n"));
        }
        Some(Detail {
            title: "world state".to_string(),
            text,
            scroll: 0,
        })
    }

    fn recognition_detail(&self) -> Option<Detail> {
        let r = &self.state.recognition;
        let target = r.target.as_ref().or(r.last_target.as_ref())?;
        let mut text = format!("watching: {target}\nencoder: {}\n", r.encoder);
        text.push_str(&format!(
            "probe: {}\nthreshold: {:.2}\nframe rate: {:.1} frames/s\n",
            r.probe.as_deref().unwrap_or("none"),
            r.threshold,
            r.fps
        ));
        if let Some((t, p)) = r.samples.back() {
            text.push_str(&format!("last sample: p = {p:.3} at {t:.1} s\n"));
        }
        if let Some(at) = r.change_at {
            text.push_str(&format!("change detected at {at:.1} s\n"));
        }
        Some(Detail {
            title: "recognition".to_string(),
            text,
            scroll: 0,
        })
    }

    fn log_detail(&self) -> Option<Detail> {
        let log = &self.state.log;
        let index = log.len().checked_sub(1 + self.state.log_scroll)?;
        let entry = log.get(index)?;
        Some(Detail {
            title: format!(
                "log entry {} of {} ({}, at {:.1} s)",
                index + 1,
                log.len(),
                level_name(entry.level),
                entry.at
            ),
            text: entry.text.clone(),
            scroll: 0,
        })
    }

    fn labelling_detail(&self) -> Option<Detail> {
        let view = self.state.labelling.as_ref()?;
        let mut text = format!(
            "recording: {}\nlength: {:.2} s at {:.1} frames/s\ncursor: {:.2} s\n",
            view.recording, view.duration, view.fps, view.cursor
        );
        text.push_str(&format!("states: {}\n", view.states.join(", ")));
        for label in &view.labels {
            text.push_str(&format!("label: {} at {:.2} s\n", label.state, label.at));
        }
        Some(Detail {
            title: "recording".to_string(),
            text,
            scroll: 0,
        })
    }

    /// A note on a step whose function's goal already holds when it is reached: its plan
    /// has no action, and it is kept so that the numbering stays the sequence's.
    pub(super) fn goal_note(&self, index: usize) -> Option<String> {
        let step = self.state.plan.steps.get(index)?;
        // A stale plan's steps need not be the sequence's any more.
        let is_function = index < self.state.sequence.len() && !self.state.plan.stale;
        (is_function && step.explanation.is_none() && step.actions.is_empty()).then(|| {
            "its goal already holds when it is reached: the plan has no action for it".to_string()
        })
    }
}

fn level_name(level: Level) -> &'static str {
    match level {
        Level::Info => "info",
        Level::Warn => "warning",
        Level::Error => "error",
    }
}
