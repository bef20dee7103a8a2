//! Rendering speed: a full frame of the main screen at 200x60 (goal: under 2 ms), and
//! a key press applied and drawn (goal: well under one 60 Hz frame).

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use souschef::app::effect::Message;
use souschef::app::state::Overlay;
use souschef::app::update::{App, ShapeChecker};
use souschef::app::{Command, ManualClock};
use souschef::tui::sample::sample_state;
use souschef::tui::{Keymap, Theme, Ui, draw};

fn full_frame(c: &mut Criterion) {
    let state = sample_state();
    let mut ui = Ui::new(Keymap::default_keymap(), Theme::color());
    let mut terminal = Terminal::new(TestBackend::new(200, 60)).unwrap();
    c.bench_function("full frame 200x60", |b| {
        b.iter(|| {
            terminal
                .draw(|frame| draw(frame, black_box(&state), &mut ui))
                .unwrap();
        })
    });
    let mut help = sample_state();
    help.overlay = Overlay::Help;
    c.bench_function("full frame 200x60 with help", |b| {
        b.iter(|| {
            terminal
                .draw(|frame| draw(frame, black_box(&help), &mut ui))
                .unwrap();
        })
    });
}

fn key_to_frame(c: &mut Criterion) {
    let mut app = App::new(
        sample_state(),
        Arc::new(ManualClock::new()),
        Arc::new(ShapeChecker),
    );
    let mut ui = Ui::new(Keymap::default_keymap(), Theme::color());
    let mut terminal = Terminal::new(TestBackend::new(200, 60)).unwrap();
    let mut down = true;
    c.bench_function("key press to frame 200x60", |b| {
        b.iter(|| {
            let command = if down { Command::Down } else { Command::Up };
            down = !down;
            let effects = app.update(Message::Command(command));
            black_box(effects);
            terminal
                .draw(|frame| draw(frame, app.state(), &mut ui))
                .unwrap();
        })
    });
}

criterion_group!(benches, full_frame, key_to_frame);
criterion_main!(benches);
