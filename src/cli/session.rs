//! `souschef session`, `souschef recording` and `souschef label`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use std::collections::BTreeMap;

use souschef::recipe::{Scene, bundled, offline};
use souschef::robot::sim::physics::VesselKind;
use souschef::robot::sim::render::{self, Renderer};
use souschef::robot::sim::view_topic;
use souschef::session::directory::GazeRegion;
use souschef::session::directory::{PROBES_DIR, SESSION_FILE};
use souschef::session::image::EncodedImage;
use souschef::session::labelling::{self, LabelRequest, Mirror};
use souschef::session::labels::{Label, LabelSet, LabelSource};
use souschef::session::loader::bundled_scene_list;
use souschef::session::recording::RecordingReader;
use souschef::session::scaffold;
use souschef::session::{SceneRef, Session, SessionConfig, Severity, ViewConfig};

use super::EXIT_BAD_INPUT;

#[derive(clap::Subcommand)]
pub enum SessionCommand {
    /// Scaffold a new session directory.
    New(NewArgs),
    /// Report what a session directory lacks or contradicts.
    Check(CheckArgs),
}

#[derive(clap::Args)]
pub struct NewArgs {
    /// Session name; the directory is DIR/NAME.
    name: String,
    /// The recipe in plain language (copied to recipe.md).
    #[arg(long)]
    recipe: PathBuf,
    /// A bundled scene (`all-in-kitchen`, `person-set`, or `RECIPE.SCENE` for another
    /// recipe's) or a .pddl file; either is copied into the session as scene.pddl.
    /// Default: the bundled `all-in-kitchen` scene of NAME, else an `all-in-kitchen` scene
    /// written from the recipe's cooking functions.
    #[arg(long)]
    scene: Option<String>,
    /// Where sessions live.
    #[arg(long, default_value = "sessions")]
    dir: PathBuf,
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The session directory.
    dir: PathBuf,
    /// Print the findings as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Subcommand)]
pub enum RecordingCommand {
    /// Topics, schemas, counts, duration and labels of a recording.
    Info(InfoArgs),
    /// Write a topic's frames as image files.
    Export(ExportArgs),
}

#[derive(clap::Args)]
pub struct InfoArgs {
    /// The MCAP file.
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
pub struct ExportArgs {
    /// The MCAP file.
    file: PathBuf,
    /// The image topic to export.
    #[arg(long)]
    topic: String,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Keep one frame in N.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    every: u64,
}

#[derive(clap::Args)]
pub struct LabelArgs {
    /// The MCAP file.
    file: PathBuf,
    /// The state reached (e.g. `melt`).
    #[arg(long)]
    state: String,
    /// When, in seconds from the recording's start.
    #[arg(long)]
    at: f64,
    /// The camera topic (default: the recording's only image topic).
    #[arg(long)]
    topic: Option<String>,
    /// Who makes the label.
    #[arg(long, default_value = "operator", value_parser = parse_source)]
    source: LabelSource,
    /// Labels file (default: the session's labels.toml, or labels.toml beside the file).
    #[arg(long)]
    labels: Option<PathBuf>,
}

fn parse_source(text: &str) -> Result<LabelSource, String> {
    match text {
        "operator" => Ok(LabelSource::Operator),
        "imported" => Ok(LabelSource::Imported),
        "simulator" => Ok(LabelSource::Simulator),
        other => Err(format!(
            "`{other}` is not a label source (operator, imported, simulator)"
        )),
    }
}

fn bad_input(message: impl std::fmt::Display) -> anyhow::Result<ExitCode> {
    eprintln!("error: {message}");
    Ok(ExitCode::from(EXIT_BAD_INPUT))
}

fn failed(message: impl std::fmt::Display) -> anyhow::Result<ExitCode> {
    eprintln!("error: {message}");
    Ok(ExitCode::from(1))
}

pub fn run_session(command: SessionCommand) -> anyhow::Result<ExitCode> {
    match command {
        SessionCommand::New(args) => session_new(args),
        SessionCommand::Check(args) => session_check(args),
    }
}

pub fn run_recording(command: RecordingCommand) -> anyhow::Result<ExitCode> {
    match command {
        RecordingCommand::Info(args) => recording_info(args),
        RecordingCommand::Export(args) => recording_export(args),
    }
}

/// The camera views of the simulated kitchen, with the gazing areas its renderer uses.
fn simulator_views() -> Vec<ViewConfig> {
    [("pan", VesselKind::FryingPan), ("pot", VesselKind::Pot)]
        .into_iter()
        .map(|(name, kind)| {
            let renderer = Renderer::new(kind, render::WIDTH, render::HEIGHT, 0);
            let region = |r: souschef::robot::PixelRect| GazeRegion {
                rect: [r.x0, r.y0, r.x1, r.y1],
                mask: None,
            };
            ViewConfig {
                name: name.to_string(),
                vessel: kind.name().to_string(),
                topic: view_topic(name),
                width: render::WIDTH,
                height: render::HEIGHT,
                content: Some(region(renderer.content_rect())),
                entire: Some(region(renderer.entire_rect())),
            }
        })
        .collect()
}

/// The scene a new session gets, as text for its `scene.pddl`, and how it was chosen.
struct ChosenScene {
    text: String,
    scene: Scene,
    why: String,
}

fn choose_scene(name: &str, arg: Option<&str>, recipe: &str) -> Result<ChosenScene, String> {
    let bundled_scene = |recipe_name: &str, scene_name: &str| {
        bundled::scene_text(recipe_name, scene_name).map(|text| {
            let file = bundled::scene_file_name(recipe_name, scene_name);
            let copied = format!(
                "; Copied by `souschef session new` from the bundled scene {recipe_name}.{scene_name}.\n{text}"
            );
            Scene::parse(text, &file).map(|scene| (copied, scene))
        })
    };
    match arg {
        Some(path) if path.ends_with(".pddl") || Path::new(path).is_file() => {
            let text =
                std::fs::read_to_string(path).map_err(|err| format!("--scene {path}: {err}"))?;
            let scene = Scene::parse(&text, path).map_err(|err| format!("--scene: {err}"))?;
            Ok(ChosenScene {
                text,
                scene,
                why: format!("copied from {path}"),
            })
        }
        Some(value) => {
            let (recipe_name, scene_name) = value.split_once('.').unwrap_or((name, value));
            match bundled_scene(recipe_name, scene_name) {
                Some(Ok((text, scene))) => Ok(ChosenScene {
                    text,
                    scene,
                    why: format!("copied from the bundled scene {recipe_name}.{scene_name}"),
                }),
                Some(Err(err)) => Err(err.to_string()),
                None => Err(format!(
                    "--scene {value}: no bundled scene `{scene_name}` for the recipe \
                     `{recipe_name}`; give a .pddl file or one of: {}",
                    bundled_scene_list()
                )),
            }
        }
        None => match bundled_scene(name, "all-in-kitchen") {
            Some(Ok((text, scene))) => Ok(ChosenScene {
                text,
                scene,
                why: format!(
                    "copied from the bundled scene {name}.all-in-kitchen, the one written for \
                     this recipe"
                ),
            }),
            Some(Err(err)) => Err(err.to_string()),
            None => {
                let written = scaffold::scene_from_recipe(name, recipe)
                    .map_err(|err| format!("{err}; give --scene NAME|FILE"))?;
                let mut why = "written from the recipe's cooking functions as an \
                               `all-in-kitchen` scene (everything on the worktop, fetched by \
                               the robot), because no bundled scene is written for this \
                               recipe and that scene assumes nothing about what was set out \
                               by the stove"
                    .to_string();
                if !written.unmapped.is_empty() {
                    why.push_str(&format!(
                        "; the offline converter could not read {} sentence(s), whose objects \
                         may be missing from the scene: {}",
                        written.unmapped.len(),
                        written.unmapped.join("; ")
                    ));
                }
                Ok(ChosenScene {
                    text: written.text,
                    scene: written.scene,
                    why,
                })
            }
        },
    }
}

fn session_new(args: NewArgs) -> anyhow::Result<ExitCode> {
    let name = args.name.trim();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return bad_input(format!(
            "session name `{}`: use letters, digits, `-` and `_` only",
            args.name
        ));
    }
    let recipe_text = match std::fs::read_to_string(&args.recipe) {
        Ok(text) if !text.trim().is_empty() => text,
        Ok(_) => return bad_input(format!("{}: the recipe is empty", args.recipe.display())),
        Err(err) => return bad_input(format!("{}: {err}", args.recipe.display())),
    };
    let dir = args.dir.join(name);
    if dir.join(SESSION_FILE).exists() {
        return failed(format!("{}: already exists", dir.display()));
    }
    let chosen = match choose_scene(name, args.scene.as_deref(), &recipe_text) {
        Ok(chosen) => chosen,
        Err(message) => return bad_input(message),
    };
    // The bundled probes for the states the recipe waits on, as read against this scene.
    let calls = offline::convert(&recipe_text, Some(&chosen.scene)).calls;
    let mut probes = BTreeMap::new();
    let mut by_eye = Vec::new();
    for waited in scaffold::waited_states(&calls) {
        match scaffold::bundled_probe_for(&waited) {
            Some(probe) => {
                probes.insert(waited.state.clone(), probe);
            }
            None => by_eye.push(waited.state.clone()),
        }
    }
    // The scene and the probes go in first: session.toml, written last, names them.
    let write = |path: PathBuf, text: &str| {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        souschef::session::fs::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))
    };
    write(dir.join(scaffold::SCENE_FILE), &chosen.text)?;
    let mut config = SessionConfig::new(scaffold::SCENE_FILE);
    config.name = Some(name.to_string());
    config.views = simulator_views();
    for (state, probe) in &probes {
        let relative = PathBuf::from(PROBES_DIR).join(probe.file);
        write(dir.join(&relative), probe.text)?;
        config.probes.insert(state.clone(), relative);
    }
    let session = match Session::create(&dir, config, &recipe_text) {
        Ok(session) => session,
        Err(err) => return failed(err),
    };
    println!("created session {} in {}", name, session.dir().display());
    println!("  scene: {}: {}", scaffold::SCENE_FILE, chosen.why);
    for (state, probe) in &probes {
        println!(
            "  probe: `{state}` is recognised by the bundled probe {} ({} of {} in the {})",
            probe.file, probe.state, probe.ingredient, probe.vessel
        );
    }
    if !by_eye.is_empty() {
        println!(
            "  no bundled probe for {}: the console asks you to confirm these by eye (or \
             train a probe: souschef train)",
            by_eye
                .iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!(
        "next: souschef run --session {} (c converts, p plans, a approves)",
        session.dir().display()
    );
    Ok(ExitCode::SUCCESS)
}

fn session_check(args: CheckArgs) -> anyhow::Result<ExitCode> {
    let session = match Session::open(&args.dir) {
        Ok(session) => session,
        Err(err) => return bad_input(err),
    };
    let findings = session.check(souschef::vision::probe_check::probe_status);
    let errors = findings
        .iter()
        .filter(|f| f.severity == Severity::Error)
        .count();
    let warnings = findings.len() - errors;
    if args.json {
        let out = serde_json::json!({
            "session": session.name(),
            "dir": session.dir(),
            "scene": match session.scene() {
                SceneRef::Bundled { recipe, scene } => format!("{recipe}.{scene}"),
                SceneRef::File(path) => path.display().to_string(),
            },
            "errors": errors,
            "warnings": warnings,
            "findings": findings,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for finding in &findings {
            println!("{finding}");
        }
        println!(
            "{}: {errors} error(s), {warnings} warning(s)",
            session.dir().display()
        );
    }
    Ok(if errors > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn seconds(ns: u64, start: u64) -> f64 {
    ns.saturating_sub(start) as f64 / 1e9
}

/// Labels of a recording from its labels file and its own metadata, without duplicates.
fn recording_labels(
    reader: &RecordingReader,
    file: &Path,
) -> (Vec<(Label, &'static str)>, Vec<String>) {
    let mut out: Vec<(Label, &'static str)> = Vec::new();
    let mut problems = Vec::new();
    let (labels_file, name) = labelling::labels_location(file);
    match LabelSet::load(&labels_file) {
        Ok(set) => out.extend(
            set.for_recording(&name)
                .into_iter()
                .map(|l| (l.clone(), "labels.toml")),
        ),
        Err(err) => problems.push(err.to_string()),
    }
    match reader.labels() {
        Ok(mirrored) => {
            for label in mirrored {
                if !out.iter().any(|(l, _)| l == &label) {
                    out.push((label, "recording"));
                }
            }
        }
        Err(err) => problems.push(err.to_string()),
    }
    out.sort_by(|a, b| a.0.at_s.total_cmp(&b.0.at_s));
    (out, problems)
}

fn recording_info(args: InfoArgs) -> anyhow::Result<ExitCode> {
    let reader = match RecordingReader::open(&args.file) {
        Ok(reader) => reader,
        Err(err) => return bad_input(err),
    };
    let topics = reader.topics();
    let start = reader.start_ns().unwrap_or(0);
    let end = reader.end_ns().unwrap_or(start);
    let (labels, label_problems) = recording_labels(&reader, &args.file);
    if args.json {
        let out = serde_json::json!({
            "file": args.file,
            "library": reader.library(),
            "profile": reader.profile(),
            "message_count": reader.message_count(),
            "start_ns": reader.start_ns(),
            "end_ns": reader.end_ns(),
            "duration_s": seconds(end, start),
            "topics": topics,
            "labels": labels.iter().map(|(l, from)| {
                let mut value = serde_json::to_value(l).unwrap_or_default();
                value["from"] = serde_json::Value::from(*from);
                value
            }).collect::<Vec<_>>(),
            "warnings": reader.warnings().iter().map(ToString::to_string)
                .chain(label_problems.iter().cloned()).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", args.file.display());
    println!(
        "  written by {} (profile {}), {} topic(s), {} message(s), {:.3} s",
        if reader.library().is_empty() {
            "?"
        } else {
            reader.library()
        },
        if reader.profile().is_empty() {
            "none"
        } else {
            reader.profile()
        },
        topics.len(),
        reader.message_count(),
        seconds(end, start)
    );
    if let Some(start_ns) = reader.start_ns() {
        let when = chrono::DateTime::from_timestamp_nanos(start_ns as i64);
        println!("  starts {} (log time {start_ns} ns)", when.to_rfc3339());
    }
    println!("  topics:");
    for topic in &topics {
        let span = match (topic.start_ns, topic.end_ns) {
            (Some(a), Some(b)) => {
                let rate = if b > a && topic.message_count > 1 {
                    format!(
                        ", {:.1} Hz",
                        (topic.message_count - 1) as f64 / seconds(b, a)
                    )
                } else {
                    String::new()
                };
                format!("{:.3}-{:.3} s{rate}", seconds(a, start), seconds(b, start))
            }
            _ => "no messages".into(),
        };
        println!(
            "    {}  {} ({}, {})  {} msgs  {span}{}",
            topic.name,
            if topic.schema.is_empty() {
                "(no schema)"
            } else {
                &topic.schema
            },
            topic.schema_encoding,
            topic.message_encoding,
            topic.message_count,
            if topic.is_image {
                ""
            } else {
                "  [not an image topic]"
            }
        );
    }
    if labels.is_empty() {
        println!("  labels: none");
    } else {
        println!("  labels:");
        for (label, from) in &labels {
            println!(
                "    {} at {:.3} s on {} ({}, {}; in {from})",
                label.state,
                label.at_s,
                label.topic,
                label.source,
                label.created_at.to_rfc3339()
            );
        }
    }
    for warning in reader.warnings() {
        eprintln!("warning: {warning}");
    }
    for problem in label_problems {
        eprintln!("warning: {problem}");
    }
    Ok(ExitCode::SUCCESS)
}

fn recording_export(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let reader = match RecordingReader::open(&args.file) {
        Ok(reader) => reader,
        Err(err) => return bad_input(err),
    };
    for warning in reader.warnings() {
        eprintln!("warning: {warning}");
    }
    let frames = match reader.frames(&args.topic, ..) {
        Ok(frames) => frames,
        Err(err) => return bad_input(err),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let start = reader.start_ns().unwrap_or(0);
    let (mut written, mut errors) = (0u64, 0u64);
    for (index, frame) in frames.enumerate() {
        if !(index as u64).is_multiple_of(args.every) {
            continue;
        }
        let frame = match frame {
            Ok(frame) => frame,
            Err(err) => {
                eprintln!("error: frame {index}: {err}");
                errors += 1;
                continue;
            }
        };
        let ms = frame.log_time_ns.saturating_sub(start) / 1_000_000;
        let stem = format!("{index:06}-{ms:08}ms");
        let (path, bytes) = match &frame.image {
            EncodedImage::Compressed { format, data } => (
                args.out.join(format!("{stem}.{}", format.extension())),
                data.clone(),
            ),
            EncodedImage::Raw { .. } => {
                let rgb = match frame.decode() {
                    Ok(rgb) => rgb,
                    Err(err) => {
                        eprintln!("error: frame {index}: {err}");
                        errors += 1;
                        continue;
                    }
                };
                let mut png = Vec::new();
                rgb.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                    .with_context(|| format!("encoding frame {index} as PNG"))?;
                (args.out.join(format!("{stem}.png")), png)
            }
        };
        souschef::session::fs::write_atomic(&path, &bytes)
            .with_context(|| format!("writing {}", path.display()))?;
        written += 1;
    }
    println!(
        "exported {written} frame(s) of {} to {}",
        args.topic,
        args.out.display()
    );
    Ok(if errors > 0 {
        eprintln!("{errors} frame(s) could not be read");
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

pub fn run_label(args: LabelArgs) -> anyhow::Result<ExitCode> {
    let request = LabelRequest {
        recording: &args.file,
        state: &args.state,
        at_s: args.at,
        topic: args.topic.as_deref(),
        source: args.source,
        labels_file: args.labels.as_deref(),
    };
    let outcome = match labelling::label_recording(&request) {
        Ok(outcome) => outcome,
        Err(err) => return bad_input(err),
    };
    let label = &outcome.label;
    println!(
        "labelled {} at {:.3} s (log time {} ns) on {} in {}",
        label.state,
        label.at_s,
        label.stamp_ns,
        label.topic,
        args.file.display()
    );
    if let Some(old) = &outcome.replaced {
        println!("  replaces the label at {:.3} s", old.at_s);
    }
    println!("  saved in {}", outcome.labels_file.display());
    match &outcome.mirror {
        Mirror::Written => println!("  mirrored into the recording's metadata"),
        Mirror::NotSouschef => println!("  (not a souschef recording: left untouched)"),
        Mirror::Failed(reason) => eprintln!("warning: not mirrored into the recording: {reason}"),
    }
    Ok(ExitCode::SUCCESS)
}
