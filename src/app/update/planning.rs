//! Converting and planning: what the operator asks for and when it is refused.

use super::*;

impl App {
    pub(super) fn plan_safe_shutdown(&mut self, out: &mut Vec<Effect>) {
        if self.state.robot.moving {
            self.warn("an action is running: stop first, then plan the safe shutdown");
            return;
        }
        if self.state.world.facts.is_empty() {
            self.warn("there is no world state to make safe: plan first");
            return;
        }
        let start = self.state.world.facts.iter().cloned().collect();
        self.say("planning the safe shutdown");
        out.push(Effect::PlanSafeShutdown { start });
    }

    /// The operator checked the kitchen: the world shown is the kitchen's. Journalled
    /// with the facts, so that a later opening starts from them.
    pub(super) fn accept_world(&mut self, out: &mut Vec<Effect>) {
        if self.state.robot.moving {
            self.warn("an action is running: the world changes with it");
            return;
        }
        let facts: Vec<String> = self.state.world.facts.iter().cloned().collect();
        self.record(
            out,
            crate::app::resume::ACCEPT_WORLD_EVENT,
            json!({"facts": facts, "doubt": self.state.world.doubt}),
        );
        self.state.world.doubt = None;
        self.state.world.edited = true;
        self.mark_plan_stale();
        self.say(
            "the world shown is now taken as the kitchen's: replan-from-state (R) goes on from it",
        );
    }

    /// False, with the reason, while the world is in doubt.
    pub(super) fn world_trusted(&mut self) -> bool {
        match &self.state.world.doubt {
            Some(why) => {
                let text = format!(
                    "{why}: only the safe shutdown may run (safe-shutdown); or check the kitchen, \
                     correct the world and accept-world"
                );
                self.warn(text);
                false
            }
            None => true,
        }
    }

    pub(super) fn convert(&mut self, out: &mut Vec<Effect>) {
        if self.state.conversion.status == WorkStatus::Running {
            self.warn("a conversion is already running");
            return;
        }
        if self.state.recipe.lines.is_empty() {
            self.warn("there is no recipe to convert");
            return;
        }
        self.state.conversion.status = WorkStatus::Running;
        self.say("converting the recipe");
        out.push(Effect::Convert {
            recipe: self.state.recipe.text(),
        });
    }

    pub(super) fn state_before_step(&self, step: usize) -> Option<Vec<String>> {
        let plan = &self.state.plan;
        if step == 0 || plan.steps.is_empty() {
            return None;
        }
        plan.steps
            .get(step - 1)
            .filter(|s| s.explanation.is_none())
            .map(|s| s.state_after.clone())
    }

    pub(super) fn plan(&mut self, from: usize, start: Option<Vec<String>>, out: &mut Vec<Effect>) {
        if self.state.plan.status == WorkStatus::Running {
            self.warn("planning is already running");
            return;
        }
        if self.state.robot.moving {
            self.warn("wait for the running action to end (or stop) before re-planning");
            return;
        }
        if self.state.sequence.is_empty() {
            self.warn("no function sequence yet: convert the recipe first");
            return;
        }
        if let Some((i, step)) = self
            .state
            .sequence
            .iter()
            .enumerate()
            .find(|(_, s)| s.problem.is_some())
        {
            let problem = step.problem.clone().unwrap_or_default();
            self.warn(format!("step {} is not valid: {problem}", i + 1));
            return;
        }
        let from = from.min(self.state.sequence.len().saturating_sub(1));
        self.state.plan.status = WorkStatus::Running;
        self.say(format!(
            "planning ({}) from step {}",
            self.state.plan.mode.name(),
            from + 1
        ));
        out.push(Effect::Plan(PlanRequest {
            calls: self.state.sequence.iter().map(|s| s.call.clone()).collect(),
            mode: self.state.plan.mode,
            from_step: from,
            start,
        }));
    }
}
