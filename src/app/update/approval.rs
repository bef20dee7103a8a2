//! Approval: one action at a time to the robot, and what runs next in each mode.

use super::*;

impl App {
    /// False, with a warning, while a stop is not acknowledged.
    pub(super) fn may_approve(&mut self) -> bool {
        if self.state.exec == ExecMode::Stopping {
            self.warn("the robot has not acknowledged the stop yet: approve once it has");
            return false;
        }
        true
    }

    pub(super) fn running_action(&self) -> Option<(usize, usize)> {
        let plan = &self.state.plan;
        plan.steps.iter().enumerate().find_map(|(s, step)| {
            step.actions
                .iter()
                .position(|a| a.status == ActionStatus::Running)
                .map(|a| (s, a))
        })
    }

    pub(super) fn approve_next(&mut self, out: &mut Vec<Effect>) {
        if let Some((step, action)) = self.running_action() {
            let text = self.state.plan.steps[step].actions[action]
                .action
                .to_string();
            self.warn(format!("{text} is still running"));
            return;
        }
        let at_safe_shutdown = self.state.plan.current().map(|(step, _)| step)
            == self.state.plan.safe_shutdown_step
            && self.state.plan.safe_shutdown_step.is_some();
        if !at_safe_shutdown && !self.world_trusted() {
            self.state.exec = ExecMode::Manual;
            return;
        }
        if self.state.plan.stale {
            self.warn("the plan is stale (the sequence, mode or state changed): re-plan first");
            self.state.exec = ExecMode::Manual;
            return;
        }
        let Some((step, action)) = self.state.plan.current() else {
            if self.state.plan.steps.is_empty() {
                self.warn("nothing to approve: plan first");
            } else {
                self.plan_done();
            }
            self.state.exec = ExecMode::Manual;
            return;
        };
        if self.state.plan.steps[step].explanation.is_some() {
            self.warn(format!("step {} has no plan", step + 1));
            self.state.exec = ExecMode::Manual;
            return;
        }
        let planned = &mut self.state.plan.steps[step].actions[action];
        planned.status = ActionStatus::Running;
        let ground = planned.action.clone();
        let text = ground.to_string();
        self.state.robot.moving = true;
        self.state.selected_step = step;
        self.record(
            out,
            "approved",
            json!({"step": step + 1, "action": action + 1, "text": text}),
        );
        self.report_progress(format!("running {text}"));
        out.push(Effect::Execute {
            step,
            action,
            ground,
        });
    }

    /// Says that the plan is done and whether the kitchen is left as the end condition
    /// asks, one mark per part of it, so the operator need not read the world pane.
    pub(super) fn plan_done(&mut self) {
        if self.state.world.facts.is_empty() {
            return self.say("every action of the plan is done");
        }
        let checks = crate::app::world::end_checks(&self.state.world.facts);
        let marks: Vec<String> = checks
            .iter()
            .map(|c| match c.holds() {
                true => format!("✓ {}", c.label),
                false => format!("✗ {} ({})", c.label, c.failing.join(", ")),
            })
            .collect();
        if checks.iter().all(crate::app::world::EndCheck::holds) {
            self.say(format!(
                "the recipe is done and the end condition holds: {}",
                marks.join("  ")
            ));
        } else {
            self.warn(format!(
                "every action of the plan is done, but the end condition does not hold: {}; \
                 safe-shutdown plans the rest",
                marks.join("  ")
            ));
        }
    }

    /// After an action completes, run the next one when the mode allows it.
    pub(super) fn continue_execution(&mut self, finished_step: usize, out: &mut Vec<Effect>) {
        let next = self.state.plan.current();
        let go = match (self.state.exec, next) {
            (_, None) => {
                self.state.exec = ExecMode::Manual;
                self.plan_done();
                false
            }
            (ExecMode::Step, Some((step, _))) => {
                if step != finished_step {
                    self.state.exec = ExecMode::Manual;
                }
                step == finished_step
            }
            (ExecMode::Auto, Some(at)) => {
                let waits = self
                    .state
                    .plan
                    .action(at)
                    .is_some_and(|a| waits_on_food(&a.action));
                if waits {
                    self.state.exec = ExecMode::Manual;
                    self.say("auto paused before a step that waits on the food: approve it");
                }
                !waits
            }
            _ => false,
        };
        if go {
            self.approve_next(out);
        }
    }
}
