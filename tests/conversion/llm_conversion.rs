//! The conversion API the console and `souschef convert` share: a converter built from a
//! session directory, and the recipe line and section of every call it returns.

use std::path::Path;

use crate::llm_common::{Scripted, Server, openai_reply};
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

/// A converter asking the scripted server at `url` for `recipe`s of the broccoli scene.
fn model_converter(url: &str) -> Converter {
    let section = BackendSection {
        api_key_env: Some("CARGO_PKG_NAME".into()),
        ..BackendSection::default()
    };
    let config = BackendConfig::resolve(
        BackendKind::OpenAi,
        Some(&section),
        "test",
        Some("test-model"),
        Some(url),
    )
    .unwrap();
    let scene = broccoli().scene().cloned();
    let prompts = prompts_for(&LlmSection::default()).unwrap();
    Converter::new(BackendChoice::Model(config), prompts).with_scene(scene)
}

#[test]
fn an_empty_or_oversized_recipe_is_refused_before_anything_is_sent() {
    let server = Server::start(vec![Scripted::json(
        200,
        openai_reply("heat(butter, melt)"),
    )]);
    let converter = model_converter(&server.url("/v1"));
    let err = converter.convert("  \n\n").unwrap_err();
    assert!(err.to_string().contains("the recipe is empty"), "{err}");
    let huge = "Melt the butter in the frying pan. ".repeat(1000);
    let err = converter.convert(&huge).unwrap_err();
    assert!(err.to_string().contains("35000 characters"), "{err}");
    assert!(server.requests().is_empty(), "nothing reaches the model");
}

#[test]
fn a_reply_that_failed_validation_is_never_served_from_the_cache() {
    let server = Server::start(vec![
        Scripted::json(200, openai_reply("serve(broccoli, plate)")),
        Scripted::json(
            200,
            openai_reply("pour(butter, frying-pan)\nheat(butter, melt)"),
        ),
    ]);
    let cache = tempfile::tempdir().unwrap();
    let converter = model_converter(&server.url("/v1"))
        .with_cache(cache.path(), false)
        .with_attempts(1)
        .unwrap();
    let recipe = "Melt butter in the frying pan.";
    let first = converter.convert(recipe).unwrap();
    assert!(!first.ok);
    // The same request again: the failed reply is not served, the model is asked anew.
    let second = converter.convert(recipe).unwrap();
    assert!(second.ok, "{:?}", second.errors());
    assert!(!second.attempts[0].cached);
    assert_eq!(server.requests().len(), 2);
    // The good reply is served from the cache from now on.
    let third = converter.convert(recipe).unwrap();
    assert!(third.attempts[0].cached);
    assert_eq!(server.requests().len(), 2);
    // Replaying a request whose only reply failed says so.
    let other = "Melt the butter in the frying pan, please.";
    let server_bad = Server::start(vec![Scripted::json(200, openai_reply("serve(egg, plate)"))]);
    let converter = model_converter(&server_bad.url("/v1"))
        .with_cache(cache.path(), false)
        .with_attempts(1)
        .unwrap();
    assert!(!converter.convert(other).unwrap().ok);
    let err = converter
        .with_cache(cache.path(), true)
        .convert(other)
        .unwrap_err();
    assert!(err.to_string().contains("failed validation"), "{err}");
}

#[test]
fn the_cache_key_holds_the_server_and_no_cache_stores_nothing() {
    let reply = openai_reply("pour(butter, frying-pan)\nheat(butter, melt)");
    let a = Server::start(vec![Scripted::json(200, reply.clone())]);
    let b = Server::start(vec![
        Scripted::json(200, reply.clone()),
        Scripted::json(200, reply),
    ]);
    let cache = tempfile::tempdir().unwrap();
    let recipe = "Melt butter in the frying pan.";
    let from_a = model_converter(&a.url("/v1")).with_cache(cache.path(), false);
    assert!(from_a.convert(recipe).unwrap().ok);
    // Another server with the same model is another request.
    let from_b = model_converter(&b.url("/v1")).with_cache(cache.path(), false);
    assert!(!from_b.convert(recipe).unwrap().attempts[0].cached);
    assert_eq!((a.requests().len(), b.requests().len()), (1, 1));
    let stored = std::fs::read_dir(cache.path()).unwrap().count();
    assert_eq!(stored, 2);
    // Without a cache the model is asked and nothing is stored.
    let uncached = from_b.without_cache();
    assert!(!uncached.convert(recipe).unwrap().attempts[0].cached);
    assert_eq!(b.requests().len(), 2);
    assert_eq!(std::fs::read_dir(cache.path()).unwrap().count(), stored);
}

#[test]
fn the_offline_converter_speaks_to_the_operator_about_a_recipe_without_steps() {
    let conversion = broccoli().convert("").unwrap();
    assert!(!conversion.ok);
    assert!(
        conversion
            .errors()
            .iter()
            .any(|e| e.contains("the recipe is empty")),
        "{:?}",
        conversion.errors()
    );
    let conversion = broccoli().convert("Serve with a smile.").unwrap();
    assert!(
        conversion
            .errors()
            .iter()
            .all(|e| !e.contains("write one call")),
        "{:?}",
        conversion.errors()
    );
    assert!(
        conversion
            .errors()
            .iter()
            .any(|e| e.contains("no cooking steps found")),
        "{:?}",
        conversion.errors()
    );
}
