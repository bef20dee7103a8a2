//! The session, recording and label subcommands, run as the operator would.

use crate::session_common;

use std::path::Path;
use std::process::{Command, Output};

use souschef::session::Session;
use souschef::session::image::CompressedFormat;
use souschef::session::labels::LabelSet;
use souschef::session::recording::{RecordingOptions, RecordingReader, RecordingWriter};

const TOPIC: &str = "/kitchen/pan/image/compressed";
const T0: i64 = 1_760_000_000_000_000_000;

fn souschef(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_souschef"))
        .current_dir(dir)
        .args(args)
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

fn record(path: &Path, frames: usize) {
    let mut writer = RecordingWriter::create(path, RecordingOptions::default()).unwrap();
    for i in 0..frames {
        let jpeg = session_common::jpeg(40, 30, i as u8);
        writer
            .write_image(
                TOPIC,
                T0 + i as i64 * 100_000_000,
                "pan",
                CompressedFormat::Jpeg,
                &jpeg,
            )
            .unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn new_check_label_info_and_export() {
    let work = tempfile::tempdir().unwrap();
    let recipe = work.path().join("recipe.md");
    std::fs::write(&recipe, "Melt butter in a pan. Fry an egg in it.\n").unwrap();
    let out = souschef(
        work.path(),
        &[
            "session",
            "new",
            "butter-sunny-side-up",
            "--recipe",
            "recipe.md",
        ],
    );
    assert!(out.status.success(), "{}", text(&out));
    let dir = work.path().join("sessions/butter-sunny-side-up");
    let session = Session::open(&dir).unwrap();
    // The bundled scene of the recipe is copied in, so the session opens anywhere.
    assert_eq!(session.config.scene, "scene.pddl");
    let scene = std::fs::read_to_string(dir.join("scene.pddl")).unwrap();
    assert!(
        scene.contains("(define (problem butter-sunny-side-up-all-in-kitchen)"),
        "{scene}"
    );
    assert_eq!(session.view_of("frying-pan").unwrap().topic, TOPIC);
    assert!(dir.join("journal.jsonl").is_file() && dir.join("recordings").is_dir());
    // A second `new` refuses to overwrite it.
    let again = souschef(
        work.path(),
        &[
            "session",
            "new",
            "butter-sunny-side-up",
            "--recipe",
            "recipe.md",
        ],
    );
    assert_eq!(again.status.code(), Some(1), "{}", text(&again));

    let check = souschef(
        work.path(),
        &["session", "check", "sessions/butter-sunny-side-up"],
    );
    assert_eq!(check.status.code(), Some(0), "{}", text(&check));
    assert!(
        text(&check).contains("functions.txt: missing"),
        "{}",
        text(&check)
    );

    let take = dir.join("recordings/take-1.mcap");
    record(&take, 50);
    let take_arg = "sessions/butter-sunny-side-up/recordings/take-1.mcap";
    let label = souschef(
        work.path(),
        &["label", take_arg, "--state", "melt", "--at", "2.5"],
    );
    assert!(label.status.success(), "{}", text(&label));
    assert!(text(&label).contains("mirrored"), "{}", text(&label));
    let labels = LabelSet::load(&dir.join("labels.toml")).unwrap();
    assert_eq!(labels.len(), 1);
    let saved = &labels.labels()[0];
    assert_eq!(saved.recording, "recordings/take-1.mcap");
    assert_eq!(saved.topic, TOPIC);
    assert_eq!(saved.stamp_ns, T0 as u64 + 2_500_000_000);
    let mirrored = RecordingReader::open(&take).unwrap().labels().unwrap();
    assert_eq!(&mirrored, labels.labels());

    let out_of_range = souschef(
        work.path(),
        &["label", take_arg, "--state", "melt", "--at", "99"],
    );
    assert_eq!(out_of_range.status.code(), Some(2));
    assert!(text(&out_of_range).contains("--at: 99 s is outside the recording (0 to 4.900 s)"));
    let bad_topic = souschef(
        work.path(),
        &[
            "label", take_arg, "--state", "melt", "--at", "1", "--topic", "/x",
        ],
    );
    assert_eq!(bad_topic.status.code(), Some(2));
    assert!(text(&bad_topic).contains("image topics: /kitchen/pan/image/compressed"));

    let info = souschef(work.path(), &["recording", "info", take_arg, "--json"]);
    assert!(info.status.success(), "{}", text(&info));
    let json: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(json["message_count"], 50);
    assert_eq!(json["topics"][0]["name"], TOPIC);
    assert_eq!(
        json["topics"][0]["schema"],
        "sensor_msgs/msg/CompressedImage"
    );
    assert!((json["duration_s"].as_f64().unwrap() - 4.9).abs() < 1e-9);
    assert_eq!(json["labels"][0]["state"], "melt");
    let plain = souschef(work.path(), &["recording", "info", take_arg]);
    assert!(text(&plain).contains("melt at 2.500 s"), "{}", text(&plain));
    assert!(text(&plain).contains("50 msgs"), "{}", text(&plain));

    let export = souschef(
        work.path(),
        &[
            "recording",
            "export",
            take_arg,
            "--topic",
            TOPIC,
            "--out",
            "frames",
            "--every",
            "10",
        ],
    );
    assert!(export.status.success(), "{}", text(&export));
    let mut files: Vec<String> = std::fs::read_dir(work.path().join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "000000-00000000ms.jpg",
            "000010-00001000ms.jpg",
            "000020-00002000ms.jpg",
            "000030-00003000ms.jpg",
            "000040-00004000ms.jpg"
        ]
    );
    let first = std::fs::read(work.path().join("frames").join(&files[1])).unwrap();
    assert_eq!(first, session_common::jpeg(40, 30, 10));

    // A label for a recording that is not there makes check fail.
    let mut labels = labels;
    let mut ghost = labels.labels()[0].clone();
    ghost.recording = "recordings/ghost.mcap".into();
    labels.add(ghost).unwrap();
    labels.save(&dir.join("labels.toml")).unwrap();
    let check = souschef(
        work.path(),
        &[
            "session",
            "check",
            "sessions/butter-sunny-side-up",
            "--json",
        ],
    );
    assert_eq!(check.status.code(), Some(1), "{}", text(&check));
    let json: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert_eq!(json["errors"], 1);
    assert!(
        json["findings"]
            .to_string()
            .contains("no recording recordings/ghost.mcap")
    );
}

#[test]
fn bad_input_is_reported_with_exit_code_2() {
    let work = tempfile::tempdir().unwrap();
    let out = souschef(work.path(), &["session", "check", "."]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out).contains("not a session directory"),
        "{}",
        text(&out)
    );
    std::fs::write(
        work.path().join("session.toml"),
        "scene = \"all-in-kitchen\"\nencoder = 3\n",
    )
    .unwrap();
    let out = souschef(work.path(), &["session", "check", "."]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out).contains("session.toml") && text(&out).contains("encoder"),
        "{}",
        text(&out)
    );
    std::fs::write(work.path().join("junk.mcap"), b"not an mcap file at all").unwrap();
    let out = souschef(work.path(), &["recording", "info", "junk.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).contains("not an MCAP file"), "{}", text(&out));
    let out = souschef(work.path(), &["session", "new", "a/b", "--recipe", "x.md"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_bundled_sessions_check_clean() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["butter-sunny-side-up", "sauteed-broccoli"] {
        let dir = root.join("sessions").join(name);
        let session = Session::open(&dir).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(session.name(), name);
        let out = souschef(root, &["session", "check", dir.to_str().unwrap(), "--json"]);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["errors"], 0, "{name}: {}", text(&out));
    }
}
