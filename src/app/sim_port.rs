//! The console's link to the simulated kitchen: a driver thread owns the robot, runs
//! approved actions on the wall clock, polls it, and turns its events into reports
//! (action done with the world it leaves, failures, stops, connection changes, and the
//! gazing-area crop of the vessel being cooked in).

use std::collections::{BTreeSet, HashMap};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::{Duration, Instant};

use image::imageops::FilterType;

use super::effect::Report;
use super::runtime::Reporter;
use super::state::{Connection, Picture, next_picture_generation};
use crate::pddl::task::Task;
use crate::pddl::{ground::ground, parse_domain, parse_problem};
use crate::recipe::compile::problem_text;
use crate::recipe::goals::end_condition;
use crate::recipe::{Atom, Scene};
use crate::robot::sim::world::TaskModel;
use crate::robot::sim::{SimConfig, SimKitchen};
use crate::robot::{
    ActionId, Completion, ConnectionState, FrameImage, GroundAction, Robot, RobotEvent,
};

/// How often the driver polls the robot.
const POLL: Duration = Duration::from_millis(40);
/// The longest side of a crop sent to the screen.
const CROP_SIZE: u32 = 96;

/// Grounds the kitchen task of a scene (and its extra objects) for the simulator's
/// action model.
pub fn kitchen_task(scene: &Scene, start: &BTreeSet<Atom>) -> Result<Task, String> {
    let domain = parse_domain(crate::recipe::bundled::DOMAIN, "pddl/kitchen/domain.pddl")
        .map_err(|d| d.to_string())?;
    let text = problem_text("console-kitchen", scene, start, &end_condition());
    let problem = parse_problem(&text, "console-kitchen.pddl").map_err(|d| d.to_string())?;
    ground(&domain, &problem)
        .map(|grounded| grounded.task)
        .map_err(|e| e.to_string())
}

enum Order {
    Start {
        task: Arc<Task>,
        atoms: BTreeSet<String>,
    },
    Execute {
        step: usize,
        action: usize,
        text: String,
        reports: Reporter,
    },
    Finish {
        reports: Reporter,
    },
    Stop {
        reports: Reporter,
    },
}

/// A handle on the driver thread; dropping it ends the thread.
pub struct SimPort {
    orders: Sender<Order>,
}

impl SimPort {
    /// Starts the driver thread (the kitchen itself is built by [`SimPort::start`]).
    pub fn spawn(reports: Reporter) -> Self {
        let (orders, inbox) = channel();
        // When the thread cannot start, the orders channel is closed and every order
        // reports that the kitchen is not running.
        let _driver = std::thread::Builder::new()
            .name("sim-kitchen".into())
            .spawn(move || Driver::new(reports).run(inbox));
        SimPort { orders }
    }

    /// Builds (or rebuilds) the kitchen from a task and its current atoms.
    pub fn start(&self, task: Arc<Task>, atoms: BTreeSet<String>) {
        let _ = self.orders.send(Order::Start { task, atoms });
    }

    /// Runs one approved action.
    pub fn execute(&self, step: usize, action: usize, text: &str, reports: Reporter) {
        let order = Order::Execute {
            step,
            action,
            text: text.to_string(),
            reports: reports.clone(),
        };
        if self.orders.send(order).is_err() {
            reports.report(Report::ActionFailed {
                step,
                action,
                reason: "the simulated kitchen is not running".into(),
            });
        }
    }

    /// Ends the running open-ended action (its food state was reached).
    pub fn finish(&self, reports: Reporter) {
        let _ = self.orders.send(Order::Finish { reports });
    }

    /// Stops the robot now.
    pub fn stop(&self, reports: Reporter) {
        if self
            .orders
            .send(Order::Stop {
                reports: reports.clone(),
            })
            .is_err()
        {
            reports.report(Report::Stopped);
        }
    }
}

struct Driver {
    reports: Reporter,
    kitchen: Option<SimKitchen>,
    started: Instant,
    next_id: ActionId,
    running: HashMap<ActionId, (usize, usize, GroundAction)>,
    frames: u64,
}

impl Driver {
    fn new(reports: Reporter) -> Self {
        Driver {
            reports,
            kitchen: None,
            started: Instant::now(),
            next_id: 1,
            running: HashMap::new(),
            frames: 0,
        }
    }

    fn now(&self) -> Duration {
        self.started.elapsed()
    }

    fn run(mut self, inbox: Receiver<Order>) {
        loop {
            match inbox.recv_timeout(POLL) {
                Ok(order) => self.order(order),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            self.poll();
        }
    }

    fn order(&mut self, order: Order) {
        let now = self.now();
        match order {
            Order::Start { task, atoms } => {
                let model = TaskModel::new(task);
                let config = SimConfig {
                    fps: 10.0,
                    ..SimConfig::default()
                };
                let mut kitchen = SimKitchen::new(config, Box::new(model), atoms);
                // Advance to now, so simulation time follows the wall clock from here.
                kitchen.poll(now);
                self.kitchen = Some(kitchen);
                self.running.clear();
                self.reports
                    .report(Report::Connection(Connection::Connected));
            }
            Order::Execute {
                step,
                action,
                text,
                reports,
            } => {
                let fail = |reason: String| {
                    reports.report(Report::ActionFailed {
                        step,
                        action,
                        reason,
                    });
                };
                let Some(ground) = GroundAction::parse(&text) else {
                    return fail(format!("`{text}` is not an action"));
                };
                let Some(kitchen) = self.kitchen.as_mut() else {
                    return fail("the simulated kitchen has not started (plan first)".into());
                };
                let id = self.next_id;
                self.next_id += 1;
                match kitchen.execute(now, id, &ground) {
                    Ok(()) => {
                        reports.report(Report::ActionStarted { step, action });
                        if ground.completion() == Completion::ByExecutor {
                            let target = ground.target_state().unwrap_or("the target").to_string();
                            reports.report(Report::NeedsConfirmation {
                                target,
                                reason:
                                    "No trained recogniser watches this state in the console yet"
                                        .to_string(),
                            });
                        }
                        self.running.insert(id, (step, action, ground));
                    }
                    Err(error) => fail(error.to_string()),
                }
            }
            Order::Finish { reports } => {
                let Some(kitchen) = self.kitchen.as_mut() else {
                    return;
                };
                let open_ended = self
                    .running
                    .iter()
                    .find(|(_, (_, _, a))| a.completion() == Completion::ByExecutor)
                    .map(|(id, _)| *id);
                match open_ended {
                    Some(id) => {
                        if let Err(error) = kitchen.finish(now, id) {
                            reports.report(Report::Log {
                                error: true,
                                text: error.to_string(),
                            });
                        }
                    }
                    None => reports.report(Report::Log {
                        error: true,
                        text: "no open-ended action is running".into(),
                    }),
                }
            }
            Order::Stop { reports } => match self.kitchen.as_mut() {
                Some(kitchen) => kitchen.stop(now),
                None => reports.report(Report::Stopped),
            },
        }
    }

    fn poll(&mut self) {
        let now = self.now();
        let Some(kitchen) = self.kitchen.as_mut() else {
            return;
        };
        let events = kitchen.poll(now);
        let atoms: Vec<String> = kitchen.atoms().iter().cloned().collect();
        let watched_vessel = self
            .running
            .values()
            .find(|(_, _, a)| a.completion() == Completion::ByExecutor)
            .and_then(|(_, _, a)| a.args.get(1).cloned());
        let views = kitchen.views();
        for event in events {
            match event {
                RobotEvent::Done { id } => {
                    if let Some((step, action, _)) = self.running.remove(&id) {
                        self.reports.report(Report::ActionDone {
                            step,
                            action,
                            facts: atoms.clone(),
                        });
                    }
                }
                RobotEvent::Failed { id, reason } => {
                    if let Some((step, action, _)) = self.running.remove(&id) {
                        self.reports.report(Report::ActionFailed {
                            step,
                            action,
                            reason,
                        });
                    }
                }
                RobotEvent::Stopped { id } => {
                    if let Some(id) = id {
                        self.running.remove(&id);
                    }
                    self.reports.report(Report::Stopped);
                }
                RobotEvent::Connection(state) => {
                    self.reports.report(Report::Connection(match state {
                        ConnectionState::Connected => Connection::Connected,
                        ConnectionState::Connecting { .. } => Connection::Connecting,
                        ConnectionState::Disconnected { .. } => Connection::Disconnected,
                    }));
                }
                RobotEvent::Frame(frame) => {
                    self.frames += 1;
                    let Some(vessel) = &watched_vessel else {
                        continue;
                    };
                    let Some(view) = views
                        .iter()
                        .find(|v| &v.vessel == vessel && v.name == frame.view)
                    else {
                        continue;
                    };
                    // Five crops a second are plenty for the operator's eye.
                    if !self.frames.is_multiple_of(2) {
                        continue;
                    }
                    if let (FrameImage::Rgb(rgb), Some(rect)) = (&frame.image, view.content) {
                        let width = rect.x1.saturating_sub(rect.x0).min(rgb.width());
                        let height = rect.y1.saturating_sub(rect.y0).min(rgb.height());
                        if width == 0 || height == 0 {
                            continue;
                        }
                        let crop = image::imageops::crop_imm(
                            rgb.as_ref(),
                            rect.x0,
                            rect.y0,
                            width,
                            height,
                        )
                        .to_image();
                        let scale = f64::from(CROP_SIZE) / f64::from(width.max(height));
                        let small = image::imageops::resize(
                            &crop,
                            ((f64::from(width) * scale) as u32).max(1),
                            ((f64::from(height) * scale) as u32).max(1),
                            FilterType::Triangle,
                        );
                        self.reports.report(Report::Crop(Picture {
                            width: small.width(),
                            height: small.height(),
                            rgb: small.into_raw(),
                            generation: next_picture_generation(),
                        }));
                    }
                }
                RobotEvent::Progress { .. } => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::effect::Message;
    use crate::app::runtime::channel;

    fn bundled_scene() -> (Scene, BTreeSet<Atom>) {
        let text =
            crate::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
        let scene = Scene::parse(text, "scene.pddl").unwrap();
        let init = scene.init.iter().cloned().collect();
        (scene, init)
    }

    fn next_report(inbox: &mut tokio::sync::mpsc::UnboundedReceiver<Message>) -> Report {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            match inbox.try_recv() {
                Ok(Message::Report(report)) => return report,
                Ok(_) => {}
                Err(_) => {
                    assert!(Instant::now() < deadline, "no report from the kitchen");
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
        }
    }

    #[test]
    fn approved_actions_run_in_the_simulated_kitchen_and_report_its_world() {
        let (scene, init) = bundled_scene();
        let task = kitchen_task(&scene, &init).unwrap();
        let atoms: BTreeSet<String> = init.iter().map(ToString::to_string).collect();
        let (reporter, mut inbox) = channel();
        let port = SimPort::spawn(reporter.clone());
        port.start(Arc::new(task), atoms);
        assert_eq!(
            next_report(&mut inbox),
            Report::Connection(Connection::Connected)
        );
        port.execute(0, 0, "(turn-on-stove frying-pan arm1)", reporter.clone());
        assert_eq!(
            next_report(&mut inbox),
            Report::ActionStarted { step: 0, action: 0 }
        );
        match next_report(&mut inbox) {
            Report::ActionDone {
                step: 0,
                action: 0,
                facts,
            } => {
                assert!(
                    facts.contains(&"(stove-on frying-pan)".to_string()),
                    "{facts:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        // An action whose preconditions do not hold fails with the robot's reason.
        port.execute(1, 0, "(fetch-water arm1)", reporter.clone());
        let mut failed = false;
        for _ in 0..3 {
            if let Report::ActionFailed {
                step: 1, reason, ..
            } = next_report(&mut inbox)
            {
                assert!(!reason.is_empty());
                failed = true;
                break;
            }
        }
        assert!(failed, "an impossible action must fail");
        port.stop(reporter);
        let mut stopped = false;
        for _ in 0..3 {
            if next_report(&mut inbox) == Report::Stopped {
                stopped = true;
                break;
            }
        }
        assert!(stopped);
    }
}
