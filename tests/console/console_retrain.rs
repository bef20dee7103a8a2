//! Retraining from the console, end to end through the real binary: a headless script
//! cooks the bundled session in the simulated kitchen until the butter melts, marks the
//! change in the watched recording, and retrains the butter's probe from it. The probe
//! file is replaced (the old one kept aside) and names the new recording.

use std::process::Command;

use crate::bundled_session::{bundled_session, session_copy};
use souschef::session::labels::{LabelSet, LabelSource};
use souschef::vision::probe::Probe;

const SCRIPT: &str = "\
convert
wait converted 30s
plan
wait planned 60s
auto
wait idle 120s
approve
wait state-change 60s
mark-change
wait idle 60s
# The recording goes on for a moment after the watch; let it end.
pause 1s
retrain
wait message retrained 120s
expect message retrained `melt` on 1 recording(s)
expect message validation accuracy
quit
yes
";

#[test]
fn a_marked_recording_retrains_the_probe_and_replaces_it_on_disk() {
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let script = root.path().join("retrain.script");
    std::fs::write(&script, SCRIPT).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_souschef"))
        .args([
            "run",
            "--headless",
            "--speed",
            "10",
            "--seed",
            "5",
            "--session",
        ])
        .arg(&dir)
        .arg("--script")
        .arg(&script)
        .env("SOUSCHEF_CACHE_DIR", root.path().join("cache"))
        .env("SOUSCHEF_DATA", root.path().join("data"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );

    // The operator's mark is on disk for the recording of the melt.
    let labels = LabelSet::load(&dir.join("labels.toml")).unwrap();
    let marked = labels
        .labels()
        .iter()
        .find(|l| l.state == "melt" && l.source == LabelSource::Operator)
        .unwrap_or_else(|| panic!("no operator label: {:?}", labels.labels()));
    assert!(
        dir.join(&marked.recording).is_file(),
        "{}",
        marked.recording
    );

    // The probe was retrained from it, keeping the settings of the bundled one.
    let bundled = Probe::load(&bundled_session().join("probes/melted-butter.json")).unwrap();
    let probe = Probe::load(&dir.join("probes/melted-butter.json")).unwrap();
    let trained_on: Vec<&str> = probe
        .training
        .iter()
        .map(|s| s.recording.as_str())
        .collect();
    assert!(
        trained_on.iter().any(|r| r.ends_with(&marked.recording)),
        "{trained_on:?} lacks {}",
        marked.recording
    );
    assert!((probe.training[0].annotation - marked.at_s).abs() < 1e-6);
    assert_eq!(probe.state, bundled.state);
    assert_eq!(probe.encoder, bundled.encoder);
    assert_eq!(probe.ingredient.as_deref(), Some("butter"));
    assert_eq!(probe.vessel.as_deref(), Some("frying-pan"));
    assert!(probe.metrics.positives > 0 && probe.metrics.positives < probe.metrics.samples);
    assert_ne!(probe.weights, bundled.weights);
    // The bundled probe is kept aside, unchanged.
    let previous = Probe::load(&dir.join("probes/melted-butter.previous.json")).unwrap();
    assert_eq!(previous.weights, bundled.weights);
}
