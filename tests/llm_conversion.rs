//! The conversion API the console and `souschef convert` share: a converter built from a
//! session directory, and the recipe line and section of every call it returns.

mod llm_common;

use std::path::Path;

use llm_common::{Scripted, Server, openai_reply};
use souschef::llm::config::{BackendConfig, BackendKind, BackendSection, LlmSection};
use souschef::llm::conversion::{BackendChoice, Converter, OFFLINE, line_sections, prompts_for};
use souschef::session::Session;

fn session_dir(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sessions")
        .join(name)
}

fn broccoli() -> Converter {
    let session = Session::open(session_dir("sauteed-broccoli")).unwrap();
    Converter::for_session(&session, &LlmSection::default(), "souschef.toml").unwrap()
}

#[test]
fn a_session_converter_uses_its_conversion_table_and_scene() {
    let converter = broccoli();
    assert_eq!(converter.choice(), &BackendChoice::Offline);
    let scene = converter.scene().expect("the session's bundled scene");
    assert!(scene.all_names().any(|n| n == "broccoli"));
}

#[test]
fn the_calls_of_a_recipe_of_several_sections_get_their_sections() {
    let recipe =
        std::fs::read_to_string(session_dir("sauteed-broccoli").join("recipe.md")).unwrap();
    let conversion = broccoli().convert(&recipe).unwrap();
    assert!(conversion.ok, "{:?}", conversion.errors());
    assert_eq!(conversion.backend, OFFLINE);
    let expected =
        std::fs::read_to_string(session_dir("sauteed-broccoli").join("functions.txt")).unwrap();
    let expected: Vec<&str> = expected.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(conversion.functions(), expected);
    let sections: Vec<Option<usize>> = conversion.calls.iter().map(|c| c.section).collect();
    assert_eq!(
        sections,
        [
            Some(1),
            Some(1),
            Some(1),
            Some(2),
            Some(2),
            Some(2),
            Some(3),
            Some(3)
        ]
    );
    assert!(
        conversion.calls.iter().all(|c| !c.inferred),
        "read, not inferred"
    );
}

#[test]
fn sections_count_non_blank_lines_not_lines() {
    // A heading and blank lines: the third sentence is on line 6 but in section 3.
    let recipe = "# Sauteed broccoli\n\nBoil water in the pot and cook the broccoli in it for three minutes.\n\
                  Then switch off the pot's burner and melt butter in the frying pan.\n\n\
                  Once the butter has melted, move the broccoli into the pan and saute it for twenty seconds.\n";
    assert_eq!(
        line_sections(recipe),
        [Some(1), None, Some(2), Some(3), None, Some(4)]
    );
    let conversion = broccoli().convert(recipe).unwrap();
    let placed: Vec<(Option<usize>, Option<usize>)> = conversion
        .calls
        .iter()
        .map(|c| (c.line, c.section))
        .collect();
    assert_eq!(
        placed,
        [
            (Some(3), Some(2)),
            (Some(3), Some(2)),
            (Some(3), Some(2)),
            (Some(4), Some(3)),
            (Some(4), Some(3)),
            (Some(4), Some(3)),
            (Some(6), Some(4)),
            (Some(6), Some(4)),
        ]
    );
}

#[test]
fn an_unmapped_sentence_fails_the_conversion_and_says_where() {
    let conversion = broccoli()
        .convert("Melt butter in the frying pan.\nGarnish with lemon zest.\n")
        .unwrap();
    assert!(!conversion.ok);
    assert!(
        conversion
            .errors()
            .iter()
            .any(|e| e.starts_with("recipe:2:1:") && e.contains("Garnish")),
        "{:?}",
        conversion.errors()
    );
    assert_eq!(
        conversion.functions(),
        ["pour(butter, frying-pan)", "heat(butter, melt)"]
    );
}

#[test]
fn a_session_asking_for_a_model_without_naming_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("session.toml"),
        "recipe = \"recipe.md\"\nscene = \"person-set\"\n[conversion]\nbackend = \"openai\"\n",
    )
    .unwrap();
    std::fs::write(dir.path().join("recipe.md"), "Melt butter in the pan.\n").unwrap();
    let session = Session::open(dir.path()).unwrap();
    // openai without a model anywhere: the error says how to give one.
    let err =
        Converter::for_session(&session, &LlmSection::default(), "souschef.toml").unwrap_err();
    assert!(err.to_string().contains("model"), "{err}");
}

#[test]
fn the_blocking_call_asks_a_model_from_tokios_blocking_pool() {
    // The console runs services on the blocking pool: the blocking call must be able to
    // start its own request runtime there.
    let server = Server::start(vec![Scripted::json(
        200,
        openai_reply("pour(butter, frying-pan)\nheat(butter, melt)\n"),
    )]);
    let section = BackendSection {
        api_key_env: Some("CARGO_PKG_NAME".into()),
        ..BackendSection::default()
    };
    let config = BackendConfig::resolve(
        BackendKind::OpenAi,
        Some(&section),
        "test",
        Some("test-model"),
        Some(&server.url("/v1")),
    )
    .unwrap();
    let converter = broccoli();
    let scene = converter.scene().cloned();
    let prompts = prompts_for(&LlmSection::default()).unwrap();
    let converter = Converter::new(BackendChoice::Model(config), prompts).with_scene(scene);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let conversion = runtime
        .block_on(async move {
            tokio::task::spawn_blocking(move || converter.convert("Melt butter in the frying pan."))
                .await
        })
        .unwrap()
        .unwrap();
    assert!(conversion.ok, "{:?}", conversion.errors());
    assert_eq!(
        conversion.functions(),
        ["pour(butter, frying-pan)", "heat(butter, melt)"]
    );
    assert_eq!(server.requests().len(), 1);
}
