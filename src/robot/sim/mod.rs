//! The simulated kitchen, souschef's default robot: a symbolic world advanced by the
//! PDDL effects of completed actions, heat physics per burner, and a camera over the
//! frying pan and the pot. It runs on its caller's clock, so a test can run minutes of
//! cooking in a fraction of a second, and it records the true time of every state
//! change so that recognition can be judged. Faults can be injected on demand: an
//! action fails, the camera drops out, the robot disconnects, an action is very slow.

pub mod look;
pub mod physics;
pub mod render;
pub mod timeline;

use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use std::time::Duration;

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use self::physics::{Crossing, Level, Physics, Portion, VesselKind};
use self::render::Renderer;
use super::world::{ActionModel, AtomSet};
use super::{
    ActionId, CameraFrame, Completion, ConnectionState, FrameImage, GroundAction, GroundTruth,
    RenderedFrame, Robot, RobotError, RobotEvent, TrueChange, ViewInfo,
};
use crate::pddl::ground::GroundAtom;

/// The longest stretch of the past a poll films: a camera takes pictures of the
/// present, so when the kitchen is advanced over a longer stretch at once (its driver
/// fell behind, on a loaded machine or at a high `--speed`), the frames before it are
/// never taken. Without this bound a driver that falls behind gets more frames to
/// handle on its next poll, falls further behind, and memory grows without end.
pub(crate) const CAMERA_BACKLOG: Duration = Duration::from_secs(10);

/// ROS stamp of the simulation's time zero (2023-11-14 22:13:20 UTC), so that frame
/// stamps look like a robot's.
pub(crate) const DEFAULT_EPOCH: Duration = Duration::from_secs(1_700_000_000);

/// Settings of a simulated kitchen.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Seed of every random choice of the run.
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    /// Camera frames per second per view; 0 renders none.
    pub fps: f64,
    /// ROS stamp of simulation time zero.
    pub epoch: Duration,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 0,
            width: render::WIDTH,
            height: render::HEIGHT,
            fps: 10.0,
            epoch: DEFAULT_EPOCH,
        }
    }
}

/// A fault to inject into the simulated kitchen.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// The next action (or the next one with this name) fails halfway with `reason`.
    FailNext {
        action: Option<String>,
        reason: String,
    },
    /// No camera frames between the two simulation times.
    CameraDropout { from: Duration, until: Duration },
    /// The robot is unreachable between the two simulation times; what it does then is
    /// reported when it is back.
    Disconnect { from: Duration, until: Duration },
    /// The next action takes `factor` times its usual time.
    SlowNext { factor: f64 },
}

#[derive(Debug, Clone)]
struct Running {
    id: ActionId,
    action: GroundAction,
    started: Duration,
    /// When a robot-ended action completes.
    ends_at: Option<Duration>,
    /// When and why it fails, if an injected fault says so.
    fails_at: Option<(Duration, String)>,
    next_progress: Duration,
}

/// The simulated kitchen.
pub struct SimKitchen {
    config: SimConfig,
    model: Box<dyn ActionModel>,
    atoms: AtomSet,
    physics: Physics,
    views: Vec<(ViewInfo, VesselKind, Renderer)>,
    running: Option<Running>,
    faults: Vec<Fault>,
    /// Events the robot produced while unreachable.
    held: VecDeque<RobotEvent>,
    out: Vec<RobotEvent>,
    connected: bool,
    next_frame: Duration,
    /// Camera frames never taken because the kitchen was advanced over more than
    /// [`CAMERA_BACKLOG`] at once.
    skipped_frames: u64,
    /// Portions taken out of a vessel (in a hand or a bowl), by name.
    carried: HashMap<String, Portion>,
    rng: ChaCha8Rng,
}

/// Seconds an action usually takes on the robot.
fn base_duration(name: &str) -> f64 {
    match name {
        "move-to" => 6.0,
        "hold" => 4.0,
        "place" => 3.0,
        "pour" => 5.0,
        "transfer" => 6.0,
        "mix" => 12.0,
        "turn-on-stove" | "set-stove" | "turn-off-stove" => 3.0,
        "open-tap" | "close-tap" => 2.5,
        "fetch-water" => 8.0,
        _ => 4.0,
    }
}

impl SimKitchen {
    /// A kitchen whose actions follow `model`, starting from `atoms`.
    pub fn new(config: SimConfig, model: Box<dyn ActionModel>, atoms: AtomSet) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let physics = Physics::new(ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed));
        let views = [("pan", VesselKind::FryingPan), ("pot", VesselKind::Pot)]
            .into_iter()
            .map(|(name, kind)| {
                let renderer = Renderer::new(kind, config.width, config.height, config.seed);
                let info = ViewInfo {
                    name: name.to_string(),
                    vessel: kind.name().to_string(),
                    topic: view_topic(name),
                    width: config.width,
                    height: config.height,
                    content: Some(renderer.content_rect()),
                    entire: Some(renderer.entire_rect()),
                };
                (info, kind, renderer)
            })
            .collect();
        let mut kitchen = SimKitchen {
            config,
            model,
            atoms,
            physics,
            views,
            running: None,
            faults: Vec::new(),
            held: VecDeque::new(),
            out: Vec::new(),
            connected: true,
            next_frame: Duration::ZERO,
            skipped_frames: 0,
            carried: HashMap::new(),
            rng,
        };
        kitchen.sync_physics();
        kitchen
    }

    /// Starts the kitchen's clock at `t`, in the state it was built in: a kitchen made
    /// when a session has run for a while begins then, instead of living through (and
    /// filming) all the time before.
    pub(crate) fn start_at(&mut self, t: Duration) {
        if self.running.is_none() && self.physics.now < t {
            self.physics.now = t;
            self.next_frame = self.next_frame.max(t);
        }
    }

    /// Injects a fault.
    pub(crate) fn inject(&mut self, fault: Fault) {
        self.faults.push(fault);
    }

    /// The atoms that hold in the kitchen now.
    pub fn atoms(&self) -> &AtomSet {
        &self.atoms
    }

    /// The heat physics (temperatures, contents and their progress).
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// Ground truth: every state change so far with its simulation time.
    pub(crate) fn crossings(&self) -> &[Crossing] {
        self.physics.crossings()
    }

    fn true_changes_of(&self, crossings: &[Crossing]) -> Vec<TrueChange> {
        crossings
            .iter()
            .map(|c| TrueChange {
                ingredient: c.ingredient.clone(),
                vessel: c.vessel.name().to_string(),
                state: timeline::label_state(c.change).to_string(),
                stamp: self.stamp(c.at),
            })
            .collect()
    }

    /// The ROS stamp of a simulation time.
    pub fn stamp(&self, t: Duration) -> Duration {
        self.config.epoch + t
    }

    fn emit(&mut self, event: RobotEvent) {
        if self.connected {
            self.out.push(event);
        } else if !matches!(event, RobotEvent::Frame(_)) {
            self.held.push_back(event);
        }
    }

    fn disconnected_at(&self, t: Duration) -> bool {
        self.faults
            .iter()
            .any(|f| matches!(f, Fault::Disconnect { from, until } if *from <= t && t < *until))
    }

    fn camera_down_at(&self, t: Duration) -> bool {
        self.faults
            .iter()
            .any(|f| matches!(f, Fault::CameraDropout { from, until } if *from <= t && t < *until))
    }

    /// The next time after `t` at which the connection changes.
    fn next_connection_change(&self, t: Duration) -> Option<Duration> {
        self.faults
            .iter()
            .filter_map(|f| match f {
                Fault::Disconnect { from, until } => Some([*from, *until]),
                _ => None,
            })
            .flatten()
            .filter(|&x| x > t)
            .min()
    }

    /// Derives burners and vessel contents from the atoms.
    fn sync_physics(&mut self) {
        for kind in [VesselKind::FryingPan, VesselKind::Pot] {
            let vessel = kind.name();
            let lit = self.atoms.contains(&format!("(stove-on {vessel})"));
            let level = self
                .atoms
                .iter()
                .filter_map(|a| GroundAtom::parse(a))
                .find_map(
                    |atom| match (atom.predicate.as_str(), atom.args.as_slice()) {
                        ("heat-level", [v, level]) if v == vessel => Level::from_name(level),
                        _ => None,
                    },
                );
            self.physics.set_burner(
                kind,
                if lit {
                    Some(level.unwrap_or(Level::Middle))
                } else {
                    None
                },
            );
            let wanted: Vec<String> = self
                .atoms
                .iter()
                .filter_map(|a| GroundAtom::parse(a))
                .filter_map(
                    |atom| match (atom.predicate.as_str(), atom.args.as_slice()) {
                        ("in", [food, v]) if v == vessel => Some(food.clone()),
                        _ => None,
                    },
                )
                .collect();
            let present: Vec<String> = self
                .physics
                .vessel(kind)
                .contents
                .iter()
                .map(|p| p.name.clone())
                .collect();
            for name in present.iter().filter(|n| !wanted.contains(n)) {
                if let Some(portion) = self.physics.remove(kind, name) {
                    self.carried.insert(name.clone(), portion);
                }
            }
            for name in wanted.iter().filter(|n| !present.contains(n)) {
                match self.carried.remove(name) {
                    Some(portion) => self.physics.insert(kind, portion),
                    None => self.physics.add(kind, name),
                }
            }
        }
    }

    fn take_fault_for(&mut self, action: &GroundAction) -> (Option<String>, f64) {
        let mut reason = None;
        let mut factor = 1.0;
        if let Some(i) = self.faults.iter().position(|f| {
            matches!(f, Fault::FailNext { action: a, .. } if a.as_ref().is_none_or(|a| *a == action.name))
        }) && let Fault::FailNext { reason: r, .. } = self.faults.remove(i)
        {
            reason = Some(r);
        }
        if let Some(i) = self
            .faults
            .iter()
            .position(|f| matches!(f, Fault::SlowNext { .. }))
            && let Fault::SlowNext { factor: k } = self.faults.remove(i)
        {
            factor = k.max(0.0);
        }
        (reason, factor)
    }

    /// Camera frames never taken because a poll covered more than [`CAMERA_BACKLOG`].
    pub fn skipped_frames(&self) -> u64 {
        self.skipped_frames
    }

    /// Runs the world from the physics' time to `t`, emitting what happens on the way.
    fn run_until(&mut self, t: Duration) {
        if self.config.fps > 0.0
            && let Some(oldest) = t.checked_sub(CAMERA_BACKLOG)
            && self.next_frame < oldest
        {
            // Skip whole frame periods, so the frames keep their times on the grid.
            let step = 1.0 / self.config.fps;
            let behind = ((oldest - self.next_frame).as_secs_f64() / step).ceil() as u64;
            self.next_frame += Duration::from_secs_f64(step * behind as f64);
            self.skipped_frames += behind * self.views.len() as u64;
        }
        loop {
            let now = self.physics.now;
            let mut next = t;
            let mut consider = |x: Option<Duration>| {
                if let Some(x) = x
                    && x < next
                {
                    next = x.max(now);
                }
            };
            if let Some(r) = &self.running {
                consider(r.ends_at);
                consider(r.fails_at.as_ref().map(|(at, _)| *at));
                consider(Some(r.next_progress));
            }
            if self.config.fps > 0.0 {
                consider(Some(self.next_frame));
            }
            consider(self.next_connection_change(now));
            self.physics.advance_to(next);
            self.handle_at(next);
            if next >= t && !self.due_at(t) {
                break;
            }
        }
    }

    /// True when something is still due at `t` (so the loop must run once more).
    fn due_at(&self, t: Duration) -> bool {
        let frame_due = self.config.fps > 0.0 && self.next_frame <= t;
        let action_due = self.running.as_ref().is_some_and(|r| {
            r.ends_at.is_some_and(|e| e <= t)
                || r.fails_at.as_ref().is_some_and(|(f, _)| *f <= t)
                || r.next_progress <= t
        });
        frame_due || action_due || self.connected == self.disconnected_at(t)
    }

    fn handle_at(&mut self, t: Duration) {
        let down = self.disconnected_at(t);
        if down && self.connected {
            self.connected = false;
            self.out
                .push(RobotEvent::Connection(ConnectionState::Disconnected {
                    reason: "the simulated robot stopped answering".into(),
                }));
        } else if !down && !self.connected {
            self.connected = true;
            self.out
                .push(RobotEvent::Connection(ConnectionState::Connected));
            let held: Vec<RobotEvent> = self.held.drain(..).collect();
            self.out.extend(held);
        }
        if let Some(running) = self.running.clone() {
            if let Some((at, reason)) = &running.fails_at
                && *at <= t
            {
                self.running = None;
                self.emit(RobotEvent::Failed {
                    id: running.id,
                    reason: reason.clone(),
                });
            } else if running.ends_at.is_some_and(|e| e <= t) {
                self.complete(running.id, &running.action);
            } else if running.next_progress <= t {
                let fraction = running.ends_at.map(|e| {
                    let total = (e - running.started).as_secs_f64().max(1e-6);
                    ((t - running.started).as_secs_f64() / total).clamp(0.0, 1.0) as f32
                });
                let note = self.progress_note(&running.action);
                if let Some(r) = &mut self.running {
                    r.next_progress = t + Duration::from_secs(1);
                }
                self.emit(RobotEvent::Progress {
                    id: running.id,
                    fraction,
                    note,
                });
            }
        }
        if self.config.fps > 0.0 && self.next_frame <= t {
            if !self.camera_down_at(t) {
                self.render_frames(t);
            }
            let step = Duration::from_secs_f64(1.0 / self.config.fps);
            while self.next_frame <= t {
                self.next_frame += step;
            }
        }
    }

    fn progress_note(&self, action: &GroundAction) -> String {
        match action.completion() {
            Completion::ByRobot => format!("{} in progress", action.name),
            Completion::ByExecutor => {
                let vessel = action.vessel().and_then(VesselKind::from_name);
                match vessel {
                    Some(kind) => format!(
                        "{} at {:.0} °C",
                        kind.name(),
                        self.physics.vessel(kind).temp_c
                    ),
                    None => format!("{} in progress", action.name),
                }
            }
        }
    }

    fn complete(&mut self, id: ActionId, action: &GroundAction) {
        self.running = None;
        match self.model.apply(action, &mut self.atoms) {
            Ok(()) => {
                self.sync_physics();
                self.emit(RobotEvent::Done { id });
            }
            Err(refused) => self.emit(RobotEvent::Failed {
                id,
                reason: refused.to_string(),
            }),
        }
    }

    /// Films every view. A frame goes out as the JPEG a camera over rosbridge sends,
    /// at the quality of the simulator's recordings, so that the recogniser decodes it
    /// (at the gazing area's size) as training decoded those recordings. Raw pixels,
    /// read at full size and without JPEG's loss, put a probe fitted to the one off
    /// on the other: a looking-back egg probe by 6.5 s on average.
    fn render_frames(&mut self, t: Duration) {
        let stamp = self.config.epoch + t;
        let seconds = t.as_secs_f64();
        let mut frames = Vec::with_capacity(self.views.len());
        for (info, kind, renderer) in &mut self.views {
            let mut image = RgbImage::new(info.width, info.height);
            renderer.render(self.physics.vessel(*kind), seconds, &mut image);
            frames.push(CameraFrame {
                view: info.name.clone(),
                stamp,
                image: FrameImage::Rendered(Arc::new(RenderedFrame::new(
                    image,
                    timeline::JPEG_QUALITY,
                ))),
            });
        }
        for frame in frames {
            self.emit(RobotEvent::Frame(frame));
        }
    }
}

/// The topic a simulated view's frames are recorded under.
pub fn view_topic(view: &str) -> String {
    format!("/kitchen/{view}/image/compressed")
}

impl Robot for SimKitchen {
    fn views(&self) -> Vec<ViewInfo> {
        self.views.iter().map(|(info, _, _)| info.clone()).collect()
    }

    fn ground_truth(&self) -> Option<&dyn GroundTruth> {
        Some(self)
    }

    fn connection(&self) -> ConnectionState {
        if self.connected {
            ConnectionState::Connected
        } else {
            ConnectionState::Disconnected {
                reason: "the simulated robot stopped answering".into(),
            }
        }
    }

    fn execute(
        &mut self,
        now: Duration,
        id: ActionId,
        action: &GroundAction,
    ) -> Result<(), RobotError> {
        self.run_until(now);
        if !self.connected {
            return Err(RobotError::NotConnected(
                "the simulated robot stopped answering".into(),
            ));
        }
        if let Some(running) = &self.running {
            return Err(RobotError::Busy {
                running: running.id,
                requested: id,
            });
        }
        let (fault, factor) = self.take_fault_for(action);
        let start = self.physics.now;
        // Check that the action can be carried out in the world as it is.
        let mut trial = self.atoms.clone();
        if let Err(refused) = self.model.apply(action, &mut trial) {
            self.emit(RobotEvent::Failed {
                id,
                reason: refused.to_string(),
            });
            return Ok(());
        }
        let usual = base_duration(&action.name) * self.rng.random_range(0.85..1.15) * factor;
        let ends_at = match action.completion() {
            Completion::ByRobot => Some(start + Duration::from_secs_f64(usual)),
            Completion::ByExecutor => None,
        };
        let fails_at = fault.map(|reason| {
            let halfway = if ends_at.is_some() { usual / 2.0 } else { 1.0 };
            (start + Duration::from_secs_f64(halfway), reason)
        });
        self.running = Some(Running {
            id,
            action: action.clone(),
            started: start,
            ends_at,
            fails_at,
            next_progress: start + Duration::from_secs(1),
        });
        Ok(())
    }

    fn finish(&mut self, now: Duration, id: ActionId) -> Result<(), RobotError> {
        self.run_until(now);
        if !self.connected {
            return Err(RobotError::NotConnected(
                "the simulated robot stopped answering".into(),
            ));
        }
        match &self.running {
            Some(r) if r.id == id => {
                let action = r.action.clone();
                self.complete(id, &action);
                Ok(())
            }
            _ => Err(RobotError::NotRunning(id)),
        }
    }

    fn stop(&mut self, now: Duration) {
        self.run_until(now);
        let id = self.running.take().map(|r| r.id);
        // A stop reaches the robot even through a bad link: it is a local e-stop.
        self.out.push(RobotEvent::Stopped { id });
    }

    fn poll(&mut self, now: Duration) -> Vec<RobotEvent> {
        self.run_until(now);
        std::mem::take(&mut self.out)
    }
}

/// The simulator knows its physics, so it knows when the food really changed.
impl GroundTruth for SimKitchen {
    fn true_changes(&self) -> Vec<TrueChange> {
        self.true_changes_of(self.crossings())
    }

    fn true_changes_left_alone(&self, horizon: Duration) -> Vec<TrueChange> {
        // The same physics run on, burners as they are, on a copy: the kitchen itself
        // stays at its present time.
        let mut ahead = self.physics.clone();
        ahead.advance_to(self.physics.now + horizon);
        self.true_changes_of(ahead.crossings())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::world::TaskModel;
    use crate::robot::world::tests::task_from;

    fn kitchen(fps: f64) -> SimKitchen {
        let task = task_from(
            &[
                "(in butter frying-pan)",
                "(holding arm1 butter)",
                "(stove-on frying-pan)",
                "(heat-level frying-pan middle)",
                "(heated butter frying-pan melt)",
            ],
            &["(holding arm1 butter)"],
            &[
                (
                    "pour",
                    &["butter", "frying-pan", "arm1", "stove"],
                    &["(holding arm1 butter)"],
                    &["(in butter frying-pan)"],
                    &[],
                ),
                (
                    "turn-on-stove",
                    &["frying-pan", "arm2"],
                    &["!(stove-on frying-pan)"],
                    &["(stove-on frying-pan)", "(heat-level frying-pan middle)"],
                    &[],
                ),
                (
                    "heat",
                    &["butter", "frying-pan", "melt"],
                    &["(stove-on frying-pan)", "(in butter frying-pan)"],
                    &["(heated butter frying-pan melt)"],
                    &[],
                ),
            ],
        );
        let model = TaskModel::new(Arc::new(task));
        let atoms = model.initial_atoms();
        SimKitchen::new(
            SimConfig {
                fps,
                seed: 9,
                ..SimConfig::default()
            },
            Box::new(model),
            atoms,
        )
    }

    fn frame_stamps(events: &[RobotEvent]) -> Vec<Duration> {
        events
            .iter()
            .filter_map(|e| match e {
                RobotEvent::Frame(f) => Some(f.stamp),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn frames_go_out_as_the_jpeg_of_the_recordings_encoded_once() {
        let mut sim = kitchen(10.0);
        let events = sim.poll(Duration::from_millis(100));
        let frame = events
            .iter()
            .find_map(|e| match e {
                RobotEvent::Frame(f) => Some(f.clone()),
                _ => None,
            })
            .expect("a frame");
        let FrameImage::Rendered(rendered) = &frame.image else {
            panic!("a rendered frame: {:?}", frame.view);
        };
        let bytes = rendered.jpeg().unwrap();
        // The bytes are those a recording of the same picture holds, and every reader
        // of the frame (a clone shares it) gets the same encoding.
        let recorded =
            crate::robot::encode_jpeg(rendered.pixels(), timeline::JPEG_QUALITY).unwrap();
        assert_eq!(bytes, recorded.as_slice());
        let copy = frame.clone();
        match copy.image.contents() {
            crate::robot::FrameContents::Encoded(again) => {
                assert!(std::ptr::eq(again.as_ptr(), bytes.as_ptr()));
            }
            crate::robot::FrameContents::Raw(_) => panic!("read as raw pixels"),
        }
        let decoded = image::load_from_memory(bytes).unwrap().to_rgb8();
        assert_eq!(decoded.dimensions(), rendered.pixels().dimensions());
    }

    #[test]
    fn a_poll_after_a_long_stall_films_only_the_recent_past() {
        let mut sim = kitchen(10.0);
        let views = sim.views().len();
        // Kept up with: every frame of every view, 10 a second from time zero.
        let mut stamps = Vec::new();
        for i in 1..=20 {
            stamps.extend(frame_stamps(&sim.poll(Duration::from_millis(100 * i))));
        }
        assert_eq!(stamps.len(), 21 * views);
        assert_eq!(sim.skipped_frames(), 0);
        // A driver that stalled for a minute: only the last CAMERA_BACKLOG is filmed,
        // on the same 10 Hz grid, up to the present.
        let now = Duration::from_secs(62);
        let late = frame_stamps(&sim.poll(now));
        let per_view = (CAMERA_BACKLOG.as_secs_f64() * 10.0).round() as usize;
        assert!(
            (per_view * views..=(per_view + 1) * views).contains(&late.len()),
            "{} frames",
            late.len()
        );
        let epoch = sim.stamp(Duration::ZERO);
        let newest = late.iter().max().unwrap().saturating_sub(epoch);
        let oldest = late.iter().min().unwrap().saturating_sub(epoch);
        assert!(now - newest < Duration::from_millis(100), "{newest:?}");
        assert!(now - oldest <= CAMERA_BACKLOG, "{oldest:?}");
        for t in &late {
            let ms = t.saturating_sub(epoch).as_millis();
            assert!(ms % 100 < 2 || ms % 100 > 98, "off the grid: {ms} ms");
        }
        assert_eq!(
            sim.skipped_frames() as usize + late.len(),
            (621 - 21) * views,
            "every frame period is either filmed or counted as skipped"
        );
    }

    fn run_to_end(sim: &mut SimKitchen, from: f64, id: ActionId) -> (f64, Vec<RobotEvent>) {
        let mut t = from;
        let mut seen = Vec::new();
        while t < from + 120.0 {
            t += 0.25;
            for e in sim.poll(Duration::from_secs_f64(t)) {
                let end = matches!(e, RobotEvent::Done { id: i } | RobotEvent::Failed { id: i, .. } if i == id);
                seen.push(e);
                if end {
                    return (t, seen);
                }
            }
        }
        (t, seen)
    }

    #[test]
    fn actions_take_time_then_change_the_world_and_the_physics() {
        let mut sim = kitchen(0.0);
        let pour = GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]);
        sim.execute(Duration::ZERO, 1, &pour).unwrap();
        assert!(
            sim.poll(Duration::from_secs(1))
                .iter()
                .all(|e| !matches!(e, RobotEvent::Done { .. }))
        );
        let (t, events) = run_to_end(&mut sim, 1.0, 1);
        assert!(
            (4.0..6.5).contains(&t),
            "pouring takes a few seconds, took {t}"
        );
        assert!(events.iter().any(
            |e| matches!(e, RobotEvent::Progress { fraction: Some(f), .. } if *f > 0.0 && *f < 1.0)
        ));
        assert!(matches!(events.last(), Some(RobotEvent::Done { id: 1 })));
        assert!(sim.atoms().contains("(in butter frying-pan)"));
        assert_eq!(sim.physics().pan.contents.len(), 1);

        let on = GroundAction::new("turn-on-stove", &["frying-pan", "arm2"]);
        sim.execute(Duration::from_secs_f64(t), 2, &on).unwrap();
        let (t, _) = run_to_end(&mut sim, t, 2);
        assert_eq!(sim.physics().pan.burner, Some(Level::Middle));

        // Heating is open-ended: it runs until the executor finishes it.
        let heat = GroundAction::new("heat", &["butter", "frying-pan", "melt"]);
        sim.execute(Duration::from_secs_f64(t), 3, &heat).unwrap();
        let events = sim.poll(Duration::from_secs_f64(t + 200.0));
        assert!(!events.iter().any(|e| matches!(e, RobotEvent::Done { .. })));
        let melted = sim
            .crossings()
            .iter()
            .find(|c| c.change == physics::Change::ButterMelting)
            .unwrap();
        assert!(
            melted.at.as_secs_f64() > t,
            "the butter melts after the burner is lit"
        );
        sim.finish(Duration::from_secs_f64(t + 200.0), 3).unwrap();
        let events = sim.poll(Duration::from_secs_f64(t + 200.5));
        assert!(
            matches!(events.as_slice(), [RobotEvent::Done { id: 3 }]),
            "{events:?}"
        );
        assert!(sim.atoms().contains("(heated butter frying-pan melt)"));
    }

    #[test]
    fn a_change_still_to_come_when_left_alone_is_known_ahead() {
        let mut sim = kitchen(0.0);
        let pour = GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]);
        sim.execute(Duration::ZERO, 1, &pour).unwrap();
        let (t, _) = run_to_end(&mut sim, 0.0, 1);
        let on = GroundAction::new("turn-on-stove", &["frying-pan", "arm2"]);
        sim.execute(Duration::from_secs_f64(t), 2, &on).unwrap();
        let (t, _) = run_to_end(&mut sim, t, 2);
        assert!(sim.true_changes().is_empty());
        let ahead = sim.true_changes_left_alone(Duration::from_secs(600));
        assert_eq!(ahead.len(), 1, "{ahead:?}");
        assert_eq!(ahead[0].state, "melted-butter");
        // Looking ahead leaves the kitchen where it was, and the change then happens
        // when the forecast said.
        assert!(sim.true_changes().is_empty());
        sim.poll(Duration::from_secs_f64(t + 600.0));
        assert_eq!(sim.true_changes(), ahead);
    }

    #[test]
    fn an_impossible_action_fails_with_the_reason() {
        let mut sim = kitchen(0.0);
        let heat = GroundAction::new("heat", &["butter", "frying-pan", "melt"]);
        sim.execute(Duration::ZERO, 1, &heat).unwrap();
        let events = sim.poll(Duration::from_millis(10));
        match events.as_slice() {
            [RobotEvent::Failed { id: 1, reason }] => {
                assert!(reason.contains("stove-on"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn injected_faults_fail_slow_disconnect_and_blind() {
        let mut sim = kitchen(10.0);
        sim.inject(Fault::FailNext {
            action: Some("pour".into()),
            reason: "the butter slipped".into(),
        });
        let pour = GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]);
        sim.execute(Duration::ZERO, 1, &pour).unwrap();
        let (t, events) = run_to_end(&mut sim, 0.0, 1);
        assert!(
            matches!(events.last(), Some(RobotEvent::Failed { reason, .. }) if reason == "the butter slipped")
        );
        assert!(
            !sim.atoms().contains("(in butter frying-pan)"),
            "a failed action changes nothing"
        );

        sim.inject(Fault::SlowNext { factor: 10.0 });
        sim.execute(Duration::from_secs_f64(t), 2, &pour).unwrap();
        let (t2, _) = run_to_end(&mut sim, t, 2);
        assert!(t2 - t > 35.0, "slow pour took {}", t2 - t);

        // Disconnected: no frames, no confirmations until the link is back; then the
        // confirmation arrives exactly once.
        let on = GroundAction::new("turn-on-stove", &["frying-pan", "arm2"]);
        let start = Duration::from_secs_f64(t2);
        sim.execute(start, 3, &on).unwrap();
        sim.inject(Fault::Disconnect {
            from: start + Duration::from_secs(1),
            until: start + Duration::from_secs(10),
        });
        let during = sim.poll(start + Duration::from_secs(9));
        assert!(matches!(
            during.last(),
            Some(RobotEvent::Connection(ConnectionState::Disconnected { .. }))
        ));
        assert!(!during.iter().any(|e| matches!(e, RobotEvent::Done { .. })));
        assert!(sim.execute(start + Duration::from_secs(9), 4, &on).is_err());
        let after = sim.poll(start + Duration::from_secs(11));
        assert!(matches!(
            after.first(),
            Some(RobotEvent::Connection(ConnectionState::Connected))
        ));
        assert_eq!(
            after
                .iter()
                .filter(|e| matches!(e, RobotEvent::Done { id: 3 }))
                .count(),
            1
        );

        let now = start + Duration::from_secs(11);
        sim.inject(Fault::CameraDropout {
            from: now,
            until: now + Duration::from_secs(5),
        });
        let frames = |events: &[RobotEvent]| {
            events
                .iter()
                .filter(|e| matches!(e, RobotEvent::Frame(_)))
                .count()
        };
        assert_eq!(frames(&sim.poll(now + Duration::from_millis(4950))), 0);
        let back = frames(&sim.poll(now + Duration::from_millis(5950)));
        assert!((19..=21).contains(&back), "10 Hz on two views: {back}");
    }

    #[test]
    fn a_kitchen_started_late_films_only_from_its_start() {
        let mut sim = kitchen(10.0);
        sim.start_at(Duration::from_secs(3600));
        let frames = |events: &[RobotEvent]| {
            events
                .iter()
                .filter(|e| matches!(e, RobotEvent::Frame(_)))
                .count()
        };
        // An hour of idle console before the kitchen started is not filmed.
        let first = sim.poll(Duration::from_secs(3601));
        assert!(
            (2..=2 * 11).contains(&frames(&first)),
            "{} frames",
            frames(&first)
        );
    }

    #[test]
    fn stop_cancels_the_running_action() {
        let mut sim = kitchen(0.0);
        let pour = GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]);
        sim.execute(Duration::ZERO, 1, &pour).unwrap();
        sim.stop(Duration::from_secs(1));
        let events = sim.poll(Duration::from_secs(30));
        assert!(
            matches!(events.last(), Some(RobotEvent::Stopped { id: Some(1) })),
            "{events:?}"
        );
        assert!(!events.iter().any(|e| matches!(e, RobotEvent::Done { .. })));
        assert!(!sim.atoms().contains("(in butter frying-pan)"));
    }
}
