//! The three wire formats against scripted servers on 127.0.0.1: request shape, retries,
//! timeouts and the errors for refused keys, unknown models and broken bodies.
//!
//! The tests never change the process environment (other test threads may read it at
//! the same time); the key variable they name is `CARGO_PKG_NAME`, which cargo sets for
//! every test process, so the key the servers must see is `souschef`.

use std::time::{Duration, Instant};

use crate::llm_common::{
    BROCCOLI, BROCCOLI_FUNCTIONS, Scripted, Server, anthropic_reply, broccoli_calls, gemini_reply,
    openai_reply,
};
use serde_json::json;
use souschef::llm::LlmError;
use souschef::llm::backend::{Backend, Message};
use souschef::llm::config::{BackendConfig, BackendKind, BackendSection};

const KEY_VAR: &str = "CARGO_PKG_NAME";

fn key() -> String {
    std::env::var(KEY_VAR).expect("cargo sets CARGO_PKG_NAME for test processes")
}

fn backend(kind: BackendKind, base_url: &str, timeout: f64, retries: u32) -> Backend {
    let section = BackendSection {
        api_key_env: Some(KEY_VAR.into()),
        timeout_secs: Some(timeout),
        retries: Some(retries),
        backoff_ms: Some(20),
        max_tokens: Some(256),
        ..BackendSection::default()
    };
    let config = BackendConfig::resolve(
        kind,
        Some(&section),
        "test",
        Some("test-model"),
        Some(base_url),
    )
    .unwrap();
    Backend::new(config).unwrap()
}

fn block_on<F: std::future::Future>(future: F) -> F::Output {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(future)
}

fn prompt() -> Vec<Message> {
    vec![Message::user(
        "[Recipe]\nMelt butter in a frying pan.\n[Function Sequence]\n",
    )]
}

#[test]
fn openai_success_sends_the_documented_request() {
    let server = Server::start(vec![Scripted::json(
        200,
        openai_reply("heat(butter, melt)"),
    )]);
    let client = backend(BackendKind::OpenAi, &server.url("/v1"), 5.0, 0);
    let reply = block_on(client.complete(&prompt())).unwrap();
    assert_eq!(reply.text, "heat(butter, melt)");
    let requests = server.requests();
    assert_eq!(requests.len(), 1);
    let request = &requests[0];
    assert_eq!(request.method, "POST");
    assert_eq!(request.path, "/v1/chat/completions");
    assert_eq!(
        request.header("authorization"),
        Some(format!("Bearer {}", key()).as_str())
    );
    assert_eq!(request.header("content-type"), Some("application/json"));
    let body = request.json();
    assert_eq!(body["model"], "test-model");
    assert_eq!(body["temperature"], 0.0);
    assert_eq!(body["max_tokens"], 256);
    assert_eq!(body["messages"][0]["role"], "user");
    assert!(
        body["messages"][0]["content"]
            .as_str()
            .unwrap()
            .contains("Melt butter")
    );
    assert_eq!(body["messages"].as_array().unwrap().len(), 1);
}

#[test]
fn anthropic_success_sends_key_and_version_headers() {
    let server = Server::start(vec![Scripted::json(200, anthropic_reply("pour(egg, pot)"))]);
    let client = backend(BackendKind::Anthropic, &server.url(""), 5.0, 0);
    let mut messages = prompt();
    messages.push(Message::assistant("pour(egg, pan)"));
    messages.push(Message::user("`pan` is not an object"));
    let reply = block_on(client.complete(&messages)).unwrap();
    assert_eq!(reply.text, "pour(egg, pot)");
    let request = &server.requests()[0];
    assert_eq!(request.path, "/v1/messages");
    assert_eq!(request.header("x-api-key"), Some(key().as_str()));
    assert_eq!(request.header("anthropic-version"), Some("2023-06-01"));
    assert_eq!(request.header("authorization"), None);
    let body = request.json();
    assert_eq!(body["model"], "test-model");
    assert_eq!(body["max_tokens"], 256);
    assert_eq!(body["temperature"], 0.0);
    let roles: Vec<&str> = body["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["role"].as_str().unwrap())
        .collect();
    assert_eq!(roles, ["user", "assistant", "user"]);
    assert_eq!(body["messages"][2]["content"], "`pan` is not an object");
}

#[test]
fn gemini_success_uses_model_path_and_goog_key() {
    let server = Server::start(vec![Scripted::json(
        200,
        gemini_reply("boil(water, boiled-water)"),
    )]);
    let client = backend(BackendKind::Gemini, &server.url(""), 5.0, 0);
    let mut messages = prompt();
    messages.push(Message::assistant("x"));
    messages.push(Message::user("y"));
    let reply = block_on(client.complete(&messages)).unwrap();
    assert_eq!(reply.text, "boil(water, boiled-water)");
    let request = &server.requests()[0];
    assert_eq!(request.path, "/v1beta/models/test-model:generateContent");
    assert_eq!(request.header("x-goog-api-key"), Some(key().as_str()));
    let body = request.json();
    assert_eq!(body["contents"][0]["role"], "user");
    assert_eq!(body["contents"][1]["role"], "model");
    assert!(
        body["contents"][0]["parts"][0]["text"]
            .as_str()
            .unwrap()
            .contains("Melt butter")
    );
    assert_eq!(body["generationConfig"]["temperature"], 0.0);
    assert_eq!(body["generationConfig"]["maxOutputTokens"], 256);
}

#[test]
fn refused_key_is_a_clear_error_without_the_key() {
    let server = Server::start(vec![Scripted::json(
        401,
        json!({"error": {"message": format!("Incorrect API key provided: {}", key()), "type": "invalid_request_error"}}),
    )]);
    let client = backend(BackendKind::OpenAi, &server.url("/v1"), 5.0, 3);
    let err = block_on(client.complete(&prompt())).unwrap_err();
    assert!(
        matches!(err, LlmError::Unauthorized { status: 401, .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains(KEY_VAR), "{text}");
    assert!(
        !text.contains(&format!(": {}", key())),
        "the key leaked: {text}"
    );
    assert!(!format!("{err:?}").contains(&format!(": {}", key())));
    assert_eq!(server.requests().len(), 1, "a refused key is not retried");
}

#[test]
fn forbidden_and_unknown_model_are_told_apart() {
    let server = Server::start(vec![
        Scripted::json(
            403,
            json!({"error": {"type": "permission_error", "message": "no access"}}),
        ),
        Scripted::json(
            404,
            json!({"error": {"code": 404, "message": "models/test-model is not found", "status": "NOT_FOUND"}}),
        ),
    ]);
    let client = backend(BackendKind::Gemini, &server.url(""), 5.0, 3);
    let err = block_on(client.complete(&prompt())).unwrap_err();
    assert!(
        matches!(err, LlmError::Unauthorized { status: 403, .. }),
        "{err:?}"
    );
    let err = block_on(client.complete(&prompt())).unwrap_err();
    assert!(matches!(err, LlmError::NotFound { .. }), "{err:?}");
    assert!(err.to_string().contains("test-model"), "{err}");
}

#[test]
fn rate_limit_waits_for_retry_after_then_succeeds() {
    let server = Server::start(vec![
        Scripted::json(429, json!({"error": {"message": "rate limited"}}))
            .with_header("retry-after", "1"),
        Scripted::json(200, anthropic_reply("cook(egg, cooked-egg)")),
    ]);
    let client = backend(BackendKind::Anthropic, &server.url(""), 5.0, 3);
    let started = Instant::now();
    let reply = block_on(client.complete(&prompt())).unwrap();
    let waited = started.elapsed();
    assert_eq!(reply.text, "cook(egg, cooked-egg)");
    assert_eq!(server.requests().len(), 2);
    assert!(
        waited >= Duration::from_millis(950),
        "waited only {waited:?}"
    );
    assert_eq!(server.requests()[0].body, server.requests()[1].body);
}

#[test]
fn server_errors_are_retried_with_backoff() {
    let server = Server::start(vec![
        Scripted::raw(500, "internal error"),
        Scripted::json(503, json!({"error": {"message": "overloaded"}})),
        Scripted::json(200, openai_reply("boil(egg, three-minutes)")),
    ]);
    let client = backend(BackendKind::OpenAi, &server.url("/v1"), 5.0, 3);
    let reply = block_on(client.complete(&prompt())).unwrap();
    assert_eq!(reply.text, "boil(egg, three-minutes)");
    assert_eq!(server.requests().len(), 3);
}

#[test]
fn server_errors_past_the_retries_report_the_last_status() {
    let server = Server::start(vec![
        Scripted::raw(500, "down"),
        Scripted::raw(502, "still down"),
    ]);
    let client = backend(BackendKind::OpenAi, &server.url("/v1"), 5.0, 1);
    let err = block_on(client.complete(&prompt())).unwrap_err();
    match err {
        LlmError::Status { status, tries, .. } => {
            assert_eq!(status, 502);
            assert_eq!(tries, 2);
        }
        other => panic!("expected a status error, got {other:?}"),
    }
}

#[test]
fn a_hung_server_is_a_timeout() {
    let server = Server::start(vec![
        Scripted::json(200, openai_reply("late")).after(Duration::from_secs(3)),
    ]);
    let client = backend(BackendKind::OpenAi, &server.url("/v1"), 0.3, 2);
    let started = Instant::now();
    let err = block_on(client.complete(&prompt())).unwrap_err();
    assert!(matches!(err, LlmError::Timeout { .. }), "{err:?}");
    assert!(started.elapsed() < Duration::from_secs(2));
    assert!(err.to_string().contains("0.3 s"), "{err}");
}

#[test]
fn malformed_json_and_missing_fields_are_named() {
    let server = Server::start(vec![
        Scripted::raw(200, "{\"choices\": [ {\"message\": "),
        Scripted::json(
            200,
            json!({"choices": [{"index": 0, "message": {"role": "assistant"}}]}),
        ),
        Scripted::json(200, json!({"id": "msg", "type": "message"})),
    ]);
    let openai = backend(BackendKind::OpenAi, &server.url("/v1"), 5.0, 0);
    let err = block_on(openai.complete(&prompt())).unwrap_err();
    assert!(matches!(err, LlmError::MalformedBody { .. }), "{err:?}");
    let err = block_on(openai.complete(&prompt())).unwrap_err();
    assert!(
        err.to_string().contains("`choices[0].message.content`"),
        "{err}"
    );
    let anthropic = backend(BackendKind::Anthropic, &server.url(""), 5.0, 0);
    let err = block_on(anthropic.complete(&prompt())).unwrap_err();
    assert!(err.to_string().contains("`content`"), "{err}");
}

#[test]
fn missing_key_variable_is_named_before_any_request() {
    let section = BackendSection {
        api_key_env: Some("SOUSCHEF_TEST_KEY_THAT_IS_NEVER_SET".into()),
        ..BackendSection::default()
    };
    let config = BackendConfig::resolve(
        BackendKind::Anthropic,
        Some(&section),
        "test",
        Some("m"),
        Some("http://127.0.0.1:9"),
    )
    .unwrap();
    let err = block_on(Backend::new(config).unwrap().complete(&prompt())).unwrap_err();
    assert!(matches!(err, LlmError::MissingKey { .. }), "{err:?}");
    assert!(
        err.to_string()
            .contains("SOUSCHEF_TEST_KEY_THAT_IS_NEVER_SET")
    );
}

// ---- Whole conversions through each wire format ---------------------------------------

use souschef::llm::conversion::{BackendChoice, Converter, RecipeConversion};
use souschef::recipe::{Scene, bundled};

fn broccoli_scene() -> Scene {
    let text = bundled::scene_text("sauteed-broccoli", "person-set").unwrap();
    Scene::parse(text, "sauteed-broccoli.person-set.pddl").unwrap()
}

/// A success body of `kind`'s wire format carrying `text`.
fn reply_of(kind: BackendKind, text: &str) -> serde_json::Value {
    match kind {
        BackendKind::OpenAi => openai_reply(text),
        BackendKind::Anthropic => anthropic_reply(text),
        BackendKind::Gemini => gemini_reply(text),
    }
}

/// The base URL of `server` as `kind` expects it.
fn base_of(kind: BackendKind, server: &Server) -> String {
    match kind {
        BackendKind::OpenAi => server.url("/v1"),
        BackendKind::Anthropic | BackendKind::Gemini => server.url(""),
    }
}

/// The conversation a request carried, as (role, text) pairs in `kind`'s wire format.
fn turns(kind: BackendKind, body: &serde_json::Value) -> Vec<(String, String)> {
    let (list, text_of): (&str, fn(&serde_json::Value) -> String) = match kind {
        BackendKind::OpenAi | BackendKind::Anthropic => ("messages", |m| {
            m["content"].as_str().unwrap_or_default().to_string()
        }),
        BackendKind::Gemini => ("contents", |m| {
            m["parts"][0]["text"]
                .as_str()
                .unwrap_or_default()
                .to_string()
        }),
    };
    body[list]
        .as_array()
        .unwrap_or_else(|| panic!("the request has no `{list}`: {body}"))
        .iter()
        .map(|m| {
            (
                m["role"].as_str().unwrap_or_default().to_string(),
                text_of(m),
            )
        })
        .collect()
}

fn converter(kind: BackendKind, server: &Server, attempts: u32) -> Converter {
    let client = backend(kind, &base_of(kind, server), 5.0, 0);
    let prompts = souschef::llm::conversion::prompts_for(&Default::default()).unwrap();
    Converter::new(BackendChoice::Model(client.config().clone()), prompts)
        .with_scene(Some(broccoli_scene()))
        .with_attempts(attempts)
        .unwrap()
}

fn prose_and_fence_reply_is_read(kind: BackendKind) -> RecipeConversion {
    let reply = format!(
        "Sure! Here is the function sequence for the sauteed broccoli:\n\n```text\n{}```\n\n\
         Let me know if you need anything else.",
        BROCCOLI_FUNCTIONS
    );
    let server = Server::start(vec![Scripted::json(200, reply_of(kind, &reply))]);
    let conversion = converter(kind, &server, 3).convert(BROCCOLI).unwrap();
    assert_eq!(server.requests().len(), 1, "{kind}: one request suffices");
    assert!(conversion.ok, "{kind}: {:?}", conversion.errors());
    assert_eq!(conversion.functions(), broccoli_calls(), "{kind}");
    assert_eq!(conversion.attempts.len(), 1);
    assert_eq!(
        conversion.attempts[0].reply, reply,
        "{kind}: the reply is kept as written"
    );
    assert!(
        conversion
            .warnings
            .iter()
            .any(|w| w.contains("Sure! Here is")),
        "{kind}: the prose is pointed out: {:?}",
        conversion.warnings
    );
    assert!(
        !conversion.functions().iter().any(|c| c.contains("Sure")),
        "{kind}: prose is not a call"
    );
    conversion
}

#[test]
fn openai_prose_and_fence_around_the_calls() {
    let conversion = prose_and_fence_reply_is_read(BackendKind::OpenAi);
    assert_eq!(conversion.backend, "openai");
    assert_eq!(conversion.model, "test-model");
}

#[test]
fn anthropic_prose_and_fence_around_the_calls() {
    assert_eq!(
        prose_and_fence_reply_is_read(BackendKind::Anthropic).backend,
        "anthropic"
    );
}

#[test]
fn gemini_prose_and_fence_around_the_calls() {
    assert_eq!(
        prose_and_fence_reply_is_read(BackendKind::Gemini).backend,
        "gemini"
    );
}

/// The first reply names `pan` (not an object of the scene) on its line 7; the feedback
/// turn must say so, and the corrected reply is the final sequence.
fn feedback_turn_corrects_an_unknown_object(kind: BackendKind) {
    let wrong = BROCCOLI_FUNCTIONS.replace("pour(broccoli, frying-pan)", "pour(broccoli, pan)");
    assert_ne!(wrong, BROCCOLI_FUNCTIONS);
    let server = Server::start(vec![
        Scripted::json(200, reply_of(kind, &wrong)),
        Scripted::json(200, reply_of(kind, BROCCOLI_FUNCTIONS)),
    ]);
    let conversion = converter(kind, &server, 3).convert(BROCCOLI).unwrap();
    let requests = server.requests();
    assert_eq!(requests.len(), 2, "{kind}: one feedback turn");
    let first = turns(kind, &requests[0].json());
    let second = turns(kind, &requests[1].json());
    assert_eq!(first.len(), 1, "{kind}");
    assert_eq!(second.len(), 3, "{kind}: prompt, the reply, the feedback");
    assert_eq!(
        second[0], first[0],
        "{kind}: the first turn is repeated as it was"
    );
    let assistant = if kind == BackendKind::Gemini {
        "model"
    } else {
        "assistant"
    };
    assert_eq!(second[1], (assistant.to_string(), wrong.clone()), "{kind}");
    let (role, feedback) = &second[2];
    assert_eq!(role, "user", "{kind}");
    assert!(
        feedback.contains("`pan`"),
        "{kind}: names the object: {feedback}"
    );
    assert!(
        feedback.contains("reply:7:"),
        "{kind}: says where (line 7 of the reply): {feedback}"
    );
    assert!(
        feedback.contains("corrected function sequence"),
        "{kind}: asks for a fix: {feedback}"
    );
    assert!(conversion.ok, "{kind}: {:?}", conversion.errors());
    assert_eq!(conversion.functions(), broccoli_calls(), "{kind}");
    assert_eq!(conversion.attempts.len(), 2, "{kind}");
    assert!(
        conversion.attempts[0]
            .errors
            .iter()
            .any(|e| e.contains("`pan`")),
        "{kind}: the first attempt keeps its errors: {:?}",
        conversion.attempts[0].errors
    );
    assert!(conversion.attempts[1].errors.is_empty());
}

#[test]
fn openai_feedback_turn_corrects_an_unknown_object() {
    feedback_turn_corrects_an_unknown_object(BackendKind::OpenAi);
}

#[test]
fn anthropic_feedback_turn_corrects_an_unknown_object() {
    feedback_turn_corrects_an_unknown_object(BackendKind::Anthropic);
}

#[test]
fn gemini_feedback_turn_corrects_an_unknown_object() {
    feedback_turn_corrects_an_unknown_object(BackendKind::Gemini);
}

#[test]
fn attempts_run_out_with_the_errors_kept() {
    let wrong = "boil(water, boiled-water)\npour(broccoli, cauldron)\n";
    let server = Server::start(vec![
        Scripted::json(200, openai_reply(wrong)),
        Scripted::json(200, openai_reply(wrong)),
    ]);
    let conversion = converter(BackendKind::OpenAi, &server, 2)
        .convert(BROCCOLI)
        .unwrap();
    assert_eq!(
        server.requests().len(),
        2,
        "no more than --attempts requests"
    );
    assert!(!conversion.ok);
    assert_eq!(conversion.attempts.len(), 2);
    assert!(
        conversion.errors().iter().any(|e| e.contains("`cauldron`")),
        "{:?}",
        conversion.errors()
    );
}

#[test]
fn a_models_calls_get_the_recipe_sections_they_align_with() {
    // The model leaves out the pour before boiling and adds a heat level: the aligned
    // calls keep their sentences' sections and the others follow their neighbours.
    let reply = "boil(water, boiled-water)\nboil(broccoli, three-minutes)\nturn-off-stove(pot)\n\
                 pour(butter, frying-pan)\nheat(butter, melt)\nset-stove(low, frying-pan)\n\
                 pour(broccoli, frying-pan)\nstir-fry(broccoli, twenty-seconds, spatula)\n";
    let server = Server::start(vec![Scripted::json(200, anthropic_reply(reply))]);
    let conversion = converter(BackendKind::Anthropic, &server, 1)
        .convert(BROCCOLI)
        .unwrap();
    let sections: Vec<Option<usize>> = conversion.calls.iter().map(|c| c.section).collect();
    assert_eq!(
        sections,
        [
            Some(1),
            Some(1),
            Some(2),
            Some(2),
            Some(2),
            Some(2),
            Some(3),
            Some(3)
        ]
    );
    assert!(conversion.calls.iter().all(|c| c.inferred));
}

// ---- The failure cases over every wire format ------------------------------------------

/// An error body as `kind`'s API writes it.
fn error_of(kind: BackendKind, status: u16, message: &str) -> serde_json::Value {
    match kind {
        BackendKind::OpenAi => {
            json!({"error": {"message": message, "type": "invalid_request_error", "code": null}})
        }
        BackendKind::Anthropic => {
            json!({"type": "error", "error": {"type": "authentication_error", "message": message}})
        }
        BackendKind::Gemini => {
            json!({"error": {"code": status, "message": message, "status": "UNAUTHENTICATED"}})
        }
    }
}

/// Runs `case` for the three backends at once (some cases wait a second on purpose).
fn for_every_backend(case: fn(BackendKind)) {
    let runs: Vec<_> = BackendKind::ALL
        .into_iter()
        .map(|kind| (kind, std::thread::spawn(move || case(kind))))
        .collect();
    for (kind, run) in runs {
        if run.join().is_err() {
            panic!("the case failed for {kind} (its message is above)");
        }
    }
}

#[test]
fn every_backend_reports_a_refused_key_without_retrying_or_leaking_it() {
    for_every_backend(|kind| {
        let server = Server::start(vec![Scripted::json(
            401,
            error_of(kind, 401, &format!("invalid key {}", key())),
        )]);
        let client = backend(kind, &base_of(kind, &server), 5.0, 3);
        let err = block_on(client.complete(&prompt())).unwrap_err();
        assert!(
            matches!(err, LlmError::Unauthorized { status: 401, .. }),
            "{kind}: {err:?}"
        );
        assert!(err.to_string().contains(KEY_VAR), "{kind}: {err}");
        assert!(
            !err.to_string().contains(&format!(" {}", key())),
            "{kind}: the key leaked: {err}"
        );
        assert_eq!(server.requests().len(), 1, "{kind}: not retried");
    });
}

#[test]
fn every_backend_honours_retry_after_on_429() {
    for_every_backend(|kind| {
        let server = Server::start(vec![
            Scripted::json(429, error_of(kind, 429, "slow down")).with_header("retry-after", "1"),
            Scripted::json(200, reply_of(kind, "heat(butter, melt)")),
        ]);
        // A base backoff far below a second: only Retry-After explains the wait.
        let client = backend(kind, &base_of(kind, &server), 5.0, 2);
        let started = Instant::now();
        let reply = block_on(client.complete(&prompt())).unwrap();
        assert_eq!(reply.text, "heat(butter, melt)", "{kind}");
        assert!(
            started.elapsed() >= Duration::from_millis(950),
            "{kind}: waited only {:?}",
            started.elapsed()
        );
        let requests = server.requests();
        assert_eq!(requests.len(), 2, "{kind}");
        assert_eq!(
            requests[0].body, requests[1].body,
            "{kind}: the same request again"
        );
    });
}

#[test]
fn every_backend_retries_two_500s_then_succeeds() {
    for_every_backend(|kind| {
        let server = Server::start(vec![
            Scripted::json(500, error_of(kind, 500, "internal")),
            Scripted::raw(500, "<html>upstream error</html>"),
            Scripted::json(200, reply_of(kind, "pour(egg, pot)")),
        ]);
        let client = backend(kind, &base_of(kind, &server), 5.0, 2);
        let reply = block_on(client.complete(&prompt())).unwrap();
        assert_eq!(reply.text, "pour(egg, pot)", "{kind}");
        assert_eq!(server.requests().len(), 3, "{kind}");
    });
}

#[test]
fn every_backend_times_out_a_hung_server() {
    for_every_backend(|kind| {
        let server = Server::start(vec![
            Scripted::json(200, reply_of(kind, "late")).after(Duration::from_secs(3)),
        ]);
        let client = backend(kind, &base_of(kind, &server), 0.3, 0);
        let started = Instant::now();
        let err = block_on(client.complete(&prompt())).unwrap_err();
        assert!(matches!(err, LlmError::Timeout { .. }), "{kind}: {err:?}");
        assert!(started.elapsed() < Duration::from_secs(2), "{kind}");
    });
}

#[test]
fn every_backend_names_malformed_json_and_the_missing_field() {
    for_every_backend(|kind| {
        let (broken, field) = match kind {
            BackendKind::OpenAi => (json!({"choices": []}), "`choices[0]`"),
            BackendKind::Anthropic => (
                json!({"type": "message", "content": [{"type": "tool_use", "id": "t"}]}),
                "`content[].text`",
            ),
            BackendKind::Gemini => (
                json!({"candidates": [{"finishReason": "SAFETY"}]}),
                "`candidates[0].content.parts`",
            ),
        };
        let server = Server::start(vec![
            Scripted::raw(200, "{\"partial\": tru"),
            Scripted::json(200, broken),
        ]);
        let client = backend(kind, &base_of(kind, &server), 5.0, 0);
        let err = block_on(client.complete(&prompt())).unwrap_err();
        assert!(
            matches!(err, LlmError::MalformedBody { .. }),
            "{kind}: {err:?}"
        );
        assert!(
            err.to_string().contains("partial"),
            "{kind}: shows the start: {err}"
        );
        let err = block_on(client.complete(&prompt())).unwrap_err();
        assert!(
            matches!(err, LlmError::MissingField { .. }),
            "{kind}: {err:?}"
        );
        assert!(err.to_string().contains(field), "{kind}: {err}");
    });
}
