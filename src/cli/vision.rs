//! `souschef train`, `souschef eval recognize`, `souschef bench encoder` and
//! `souschef model fetch`: the food-state recogniser on the command line.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use souschef::vision::detector::{DEFAULT_SUSTAINED_SHARE, DecisionRule, DetectorConfig};
use souschef::vision::encoder::{ClipOptions, EncoderSpec};
use souschef::vision::eval::{self, EvalRow};
use souschef::vision::probe::{Probe, ProbeMeta, ProbeOptions};
use souschef::vision::source::RecordingArg;
use souschef::vision::training::{self, EmbedOptions, Embedded, Embedder, TrainRequest};
use souschef::vision::{CropKind, GazingArea, VisionError, bench, fetch};

/// Options shared by training and evaluation: how frames become embeddings.
#[derive(clap::Args, Debug, Clone)]
pub struct EmbedArgs {
    /// Gazing area: `content` (the food only) or `entire` (the whole vessel).
    #[arg(long, value_parser = ["content", "entire"])]
    crop: Option<String>,
    /// Gazing area in pixels, X0,Y0,X1,Y1 (end exclusive), for recordings that declare none.
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    gaze: Option<String>,
    /// Camera topic (needed when a recording has several image topics).
    #[arg(long)]
    topic: Option<String>,
    /// A session directory: gazing areas come from its session.toml `[[view]]` of each
    /// recording's topic, and recordings are also looked for in its recordings/.
    #[arg(long, value_name = "DIR")]
    session: Option<PathBuf>,
    /// ONNX Runtime intra-op threads for `clip:` encoders.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Frames per encoder run.
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Embed again instead of using the embedding cache.
    #[arg(long)]
    no_cache: bool,
}

/// `souschef train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// The state whose change the probe detects, as labelled (e.g. `melted-butter`).
    #[arg(long)]
    state: String,
    /// Labelled recordings: FILE.mcap, a rosbag2 directory, a directory of frames, each
    /// optionally FILE@SECONDS to give the change time.
    #[arg(long, num_args = 1.., required = true)]
    recordings: Vec<String>,
    /// `builtin` or `clip:PATH` (an ONNX file or a fetched model's name).
    #[arg(long, default_value = "builtin")]
    encoder: String,
    #[command(flatten)]
    embed: EmbedArgs,
    /// Seconds around each annotation left out of training.
    #[arg(long, default_value_t = 0.0)]
    margin: f64,
    /// A fixed regularisation C instead of choosing it by validation.
    #[arg(long)]
    c: Option<f64>,
    /// Do not weight the classes inversely to their frequency.
    #[arg(long)]
    no_balance: bool,
    /// The ingredient whose state this is (`butter`), stored in the probe for the executor.
    #[arg(long)]
    ingredient: Option<String>,
    /// Seconds back each frame is compared with: the probe reads how the food looks
    /// and how it changed since then (0: how it looks alone).
    #[arg(long, value_name = "SECONDS", default_value_t = souschef::vision::lookback::DEFAULT_LOOKBACK_S)]
    lookback: f64,
    /// Share of the training frames a frame must look as familiar as to vote on the
    /// change: a frame unlike them (an arm, steam over the food) does not (0: every
    /// frame votes).
    #[arg(long, value_name = "SHARE", default_value_t = souschef::vision::familiarity::DEFAULT_FAMILIAR_SHARE)]
    familiar_share: f64,
    /// Probability at or above which a frame counts as post-change when run live
    /// (without it, --sustained and --k-of-n, the rule is chosen on the timelines held
    /// out in turn).
    #[arg(long)]
    threshold: Option<f64>,
    /// Declare the change live when p reached the threshold for SHARE (default 0.75)
    /// of the last SECONDS (without it, the first frame at the threshold does).
    #[arg(long, value_name = "SECONDS[/SHARE]", conflicts_with = "k_of_n")]
    sustained: Option<String>,
    /// Declare the change live when K of the last N frames reach the threshold,
    /// counted in frames of whatever rate the camera has.
    #[arg(long, value_name = "K/N")]
    k_of_n: Option<String>,
    /// Where to write the probe (JSON).
    #[arg(long)]
    out: PathBuf,
}

/// `souschef eval recognize`.
#[derive(clap::Args, Debug)]
pub struct EvalRecognizeArgs {
    /// The probe to evaluate.
    #[arg(long)]
    probe: PathBuf,
    /// Annotated recordings (same forms as for `train`).
    #[arg(required = true)]
    recordings: Vec<String>,
    #[command(flatten)]
    embed: EmbedArgs,
    /// Draw confidence over time with the threshold, annotation and estimate.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// Print the rows as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also run the paper's comparisons: 1 training timeline vs all, content vs entire.
    #[arg(long)]
    compare: bool,
    /// Probability at or above which a frame counts as post-change (default: the
    /// probe's own rule; with this, --sustained or --k-of-n, the paper's first-frame
    /// rule at 0.5 for what is not given).
    #[arg(long)]
    threshold: Option<f64>,
    /// Decide when p reached the threshold for SHARE (default 0.75) of the last SECONDS.
    #[arg(long, value_name = "SECONDS[/SHARE]", conflicts_with = "k_of_n")]
    sustained: Option<String>,
    /// Decide when K of the last N frames reach the threshold.
    #[arg(long, value_name = "K/N")]
    k_of_n: Option<String>,
    /// Seconds from the first frame before any decision.
    #[arg(long)]
    min_elapsed: Option<f64>,
}

/// `souschef bench ...`.
#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// Frames per second of an image encoder, end to end from JPEG bytes to p(post-change).
    Encoder(BenchEncoderArgs),
    /// Recognition frames per second and key-to-screen latency while the operator scrolls.
    Console(super::run::BenchConsoleArgs),
}

/// `souschef bench encoder`.
#[derive(clap::Args, Debug)]
pub struct BenchEncoderArgs {
    /// `builtin` or `clip:PATH`.
    #[arg(long, default_value = "builtin")]
    encoder: String,
    /// Frames to process.
    #[arg(long, default_value_t = 300)]
    frames: usize,
    /// ONNX Runtime intra-op threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Frames per encoder run.
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Frame size WxH of the synthetic JPEG frames.
    #[arg(long, default_value = "640x480")]
    size: String,
    /// Gazing area X0,Y0,X1,Y1 (default: the middle 270x180 pixels).
    #[arg(long)]
    gaze: Option<String>,
    /// Let ONNX Runtime's idle pool threads spin between operators (its own default,
    /// which the Python package uses): faster on an idle machine, wasteful on a busy one.
    #[arg(long)]
    spin: bool,
}

/// `souschef model ...`.
#[derive(clap::Subcommand, Debug)]
pub enum ModelCommand {
    /// Download an ONNX encoder, verify it and register it for `--encoder clip:NAME`.
    Fetch(FetchArgs),
}

/// `souschef model fetch`.
#[derive(clap::Args, Debug)]
pub struct FetchArgs {
    /// Where to download from (http or https).
    url: String,
    /// Expected SHA-256 of the file, hex.
    #[arg(long)]
    sha256: String,
    /// Name to register (default: the URL's file name without `.onnx`).
    #[arg(long)]
    name: Option<String>,
    /// Times a broken connection is resumed before giving up.
    #[arg(long, default_value_t = 5)]
    retries: u32,
}

fn bad_input(err: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {err}");
    ExitCode::from(super::EXIT_BAD_INPUT)
}

fn failed(err: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {err}");
    ExitCode::from(1)
}

impl EmbedArgs {
    fn options(&self) -> EmbedOptions {
        EmbedOptions {
            gaze: self.gaze.clone(),
            topic: self.topic.clone(),
            session: self.session.clone(),
            threads: self.threads,
            batch: self.batch,
            no_cache: self.no_cache,
        }
    }
}

/// A progress callback that draws one bar per recording on a terminal.
fn progress_bars() -> impl FnMut(&str, usize, usize) {
    let mut bar: Option<indicatif::ProgressBar> = None;
    move |name, done, total| {
        if done == 0 || bar.is_none() {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
            bar = progress_bar(total as u64, &format!("embedding {name}"));
        }
        if let Some(b) = &bar {
            b.set_position(done as u64);
            if done >= total {
                b.finish_and_clear();
                bar = None;
            }
        }
    }
}

/// Embeds a recording with a progress bar on the terminal.
fn embed_with_bar(
    embedder: &mut Embedder,
    arg: &RecordingArg,
    state: &str,
    kind: CropKind,
    gaze: Option<&GazingArea>,
    topic: Option<&str>,
) -> Result<Embedded, VisionError> {
    embedder.embed(arg, state, kind, gaze, topic, &mut progress_bars())
}

fn progress_bar(total: u64, message: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} frames {per_sec}")
    {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    Some(bar)
}

fn parse_recordings(items: &[String]) -> Result<Vec<RecordingArg>, VisionError> {
    items.iter().map(|r| RecordingArg::parse(r)).collect()
}

fn crop_kind(args: &EmbedArgs, default: CropKind) -> CropKind {
    match args.crop.as_deref() {
        Some("entire") => CropKind::Entire,
        Some(_) => CropKind::Content,
        None => default,
    }
}

pub fn run_train(args: TrainArgs) -> anyhow::Result<ExitCode> {
    let spec: EncoderSpec = match args.encoder.parse() {
        Ok(s) => s,
        Err(e) => return Ok(bad_input(e)),
    };
    let recordings = match parse_recordings(&args.recordings) {
        Ok(r) => r,
        Err(e) => return Ok(bad_input(e)),
    };
    if !(args.margin.is_finite() && args.margin >= 0.0) {
        return Ok(bad_input("--margin must be 0 or more seconds"));
    }
    if !(args.lookback.is_finite() && args.lookback >= 0.0) {
        return Ok(bad_input("--lookback must be 0 or more seconds"));
    }
    if !(0.0..=1.0).contains(&args.familiar_share) {
        return Ok(bad_input("--familiar-share must be between 0 and 1"));
    }
    if let Some(c) = args.c
        && !(c.is_finite() && c > 0.0)
    {
        return Ok(bad_input("--c must be a positive number"));
    }
    let kind = crop_kind(&args.embed, CropKind::Content);
    let mut embedder = match Embedder::open(&spec, &args.embed.options()) {
        Ok(e) => e,
        Err(e) => return Ok(bad_input(e)),
    };
    if let Err(e) = embedder.explicit_gaze(kind) {
        return Ok(bad_input(e));
    }
    let given = args.threshold.is_some() || args.sustained.is_some() || args.k_of_n.is_some();
    let detector =
        match decision_rule(args.sustained.as_deref(), args.k_of_n.as_deref()).and_then(|rule| {
            let config = DetectorConfig {
                threshold: args
                    .threshold
                    .unwrap_or(DetectorConfig::default().threshold),
                rule,
                min_elapsed: 0.0,
            };
            config.validate().map(|()| given.then_some(config))
        }) {
            Ok(d) => d,
            Err(e) => return Ok(bad_input(e)),
        };
    let request = TrainRequest {
        state: args.state.clone(),
        recordings: recordings.into_iter().map(Into::into).collect(),
        crop: kind,
        margin: args.margin,
        options: ProbeOptions {
            c: args.c,
            balanced: !args.no_balance,
            lookback_s: (args.lookback > 0.0).then_some(args.lookback),
            familiar_share: (args.familiar_share > 0.0).then_some(args.familiar_share),
            ..ProbeOptions::default()
        },
        detector,
        ingredient: args.ingredient.clone(),
    };
    let trained = match training::train(&mut embedder, &spec, &request, &mut progress_bars()) {
        Ok(t) => t,
        Err(e) if e.is_bad_input() => return Ok(bad_input(e)),
        Err(e) => return Ok(failed(e)),
    };
    let probe = &trained.probe;
    training::save(probe, &args.out)?;
    let m = &probe.metrics;
    println!(
        "trained {} on {} timelines ({} frames, {} after the change) in {:.2} s",
        probe.state,
        trained.recordings,
        m.samples,
        m.positives,
        trained.took.as_secs_f64()
    );
    println!(
        "encoder {}, crop {}, C = {:.3e}, train accuracy {:.3}{}",
        probe.encoder,
        probe.crop,
        probe.c,
        m.train_accuracy,
        m.validation_accuracy
            .map(|a| format!(", validation accuracy {a:.3}"))
            .unwrap_or_default()
    );
    println!("detector: {}", describe_detector(probe));
    println!("wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// The probe's own rule, or the one given on the command line.
fn detector_config(args: &EvalRecognizeArgs, probe: &Probe) -> Result<DetectorConfig, VisionError> {
    let given = args.threshold.is_some()
        || args.sustained.is_some()
        || args.k_of_n.is_some()
        || args.min_elapsed.is_some();
    if !given {
        return Ok(probe.detector);
    }
    let paper = DetectorConfig::default();
    let config = DetectorConfig {
        threshold: args.threshold.unwrap_or(paper.threshold),
        rule: decision_rule(args.sustained.as_deref(), args.k_of_n.as_deref())?,
        min_elapsed: args.min_elapsed.unwrap_or(paper.min_elapsed),
    };
    config.validate()?;
    Ok(config)
}

/// `--sustained SECONDS[/SHARE]` or `--k-of-n K/N` (clap keeps them apart), or the first
/// frame at the threshold without either.
fn decision_rule(
    sustained: Option<&str>,
    k_of_n: Option<&str>,
) -> Result<DecisionRule, VisionError> {
    if let Some(text) = sustained {
        let (span, share) = match text.split_once('/') {
            Some((span, share)) => (span, Some(share)),
            None => (text, None),
        };
        let span_s = span.trim().parse::<f64>().ok();
        let share = match share {
            Some(share) => share.trim().parse::<f64>().ok(),
            None => Some(DEFAULT_SUSTAINED_SHARE),
        };
        return match (span_s, share) {
            (Some(span_s), Some(share)) => {
                // Checked here, so that a span or share out of range names the flag.
                let rule = DecisionRule::Sustained { span_s, share };
                DetectorConfig {
                    rule,
                    ..DetectorConfig::default()
                }
                .validate()
                .map(|()| rule)
                .map_err(|e| VisionError::Input(format!("--sustained `{text}`: {e}")))
            }
            _ => Err(VisionError::Input(format!(
                "--sustained `{text}`: expected SECONDS or SECONDS/SHARE, e.g. 1.0/0.75"
            ))),
        };
    }
    let Some(text) = k_of_n else {
        return Ok(DecisionRule::FirstAbove);
    };
    let parsed = text
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) => Ok(DecisionRule::KOfN { k, n }),
        None => Err(VisionError::Input(format!(
            "--k-of-n `{text}`: expected K/N, e.g. 3/5"
        ))),
    }
}

pub fn run_eval(args: EvalRecognizeArgs) -> anyhow::Result<ExitCode> {
    let probe = match Probe::load(&args.probe) {
        Ok(p) => p,
        Err(e) => return Ok(bad_input(e)),
    };
    let config = match detector_config(&args, &probe) {
        Ok(c) => c,
        Err(e) => return Ok(bad_input(e)),
    };
    let recordings = match parse_recordings(&args.recordings) {
        Ok(r) => r,
        Err(e) => return Ok(bad_input(e)),
    };
    let spec: EncoderSpec = match probe.encoder_spec.parse() {
        Ok(s) => s,
        Err(e) => return Ok(bad_input(format!("{}: {e}", args.probe.display()))),
    };
    let mut embedder = match Embedder::open(&spec, &args.embed.options()) {
        Ok(e) => e,
        Err(e) => return Ok(bad_input(e)),
    };
    if embedder.encoder.identity() != probe.encoder {
        return Ok(bad_input(format!(
            "{} was trained with encoder {}, but {} is now {}",
            args.probe.display(),
            probe.encoder,
            probe.encoder_spec,
            embedder.encoder.identity()
        )));
    }
    let kind = crop_kind(&args.embed, probe.crop);
    let topic = probe.topic.clone();
    let mut rows: Vec<EvalRow> = Vec::new();
    let main_gaze = match gaze_for(&embedder, &probe, kind) {
        Ok(g) => g,
        Err(e) => return Ok(bad_input(e)),
    };
    for r in &recordings {
        let t = match embed_with_bar(
            &mut embedder,
            r,
            &probe.state,
            kind,
            main_gaze.as_ref(),
            topic.as_deref(),
        ) {
            Ok(t) => t,
            Err(e) => return Ok(bad_input(e)),
        };
        let emb = souschef::vision::cache::CachedEmbeddings {
            times: t.times,
            embeddings: t.embeddings,
        };
        match eval::evaluate(&probe, &t.name, "", &emb, t.annotation, config) {
            Ok(row) => rows.push(row),
            Err(e) => return Ok(failed(e)),
        }
    }
    if args.compare {
        match compare(&probe, &recordings, &mut embedder, config) {
            Ok(more) => rows.extend(more),
            Err(e) => return Ok(failed(e)),
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json_rows(&rows))?);
    } else {
        print!("{}", eval::format_table(&rows));
        print!("{}", eval::format_summary(&rows));
    }
    if let Some(path) = &args.plot {
        if let Err(e) = eval::plot(&rows, config.threshold, path) {
            return Ok(failed(e));
        }
        eprintln!(
            "plotted {}: one panel per row in table order; blue p(post-change), black threshold, green annotation, red estimate, grid 0.25 x 10 s",
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The gazing area of `kind`: `--gaze`, else the one the probe was trained with when it
/// is of that kind; `None` lets each recording declare its own.
fn gaze_for(
    embedder: &Embedder,
    probe: &Probe,
    kind: CropKind,
) -> Result<Option<GazingArea>, VisionError> {
    match embedder.explicit_gaze(kind)? {
        Some(g) => Ok(Some(g)),
        None => Ok(probe.gaze.clone().filter(|g| g.kind == kind)),
    }
}

fn json_rows(rows: &[EvalRow]) -> Vec<serde_json::Value> {
    rows.iter()
        .map(|r| {
            serde_json::json!({
                "variant": r.variant,
                "state": r.state,
                "recording": r.recording,
                "annotation_s": r.annotation,
                "estimate_s": r.estimate,
                "difference_s": r.difference(),
            })
        })
        .collect()
}

/// The paper's comparisons: probes retrained on the first training timeline and on
/// all of them, with content and entire gazing areas, each evaluated on `recordings`.
fn compare(
    probe: &Probe,
    recordings: &[RecordingArg],
    embedder: &mut Embedder,
    config: DetectorConfig,
) -> Result<Vec<EvalRow>, VisionError> {
    if probe.training.is_empty() {
        return Err(VisionError::Input(
            "the probe lists no training recordings to retrain from".into(),
        ));
    }
    let training: Vec<RecordingArg> = probe
        .training
        .iter()
        .map(|s| RecordingArg {
            path: PathBuf::from(&s.recording),
            annotation: Some(s.annotation),
        })
        .collect();
    let options = ProbeOptions {
        balanced: probe.balanced,
        lookback_s: probe.lookback_s,
        familiar_share: probe.familiarity.as_ref().map(|f| f.share),
        ..ProbeOptions::default()
    };
    let mut rows = Vec::new();
    for kind in [CropKind::Content, CropKind::Entire] {
        let gaze = gaze_for(embedder, probe, kind)?;
        let mut train_set = Vec::new();
        let mut skipped = None;
        for r in &training {
            match embed_with_bar(
                embedder,
                r,
                &probe.state,
                kind,
                gaze.as_ref(),
                probe.topic.as_deref(),
            ) {
                Ok(t) => train_set.push(t),
                Err(e) => {
                    skipped = Some(e);
                    break;
                }
            }
        }
        if let Some(e) = skipped {
            eprintln!("note: skipping the {kind} comparison: {e}");
            continue;
        }
        let mut evals = Vec::new();
        for r in recordings {
            evals.push(embed_with_bar(
                embedder,
                r,
                &probe.state,
                kind,
                gaze.as_ref(),
                probe.topic.as_deref(),
            )?);
        }
        let mut counts = vec![1];
        if training.len() > 1 {
            counts.push(training.len());
        }
        for n in counts {
            let meta = ProbeMeta {
                state: probe.state.clone(),
                encoder: probe.encoder.clone(),
                encoder_spec: probe.encoder_spec.clone(),
                crop: kind,
                topic: probe.topic.clone(),
                gaze: gaze.clone(),
                margin: probe.margin,
            };
            let variant_probe = training::fit_probe(&train_set[..n], meta, &options)?;
            let variant = format!("{kind}/{n}");
            for t in &evals {
                let emb = souschef::vision::cache::CachedEmbeddings {
                    times: t.times.clone(),
                    embeddings: t.embeddings.clone(),
                };
                rows.push(eval::evaluate(
                    &variant_probe,
                    &t.name,
                    &variant,
                    &emb,
                    t.annotation,
                    config,
                )?);
            }
        }
    }
    Ok(rows)
}

fn parse_size(text: &str) -> Option<(u32, u32)> {
    let (w, h) = text.split_once('x')?;
    let (w, h) = (w.parse().ok()?, h.parse().ok()?);
    (w > 0 && h > 0).then_some((w, h))
}

pub fn run_bench(command: BenchCommand) -> anyhow::Result<ExitCode> {
    let args = match command {
        BenchCommand::Encoder(args) => args,
        BenchCommand::Console(args) => return super::run::run_bench_console(args),
    };
    let spec: EncoderSpec = match args.encoder.parse() {
        Ok(s) => s,
        Err(e) => return Ok(bad_input(e)),
    };
    let Some((w, h)) = parse_size(&args.size) else {
        return Ok(bad_input(format!(
            "--size `{}`: expected WxH, e.g. 640x480",
            args.size
        )));
    };
    let gaze = match &args.gaze {
        Some(g) => GazingArea::parse_rect(CropKind::Content, g),
        None => {
            let (cw, ch) = (270.min(w), 180.min(h));
            let (x0, y0) = ((w - cw) / 2, (h - ch) / 2);
            GazingArea::rect(CropKind::Content, [x0, y0, x0 + cw, y0 + ch])
        }
    };
    let gaze = match gaze {
        Ok(g) => g,
        Err(e) => return Ok(bad_input(e)),
    };
    if args.frames == 0 {
        return Ok(bad_input("--frames must be at least 1"));
    }
    let options = ClipOptions {
        intra_threads: args.threads,
        max_batch: args.batch,
        spinning: args.spin,
        ..ClipOptions::default()
    };
    let mut encoder = match spec.open(&options) {
        Ok(e) => e,
        Err(e) => return Ok(bad_input(e)),
    };
    let jpegs = bench::synthetic_jpegs(64, w, h, 1)?;
    // One warm-up batch so that one-time set-up is not counted.
    bench::run(
        encoder.as_mut(),
        &jpegs,
        Some(&gaze),
        args.batch.max(1),
        args.batch,
    )?;
    let report = match bench::run(
        encoder.as_mut(),
        &jpegs,
        Some(&gaze),
        args.frames,
        args.batch,
    ) {
        Ok(r) => r,
        Err(e) => return Ok(failed(e)),
    };
    println!(
        "{}x{} JPEG frames, gazing area {}, batch {}, {} thread(s){}",
        w,
        h,
        gaze,
        args.batch,
        args.threads,
        if args.spin { ", spinning" } else { "" }
    );
    println!("{}", report.describe(encoder.identity()));
    Ok(ExitCode::SUCCESS)
}

pub fn run_model(command: ModelCommand) -> anyhow::Result<ExitCode> {
    let ModelCommand::Fetch(args) = command;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the download runtime")?;
    let bar = progress_bar(0, "downloading");
    if let Some(b) = &bar
        && let Ok(style) = indicatif::ProgressStyle::with_template(
            "{msg} {bar:30} {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
        )
    {
        b.set_style(style);
    }
    let mut progress = |done: u64, total: Option<u64>| {
        if let Some(b) = &bar {
            if let Some(t) = total {
                b.set_length(t);
            }
            b.set_position(done);
        }
    };
    let outcome = runtime.block_on(fetch::fetch_model(
        &args.url,
        &args.sha256,
        args.name.as_deref(),
        args.retries,
        &mut progress,
    ));
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    match outcome {
        Ok(f) => {
            println!(
                "fetched {} ({} bytes downloaded{}), checksum verified",
                f.path.display(),
                f.downloaded,
                if f.resumed > 0 {
                    format!(", resumed {} time(s)", f.resumed)
                } else {
                    String::new()
                }
            );
            println!("use it with --encoder clip:{}", f.name);
            Ok(ExitCode::SUCCESS)
        }
        Err(e @ VisionError::Download { .. }) if e.to_string().contains("sha256") => {
            Ok(bad_input(e))
        }
        Err(e) => Ok(failed(e)),
    }
}

/// The probe's decision rule, and what choosing it on held-out timelines measured.
fn describe_detector(probe: &souschef::vision::Probe) -> String {
    let d = probe.detector;
    let rule = match d.rule {
        DecisionRule::FirstAbove => format!("first frame at p >= {:.2}", d.threshold),
        DecisionRule::KOfN { k, n } => {
            format!("{k} of the last {n} frames at p >= {:.2}", d.threshold)
        }
        DecisionRule::Sustained { span_s, share } => format!(
            "p >= {:.2} for {:.0}% of the last {span_s} s",
            d.threshold,
            share * 100.0
        ),
    };
    match probe.metrics.held_out_rule {
        Some(choice) => format!(
            "{rule}, chosen on {} held-out timelines: mean |error| {:.2} s (paper's rule {:.2} s)",
            choice.traces, choice.mean_error_s, choice.paper_rule_error_s
        ),
        None => rule,
    }
}
