//! `souschef run` (and `souschef` with no subcommand): the console on a session, or a
//! headless script against the same application core.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use souschef::app::App;
use souschef::app::clock::{Clock, ScaledClock};
use souschef::app::execution::RobotBackend;
use souschef::app::recognition::SessionRecognition;
use souschef::app::resume::resume_from_journal;
use souschef::app::services::{
    KitchenServices, ServiceOptions, SessionSetup, bundled_session_dir, data_root,
};
use souschef::app::state::{Level, LogEntry};
use souschef::headless::{Script, run_blocking};
use souschef::session::LoadedSession;
use souschef::session::directory::JOURNAL_FILE;
use souschef::tui::keymap::{Keymap, user_keymap_path};
use souschef::tui::terminal::run_console;
use souschef::tui::{Theme, Ui};

#[derive(clap::Args, Default)]
pub struct RunArgs {
    /// The session directory (default: the bundled example session).
    #[arg(long)]
    session: Option<PathBuf>,
    /// Run a script of commands instead of the console.
    #[arg(long, requires = "script")]
    headless: bool,
    /// The script for --headless: one command, `wait`, `expect` or `pause` per line.
    #[arg(long, requires = "headless")]
    script: Option<PathBuf>,
    /// The bundled key bindings to start from: default or vim.
    #[arg(long)]
    keymap: Option<String>,
    /// Replaces the scene session.toml names, for this run: a bundled scene (person-set,
    /// all-in-kitchen, RECIPE.SCENE) or a .pddl file.
    #[arg(long)]
    scene: Option<String>,
    /// Use no colours (as a non-empty NO_COLOR does).
    #[arg(long)]
    no_color: bool,
    /// Run the simulated kitchen this many times faster than real time (scripts and
    /// demonstrations: minutes of cooking in seconds).
    #[arg(long, default_value_t = 1.0, value_parser = parse_speed)]
    speed: f64,
    /// Seed of the simulated kitchen's physics and camera noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The robot: `sim` (the simulated kitchen) or a rosbridge server `ws://HOST:PORT`
    /// (default: the session's `[robot]` section, else the simulated kitchen).
    #[arg(long, value_name = "sim|URL")]
    robot: Option<String>,
}

fn parse_speed(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(speed) if speed.is_finite() && (0.01..=1000.0).contains(&speed) => Ok(speed),
        _ => Err(format!(
            "`{text}` is not a speed factor between 0.01 and 1000"
        )),
    }
}

pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let dir = match &args.session {
        Some(dir) => dir.clone(),
        None => bundled_session_dir(&data_root())
            .context("cannot prepare the bundled example session")?,
    };
    // One reading of the session for everything below: name, recipe, scene (`--scene`
    // replaces session.toml's), views, robot and probes.
    let loaded = match LoadedSession::load_with_scene(
        &dir,
        args.scene.as_deref(),
        souschef::vision::probe_check::probe_status,
    ) {
        Ok(loaded) => loaded,
        Err(err) => {
            eprintln!("error: {err}");
            return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
        }
    };
    let setup = SessionSetup::from_loaded(&loaded);
    let clock: Arc<dyn Clock> = Arc::new(ScaledClock::new(args.speed));
    let checker = setup.checker();
    let mut options = ServiceOptions {
        clock: clock.clone(),
        ..ServiceOptions::default()
    };
    options.sim.seed = args.seed;
    let config = loaded.config();
    let section = config.robot.as_ref();
    let views = config.views.as_slice();
    let robot = match args.robot.as_deref() {
        // `--robot sim` wins over the session's robot.
        Some("sim") => Ok(RobotBackend::Simulated),
        url => RobotBackend::for_session(section, views, url),
    };
    options.robot = match robot {
        Ok(robot) => robot,
        Err(err) => {
            eprintln!("error: --robot: {err}");
            return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
        }
    };
    if !matches!(options.robot, RobotBackend::Simulated) && args.speed != 1.0 {
        // A real kitchen's timers run in real time: a faster clock would cut them short.
        eprintln!("error: --speed applies to the simulated kitchen only, not to a real robot");
        return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
    }
    let mut notes = vec![(Level::Info, format!("scene: {}", loaded.scene.describe()))];
    match SessionRecognition::open(&dir) {
        Ok(recognition) => {
            notes.extend(
                recognition
                    .unusable()
                    .iter()
                    .map(|why| (Level::Warn, format!("no recogniser: {why}"))),
            );
            options.recognition = Arc::new(recognition);
        }
        Err(err) => notes.push((Level::Warn, format!("no recognisers: {err}"))),
    }
    for unfinished in loaded.unfinished_recordings() {
        eprintln!("warning: {unfinished}");
        notes.push((Level::Warn, unfinished));
    }
    let services = Arc::new(KitchenServices::with_options(setup, options));
    let mut state = services.opening_state();
    let unreadable = loaded.unreadable_probes();
    if !unreadable.is_empty() {
        // A step waiting on a probe that cannot be read would wait for ever. Refuse, unless
        // an earlier run may have left the kitchen going: then the console must open so
        // that the operator can shut it down safely.
        let kitchen_may_be_live =
            services.resumed().is_some() || resume_from_journal(&dir.join(JOURNAL_FILE)).is_err();
        for problem in &unreadable {
            eprintln!("error: {problem}");
        }
        if !kitchen_may_be_live {
            eprintln!(
                "error: {}: not opened: a step waiting on an unreadable probe would never end",
                dir.display()
            );
            return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
        }
        let text = format!(
            "{} probe file(s) cannot be read, and the journal shows an unfinished run: \
             shut the kitchen down safely, then fix them: {}",
            unreadable.len(),
            unreadable.join("; ")
        );
        notes.push((Level::Error, text));
    }
    for (level, text) in notes {
        state.log.push(LogEntry {
            at: 0.0,
            level,
            text,
        });
    }
    let app = App::new(state, clock, checker);

    if args.headless {
        let Some(path) = &args.script else {
            eprintln!("error: --headless needs --script FILE");
            return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
        };
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(err) => {
                eprintln!("error: cannot read {}: {err}", path.display());
                return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
            }
        };
        let script = match Script::parse(&path.display().to_string(), &text) {
            Ok(script) => script,
            Err(err) => {
                eprintln!("error: {err}");
                return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
            }
        };
        return Ok(match run_blocking(app, services, &script) {
            Ok(_) => ExitCode::SUCCESS,
            Err(err) => {
                eprintln!("error: {err}");
                ExitCode::from(if err.is_bad_input() {
                    super::EXIT_BAD_INPUT
                } else {
                    1
                })
            }
        });
    }

    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        eprintln!("error: the console needs a terminal; use --headless --script FILE");
        return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
    }
    let base = args.keymap.as_deref().unwrap_or("default");
    let keymap = match Keymap::load(base, user_keymap_path().as_deref()) {
        Ok(keymap) => keymap,
        Err(err) => {
            eprintln!("error: the keymap is not valid:\n{err}");
            return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
        }
    };
    let theme = if args.no_color {
        Theme::mono()
    } else {
        Theme::from_env()
    };
    // Asking the terminal for its picture protocol is opt-in: when the terminal does not
    // answer (tmux without passthrough, many others), the query's reader thread stays
    // blocked on stdin and swallows the operator's first key press, which may be stop.
    let query_pictures = std::env::var("SOUSCHEF_PICTURES").as_deref() == Ok("query");
    let stats = run_console(app, services, Ui::new(keymap, theme), query_pictures)
        .context("the console failed")?;
    if std::env::var_os("SOUSCHEF_STATS").is_some()
        && let Some((mean, max)) = stats.summary()
    {
        eprintln!(
            "key press to screen: mean {mean:.2} ms, worst {max:.2} ms over {} keys",
            stats.samples.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `souschef bench console`.
#[derive(clap::Args, Debug)]
pub struct BenchConsoleArgs {
    /// The session directory (default: a fresh copy of the bundled example session).
    #[arg(long)]
    session: Option<PathBuf>,
    /// The kitchen's speed relative to real time (1: the camera's 10 frames a second).
    #[arg(long, default_value_t = 1.0, value_parser = parse_speed)]
    speed: f64,
    /// Scroll keys per second (a key repeat sends 30 to 60); 0 sends them flat out.
    #[arg(long, default_value_t = 60.0)]
    key_rate: f64,
    /// Seconds of scrolling to measure.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// The terminal's size, WxH.
    #[arg(long, default_value = "200x60")]
    size: String,
    /// Seed of the simulated kitchen.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

pub fn run_bench_console(args: BenchConsoleArgs) -> anyhow::Result<ExitCode> {
    let size = args
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u16>().ok()?, h.parse::<u16>().ok()?)))
        .filter(|(w, h)| *w >= 20 && *h >= 10);
    let Some((width, height)) = size else {
        eprintln!(
            "error: --size `{}`: expected WxH, at least 20x10",
            args.size
        );
        return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
    };
    let valid = args.seconds.is_finite()
        && args.seconds > 0.0
        && args.key_rate.is_finite()
        && args.key_rate >= 0.0;
    if !valid {
        eprintln!("error: --seconds must be positive and --key-rate 0 or more");
        return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
    }
    // Without a session, a fresh copy of the bundled one, so the run starts from the
    // scene and not from an earlier journal; it is removed afterwards.
    let (session, scratch) = match args.session {
        Some(dir) => (dir, None),
        None => {
            let root = std::env::temp_dir().join(format!("souschef-bench-{}", std::process::id()));
            let dir =
                bundled_session_dir(&root).context("cannot prepare the bundled example session")?;
            (dir, Some(root))
        }
    };
    let options = souschef::tui::bench::BenchOptions {
        session,
        speed: args.speed,
        key_rate: (args.key_rate > 0.0).then_some(args.key_rate),
        seconds: args.seconds,
        width,
        height,
        seed: args.seed,
    };
    let mut ui = Ui::new(Keymap::default_keymap(), Theme::color());
    eprintln!("cooking up to the first watched step...");
    let outcome = souschef::tui::bench::run(&options, &mut ui);
    if let Some(root) = &scratch {
        let _ = std::fs::remove_dir_all(root);
    }
    match outcome {
        Ok(report) => {
            println!("{}", report.describe(&options));
            Ok(ExitCode::SUCCESS)
        }
        Err(err) => {
            eprintln!("error: {err}");
            Ok(ExitCode::from(1))
        }
    }
}
