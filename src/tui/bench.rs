//! The console under load: the real application core, services and recogniser on a
//! session in the simulated kitchen, watched while the operator scrolls. The session is
//! cooked (convert, plan, auto, approve) up to the heat step whose food state the
//! recogniser watches; then arrow keys arrive at a key-repeat rate (or flat out), each
//! applied through the keymap and drawn on an in-memory terminal, while the
//! recogniser's reports arrive and are drawn as the console's event loop draws them.
//! It measures the recognition frames per second seen by the console and the time from
//! each key to its redrawn screen.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::layout::Rect;
use tokio::sync::mpsc::UnboundedReceiver;

use super::draw::{Ui, draw};
use super::input::messages;
use super::terminal::FRAME;
use crate::app::clock::{Clock, ScaledClock};
use crate::app::command::{Command, Pane};
use crate::app::effect::{Message, Report};
use crate::app::execution::{Recognition, RecognitionError};
use crate::app::recognition::SessionRecognition;
use crate::app::runtime::{Runtime, channel};
use crate::app::services::{KitchenServices, ServiceError, ServiceOptions, SessionSetup};
use crate::app::state::WorkStatus;
use crate::app::update::App;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The session cannot be opened.
    #[error("session: {0}")]
    Session(#[from] ServiceError),
    /// The session's recognisers cannot be read.
    #[error("session: {0}")]
    Recognition(#[from] RecognitionError),
    /// The kitchen did not get to the watched step in time.
    #[error("{0}")]
    Kitchen(String),
    /// The in-memory terminal failed (it does not, but its API can).
    #[error("drawing: {0}")]
    Draw(String),
    /// The async runtime could not start.
    #[error("runtime: {0}")]
    Runtime(#[from] std::io::Error),
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// The session directory (one whose recipe heats something under a camera).
    pub session: std::path::PathBuf,
    /// The kitchen's speed relative to real time (at 1 the camera delivers its 10
    /// frames per second).
    pub speed: f64,
    /// Keys per second, or `None` to send them flat out.
    pub key_rate: Option<f64>,
    /// Seconds of scrolling to measure.
    pub seconds: f64,
    /// The terminal's size.
    pub width: u16,
    pub height: u16,
    /// The simulated kitchen's seed.
    pub seed: u64,
}

/// The figures.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// Seconds measured.
    pub seconds: f64,
    /// Keys applied and drawn.
    pub keys: usize,
    /// Screens drawn in all (keys and reports).
    pub draws: usize,
    /// Recognition results that reached the console while scrolling.
    pub recognition_frames: usize,
    /// The same, per second.
    pub recognition_fps: f64,
    /// Frames per second the kitchen's camera delivers at this speed.
    pub camera_fps: f64,
    /// Key press to redrawn screen, in milliseconds: mean, 99th percentile, worst.
    pub key_to_screen_ms: (f64, f64, f64),
    /// What was watched.
    pub target: String,
}

impl BenchReport {
    /// The figures as the command prints them.
    pub fn describe(&self, options: &BenchOptions) -> String {
        let (mean, p99, max) = self.key_to_screen_ms;
        format!(
            "watching {} at {}x real time, {}x{} terminal, keys {}\n\
             recognition: {} frames in {:.1} s = {:.1} frames/s (camera: {:.1} frames/s)\n\
             keys: {} scroll keys, {} screens drawn; key press to screen: mean {mean:.2} ms, p99 {p99:.2} ms, worst {max:.2} ms",
            self.target,
            options.speed,
            options.width,
            options.height,
            options
                .key_rate
                .map_or_else(|| "flat out".to_string(), |r| format!("at {r:.0} Hz")),
            self.recognition_frames,
            self.seconds,
            self.recognition_fps,
            self.camera_fps,
            self.keys,
            self.draws,
        )
    }
}

struct Harness {
    app: App,
    effects: Runtime,
    inbox: UnboundedReceiver<Message>,
    confidences: usize,
}

impl Harness {
    fn apply(&mut self, message: Message) {
        if matches!(message, Message::Report(Report::Confidence { .. })) {
            self.confidences += 1;
        }
        for effect in self.app.update(message) {
            self.effects.run(effect);
        }
    }

    fn command(&mut self, command: Command) {
        self.apply(Message::Command(command));
    }

    /// Applies what the background sent; true when anything arrived.
    fn drain(&mut self) -> bool {
        let mut any = false;
        while let Ok(message) = self.inbox.try_recv() {
            self.apply(message);
            any = true;
        }
        any
    }

    /// Applies reports until `done` holds.
    fn until(
        &mut self,
        what: &str,
        timeout: Duration,
        done: impl Fn(&App) -> bool,
    ) -> Result<(), BenchError> {
        let start = Instant::now();
        while !done(&self.app) {
            if start.elapsed() > timeout {
                let message = self.app.state().message.clone().map(|(_, m)| m);
                return Err(BenchError::Kitchen(format!(
                    "timed out after {:.0} s waiting for {what} (status: {})",
                    timeout.as_secs_f64(),
                    message.unwrap_or_default()
                )));
            }
            if !self.drain() {
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        Ok(())
    }
}

fn key(code: KeyCode) -> Event {
    Event::Key(KeyEvent::new(code, KeyModifiers::NONE))
}

/// Cooks the session up to its first watched step, then scrolls while it is watched.
pub fn run(options: &BenchOptions, ui: &mut Ui) -> Result<BenchReport, BenchError> {
    let setup = SessionSetup::open(&options.session, "person-set")?;
    let recognition = SessionRecognition::open(&options.session)?;
    let clock: Arc<dyn Clock> = Arc::new(ScaledClock::new(options.speed));
    let mut service_options = ServiceOptions {
        clock: clock.clone(),
        recognition: Arc::new(recognition) as Arc<dyn Recognition>,
        ..ServiceOptions::default()
    };
    service_options.sim.seed = options.seed;
    let camera_fps = service_options.sim.fps * options.speed;
    let checker = setup.checker();
    let services = Arc::new(KitchenServices::with_options(setup, service_options));
    let app = App::new(services.opening_state(), clock, checker);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let _entered = runtime.enter();
    let (reporter, inbox) = channel();
    let mut h = Harness {
        app,
        effects: Runtime::new(services, reporter),
        inbox,
        confidences: 0,
    };
    let slow = Duration::from_secs_f64(600.0 / options.speed.max(0.01) + 60.0);

    h.command(Command::Convert);
    h.until("the conversion", Duration::from_secs(60), |a| {
        a.state().conversion.status != WorkStatus::Running
    })?;
    h.command(Command::Plan);
    h.until("the plan", Duration::from_secs(120), |a| {
        a.state().plan.status != WorkStatus::Running
    })?;
    if h.app.state().plan.steps.is_empty() {
        return Err(BenchError::Kitchen("the session did not plan".into()));
    }
    // Auto mode runs the actions before the first wait on the food, then approve runs it.
    h.command(Command::Auto);
    h.until("the actions before the watched step", slow, |a| {
        !a.state().robot.moving && a.state().plan.current().is_some()
    })?;
    h.command(Command::Approve);
    h.until("the recogniser to watch", slow, |a| {
        a.state().recognition.target.is_some() && !a.state().recognition.samples.is_empty()
    })?;
    let target = h
        .app
        .state()
        .recognition
        .target
        .as_ref()
        .map(ToString::to_string)
        .unwrap_or_default();
    h.command(Command::Focus(Pane::World));

    let size = Rect::new(0, 0, options.width, options.height);
    let mut terminal = Terminal::new(TestBackend::new(options.width, options.height))
        .map_err(|e| BenchError::Draw(e.to_string()))?;
    let mut latencies = Vec::new();
    let mut draws = 0usize;
    let key_period = options.key_rate.map(|r| Duration::from_secs_f64(1.0 / r));
    let start = Instant::now();
    let end = start + Duration::from_secs_f64(options.seconds);
    let confidences_before = h.confidences;
    let mut next_key = start;
    let mut last_draw = start - FRAME;
    let mut dirty = false;
    let mut sent = 0usize;
    while Instant::now() < end && h.app.state().recognition.target.is_some() {
        let now = Instant::now();
        if now >= next_key {
            // Twenty keys down, twenty up: the selection moves through the facts.
            let code = if (sent / 20).is_multiple_of(2) {
                KeyCode::Down
            } else {
                KeyCode::Up
            };
            let pressed = Instant::now();
            for message in messages(&key(code), h.app.state(), &ui.keymap, size) {
                h.apply(message);
            }
            terminal
                .draw(|frame| draw(frame, h.app.state(), ui))
                .map_err(|e| BenchError::Draw(e.to_string()))?;
            latencies.push(pressed.elapsed().as_secs_f64() * 1e3);
            last_draw = Instant::now();
            draws += 1;
            dirty = false;
            sent += 1;
            next_key = match key_period {
                Some(period) => next_key + period,
                None => Instant::now(),
            };
        }
        dirty |= h.drain();
        if dirty && Instant::now() >= last_draw + FRAME {
            terminal
                .draw(|frame| draw(frame, h.app.state(), ui))
                .map_err(|e| BenchError::Draw(e.to_string()))?;
            last_draw = Instant::now();
            draws += 1;
            dirty = false;
        }
        if key_period.is_some() {
            let wake = next_key.min(last_draw + FRAME).min(end);
            let now = Instant::now();
            if wake > now {
                std::thread::sleep((wake - now).min(Duration::from_millis(2)));
            }
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let frames = h.confidences - confidences_before;
    h.command(Command::Stop);
    std::thread::sleep(Duration::from_millis(50));
    h.drain();
    latencies.sort_by(f64::total_cmp);
    let mean = latencies.iter().sum::<f64>() / latencies.len().max(1) as f64;
    let p99 = latencies
        .get((latencies.len() as f64 * 0.99) as usize)
        .or(latencies.last())
        .copied()
        .unwrap_or(0.0);
    let max = latencies.last().copied().unwrap_or(0.0);
    Ok(BenchReport {
        seconds,
        keys: latencies.len(),
        draws,
        recognition_frames: frames,
        recognition_fps: frames as f64 / seconds.max(1e-9),
        camera_fps,
        key_to_screen_ms: (mean, p99, max),
        target,
    })
}
