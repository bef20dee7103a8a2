//! `souschef convert` and `souschef eval convert`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use serde_json::json;
use souschef::llm::config;
use souschef::llm::conversion::{BackendChoice, Converter, Overrides, RecipeConversion};
use souschef::llm::convert::DEFAULT_ATTEMPTS;
use souschef::llm::eval::{DiffLine, compare, diff};
use souschef::recipe::{Scene, bundled, offline};
use souschef::session::LoadedSession;
use souschef::session::directory::SESSION_FILE;

#[derive(clap::Args)]
pub struct ConvertArgs {
    /// The recipe: a text file, or a session directory holding recipe.md.
    recipe: PathBuf,
    /// offline (rule-based, the default when no backend is configured), openai, anthropic or gemini.
    #[arg(long)]
    backend: Option<String>,
    /// The model name (overrides the configuration).
    #[arg(long)]
    model: Option<String>,
    /// The API base URL (OpenAI-compatible servers: up to and including /v1).
    #[arg(long)]
    base_url: Option<String>,
    /// A bundled scene name (person-set, all-in-kitchen) or a scene file (default: a
    /// session's scene from its session.toml, else the recipe's bundled person-set).
    #[arg(long)]
    scene: Option<String>,
    /// Attempts: the first reply and the feedback turns.
    #[arg(long)]
    attempts: Option<u32>,
    /// Answer from the session's cache only; a miss is an error.
    #[arg(long, conflicts_with = "no_cache")]
    replay: bool,
    /// Ask the model anew and store nothing in the session's cache.
    #[arg(long)]
    no_cache: bool,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
pub struct EvalConvertArgs {
    /// A directory of NAME.md + NAME.functions, or of sessions with recipe.md + functions.txt.
    #[arg(long)]
    recipes: PathBuf,
    /// The backend to evaluate (default: offline).
    #[arg(long)]
    backend: Option<String>,
    /// The model name.
    #[arg(long)]
    model: Option<String>,
    /// The API base URL.
    #[arg(long)]
    base_url: Option<String>,
    /// A bundled scene name or a scene file for every recipe (default: the recipe's own
    /// NAME.scene.pddl or scene.pddl beside it, else its bundled person-set scene, else
    /// the built-in kitchen).
    #[arg(long)]
    scene: Option<String>,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

/// The session directory `recipe` is or lies in (one with a session.toml).
fn session_of(recipe: &Path) -> Option<PathBuf> {
    let dir = if recipe.is_dir() {
        recipe.to_path_buf()
    } else {
        recipe
            .parent()
            .filter(|p| !p.as_os_str().is_empty())?
            .to_path_buf()
    };
    dir.join(SESSION_FILE).is_file().then_some(dir)
}

/// The recipe file, its name (for bundled scenes) and the session directory of its cache.
fn locate(recipe: &Path) -> anyhow::Result<(PathBuf, String, PathBuf)> {
    if recipe.is_dir() {
        let name = dir_name(recipe);
        return Ok((recipe.join("recipe.md"), name, recipe.to_path_buf()));
    }
    let stem = recipe
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if stem == "recipe"
        && let Some(parent) = recipe.parent().filter(|p| !p.as_os_str().is_empty())
    {
        return Ok((recipe.to_path_buf(), dir_name(parent), parent.to_path_buf()));
    }
    Ok((
        recipe.to_path_buf(),
        stem.clone(),
        PathBuf::from("sessions").join(stem),
    ))
}

fn dir_name(dir: &Path) -> String {
    std::fs::canonicalize(dir)
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_default()
}

fn load_scene(arg: Option<&str>, recipe_name: &str) -> anyhow::Result<Option<Scene>> {
    match arg {
        Some(name) if bundled::SCENE_NAMES.contains(&name) => {
            let text = bundled::scene_text(recipe_name, name).with_context(|| {
                format!("--scene {name}: no bundled scene for the recipe {recipe_name:?}; pass a scene file")
            })?;
            Ok(Some(Scene::parse(
                text,
                &bundled::scene_file_name(recipe_name, name),
            )?))
        }
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("--scene {path}"))?;
            Ok(Some(Scene::parse(&text, path)?))
        }
        None => Ok(bundled::scene_text(recipe_name, "person-set")
            .map(|text| Scene::parse(text, &bundled::scene_file_name(recipe_name, "person-set")))
            .transpose()?),
    }
}

fn overrides(backend: Option<&str>, model: Option<&str>, base_url: Option<&str>) -> Overrides {
    Overrides {
        backend: backend.map(str::to_string),
        model: model.map(str::to_string),
        base_url: base_url.map(str::to_string),
    }
}

pub fn run(args: ConvertArgs) -> anyhow::Result<ExitCode> {
    let (section, origin) = config::load_configured()?;
    let wanted = overrides(
        args.backend.as_deref(),
        args.model.as_deref(),
        args.base_url.as_deref(),
    );
    let (converter, recipe) = match session_of(&args.recipe) {
        // A session converts with what its session.toml names: its recipe, its scene
        // (unless --scene says otherwise), its backend (unless --backend does), its cache.
        Some(dir) => {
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
            let recipe = if args.recipe.is_dir() {
                loaded.recipe.clone()
            } else {
                std::fs::read_to_string(&args.recipe)
                    .with_context(|| format!("cannot read the recipe {}", args.recipe.display()))?
            };
            let conversion = &loaded.config().conversion;
            let wanted = Overrides {
                backend: wanted.backend.or_else(|| Some(conversion.backend.clone())),
                model: wanted.model.or_else(|| conversion.model.clone()),
                base_url: wanted.base_url,
            };
            let converter = Converter::from_config(&section, &origin, &wanted)?
                .with_scene(Some(loaded.scene.scene.clone()))
                .with_cache(loaded.session.llm_dir(), args.replay);
            (converter, recipe)
        }
        None => {
            let (file, name, session) = locate(&args.recipe)?;
            let recipe = std::fs::read_to_string(&file)
                .with_context(|| format!("cannot read the recipe {}", file.display()))?;
            let scene = load_scene(args.scene.as_deref(), &name)?;
            let converter = Converter::from_config(&section, &origin, &wanted)?
                .with_scene(scene)
                .with_cache(
                    session.join(souschef::session::directory::LLM_DIR),
                    args.replay,
                );
            (converter, recipe)
        }
    };
    let mut converter = if args.no_cache {
        converter.without_cache()
    } else {
        converter
    };
    if let Some(attempts) = args.attempts {
        converter = converter.with_attempts(attempts).context("--attempts")?;
    }
    let conversion = match converter.convert(&recipe) {
        Ok(conversion) => conversion,
        Err(err) => {
            eprintln!("error: {err:#}");
            return Ok(ExitCode::from(1));
        }
    };
    if args.json {
        print_json(&conversion);
    } else {
        print_text(&conversion);
    }
    Ok(if conversion.ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_json(conversion: &RecipeConversion) {
    let attempts: Vec<_> = conversion
        .attempts
        .iter()
        .map(|a| json!({"reply": a.reply, "errors": a.errors, "warnings": a.warnings, "cached": a.cached}))
        .collect();
    let sources: Vec<_> = conversion
        .calls
        .iter()
        .map(|c| json!({"call": c.call, "line": c.line, "section": c.section, "inferred": c.inferred}))
        .collect();
    println!(
        "{}",
        json!({
            "backend": conversion.backend,
            "model": conversion.model,
            "attempts": attempts,
            "functions": conversion.functions(),
            "sources": sources,
            "warnings": conversion.warnings,
            "ok": conversion.ok,
        })
    );
}

fn print_text(conversion: &RecipeConversion) {
    if conversion.is_offline() {
        eprintln!("converted by {}", offline::DESCRIPTION);
    }
    for (i, attempt) in conversion.attempts.iter().enumerate() {
        let from = if attempt.cached {
            " (from the cache)"
        } else {
            ""
        };
        eprintln!("attempt {}{from}: {} error(s)", i + 1, attempt.errors.len());
        for error in &attempt.errors {
            eprintln!("  error: {error}");
        }
    }
    for warning in &conversion.warnings {
        eprintln!("warning: {warning}");
    }
    for call in &conversion.calls {
        println!("{}", call.call);
    }
}

/// The recipes of an evaluation directory: (name, recipe file, annotation file).
fn eval_set(dir: &Path) -> anyhow::Result<Vec<(String, PathBuf, PathBuf)>> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("--recipes {}", dir.display()))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() && path.join("recipe.md").is_file() && path.join("functions.txt").is_file()
        {
            out.push((
                dir_name(&path),
                path.join("recipe.md"),
                path.join("functions.txt"),
            ));
        } else if path.extension().is_some_and(|e| e == "md")
            && path.with_extension("functions").is_file()
        {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let annotation = path.with_extension("functions");
            out.push((name, path, annotation));
        }
    }
    if out.is_empty() {
        bail!(
            "--recipes {}: no NAME.md + NAME.functions pairs or sessions with recipe.md + functions.txt",
            dir.display()
        );
    }
    Ok(out)
}

pub fn run_eval(args: EvalConvertArgs) -> anyhow::Result<ExitCode> {
    let (section, origin) = config::load_configured()?;
    let wanted = overrides(
        args.backend.as_deref(),
        args.model.as_deref(),
        args.base_url.as_deref(),
    );
    let converter =
        Converter::from_config(&section, &origin, &wanted)?.with_attempts(DEFAULT_ATTEMPTS)?;
    let set = eval_set(&args.recipes)?;
    let colour =
        std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none() && !args.json;
    let mut rows = Vec::new();
    let mut exact = 0;
    for (name, recipe_file, annotation_file) in &set {
        let recipe = std::fs::read_to_string(recipe_file)
            .with_context(|| recipe_file.display().to_string())?;
        let annotation = std::fs::read_to_string(annotation_file)
            .with_context(|| annotation_file.display().to_string())?;
        let expected: Vec<String> = annotation
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(str::to_string)
            .collect();
        let scene = match &args.scene {
            Some(arg) if bundled::SCENE_NAMES.contains(&arg.as_str()) => {
                load_scene(Some(arg), name).ok().flatten()
            }
            Some(arg) => load_scene(Some(arg), name)?,
            None => match own_scene(recipe_file) {
                Some(path) => load_scene(Some(&path.display().to_string()), name)?,
                None => load_scene(Some("person-set"), name).ok().flatten(),
            },
        };
        let cache = PathBuf::from("sessions").join(name).join("llm");
        let conversion = converter
            .clone()
            .with_scene(scene)
            .with_cache(cache, false)
            .convert(&recipe);
        let (got, failure) = match conversion {
            Ok(c) => (c.functions(), c.errors().to_vec()),
            Err(err) => (Vec::new(), vec![format!("{err:#}")]),
        };
        let cmp = compare(&expected, &got);
        exact += usize::from(cmp.exact);
        let lines = diff(&expected, &got);
        rows.push((name.clone(), cmp, failure, lines, got.len(), expected.len()));
    }
    if args.json {
        let recipes: Vec<_> = rows
            .iter()
            .map(|(name, c, errors, lines, got, want)| {
                json!({
                    "recipe": name, "exact": c.exact, "edit_distance": c.distance,
                    "diff": lines,
                    "calls": got, "annotated_calls": want,
                    "missing": c.missing, "extra": c.extra,
                    "argument_differences": c.argument_differences.iter().map(|(e, g)| json!({"expected": e, "got": g})).collect::<Vec<_>>(),
                    "errors": errors,
                })
            })
            .collect();
        println!(
            "{}",
            json!({"backend": backend_name(converter.choice()), "recipes": recipes, "exact": exact, "total": rows.len()})
        );
    } else {
        println!("backend: {}", backend_name(converter.choice()));
        println!(
            "{:<24} {:>5} {:>5} {:>7} {:>5} {:>4}",
            "recipe", "exact", "edits", "missing", "extra", "args"
        );
        for (name, c, errors, lines, _, _) in &rows {
            println!(
                "{:<24} {:>5} {:>5} {:>7} {:>5} {:>4}",
                name,
                if c.exact { "yes" } else { "no" },
                c.distance,
                c.missing.len(),
                c.extra.len(),
                c.argument_differences.len()
            );
            if !c.exact {
                for line in lines {
                    let text = match line {
                        DiffLine::Same(call) => format!("      {call}"),
                        DiffLine::Missing(call) => paint(&format!("    - {call}"), "34", colour),
                        DiffLine::Extra(call) => paint(&format!("    + {call}"), "31", colour),
                    };
                    println!("{text}");
                }
            }
            for error in errors {
                println!("    ! {error}");
            }
        }
        println!("exact: {exact}/{}", rows.len());
    }
    Ok(ExitCode::SUCCESS)
}

/// The scene file that belongs to an evaluation recipe: `NAME.scene.pddl` beside
/// `NAME.md`, or `scene.pddl` in a session directory.
fn own_scene(recipe_file: &Path) -> Option<PathBuf> {
    let beside = recipe_file.with_extension("scene.pddl");
    if beside.is_file() {
        return Some(beside);
    }
    let in_dir = recipe_file.with_file_name("scene.pddl");
    (recipe_file.file_name().is_some_and(|n| n == "recipe.md") && in_dir.is_file())
        .then_some(in_dir)
}

fn backend_name(choice: &BackendChoice) -> String {
    format!("{} ({})", choice.name(), choice.model())
}

fn paint(text: &str, code: &str, colour: bool) -> String {
    if colour {
        format!("\x1b[{code}m{text}\x1b[0m")
    } else {
        text.to_string()
    }
}
