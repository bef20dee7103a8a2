//! Snapshots of every pane, the overlays and the labelling screen, drawn from a state
//! built by hand into ratatui's TestBackend; plus the styles that carry meaning.

use std::sync::Arc;

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::style::Color;
use souschef::app::command::Pane;
use souschef::app::state::{
    AppState, ExecMode, LabellingView, LineInput, Overlay, Question, Screen, TimelineLabel,
    TimerView,
};
use souschef::tui::sample::{gradient, sample_state};
use souschef::tui::{Keymap, Theme, Ui, draw};

fn render(state: &AppState, width: u16, height: u16, theme: Theme) -> Terminal<TestBackend> {
    let mut ui = Ui::new(Keymap::default_keymap(), theme);
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal.draw(|frame| draw(frame, state, &mut ui)).unwrap();
    terminal
}

fn zoomed(pane: Pane) -> String {
    let mut state = sample_state();
    state.focus = pane;
    state.zoomed = true;
    state.show_log = pane == Pane::Log;
    if pane == Pane::Log {
        state.log = vec![
            souschef::app::state::LogEntry {
                at: 1.5,
                level: souschef::app::state::Level::Info,
                text: "converted: 4 functions".into(),
            },
            souschef::app::state::LogEntry {
                at: 9.0,
                level: souschef::app::state::Level::Error,
                text: "step 4 has no plan".into(),
            },
        ];
    }
    render(&state, 80, 24, Theme::color()).backend().to_string()
}

#[test]
fn main_screen_80x24() {
    insta::assert_snapshot!(render(&sample_state(), 80, 24, Theme::color()).backend());
}

#[test]
fn main_screen_160x40_with_log() {
    let mut state = sample_state();
    state.show_log = true;
    insta::assert_snapshot!(render(&state, 160, 40, Theme::color()).backend());
}

#[test]
fn fresh_session_says_what_to_do_next() {
    let mut state = sample_state();
    state.sequence.clear();
    state.conversion = Default::default();
    state.plan = Default::default();
    state.world = Default::default();
    state.recognition = Default::default();
    // Before the first approval no kitchen runs: the status bar says so, not that the
    // robot is disconnected.
    state.robot = souschef::app::state::RobotView {
        backend: "sim".into(),
        ..Default::default()
    };
    state.robot.moving = false;
    insta::assert_snapshot!(render(&state, 80, 24, Theme::color()).backend());
}

#[test]
fn pane_recipe() {
    insta::assert_snapshot!(zoomed(Pane::Recipe));
}

#[test]
fn pane_conversion() {
    insta::assert_snapshot!(zoomed(Pane::Conversion));
}

#[test]
fn pane_plan() {
    insta::assert_snapshot!(zoomed(Pane::Plan));
}

#[test]
fn pane_world() {
    insta::assert_snapshot!(zoomed(Pane::World));
}

#[test]
fn pane_recognition() {
    insta::assert_snapshot!(zoomed(Pane::Recognition));
}

#[test]
fn pane_log() {
    insta::assert_snapshot!(zoomed(Pane::Log));
}

#[test]
fn help_overlay_lists_the_keymap_in_force() {
    let mut state = sample_state();
    state.overlay = Overlay::Help;
    let text = render(&state, 100, 30, Theme::color())
        .backend()
        .to_string();
    assert!(text.contains("ctrl-space, space  stop"), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn help_overlay_follows_a_user_layer() {
    use souschef::tui::keymap::{Layer, bundled_layers};
    let mut layers = bundled_layers("default").unwrap();
    layers.push(Layer::new(
        "user.toml",
        "[main]\n\"a\" = \"no-op\"\n\"x\" = \"approve\"\n",
    ));
    let keymap = Keymap::from_layers(&layers).unwrap();
    let mut state = sample_state();
    state.overlay = Overlay::Help;
    state.help_scroll = 30;
    let mut ui = Ui::new(keymap, Theme::color());
    let mut terminal = Terminal::new(TestBackend::new(100, 30)).unwrap();
    terminal.draw(|frame| draw(frame, &state, &mut ui)).unwrap();
    let text = terminal.backend().to_string();
    assert!(text.contains("x  approve "), "{text}");
    assert!(!text.contains("a  approve "), "{text}");
}

#[test]
fn palette_shows_completions() {
    let mut state = sample_state();
    state.overlay = Overlay::Palette(LineInput::with_text("re"));
    insta::assert_snapshot!(render(&state, 80, 24, Theme::color()).backend());
}

#[test]
fn question_dialog() {
    let mut state = sample_state();
    state.overlay = Overlay::Confirm(Question::SafeShutdown);
    state.exec = ExecMode::Stopped;
    insta::assert_snapshot!(render(&state, 80, 24, Theme::color()).backend());
}

#[test]
fn a_timed_step_counts_down() {
    let mut state = sample_state();
    state.focus = Pane::Recognition;
    state.zoomed = true;
    let r = &mut state.recognition;
    r.target = None;
    r.samples.clear();
    r.timer = Some(TimerView {
        target: "(boil broccoli pot three-minutes)".into(),
        seconds: 180.0,
        until: 200.0,
    });
    state.now = 75.0;
    let screen = render(&state, 80, 24, Theme::color()).backend().to_string();
    assert!(screen.contains("2:05 left of 3:00"), "{screen}");
    insta::assert_snapshot!(screen);
}

#[test]
fn a_question_by_eye_shows_the_vessel() {
    let mut state = sample_state();
    state.recognition.target = None;
    state.recognition.crop = Some(Arc::new(gradient(48, 36, 3)));
    state.overlay = Overlay::Confirm(Question::ConfirmState {
        target: "cooked-egg".into(),
        reason: "Is cooked-egg reached? no probe recognises it".into(),
    });
    let terminal = render(&state, 80, 24, Theme::color());
    let (_, row) = row_of(&terminal, "Question");
    let (_, text_row) = row_of(&terminal, "Is cooked-egg reached?");
    // The picture is inside the dialog, between its title and its question.
    let pictured = terminal
        .backend()
        .buffer()
        .content()
        .chunks(80)
        .enumerate()
        .filter(|(y, _)| (row + 1..text_row).contains(&(*y as u16)))
        .flat_map(|(_, cells)| cells.iter())
        .filter(|c| matches!(c.fg, Color::Rgb(..)) || matches!(c.bg, Color::Rgb(..)))
        .count();
    assert!(pictured > 30, "only {pictured} picture cells in the dialog");
    insta::assert_snapshot!(terminal.backend());
}

#[test]
fn labelling_screen() {
    let mut state = sample_state();
    state.screen = Screen::Labelling;
    state.labelling = Some(LabellingView {
        recording: "butter-melting-seed3.mcap".into(),
        duration: 60.0,
        fps: 10.0,
        cursor: 21.5,
        playing: false,
        speed: 1.0,
        states: vec!["melt".into(), "browned".into()],
        current_state: 0,
        labels: vec![TimelineLabel {
            state: "melt".into(),
            at: 20.0,
        }],
        confidence: (0..600)
            .map(|i| {
                let t = f64::from(i) * 0.1;
                (t, 1.0 / (1.0 + (-(t - 20.0)).exp()))
            })
            .collect(),
        frame: Some(Arc::new(gradient(64, 48, 7))),
        frame_at: Some(21.5),
    });
    insta::assert_snapshot!(render(&state, 80, 24, Theme::color()).backend());
}

fn row_of(terminal: &Terminal<TestBackend>, needle: &str) -> (u16, u16) {
    let buffer = terminal.backend().buffer();
    for y in 0..buffer.area.height {
        let line: String = (0..buffer.area.width)
            .map(|x| buffer[(x, y)].symbol().to_string())
            .collect();
        if let Some(byte) = line.find(needle) {
            let column = line[..byte].chars().count() as u16;
            return (column, y);
        }
    }
    panic!("`{needle}` is not on the screen");
}

#[test]
fn filled_in_actions_are_blue_and_function_actions_plain() {
    let mut state = sample_state();
    state.focus = Pane::Plan;
    state.zoomed = true;
    let terminal = render(&state, 80, 24, Theme::color());
    let buffer = terminal.backend().buffer();
    let (x, y) = row_of(&terminal, "(hold egg arm1 stove)");
    assert_eq!(buffer[(x, y)].fg, Color::LightBlue);
    let (x, y) = row_of(&terminal, "(pour egg frying-pan arm1 stove)");
    assert_eq!(buffer[(x, y)].fg, Color::Reset);
    // The current action is marked with a symbol, not by colour alone.
    let (x, y) = row_of(&terminal, "(heat butter frying-pan melt)");
    let line: String = (0..x)
        .map(|c| buffer[(c, y)].symbol().to_string())
        .collect();
    assert!(line.contains('▶'), "{line}");
}

#[test]
fn no_color_theme_draws_without_colours() {
    let terminal = render(&sample_state(), 120, 40, Theme::mono());
    let buffer = terminal.backend().buffer();
    for cell in buffer.content() {
        // Pictures keep their own colours; everything else is colourless.
        if cell.symbol() != "▀" && cell.symbol() != "▄" {
            assert_eq!(cell.fg, Color::Reset, "{cell:?}");
        }
    }
}

#[test]
fn the_crop_is_drawn_as_a_picture() {
    let mut state = sample_state();
    state.focus = Pane::Recognition;
    state.zoomed = true;
    let terminal = render(&state, 80, 24, Theme::color());
    let coloured = terminal
        .backend()
        .buffer()
        .content()
        .iter()
        .filter(|c| matches!(c.fg, Color::Rgb(..)) || matches!(c.bg, Color::Rgb(..)))
        .count();
    assert!(coloured > 50, "only {coloured} picture cells");
}
