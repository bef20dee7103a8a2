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
    /// Render in the random look drawn from this seed (its frame size replaces --size;
    /// see `sim dataset --randomize-looks`).
    #[arg(long, value_name = "SEED")]
    look: Option<u64>,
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
    /// Render every timeline in its own random look (worktop and vessel colours, white
    /// balance, exposure drift, noise, steam, camera shift, frame size 160x120 to
    /// 640x480, JPEG quality 40 to 95) instead of the simulator's own.
    #[arg(long)]
    randomize_looks: bool,
    /// Also write this many timelines per state, each in a look of its own that no
    /// training timeline has, into OUT/held-out/ with their own labels.toml.
    #[arg(long, default_value_t = 0, value_name = "N")]
    held_out_looks: u32,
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
        look: args.look,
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
    if args.held_out_looks > 100 {
        return bad_input(format!(
            "--held-out-looks must be between 0 and 100, got {}",
            args.held_out_looks
        ));
    }
    // Held-out timelines take seeds above any training seed, and so looks that no
    // training timeline has.
    let training = DatasetPart {
        dir: args.out.clone(),
        first: 1,
        count: args.per_state,
        randomize: args.randomize_looks,
    };
    if let Some(code) = write_dataset_part(&args, &training)? {
        return Ok(code);
    }
    if args.held_out_looks > 0 {
        let held_out = DatasetPart {
            dir: args.out.join("held-out"),
            first: 501,
            count: args.held_out_looks,
            randomize: true,
        };
        if let Some(code) = write_dataset_part(&args, &held_out)? {
            return Ok(code);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Timelines `first..first + count` of each state, written into `dir`.
struct DatasetPart {
    dir: PathBuf,
    first: u32,
    count: u32,
    randomize: bool,
}

fn write_dataset_part(args: &DatasetArgs, part: &DatasetPart) -> anyhow::Result<Option<ExitCode>> {
    std::fs::create_dir_all(&part.dir)
        .with_context(|| format!("creating {}", part.dir.display()))?;
    let mut labels = LabelSet::default();
    let states = [
        StateArg::ButterMelting,
        StateArg::WaterBoiling,
        StateArg::EggCooking,
    ];
    for (s, state) in states.into_iter().enumerate() {
        let change = state.change();
        for i in 0..part.count {
            let seed = 1000 * (s as u64 + 1) + u64::from(part.first + i);
            let spec = TimelineSpec {
                change,
                seed,
                heat: args.heat.level(),
                fps: args.fps,
                duration: None,
                width: WIDTH,
                height: HEIGHT,
                look: part.randomize.then_some(seed),
            };
            let timeline = match plan_or_report(spec) {
                Ok(timeline) => timeline,
                Err(code) => return Ok(Some(code)),
            };
            let name = format!("{}-{}.mcap", change.name(), i + 1);
            let label = write(&timeline, &part.dir.join(&name))?;
            println!(
                "{name}: seed {seed}, {}x{}, {:.1} s, {} at {:.2} s",
                timeline.view.width,
                timeline.view.height,
                timeline.duration,
                label.state,
                label.at_s
            );
            labels.add(label).map_err(|invalid| {
                anyhow::anyhow!("label of {name}: {}: {}", invalid.field, invalid.reason)
            })?;
        }
    }
    let labels_path = part.dir.join(souschef::session::directory::LABELS_FILE);
    labels
        .save(&labels_path)
        .with_context(|| format!("writing {}", labels_path.display()))?;
    println!("{}: {} labels", labels_path.display(), labels.len());
    Ok(None)
}
