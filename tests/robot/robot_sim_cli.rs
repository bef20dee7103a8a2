//! `souschef sim record` and `souschef sim dataset` write recordings that carry their
//! ground-truth label, and refuse bad requests with the documented exit codes.

use std::process::Command;

use souschef::session::labels::{LabelSet, LabelSource};
use souschef::session::recording::RecordingReader;

fn souschef(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_souschef"))
        .args(args)
        .output()
        .expect("running souschef")
}

#[test]
fn sim_record_writes_a_labelled_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("boil.mcap");
    let out_str = out.to_str().unwrap();
    let run = souschef(&[
        "sim",
        "record",
        "--state",
        "water-boiling",
        "--seed",
        "2",
        "--fps",
        "1",
        "--heat",
        "high",
        "--size",
        "160x120",
        "--out",
        out_str,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let reader = RecordingReader::open(&out).unwrap();
    let labels = reader.labels().unwrap();
    assert_eq!(labels.len(), 1);
    assert_eq!(labels[0].state, "boiled-water");
    assert_eq!(labels[0].source, LabelSource::Simulator);
    let duration = (reader.end_ns().unwrap() - reader.start_ns().unwrap()) as f64 / 1e9;
    assert!(
        labels[0].at_s > 5.0 && labels[0].at_s < duration,
        "{} of {duration}",
        labels[0].at_s
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("boiled-water"), "{stdout}");

    // Another seed changes the ground truth.
    let other = dir.path().join("boil-3.mcap");
    let run = souschef(&[
        "sim",
        "record",
        "--state",
        "water-boiling",
        "--seed",
        "3",
        "--fps",
        "1",
        "--heat",
        "high",
        "--size",
        "160x120",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let other_label = &RecordingReader::open(&other).unwrap().labels().unwrap()[0];
    assert!((other_label.at_s - labels[0].at_s).abs() > 0.01);
}

#[test]
fn sim_record_refuses_what_it_cannot_film() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let out = out.to_str().unwrap();
    let short = souschef(&[
        "sim",
        "record",
        "--state",
        "water-boiling",
        "--duration",
        "3",
        "--out",
        out,
    ]);
    assert_eq!(short.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&short.stderr).contains("after the end"));
    assert!(!std::path::Path::new(out).exists(), "nothing written");
    let bad_fps = souschef(&[
        "sim",
        "record",
        "--state",
        "egg-cooking",
        "--fps",
        "0",
        "--out",
        out,
    ]);
    assert_eq!(bad_fps.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad_fps.stderr).contains("--fps"));
    let bad_size = souschef(&[
        "sim",
        "record",
        "--state",
        "egg-cooking",
        "--size",
        "abc",
        "--out",
        out,
    ]);
    assert_eq!(bad_size.status.code(), Some(2));
}

#[test]
fn sim_dataset_writes_every_state_with_labels() {
    let dir = tempfile::tempdir().unwrap();
    let run = souschef(&[
        "sim",
        "dataset",
        "--out",
        dir.path().to_str().unwrap(),
        "--per-state",
        "1",
        "--fps",
        "0.5",
        "--heat",
        "high",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let labels = LabelSet::load(&dir.path().join("labels.toml")).unwrap();
    let mut states: Vec<&str> = labels.labels().iter().map(|l| l.state.as_str()).collect();
    states.sort();
    assert_eq!(states, vec!["boiled-water", "cooked-egg", "melted-butter"]);
    for label in labels.labels() {
        let reader = RecordingReader::open(dir.path().join(&label.recording)).unwrap();
        assert_eq!(reader.labels().unwrap()[0].at_s, label.at_s);
    }
}
