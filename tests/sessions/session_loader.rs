//! One reading of a session for every command: a copy of a bundled session under another
//! directory name converts, plans and cooks exactly like the original; `session new`
//! makes a self-contained session for a recipe nobody bundled, which then cooks in the
//! simulated kitchen; and `session check` fails on whatever `run` refuses to open.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use souschef::session::Session;
use souschef::session::journal::{Event, replay};
use souschef::session::labels::LabelSet;
use souschef::session::recording::{RecordingOptions, RecordingWriter};

/// The bundled butter sunny-side-up session in the source tree.
fn bundled_session() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up")
}

/// How a test spoils a session copy.
type Spoil = Box<dyn FnOnce(&Path)>;

/// The kitchen runs this many times faster than real time in the cooking runs.
const SPEED: &str = "10";

/// Cooking runs one at a time: side by side on a small machine, each slows the others'
/// simulated kitchens down.
static COOKING: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn cooking() -> std::sync::MutexGuard<'static, ()> {
    COOKING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn souschef(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_souschef"))
        .current_dir(dir)
        .args(args)
        .env("NO_COLOR", "1")
        // No configuration or data of the machine's user reaches the run.
        .env_remove("SOUSCHEF_CONFIG")
        .env("XDG_CONFIG_HOME", dir.join("config"))
        .env("SOUSCHEF_DATA", dir.join("data"))
        .env("SOUSCHEF_CACHE_DIR", dir.join("cache"))
        .output()
        .expect("souschef runs")
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// A copy of the bundled butter session named `name`: texts, configuration, labels and
/// probes, no journal or recordings.
fn copy_as(root: &Path, name: &str) -> PathBuf {
    let dir = root.join(name);
    std::fs::create_dir_all(dir.join("probes")).unwrap();
    for file in ["recipe.md", "functions.txt", "session.toml", "labels.toml"] {
        std::fs::copy(bundled_session().join(file), dir.join(file)).unwrap();
    }
    for probe in ["melted-butter.json", "cooked-egg.json"] {
        std::fs::copy(
            bundled_session().join("probes").join(probe),
            dir.join("probes").join(probe),
        )
        .unwrap();
    }
    dir
}

fn run_script(root: &Path, session: &Path, script: &str, speed: &str) -> Output {
    let file = root.join(format!(
        "{}.script",
        session.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&file, script).unwrap();
    souschef(
        root,
        &[
            "run",
            "--headless",
            "--speed",
            speed,
            "--session",
            session.to_str().unwrap(),
            "--script",
            file.to_str().unwrap(),
        ],
    )
}

fn json(output: &Output) -> serde_json::Value {
    serde_json::from_slice(&output.stdout)
        .unwrap_or_else(|e| panic!("{e}: not JSON:\n{}", text(output)))
}

/// The ground actions of `souschef plan --json`, in order.
fn planned_actions(plan: &serde_json::Value) -> Vec<String> {
    plan["steps"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|step| step["actions"].as_array().unwrap().iter())
        .map(|a| {
            let mut words = vec![a["name"].as_str().unwrap().to_string()];
            words.extend(
                a["args"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|w| w.as_str().unwrap().to_string()),
            );
            format!("({})", words.join(" "))
        })
        .collect()
}

fn confirmed_actions(session: &Path) -> Vec<String> {
    replay(&session.join("journal.jsonl"))
        .unwrap()
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::ActionConfirmed { action, .. } => Some(action.clone()),
            _ => None,
        })
        .collect()
}

/// Cooks the butter session to its end condition: auto mode runs the filled-in actions
/// and pauses before each wait on the food, which the bundled probes end.
const COOK_BUTTER: &str = "\
convert
wait converted 30s
plan
wait planned 60s
expect fact (at frying-pan kitchen)
auto
wait idle 120s
approve
wait state-change 60s
wait idle 60s
auto
wait idle 120s
approve
wait state-change 60s
wait idle 60s
auto
wait idle 120s
expect fact (cooked egg cooked-egg)
expect not fact (stove-on frying-pan)
expect fact (arm-free arm1)
expect fact (arm-free arm2)
quit
";

#[test]
fn a_copy_under_another_name_converts_plans_and_cooks_like_the_original() {
    let root = tempfile::tempdir().unwrap();
    let original = copy_as(root.path(), "butter-sunny-side-up");
    let copy = copy_as(root.path(), "s1");

    let convert = |dir: &Path| {
        let out = souschef(root.path(), &["convert", dir.to_str().unwrap(), "--json"]);
        assert!(out.status.success(), "{}", text(&out));
        json(&out)["functions"].clone()
    };
    let functions = convert(&original);
    assert_eq!(convert(&copy), functions);
    assert!(
        functions.to_string().contains("pour(butter, frying-pan)"),
        "{functions}"
    );

    // Both plan in the scene session.toml names, all-in-kitchen, not person-set.
    let plan = |dir: &Path| {
        let functions = dir.join("functions.txt");
        let out = souschef(
            root.path(),
            &["plan", functions.to_str().unwrap(), "--json"],
        );
        assert!(out.status.success(), "{}", text(&out));
        json(&out)
    };
    let of_original = plan(&original);
    let of_copy = plan(&copy);
    assert_eq!(of_original["scene"], "butter-sunny-side-up-all-in-kitchen");
    assert_eq!(of_copy, of_original);
    let actions = planned_actions(&of_copy);
    assert_eq!(
        actions.first().map(String::as_str),
        Some("(move-to stove kitchen)")
    );

    // An explicit --scene overrides it, for the copy as for the original.
    let functions_file = copy.join("functions.txt");
    let out = souschef(
        root.path(),
        &[
            "plan",
            functions_file.to_str().unwrap(),
            "--scene",
            "person-set",
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(json(&out)["scene"], "butter-sunny-side-up-person-set");

    // The console on the copy cooks those very actions, each once, to the end.
    let _one_at_a_time = cooking();
    let out = run_script(root.path(), &copy, COOK_BUTTER, SPEED);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(confirmed_actions(&copy), actions);
    let check = souschef(root.path(), &["session", "check", copy.to_str().unwrap()]);
    assert!(check.status.success(), "{}", text(&check));
}

/// A recipe none of the bundled sessions, scenes or examples has.
const UNBUNDLED_RECIPE: &str = "\
# Broccoli in butter

Melt the butter in the frying pan.
Add the broccoli and stir-fry it with the spatula until tender.
";

/// Cooks it: the bundled butter probe ends the melt; the broccoli has no probe, so the
/// console asks to confirm it by eye and the script says yes.
const COOK_UNBUNDLED: &str = "\
convert
wait converted 30s
plan
wait planned 60s
auto
wait idle 120s
approve
wait state-change 60s
wait idle 60s
auto
wait idle 120s
approve
wait question 60s
yes
wait idle 60s
auto
wait idle 120s
expect fact (heated butter melt)
expect fact (stir-fried broccoli broccoli-tender spatula)
expect not fact (stove-on frying-pan)
expect fact (arm-free arm1)
expect fact (arm-free arm2)
quit
";

#[test]
fn a_new_session_for_a_recipe_nobody_bundled_cooks_in_the_simulator_wherever_it_is_moved() {
    let root = tempfile::tempdir().unwrap();
    std::fs::write(root.path().join("broccoli.md"), UNBUNDLED_RECIPE).unwrap();
    let out = souschef(
        root.path(),
        &[
            "session",
            "new",
            "broccoli-in-butter",
            "--recipe",
            "broccoli.md",
            "--dir",
            "made",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    let said = text(&out);
    assert!(
        said.contains("written from the recipe's cooking functions"),
        "{said}"
    );
    assert!(said.contains("`broccoli-tender`"), "{said}");

    // Moved elsewhere, it holds everything it needs.
    let moved = root.path().join("elsewhere");
    std::fs::rename(root.path().join("made/broccoli-in-butter"), &moved).unwrap();
    let session = Session::open(&moved).unwrap();
    assert_eq!(session.config.scene, "scene.pddl");
    assert_eq!(session.name(), "broccoli-in-butter");
    assert_eq!(
        session.config.probes.get("melt"),
        Some(&PathBuf::from("probes/melted-butter.json"))
    );
    assert_eq!(
        std::fs::read(moved.join("probes/melted-butter.json")).unwrap(),
        std::fs::read(bundled_session().join("probes/melted-butter.json")).unwrap()
    );
    let check = souschef(root.path(), &["session", "check", moved.to_str().unwrap()]);
    assert!(check.status.success(), "{}", text(&check));
    assert!(text(&check).contains("0 error(s)"), "{}", text(&check));

    let _one_at_a_time = cooking();
    let out = run_script(root.path(), &moved, COOK_UNBUNDLED, SPEED);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("\"change-detected\""), "{stdout}");
    let confirmed = confirmed_actions(&moved);
    assert!(
        confirmed
            .iter()
            .any(|a| a.starts_with("(stir-fry broccoli frying-pan spatula")),
        "{confirmed:?}"
    );
}

#[test]
fn a_new_session_copies_the_scene_it_is_given_and_plans_in_it() {
    let root = tempfile::tempdir().unwrap();
    std::fs::write(root.path().join("broccoli.md"), UNBUNDLED_RECIPE).unwrap();
    let scene_file = root.path().join("my-kitchen.pddl");
    let bundled_text = souschef::recipe::bundled::scene_text("sauteed-broccoli", "person-set")
        .unwrap()
        .replace("sauteed-broccoli-person-set", "my-kitchen");
    std::fs::write(&scene_file, &bundled_text).unwrap();
    for (name, scene) in [
        ("from-file", scene_file.to_str().unwrap()),
        ("from-bundled", "sauteed-broccoli.all-in-kitchen"),
    ] {
        let out = souschef(
            root.path(),
            &[
                "session",
                "new",
                name,
                "--recipe",
                "broccoli.md",
                "--scene",
                scene,
                "--dir",
                "s",
            ],
        );
        assert!(out.status.success(), "{name}: {}", text(&out));
        let dir = root.path().join("s").join(name);
        let copied = std::fs::read_to_string(dir.join("scene.pddl")).unwrap();
        let expected_problem = if name == "from-file" {
            "(define (problem my-kitchen)"
        } else {
            "(define (problem sauteed-broccoli-all-in-kitchen)"
        };
        assert!(copied.contains(expected_problem), "{name}: {copied}");
        let out = run_script(
            root.path(),
            &dir,
            "convert\nwait converted 30s\nplan\nwait planned 60s\nquit\n",
            "1",
        );
        assert!(out.status.success(), "{name}: {}", text(&out));
    }
    // A scene that is not one is refused before anything is written.
    std::fs::write(
        root.path().join("bad.pddl"),
        "(define (problem x) (:init (at egg stove)))",
    )
    .unwrap();
    let out = souschef(
        root.path(),
        &[
            "session",
            "new",
            "bad",
            "--recipe",
            "broccoli.md",
            "--scene",
            "bad.pddl",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("bad.pddl:1:"), "{}", text(&out));
    assert!(!root.path().join("sessions/bad").exists());
}

/// `session check` and `run` on a copy of the bundled session spoilt by `spoil`.
fn check_and_run(root: &Path, name: &str, spoil: impl FnOnce(&Path)) -> (Output, Output) {
    let dir = copy_as(root, name);
    spoil(&dir);
    let check = souschef(root, &["session", "check", dir.to_str().unwrap()]);
    let run = run_script(root, &dir, "convert\nwait converted 10s\nquit\n", "1");
    (check, run)
}

fn set_scene(dir: &Path, scene: &str) {
    let path = dir.join("session.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "scene = \"all-in-kitchen\"",
        &format!("scene = \"{scene}\""),
    );
    std::fs::write(path, text).unwrap();
}

#[test]
fn session_check_fails_on_whatever_run_refuses_to_open() {
    let root = tempfile::tempdir().unwrap();
    let cases: [(&str, Spoil, &str); 4] = [
        (
            "unknown-scene",
            Box::new(|dir: &Path| set_scene(dir, "kitchen-table")),
            "session.toml: scene: `kitchen-table` is not a bundled scene",
        ),
        (
            "missing-scene-file",
            Box::new(|dir: &Path| set_scene(dir, "scene.pddl")),
            "scene.pddl: cannot read the scene",
        ),
        (
            "broken-scene-file",
            Box::new(|dir: &Path| {
                set_scene(dir, "scene.pddl");
                std::fs::write(
                    dir.join("scene.pddl"),
                    "(define (problem x)\n  (:domain kitchen)\n  (:init (at egg kitchen)))\n",
                )
                .unwrap();
            }),
            "3:10: fact (at egg kitchen) names `egg`, which is not an object of the scene",
        ),
        (
            "broken-probe",
            Box::new(|dir: &Path| {
                std::fs::write(
                    dir.join("probes/melted-butter.json"),
                    "{\"not\": \"a probe\"",
                )
                .unwrap();
            }),
            "probes/melted-butter.json: not a probe file: EOF while parsing an object at line 1 \
             column 17; the state `melt` has no recogniser",
        ),
    ];
    for (name, spoil, message) in cases {
        let (check, run) = check_and_run(root.path(), name, spoil);
        assert_eq!(check.status.code(), Some(1), "{name}: {}", text(&check));
        assert!(text(&check).contains(message), "{name}: {}", text(&check));
        assert_eq!(run.status.code(), Some(2), "{name}: {}", text(&run));
        let said = String::from_utf8_lossy(&run.stderr);
        assert!(said.contains(message), "{name}: {said}");
    }
}

#[test]
fn a_broken_probe_does_not_lock_the_operator_out_of_a_kitchen_left_running() {
    let root = tempfile::tempdir().unwrap();
    let dir = copy_as(root.path(), "left-running");
    // A run that ends without quitting, a burner lit: as a crash leaves it.
    let one_at_a_time = cooking();
    let out = run_script(
        root.path(),
        &dir,
        "convert\nwait converted 30s\nplan\nwait planned 60s\nauto\nwait idle 120s\n",
        SPEED,
    );
    drop(one_at_a_time);
    assert!(out.status.success(), "{}", text(&out));
    std::fs::write(
        dir.join("probes/melted-butter.json"),
        "{\"not\": \"a probe\"",
    )
    .unwrap();
    let out = run_script(
        root.path(),
        &dir,
        "expect fact (at frying-pan stove)\nquit\nyes\n",
        "1",
    );
    assert!(out.status.success(), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("error: probes/melted-butter.json: not a probe file"),
        "{said}"
    );
}

fn record(path: &Path, frames: usize) {
    // Small chunks, so that the front half of the file holds whole chunks of frames.
    let options = RecordingOptions {
        chunk_size: 1024,
        ..RecordingOptions::default()
    };
    let mut writer = RecordingWriter::create(path, options).unwrap();
    let start: i64 = 1_760_000_000_000_000_000;
    for i in 0..frames {
        let pixels = vec![i as u8; 8 * 6 * 3];
        writer
            .write_raw_image(
                "/kitchen/pan/image/compressed",
                start + i as i64 * 100_000_000,
                "pan",
                souschef::session::image::RawEncoding::Rgb8,
                8,
                6,
                &pixels,
            )
            .unwrap();
    }
    writer.finish().unwrap();
}

fn findings(check: &Output) -> Vec<String> {
    json(check)["findings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["severity"] == "error")
        .map(|f| {
            format!(
                "{}: {}",
                f["file"].as_str().unwrap(),
                f["message"].as_str().unwrap()
            )
        })
        .collect()
}

#[test]
fn session_check_reports_unfinished_recordings_labels_outside_them_and_broken_journals() {
    let root = tempfile::tempdir().unwrap();
    let dir = copy_as(root.path(), "spoilt");
    std::fs::create_dir_all(dir.join("recordings")).unwrap();
    // A finished recording of 3 s, and a label 0.4 s past its end.
    let take = dir.join("recordings/take-1.mcap");
    record(&take, 31);
    let out = souschef(
        root.path(),
        &[
            "label",
            take.to_str().unwrap(),
            "--state",
            "melt",
            "--at",
            "2.5",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    let mut labels = LabelSet::load(&dir.join("labels.toml")).unwrap();
    let mut late = labels.labels()[0].clone();
    late.state = "cooked-egg".into();
    late.at_s = 3.4;
    late.stamp_ns += 900_000_000;
    labels.add(late).unwrap();
    labels.save(&dir.join("labels.toml")).unwrap();
    // A recording cut short by a crash: the front half of a finished one.
    let cut = std::fs::read(&take).unwrap();
    std::fs::write(
        dir.join("recordings/take-2.mcap.partial"),
        &cut[..cut.len() / 2],
    )
    .unwrap();
    std::fs::write(dir.join("recordings/take-3.mcap.partial"), b"\x89MCAP0\r\n").unwrap();
    // A journal with a line that is not JSON and a line deleted.
    let line =
        |seq: u64, body: &str| format!("{{\"seq\":{seq},\"at\":\"2026-05-06T07:08:09Z\",{body}}}");
    let journal = [
        line(0, r#""kind":"session-opened","by":"console""#),
        line(
            1,
            r#""kind":"action-sent","index":0,"action":"(move-to stove kitchen)""#,
        ),
        line(
            2,
            r#""kind":"action-confirmed","index":0,"action":"(move-to stove kitchen)""#,
        )[..50]
            .to_string(),
        line(
            3,
            r#""kind":"action-sent","index":1,"action":"(hold small-bowl arm1 kitchen)""#,
        ),
        line(5, r#""kind":"stop","reason":"operator""#),
    ];
    std::fs::write(dir.join("journal.jsonl"), journal.join("\n") + "\n").unwrap();

    let check = souschef(
        root.path(),
        &["session", "check", dir.to_str().unwrap(), "--json"],
    );
    assert_eq!(check.status.code(), Some(1), "{}", text(&check));
    let errors = findings(&check);
    let has = |needle: &str| {
        assert!(
            errors.iter().any(|e| e.contains(needle)),
            "no error with `{needle}` in {errors:#?}"
        )
    };
    has(
        "labels.toml: label[1] (cooked-egg at 3.4 s): stamp 1760000003400000000 ns is outside \
         the recording",
    );
    has("recordings/take-2.mcap.partial: a recording that was never finished");
    has("keep it with `mv recordings/take-2.mcap.partial recordings/take-2.mcap`");
    has("s readable)");
    has(
        "recordings/take-3.mcap.partial: a recording that was never finished (no frame in it \
         can be read); souschef was ending or crashed while it recorded. Unless souschef is \
         running on this session now, delete it",
    );
    has("journal.jsonl: line 3 (byte ");
    has("not JSON");
    has("the event it held is lost, so the kitchen state after it cannot be trusted on resume");
    has("journal.jsonl: line 5 (byte ");
    has("seq 5 where 4 was due: 1 event(s) before this line are missing, so the kitchen state");

    // The console says the same about the unfinished recording when it opens.
    let out = run_script(root.path(), &dir, "quit\nyes\n", "1");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains(
            "warning: recordings/take-2.mcap.partial: a recording that was never finished"
        ),
        "{said}"
    );
}
