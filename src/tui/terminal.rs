//! The terminal's lifecycle and the console's event loop.
//!
//! One `tokio::select!` waits on crossterm's event stream, the application channel and
//! a frame deadline. The screen is redrawn only when the state changed, at most once per
//! frame (60 Hz), so resize bursts and fast reports coalesce; a key press after a quiet
//! moment is drawn at once. A panic anywhere restores the terminal before the message
//! is printed.

use std::io::{self, Stdout};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossterm::event::{DisableMouseCapture, EnableMouseCapture, Event, EventStream};
use crossterm::execute;
use crossterm::terminal::{
    EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode,
};
use futures::StreamExt;
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui::layout::Rect;

use super::draw::{Ui, draw};
use super::input::messages;
use super::picture::Pictures;
use crate::app::effect::Message;
use crate::app::runtime::{Runtime, Services, channel};
use crate::app::state::Screen;
use crate::app::update::App;

/// The time between two frames at most.
pub(crate) const FRAME: Duration = Duration::from_micros(16_667);

fn restore_terminal() {
    let _ = disable_raw_mode();
    let _ = execute!(
        io::stdout(),
        DisableMouseCapture,
        LeaveAlternateScreen,
        crossterm::cursor::Show
    );
}

/// Restores the terminal when dropped, however the console ends.
struct TerminalGuard;

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore_terminal();
    }
}

fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore_terminal();
        previous(info);
        // A panic in a worker would leave a console that looks alive but is not.
        std::process::exit(101);
    }));
}

fn enter() -> io::Result<(TerminalGuard, Terminal<CrosstermBackend<Stdout>>)> {
    install_panic_hook();
    enable_raw_mode()?;
    let guard = TerminalGuard;
    execute!(io::stdout(), EnterAlternateScreen, EnableMouseCapture)?;
    let terminal = Terminal::new(CrosstermBackend::new(io::stdout()))?;
    Ok((guard, terminal))
}

/// Key-press-to-screen latencies seen by the loop, in seconds.
#[derive(Debug, Default, Clone)]
pub struct LatencyStats {
    pub samples: Vec<f64>,
}

impl LatencyStats {
    /// Mean and worst latency, in milliseconds.
    pub fn summary(&self) -> Option<(f64, f64)> {
        if self.samples.is_empty() {
            return None;
        }
        let mean = self.samples.iter().sum::<f64>() / self.samples.len() as f64;
        let max = self.samples.iter().copied().fold(0.0, f64::max);
        Some((mean * 1e3, max * 1e3))
    }
}

/// Runs the console until the operator quits. `query_pictures` asks the terminal for
/// its picture protocol at start-up (else halfblocks everywhere).
pub fn run_console(
    app: App,
    services: Arc<dyn Services>,
    mut ui: Ui,
    query_pictures: bool,
) -> io::Result<LatencyStats> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let (guard, mut terminal) = enter()?;
    if query_pictures {
        // The query reads stdin, so it must finish before the event stream starts.
        if let Ok(picker) = ratatui_image::picker::Picker::from_query_stdio() {
            ui.pictures = Pictures::with_picker(picker);
        }
    }
    let outcome = runtime.block_on(event_loop(app, services, &mut ui, &mut terminal));
    drop(guard);
    runtime.shutdown_timeout(Duration::from_millis(200));
    outcome
}

async fn event_loop(
    mut app: App,
    services: Arc<dyn Services>,
    ui: &mut Ui,
    terminal: &mut Terminal<CrosstermBackend<Stdout>>,
) -> io::Result<LatencyStats> {
    let (reporter, mut inbox) = channel();
    let effects = Runtime::new(services, reporter);
    let mut events = EventStream::new();
    let mut stats = LatencyStats::default();
    // Seconds of wall time between redraws of a running countdown.
    const COUNTDOWN_TICK: f64 = 0.1;
    let mut dirty = true;
    let mut last_draw = Instant::now() - FRAME;
    let mut pending_key: Option<Instant> = None;
    let mut next_tick = Instant::now();
    let mut quit = false;

    let apply = |app: &mut App, message: Message, quit: &mut bool| {
        for effect in app.update(message) {
            if !effects.run(effect) {
                *quit = true;
            }
        }
    };

    while !quit && !app.state().quit {
        let now = Instant::now();
        if dirty && now >= last_draw + FRAME {
            terminal.draw(|frame| draw(frame, app.state(), ui))?;
            let drawn = Instant::now();
            if let Some(pressed) = pending_key.take() {
                stats.samples.push((drawn - pressed).as_secs_f64());
            }
            last_draw = drawn;
            dirty = false;
        }
        let playing = app.state().screen == Screen::Labelling
            && app.state().labelling.as_ref().is_some_and(|l| l.playing);
        let frame_deadline = if dirty {
            last_draw + FRAME
        } else {
            now + Duration::from_secs(3600)
        };
        // A countdown on screen moves with the clock, not with reports.
        let counting = app.state().recognition.timer.is_some();
        let tick_deadline = if playing || counting {
            next_tick
        } else {
            now + Duration::from_secs(3600)
        };
        let deadline = frame_deadline.min(tick_deadline);
        tokio::select! {
            event = events.next() => match event {
                Some(Ok(event)) => {
                    if matches!(event, Event::Key(_)) && pending_key.is_none() {
                        pending_key = Some(Instant::now());
                    }
                    let size = terminal.size()?;
                    let area = Rect::new(0, 0, size.width, size.height);
                    for message in messages(&event, app.state(), &ui.keymap, area) {
                        apply(&mut app, message, &mut quit);
                    }
                    dirty = true;
                }
                Some(Err(error)) => return Err(error),
                None => break,
            },
            message = inbox.recv() => {
                if let Some(message) = message {
                    apply(&mut app, message, &mut quit);
                    // Take whatever else is queued before drawing once.
                    while let Ok(message) = inbox.try_recv() {
                        apply(&mut app, message, &mut quit);
                    }
                    dirty = true;
                }
            },
            _ = tokio::time::sleep_until(deadline.into()) => {
                if (playing || counting) && Instant::now() >= next_tick {
                    let step = match app.state().labelling.as_ref() {
                        Some(view) if playing => view.frame_step(),
                        _ => COUNTDOWN_TICK,
                    };
                    next_tick = Instant::now() + Duration::from_secs_f64(step);
                    apply(&mut app, Message::Tick, &mut quit);
                    dirty = true;
                }
            },
        }
    }
    Ok(stats)
}
