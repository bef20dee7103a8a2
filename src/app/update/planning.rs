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

    /// Converts the recipe; asks first when that would replace edits of the sequence
    /// or a plan that has started running.
    pub(super) fn convert(&mut self, out: &mut Vec<Effect>) {
        let sequence_edited = !self.state.sequence.is_empty()
            && !self.state.sequence.iter().map(|s| &s.call).eq(self
                .state
                .session
                .saved
                .calls
                .iter());
        let done = self.actions_done();
        let why = if done > 0 {
            Some(format!("{done} action{} of the plan ran", plural(done)))
        } else if sequence_edited {
            Some("The sequence has changes that are not saved".to_string())
        } else {
            None
        };
        match why {
            Some(why) if self.state.conversion.status != WorkStatus::Running => {
                self.state.overlay = Overlay::Confirm(Question::Reconvert { why });
            }
            _ => self.start_conversion(out),
        }
    }

    /// The number of actions of the plan that have run.
    pub(super) fn actions_done(&self) -> usize {
        let steps = &self.state.plan.steps;
        let actions = steps.iter().flat_map(|s| &s.actions);
        actions.filter(|a| a.status == ActionStatus::Done).count()
    }

    pub(super) fn start_conversion(&mut self, out: &mut Vec<Effect>) {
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

    /// Plans from step `from` (0-based) and the state `start`; none starts the kitchen
    /// again from the scene (or where the journal left it), so that asks first when
    /// actions of the plan have run.
    pub(super) fn plan(&mut self, from: usize, start: Option<Vec<String>>, out: &mut Vec<Effect>) {
        if !self.may_plan() {
            return;
        }
        let done = self.actions_done();
        if start.is_none() && done > 0 {
            self.state.overlay = Overlay::Confirm(Question::PlanFromStart { done });
            return;
        }
        self.send_plan(from, start, out);
    }

    /// True when a plan may be asked for now; else says why not.
    fn may_plan(&mut self) -> bool {
        if self.state.plan.status == WorkStatus::Running {
            self.warn("planning is already running");
            return false;
        }
        if self.state.robot.moving {
            self.warn("wait for the running action to end (or stop) before re-planning");
            return false;
        }
        if self.state.sequence.is_empty() {
            self.warn("no function sequence yet: convert the recipe first");
            return false;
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
            return false;
        }
        true
    }

    pub(super) fn start_planning(
        &mut self,
        from: usize,
        start: Option<Vec<String>>,
        out: &mut Vec<Effect>,
    ) {
        if self.may_plan() {
            self.send_plan(from, start, out);
        }
    }

    fn send_plan(&mut self, from: usize, start: Option<Vec<String>>, out: &mut Vec<Effect>) {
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

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
