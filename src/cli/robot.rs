//! `souschef sim`: synthetic camera timelines of the simulated kitchen, each with its
//! ground-truth label, for training and evaluating the recognisers.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use souschef::robot::sim::physics::{Change, Level};
use souschef::robot::sim::render::{HEIGHT, WIDTH};
use souschef::robot::sim::timeline::{Timeline, TimelineError, TimelineSpec};
use souschef::session::labels::LabelSet;

/// The state changes the simulator records.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum StateArg {
    ButterMelting,
    WaterBoiling,
    EggCooking,
    BroccoliBoiling,
    BroccoliSauteing,
}

impl StateArg {
    fn change(self) -> Change {
        match self {
            StateArg::ButterMelting => Change::ButterMelting,
            StateArg::WaterBoiling => Change::WaterBoiling,
            StateArg::EggCooking => Change::EggCooking,
            StateArg::BroccoliBoiling => Change::BroccoliBoiling,
            StateArg::BroccoliSauteing => Change::BroccoliSauteing,
        }
    }
}

/// Burner heat levels.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum HeatArg {
    Low,
    Middle,
    High,
}

impl HeatArg {
    fn level(self) -> Level {
        match self {
            HeatArg::Low => Level::Low,
            HeatArg::Middle => Level::Middle,
            HeatArg::High => Level::High,
        }
    }
}

#[derive(clap::Args)]
pub struct RecordArgs {
    /// The state change to film.
    #[arg(long, value_enum)]
    state: StateArg,
    /// Seed of the run's randomness (rates, layout, camera).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Length in seconds (default: about twice the time of the change).
    #[arg(long)]
    duration: Option<f64>,
    /// Frames per second.
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// Burner heat level.
    #[arg(long, value_enum, default_value = "middle")]
    heat: HeatArg,
    /// Frame size as WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240")]
    size: String,
    /// The recording to write (.mcap).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
pub struct DatasetArgs {
    /// Directory to write the recordings and their labels.toml into.
    #[arg(long)]
    out: PathBuf,
    /// Timelines per state (the paper had 4).
    #[arg(long, default_value_t = 4)]
    per_state: u32,
    /// Frames per second.
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// Burner heat level.
    #[arg(long, value_enum, default_value = "middle")]
    heat: HeatArg,
}

#[derive(clap::Subcommand)]
pub enum SimCommand {
    /// Record a synthetic camera timeline with its ground-truth label.
    Record(RecordArgs),
    /// Record the timeline set the recognition evaluation uses.
    Dataset(DatasetArgs),
}

pub fn run_sim(command: SimCommand) -> anyhow::Result<ExitCode> {
    match command {
        SimCommand::Record(args) => record(args),
        SimCommand::Dataset(args) => dataset(args),
    }
}

fn parse_size(text: &str) -> Option<(u32, u32)> {
    let (w, h) = text.split_once(['x', 'X'])?;
    let (w, h) = (w.trim().parse().ok()?, h.trim().parse().ok()?);
    ((16..=4096).contains(&w) && (16..=4096).contains(&h)).then_some((w, h))
}

fn bad_input(message: impl std::fmt::Display) -> anyhow::Result<ExitCode> {
    eprintln!("error: {message}");
    Ok(ExitCode::from(super::EXIT_BAD_INPUT))
}

fn plan_or_report(spec: TimelineSpec) -> Result<Timeline, ExitCode> {
    Timeline::plan(spec).map_err(|err| {
        eprintln!("error: {err}");
        match err {
            TimelineError::ChangeAfterEnd { .. } | TimelineError::NoChange { .. } => {
                ExitCode::from(1)
            }
            _ => ExitCode::from(super::EXIT_BAD_INPUT),
        }
    })
}

fn record(args: RecordArgs) -> anyhow::Result<ExitCode> {
    let Some((width, height)) = parse_size(&args.size) else {
        return bad_input(format!(
            "--size: expected WIDTHxHEIGHT between 16 and 4096, got `{}`",
            args.size
        ));
    };
    let spec = TimelineSpec {
        change: args.state.change(),
        seed: args.seed,
        heat: args.heat.level(),
        fps: args.fps,
        duration: args.duration,
        width,
        height,
    };
    let timeline = match plan_or_report(spec) {
        Ok(timeline) => timeline,
        Err(code) => return Ok(code),
    };
    let label = write(&timeline, &args.out)?;
    println!(
        "{}: {} frames over {:.1} s on {}; {} at {:.2} s (ground truth)",
        args.out.display(),
        timeline.frame_count(),
        timeline.duration,
        label.topic,
        label.state,
        label.at_s
    );
    Ok(ExitCode::SUCCESS)
}

fn write(timeline: &Timeline, path: &Path) -> anyhow::Result<souschef::session::labels::Label> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    timeline
        .record(path)
        .with_context(|| format!("writing {}", path.display()))
}

fn dataset(args: DatasetArgs) -> anyhow::Result<ExitCode> {
    if args.per_state == 0 || args.per_state > 100 {
        return bad_input(format!(
            "--per-state must be between 1 and 100, got {}",
            args.per_state
        ));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut labels = LabelSet::default();
    let states = [
        StateArg::ButterMelting,
        StateArg::WaterBoiling,
        StateArg::EggCooking,
    ];
    for (s, state) in states.into_iter().enumerate() {
        let change = state.change();
        for i in 0..args.per_state {
            let seed = 1000 * (s as u64 + 1) + u64::from(i) + 1;
            let spec = TimelineSpec {
                change,
                seed,
                heat: args.heat.level(),
                fps: args.fps,
                duration: None,
                width: WIDTH,
                height: HEIGHT,
            };
            let timeline = match plan_or_report(spec) {
                Ok(timeline) => timeline,
                Err(code) => return Ok(code),
            };
            let name = format!("{}-{}.mcap", change.name(), i + 1);
            let label = write(&timeline, &args.out.join(&name))?;
            println!(
                "{name}: seed {seed}, {:.1} s, {} at {:.2} s",
                timeline.duration, label.state, label.at_s
            );
            labels
                .add(label)
                .map_err(|(field, reason)| anyhow::anyhow!("label of {name}: {field}: {reason}"))?;
        }
    }
    let labels_path = args.out.join("labels.toml");
    labels
        .save(&labels_path)
        .with_context(|| format!("writing {}", labels_path.display()))?;
    println!("{}: {} labels", labels_path.display(), labels.len());
    Ok(ExitCode::SUCCESS)
}
