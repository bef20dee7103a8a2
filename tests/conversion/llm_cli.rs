//! `souschef convert` as an operator runs it: the real binary, offline and against local
//! servers on 127.0.0.1 configured through `SOUSCHEF_CONFIG`, with its output and its
//! exit codes (0 the sequence validates, 1 it still fails or the backend failed, 2 bad
//! input or configuration).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::llm_common::{
    BROCCOLI, BROCCOLI_FUNCTIONS, Scripted, Server, anthropic_reply, broccoli_calls, openai_reply,
};
use serde_json::{Value, json};

const KEY_VAR: &str = "SOUSCHEF_CLI_TEST_KEY";
const KEY: &str = "sk-cli-test-0123456789";

/// A working directory holding `sauteed-broccoli/recipe.md` (so the bundled scene of
/// that recipe is used) with `recipe` as its text.
struct Workspace {
    dir: tempfile::TempDir,
}

impl Workspace {
    fn new(recipe: &str) -> Workspace {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("sauteed-broccoli")).unwrap();
        std::fs::write(dir.path().join("sauteed-broccoli/recipe.md"), recipe).unwrap();
        Workspace { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn recipe(&self) -> PathBuf {
        self.path().join("sauteed-broccoli/recipe.md")
    }

    /// Writes `souschef.toml` with `text` and returns its path.
    fn config(&self, text: &str) -> PathBuf {
        let path = self.path().join("souschef.toml");
        std::fs::write(&path, text).unwrap();
        path
    }

    /// Runs `souschef convert RECIPE ARGS` here, with the test key in the environment
    /// and `config` (if any) as the configuration file.
    fn convert(&self, config: Option<&Path>, args: &[&str]) -> Output {
        let mut command = Command::new(env!("CARGO_BIN_EXE_souschef"));
        command
            .current_dir(self.path())
            .arg("convert")
            .arg(self.recipe())
            .args(args)
            .env(KEY_VAR, KEY)
            .env("NO_COLOR", "1");
        match config {
            Some(path) => command.env("SOUSCHEF_CONFIG", path),
            None => command.env_remove("SOUSCHEF_CONFIG"),
        };
        command.output().expect("the souschef binary runs")
    }
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn code(out: &Output) -> i32 {
    out.status.code().expect("exited, not killed")
}

fn lines(text: &str) -> Vec<String> {
    text.lines().map(str::to_string).collect()
}

fn openai_config(server: &Server) -> String {
    format!(
        "[llm]\nbackend = \"openai\"\nattempts = 3\n\n[llm.openai]\nmodel = \"test-model\"\n\
         base_url = \"{}\"\napi_key_env = \"{KEY_VAR}\"\nretries = 0\ntimeout_secs = 5\n",
        server.url("/v1")
    )
}

#[test]
fn offline_prints_the_sequence_and_exits_0() {
    let work = Workspace::new(BROCCOLI);
    let out = work.convert(None, &[]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(lines(&stdout(&out)), broccoli_calls());
    let err = stderr(&out);
    assert!(
        err.contains("rule-based") && err.contains("no language model"),
        "{err}"
    );
    assert!(err.contains("attempt 1: 0 error(s)"), "{err}");
    assert!(
        !work.path().join("sauteed-broccoli/llm").exists(),
        "offline asks no cache"
    );
}

#[test]
fn offline_json_carries_the_calls_with_their_sections() {
    let work = Workspace::new(BROCCOLI);
    let out = work.convert(None, &["--backend", "offline", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let value: Value = serde_json::from_str(&stdout(&out)).expect("stdout is one JSON value");
    assert_eq!(value["backend"], "offline");
    assert_eq!(value["model"], "rule-based");
    assert_eq!(value["ok"], true);
    assert_eq!(value["functions"], json!(broccoli_calls()));
    assert_eq!(value["attempts"].as_array().unwrap().len(), 1);
    assert_eq!(value["attempts"][0]["errors"], json!([]));
    let sections: Vec<u64> = value["sources"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["section"].as_u64().unwrap())
        .collect();
    assert_eq!(sections, [1, 1, 1, 2, 2, 2, 3, 3]);
}

#[test]
fn offline_with_an_unmappable_sentence_exits_1_and_names_it() {
    let work = Workspace::new("Melt butter in the frying pan.\nGarnish with lemon zest.\n");
    let out = work.convert(None, &[]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("recipe:2:1") && err.contains("Garnish with lemon zest"),
        "{err}"
    );
    assert_eq!(
        lines(&stdout(&out)),
        ["pour(butter, frying-pan)", "heat(butter, melt)"],
        "the calls it could read are still printed"
    );
}

#[test]
fn bad_input_and_configuration_exit_2_with_what_is_wrong() {
    let work = Workspace::new(BROCCOLI);
    let missing = work.path().join("nowhere/recipe.md");
    let out = Command::new(env!("CARGO_BIN_EXE_souschef"))
        .current_dir(work.path())
        .env_remove("SOUSCHEF_CONFIG")
        .args(["convert", missing.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(code(&out), 2);
    assert!(
        stderr(&out).contains("cannot read the recipe"),
        "{}",
        stderr(&out)
    );

    let out = work.convert(None, &["--backend", "telepathy"]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("telepathy"), "{}", stderr(&out));

    let out = work.convert(None, &["--attempts", "0"]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("--attempts"), "{}", stderr(&out));

    let out = work.convert(None, &["--backend", "gemini"]);
    assert_eq!(code(&out), 2, "a model backend without a model");
    assert!(stderr(&out).contains("--model"), "{}", stderr(&out));

    let config = work.config("[llm.openai]\nmodle = \"x\"\n");
    let out = work.convert(Some(&config), &[]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("modle"), "{}", stderr(&out));

    let out = work.convert(Some(&work.path().join("absent.toml")), &[]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("SOUSCHEF_CONFIG"), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
}

#[test]
fn a_configured_server_is_asked_corrected_and_then_replayed_from_the_cache() {
    let wrong = BROCCOLI_FUNCTIONS.replace("pour(broccoli, frying-pan)", "pour(broccoli, pan)");
    let server = Server::start(vec![
        Scripted::json(200, openai_reply(&wrong)),
        Scripted::json(200, openai_reply(BROCCOLI_FUNCTIONS)),
    ]);
    let work = Workspace::new(BROCCOLI);
    let config = work.config(&openai_config(&server));
    let out = work.convert(Some(&config), &[]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(lines(&stdout(&out)), broccoli_calls());
    let err = stderr(&out);
    assert!(
        err.contains("attempt 1: 1 error(s)") && err.contains("`pan`"),
        "{err}"
    );
    assert!(err.contains("attempt 2: 0 error(s)"), "{err}");
    assert!(
        !err.contains("rule-based"),
        "a model is not presented as the offline converter"
    );
    assert!(!err.contains(KEY), "the key never shows");
    let requests = server.requests();
    assert_eq!(requests.len(), 2);
    let bearer = format!("Bearer {KEY}");
    assert_eq!(requests[0].header("authorization"), Some(bearer.as_str()));
    let second = requests[1].json();
    assert_eq!(second["model"], "test-model");
    let feedback = second["messages"][2]["content"].as_str().unwrap();
    assert!(
        feedback.contains("`pan`") && feedback.contains("reply:7:"),
        "{feedback}"
    );

    // The conversation is in the session's cache: --replay answers without the server.
    let cached = std::fs::read_dir(work.path().join("sauteed-broccoli/llm"))
        .unwrap()
        .count();
    assert!(cached > 0, "the replies are stored under the session");
    let out = work.convert(Some(&config), &["--replay", "--json"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let value: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(value["backend"], "openai");
    assert_eq!(value["model"], "test-model");
    assert_eq!(value["functions"], json!(broccoli_calls()));
    let attempts = value["attempts"].as_array().unwrap();
    assert_eq!(attempts.len(), 2);
    assert!(attempts.iter().all(|a| a["cached"] == true));
    assert_eq!(attempts[0]["reply"], wrong.as_str());
    assert_eq!(server.requests().len(), 2, "replay sends nothing");
}

#[test]
fn flags_override_the_file_and_a_sequence_still_wrong_exits_1() {
    let wrong = "boil(water, boiled-water)\npour(broccoli, cauldron)\n";
    let server = Server::start(vec![
        Scripted::json(200, anthropic_reply(wrong)),
        Scripted::json(200, anthropic_reply(wrong)),
    ]);
    let work = Workspace::new(BROCCOLI);
    let config = work.config(&format!(
        "[llm]\nbackend = \"openai\"\n[llm.anthropic]\napi_key_env = \"{KEY_VAR}\"\nretries = 0\n"
    ));
    let base = server.url("");
    let out = work.convert(
        Some(&config),
        &[
            "--backend",
            "anthropic",
            "--model",
            "claude-test",
            "--base-url",
            &base,
            "--attempts",
            "2",
            "--json",
        ],
    );
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let value: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(value["backend"], "anthropic");
    assert_eq!(value["model"], "claude-test");
    assert_eq!(value["ok"], false);
    let attempts = value["attempts"].as_array().unwrap();
    assert_eq!(attempts.len(), 2);
    assert!(
        attempts[1]["errors"].to_string().contains("`cauldron`"),
        "{}",
        attempts[1]["errors"]
    );
    let requests = server.requests();
    assert_eq!(requests.len(), 2);
    assert_eq!(requests[0].path, "/v1/messages");
    assert_eq!(requests[0].header("x-api-key"), Some(KEY));
    assert_eq!(requests[0].json()["model"], "claude-test");
}

#[test]
fn a_refused_key_exits_1_naming_the_variable_not_the_key() {
    let server = Server::start(vec![Scripted::json(
        401,
        json!({"error": {"code": 401, "message": "API key not valid", "status": "UNAUTHENTICATED"}}),
    )]);
    let work = Workspace::new(BROCCOLI);
    let config = work.config(&format!(
        "[llm]\nbackend = \"gemini\"\n[llm.gemini]\nmodel = \"gemini-test\"\nbase_url = \"{}\"\n\
         api_key_env = \"{KEY_VAR}\"\n",
        server.url("")
    ));
    let out = work.convert(Some(&config), &[]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("401") && err.contains(KEY_VAR), "{err}");
    assert!(!err.contains(KEY), "the key leaked: {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn replay_without_a_recorded_reply_exits_1() {
    let work = Workspace::new(BROCCOLI);
    let config = work.config(&format!(
        "[llm]\nbackend = \"openai\"\n[llm.openai]\nmodel = \"test-model\"\n\
         base_url = \"http://127.0.0.1:9/v1\"\napi_key_env = \"{KEY_VAR}\"\n"
    ));
    let out = work.convert(Some(&config), &["--replay"]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert!(stderr(&out).contains("no cached reply"), "{}", stderr(&out));
}

#[test]
fn eval_convert_scores_the_offline_converter_against_annotations() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("prompts/examples");
    let work = Workspace::new(BROCCOLI);
    let run = |dir: &Path| {
        Command::new(env!("CARGO_BIN_EXE_souschef"))
            .current_dir(work.path())
            .env_remove("SOUSCHEF_CONFIG")
            .args(["eval", "convert", "--json", "--recipes"])
            .arg(dir)
            .output()
            .unwrap()
    };
    let out = run(&examples);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let value: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(value["exact"], 3);
    assert_eq!(value["total"], 3);

    // An annotation that differs: the pour is missing from the conversion's point of view
    // and the tool differs.
    let dir = work.path().join("annotated");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("sauteed-broccoli.md"), BROCCOLI).unwrap();
    let annotation = BROCCOLI_FUNCTIONS
        .replace("pour(broccoli, pot)\n", "")
        .replace("twenty-seconds, spatula", "twenty-seconds, wooden-spatula");
    std::fs::write(dir.join("sauteed-broccoli.functions"), annotation).unwrap();
    let out = run(&dir);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let value: Value = serde_json::from_str(&stdout(&out)).unwrap();
    let recipe = &value["recipes"][0];
    assert_eq!(recipe["recipe"], "sauteed-broccoli");
    assert_eq!(recipe["exact"], false);
    assert_eq!(recipe["edit_distance"], 2);
    assert_eq!(recipe["extra"], json!(["pour(broccoli, pot)"]));
    assert_eq!(recipe["missing"], json!([]));
    assert_eq!(
        recipe["argument_differences"],
        json!([{
            "expected": "stir-fry(broccoli, twenty-seconds, wooden-spatula)",
            "got": "stir-fry(broccoli, twenty-seconds, spatula)"
        }])
    );
}

#[test]
fn no_cache_asks_every_time_and_stores_nothing() {
    let server = Server::start(vec![
        Scripted::json(200, openai_reply(BROCCOLI_FUNCTIONS)),
        Scripted::json(200, openai_reply(BROCCOLI_FUNCTIONS)),
    ]);
    let work = Workspace::new(BROCCOLI);
    let config = work.config(&openai_config(&server));
    for _ in 0..2 {
        let out = work.convert(Some(&config), &["--no-cache"]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        assert_eq!(lines(&stdout(&out)), broccoli_calls());
    }
    assert_eq!(server.requests().len(), 2, "each run asks the model");
    assert!(!work.path().join("sauteed-broccoli/llm").exists());
    let out = work.convert(Some(&config), &["--no-cache", "--replay"]);
    assert_eq!(code(&out), 2, "replay needs the cache");
}

#[test]
fn an_empty_recipe_is_never_sent_to_a_model() {
    let server = Server::start(vec![Scripted::json(200, openai_reply(BROCCOLI_FUNCTIONS))]);
    let work = Workspace::new("\n   \n");
    let config = work.config(&openai_config(&server));
    let out = work.convert(Some(&config), &[]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the recipe is empty"),
        "{}",
        stderr(&out)
    );
    assert!(server.requests().is_empty());
}
