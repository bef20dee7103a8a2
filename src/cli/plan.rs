//! `souschef plan`: plans a function sequence in the kitchen domain, step by step or as
//! a whole, and prints the plan as text (filled-in actions marked `+`) or JSON.

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use serde_json::json;

use souschef::recipe::bundled::{self, SCENE_NAMES};
use souschef::recipe::plan::{Kitchen, Mode, PlanConfig, PlanError, RecipePlan};
use souschef::recipe::{Atom, Scene, StepGoal, compile_goals, parse_sequence};
use souschef::session::LoadedSession;
use souschef::session::directory::SESSION_FILE;

use super::EXIT_BAD_INPUT;

/// Exit code of a well-formed request without a plan.
const EXIT_NO_PLAN: u8 = 1;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum ModeArg {
    /// Each function planned from the state the previous one left (the paper's way).
    Stepwise,
    /// The whole recipe as one task, set-ups protected.
    Whole,
}

#[derive(clap::Args)]
pub struct PlanArgs {
    /// The function sequence: one `name(arg, ...)` per line.
    functions: PathBuf,
    /// A bundled scene (`person-set`, `all-in-kitchen`, or `RECIPE.SCENE`) or a scene
    /// file; bundled names pick the scene of the recipe named by FUNCTIONS_FILE. Default:
    /// the scene of the session FUNCTIONS_FILE lies in, else `person-set`.
    #[arg(long)]
    scene: Option<String>,
    /// A kitchen domain file instead of the bundled one.
    #[arg(long)]
    domain: Option<PathBuf>,
    /// How to plan.
    #[arg(long, value_enum, default_value = "stepwise")]
    mode: ModeArg,
    /// Print the plan as JSON.
    #[arg(long)]
    json: bool,
    /// Write each step's problem (and the domain) as PDDL files into this directory.
    #[arg(long)]
    problem_out: Option<PathBuf>,
}

/// The recipe a functions file belongs to: `sessions/NAME/functions.txt` -> NAME,
/// `prompts/examples/NAME.functions` -> NAME.
fn recipe_name(path: &Path) -> Option<String> {
    let file = path.file_name()?.to_str()?;
    if file == "functions.txt" {
        let parent = path.parent()?.file_name()?.to_str()?;
        return Some(parent.to_string());
    }
    file.split('.').next().map(str::to_string)
}

/// Loads the scene named or pointed to by `--scene`.
fn load_scene(arg: &str, functions: &Path) -> anyhow::Result<(Scene, String)> {
    let path = Path::new(arg);
    if path.extension().is_some_and(|e| e == "pddl") || path.exists() {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read scene {}", path.display()))?;
        let scene = Scene::parse(&text, &path.display().to_string())?;
        return Ok((scene, path.display().to_string()));
    }
    let (recipe, scene_name) = match arg.split_once('.') {
        Some((recipe, scene)) => (recipe.to_string(), scene.to_string()),
        None => {
            let recipe = recipe_name(functions).unwrap_or_default();
            (recipe, arg.to_string())
        }
    };
    if !SCENE_NAMES.contains(&scene_name.as_str()) {
        anyhow::bail!(
            "unknown scene `{arg}`: there is no such file, and the bundled scenes are {} \
             (give a scene file's path, such as my-kitchen.pddl)",
            SCENE_NAMES.join(", ")
        );
    }
    let Some(text) = bundled::scene_text(&recipe, &scene_name) else {
        anyhow::bail!(
            "no bundled `{scene_name}` scene for the recipe `{recipe}` (bundled recipes: {}); \
             give --scene RECIPE.{scene_name} or a scene file",
            bundled::RECIPES.join(", ")
        );
    };
    let file = bundled::scene_file_name(&recipe, &scene_name);
    let scene = Scene::parse(text, &file)?;
    let name = scene.name.clone();
    Ok((scene, name))
}

/// The scene to plan in: a functions file inside a session directory plans in the
/// session's scene (or the one `--scene` names instead); any other in `--scene`'s, by
/// default `person-set`.
fn scene_for(arg: Option<&str>, functions: &Path) -> anyhow::Result<(Scene, String)> {
    let session_dir = functions
        .parent()
        .filter(|dir| dir.join(SESSION_FILE).is_file());
    match session_dir {
        Some(dir) => {
            let loaded = LoadedSession::load_with_scene(
                dir,
                arg,
                souschef::vision::probe_check::probe_status,
            )?;
            let name = loaded.scene.scene.name.clone();
            Ok((loaded.scene.scene, name))
        }
        None => load_scene(arg.unwrap_or("person-set"), functions),
    }
}

/// Writes one PDDL file atomically, naming it in the error.
fn write_pddl(path: &Path, text: &str) -> anyhow::Result<()> {
    souschef::session::fs::write_atomic(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Writes the domain and each step's problem, from the state each step starts in.
fn write_problems(
    dir: &Path,
    kitchen: &Kitchen,
    scene: &Scene,
    steps: &[StepGoal],
    plan: Option<&RecipePlan>,
    initial: &BTreeSet<Atom>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_pddl(&dir.join("domain.pddl"), kitchen.text())?;
    let mut state = initial.clone();
    for (index, step) in steps.iter().enumerate() {
        let problem = kitchen.step_problem(scene, index, step, &state);
        let name = format!("step-{:02}.pddl", index + 1);
        write_pddl(&dir.join(name), &problem)?;
        match plan.and_then(|p| p.steps.get(index)) {
            Some(planned) => state = planned.state_after.clone(),
            None => break,
        }
    }
    Ok(())
}

fn colour_enabled() -> bool {
    std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

fn render_text(plan: &RecipePlan, scene_name: &str) -> String {
    let colour = colour_enabled();
    let (bold, fill, reset) = if colour {
        ("\x1b[1m", "\x1b[36m", "\x1b[0m")
    } else {
        ("", "", "")
    };
    let mut out = String::new();
    let mut filled = 0;
    for (i, step) in plan.steps.iter().enumerate() {
        out.push_str(&format!(
            "{bold}{}. {}{reset}\n",
            plan.first_step + i + 1,
            step.kind
        ));
        if step.actions.is_empty() {
            out.push_str("     (already holds)\n");
        }
        for action in &step.actions {
            if action.filled_in {
                filled += 1;
                out.push_str(&format!("   {fill}+ {action}{reset}\n"));
            } else {
                out.push_str(&format!("     {action}\n"));
            }
        }
    }
    out.push_str(&format!(
        "{} actions ({filled} filled in) in {} steps; mode {}, scene {scene_name}\n",
        plan.total_actions(),
        plan.steps.len(),
        plan.mode
    ));
    out
}

fn render_json(plan: &RecipePlan, scene_name: &str) -> serde_json::Value {
    let steps: Vec<serde_json::Value> = plan
        .steps
        .iter()
        .map(|step| {
            json!({
                "function": step.kind.to_string(),
                "goal": step.goal.iter().map(|l| l.to_string()).collect::<Vec<_>>(),
                "actions": step.actions.iter().map(|a| json!({
                    "name": a.name,
                    "args": a.args,
                    "filled_in": a.filled_in,
                })).collect::<Vec<_>>(),
                "state_after": step.state_after.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "mode": plan.mode.name(),
        "scene": scene_name,
        "steps": steps,
        "total_actions": plan.total_actions(),
    })
}

pub fn run(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let bad = |err: anyhow::Error| -> anyhow::Result<ExitCode> {
        eprintln!("error: {err:#}");
        Ok(ExitCode::from(EXIT_BAD_INPUT))
    };
    let file = args.functions.display().to_string();
    let text = match std::fs::read_to_string(&args.functions) {
        Ok(text) => text,
        Err(err) => return bad(anyhow::anyhow!("cannot read {file}: {err}")),
    };
    let kitchen = match &args.domain {
        Some(path) => match std::fs::read_to_string(path) {
            Ok(domain) => Kitchen::new(&domain, &path.display().to_string()),
            Err(err) => return bad(anyhow::anyhow!("cannot read {}: {err}", path.display())),
        },
        None => Kitchen::bundled(),
    };
    let kitchen = match kitchen {
        Ok(k) => k,
        Err(err) => return bad(err.into()),
    };
    let (scene, scene_name) = match scene_for(args.scene.as_deref(), &args.functions) {
        Ok(found) => found,
        Err(err) => return bad(err),
    };
    let sequence = match parse_sequence(&text, &file, Some(&scene)) {
        Ok(seq) => seq,
        Err(errors) => {
            for e in &errors {
                eprintln!("error: {e}");
            }
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    for note in &sequence.notes {
        eprintln!("note: {file}:{note}");
    }
    for object in &sequence.new_objects {
        eprintln!(
            "note: {file}:{}: `{}` is new to the scene and becomes a {} object",
            object.span, object.name, object.kind
        );
    }
    let burners = scene.burner_problems(&sequence.calls);
    if !burners.is_empty() {
        for (span, message) in &burners {
            eprintln!("error: {file}:{span}: {message}");
        }
        return Ok(ExitCode::from(EXIT_BAD_INPUT));
    }
    let scene = sequence.extend_scene(&scene);
    let steps = compile_goals(&sequence);
    let initial: BTreeSet<Atom> = scene.init.iter().cloned().collect();
    let config = PlanConfig::default();
    let result = match args.mode {
        ModeArg::Stepwise => kitchen.plan_stepwise(&scene, &steps, 0, &initial, &config),
        ModeArg::Whole => kitchen.plan_whole(&scene, &steps, 0, &initial, &config),
    };
    if let Some(dir) = &args.problem_out {
        write_problems(
            dir,
            &kitchen,
            &scene,
            &steps,
            result.as_ref().ok(),
            &initial,
        )?;
        if matches!(args.mode, ModeArg::Whole) {
            let whole = souschef::recipe::compile::compile_whole_recipe(
                kitchen.text(),
                "domain.pddl",
                &scene,
                &initial,
                &steps,
            )?;
            write_pddl(&dir.join("whole-recipe.domain.pddl"), &whole.domain)?;
            write_pddl(&dir.join("whole-recipe.problem.pddl"), &whole.problem)?;
        }
    }
    match result {
        Ok(plan) => {
            if args.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&render_json(&plan, &scene_name))?
                );
            } else {
                print!("{}", render_text(&plan, &scene_name));
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(err @ (PlanError::NoPlan { .. } | PlanError::Limit { .. })) => {
            eprintln!("error: {err}");
            if args.json {
                println!(
                    "{}",
                    json!({"mode": kitchen_mode(args.mode), "scene": scene_name, "error": err.to_string()})
                );
            }
            Ok(ExitCode::from(EXIT_NO_PLAN))
        }
        Err(err @ PlanError::BadState(_)) | Err(err @ PlanError::Pddl { .. }) => bad(err.into()),
        Err(err) => {
            eprintln!("error: {err}");
            Ok(ExitCode::from(EXIT_NO_PLAN))
        }
    }
}

fn kitchen_mode(mode: ModeArg) -> &'static str {
    match mode {
        ModeArg::Stepwise => Mode::Stepwise.name(),
        ModeArg::Whole => Mode::Whole.name(),
    }
}
