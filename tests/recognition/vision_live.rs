//! The live recogniser on the bundled sessions: their probes, run frame by frame on
//! fresh simulated timelines of seeds they were not trained on, declare the change
//! close to the simulator's ground truth; the session says which (ingredient, state)
//! pairs it can recognise; bad requests get errors that say what is missing.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use souschef::robot::sim::physics::{Change, Level};
use souschef::robot::sim::timeline::{Timeline, TimelineSpec};
use souschef::robot::{CameraFrame, FrameImage};
use souschef::session::Session;
use souschef::vision::detector::DecisionRule;
use souschef::vision::{Frame, LiveOptions, LiveRecogniser, VisionError, trained_probes};

/// A seed none of the bundled probes was trained on (bench/bundled-probes.sh uses 11-22).
const FRESH_SEED: u64 = 97;

fn session(name: &str) -> Session {
    let dir: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sessions")
        .join(name);
    Session::open(&dir).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The simulated robot's camera rate, at which the bundled probes were trained.
const ROBOT_FPS: f64 = 10.0;

fn fresh_timeline(change: Change, seed: u64, fps: f64) -> Timeline {
    Timeline::plan(TimelineSpec {
        change,
        seed,
        heat: Level::Middle,
        fps,
        duration: None,
        width: 320,
        height: 240,
        look: None,
    })
    .unwrap()
}

/// The timeline's frames as the simulated robot streams them: JPEG, stamped from zero.
fn camera_frames(timeline: &Timeline, view: &str) -> Vec<CameraFrame> {
    timeline
        .jpeg_frames()
        .map(|frame| {
            let (stamp, jpeg) = frame.unwrap();
            CameraFrame {
                view: view.into(),
                stamp,
                image: FrameImage::Jpeg(Arc::new(jpeg)),
            }
        })
        .collect()
}

/// Runs the session's recogniser of `state` over a fresh timeline filmed at `fps`, fed
/// as the simulated robot streams it; returns the detection time and the ground truth.
fn run_live(
    session: &Session,
    state: &str,
    vessel: &str,
    change: Change,
    fps: f64,
) -> (Option<f64>, f64) {
    let mut live = LiveRecogniser::open(session, state, Some(vessel), &LiveOptions::default())
        .unwrap_or_else(|e| panic!("{state}: {e}"));
    let seed_name = format!("seed{FRESH_SEED}.");
    assert!(
        live.probe()
            .training
            .iter()
            .all(|t| !t.recording.contains(&seed_name)),
        "{state}: the probe was trained on the test seed"
    );
    let timeline = fresh_timeline(change, FRESH_SEED, fps);
    let mut declared = None;
    for frame in camera_frames(&timeline, "view") {
        let reading = live.push_camera(&frame).unwrap();
        assert!((0.0..=1.0).contains(&reading.probability));
        assert_eq!(reading.time, frame.stamp.as_secs_f64());
        if let Some(d) = reading.detection {
            assert!(declared.is_none(), "{state}: declared twice");
            assert_eq!(d.time, reading.time);
            declared = Some(d.time);
        }
    }
    assert_eq!(live.detection().map(|d| d.time), declared);
    let stats = live.stats();
    assert_eq!(stats.frames, timeline.frame_count());
    assert!((stats.input_rate.unwrap() - fps).abs() < 0.01);
    assert!(stats.frames_per_second.unwrap() > fps, "{stats:?}");
    (declared, timeline.change_at)
}

#[test]
fn bundled_probes_declare_the_change_within_two_seconds_on_an_unseen_seed() {
    let butter = session("butter-sunny-side-up");
    let broccoli = session("sauteed-broccoli");
    // (session, state, vessel, change, largest error allowed in seconds). The egg's
    // white keeps changing until its labelled set fraction, but the change is slow
    // there, so the egg probe is held to 5 s (measured: 2.5 s early on this seed).
    for (session, state, vessel, change, allowed) in [
        (&broccoli, "boiled-water", "pot", Change::WaterBoiling, 2.0),
        (&butter, "melt", "frying-pan", Change::ButterMelting, 2.0),
        (&butter, "cooked-egg", "frying-pan", Change::EggCooking, 5.0),
    ] {
        let (declared, truth) = run_live(session, state, vessel, change, ROBOT_FPS);
        let declared = declared.unwrap_or_else(|| panic!("{state}: never declared"));
        assert!(
            (declared - truth).abs() <= allowed,
            "{state}: declared at {declared:.1} s, the change was at {truth:.1} s"
        );
    }
}

#[test]
fn a_camera_at_another_rate_than_training_waits_as_long() {
    // The probes' windows are seconds, not frames: a camera at half or twice the
    // training rate declares the melt about when the training rate does. Measured on
    // this seed: +1.5 s at 5 frames/s against +1.0 s at 10; a window of frames chosen
    // at 10 frames/s was +2.3 s at 5.
    let butter = session("butter-sunny-side-up");
    let at = |fps| {
        let (declared, truth) = run_live(&butter, "melt", "frying-pan", Change::ButterMelting, fps);
        declared.unwrap_or_else(|| panic!("{fps} frames/s: never declared")) - truth
    };
    let trained_rate = at(ROBOT_FPS);
    for fps in [5.0, 20.0] {
        let off = at(fps);
        assert!(
            (off - trained_rate).abs() <= 0.75,
            "{fps} frames/s: {off:+.2} s off, {trained_rate:+.2} s at {ROBOT_FPS} frames/s"
        );
    }
}

#[test]
fn sessions_say_which_ingredient_states_have_probes() {
    let butter = trained_probes(&session("butter-sunny-side-up"));
    assert!(butter.unusable.is_empty(), "{:?}", butter.unusable);
    let mut pairs = butter.pairs();
    pairs.sort();
    assert_eq!(pairs, [("butter", "melt"), ("egg", "cooked-egg")]);
    let melt = butter.find("butter", "melt").unwrap();
    assert_eq!(melt.trained_state, "melted-butter");
    assert_eq!(melt.vessel.as_deref(), Some("frying-pan"));
    let probe = souschef::vision::Probe::load(&melt.path).unwrap();
    let longest = probe
        .training
        .iter()
        .map(|t| t.duration.unwrap())
        .fold(0.0, f64::max);
    assert!(longest > 60.0);
    assert_eq!(melt.timeout, Duration::from_secs_f64(3.0 * longest));
    assert!(butter.find("egg", "melt").is_none());
    let broccoli = trained_probes(&session("sauteed-broccoli"));
    assert!(broccoli.find("water", "boiled-water").is_some());
    assert!(broccoli.find("broccoli", "three-minutes").is_none());
}

#[test]
fn a_session_without_the_probe_view_or_area_says_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up");
    std::fs::create_dir(dir.path().join("probes")).unwrap();
    std::fs::copy(
        root.join("probes/melted-butter.json"),
        dir.path().join("probes/melted-butter.json"),
    )
    .unwrap();
    std::fs::copy(root.join("functions.txt"), dir.path().join("functions.txt")).unwrap();
    let toml = std::fs::read_to_string(root.join("session.toml")).unwrap();
    std::fs::write(dir.path().join("session.toml"), &toml).unwrap();
    let s = Session::open(dir.path()).unwrap();
    let err = |state: &str, vessel: Option<&str>| {
        LiveRecogniser::open(&s, state, vessel, &LiveOptions::default())
            .map(|_| ())
            .unwrap_err()
    };
    let e = err("boiled-water", None);
    assert!(matches!(e, VisionError::NoRecogniser { .. }));
    assert!(
        e.to_string().contains("no entry") && e.to_string().contains("melt"),
        "{e}"
    );
    let e = err("cooked-egg", None);
    assert!(e.to_string().contains("not trained yet"), "{e}");
    let e = err("melt", Some("wok"));
    assert!(
        e.to_string().contains("`wok`") && e.to_string().contains("pan (frying-pan)"),
        "{e}"
    );
    // The index reports the untrained egg probe instead of listing it.
    let index = trained_probes(&s);
    assert_eq!(index.pairs(), [("butter", "melt")]);
    assert!(
        index.unusable.iter().any(|u| u.starts_with("cooked-egg")),
        "{:?}",
        index.unusable
    );

    // Without a vessel the probe's own (the frying pan) is watched; a frame too small
    // for its gazing area is an error, not a panic, and debouncing can be asked for.
    let options = LiveOptions {
        rule: Some(DecisionRule::KOfN { k: 3, n: 5 }),
        ..LiveOptions::default()
    };
    let mut live = LiveRecogniser::open(&s, "melt", None, &options).unwrap();
    assert_eq!(live.view(), Some("pan"));
    assert_eq!(live.topic(), Some("/kitchen/pan/image/compressed"));
    assert_eq!(live.config().rule, DecisionRule::KOfN { k: 3, n: 5 });
    let tiny = Frame {
        time: 0.0,
        image: image::RgbImage::new(40, 30),
    };
    assert!(matches!(live.push(&tiny), Err(VisionError::Gaze { .. })));
    let frame = Frame {
        time: 1.0,
        image: image::RgbImage::new(320, 240),
    };
    live.push(&frame).unwrap();
    let earlier = Frame { time: 0.5, ..frame };
    assert!(live.push(&earlier).is_err());
    live.reset().unwrap();
    assert!(live.trace().is_empty());
    live.push(&earlier).unwrap();
}

#[test]
fn a_backlog_pushed_as_one_batch_reads_as_frame_by_frame() {
    let butter = session("butter-sunny-side-up");
    let open = || {
        LiveRecogniser::open(&butter, "melt", Some("frying-pan"), &LiveOptions::default()).unwrap()
    };
    let timeline = fresh_timeline(Change::ButterMelting, FRESH_SEED, ROBOT_FPS);
    let frames = camera_frames(&timeline, "pan");
    let mut one_by_one = open();
    let singles: Vec<_> = frames
        .iter()
        .map(|f| one_by_one.push_camera(f).unwrap())
        .collect();
    // Backlogs of uneven sizes, some larger than the encoder's batch.
    let mut batched = open();
    let mut readings = Vec::new();
    let mut rest: Vec<&CameraFrame> = frames.iter().collect();
    for size in [1, 3, 20, 7, 64].iter().cycle() {
        if rest.is_empty() {
            break;
        }
        let chunk: Vec<&CameraFrame> = rest.drain(..(*size).min(rest.len())).collect();
        readings.extend(batched.push_cameras(&chunk).unwrap());
    }
    assert_eq!(readings.len(), singles.len());
    for (a, b) in readings.iter().zip(&singles) {
        assert_eq!((a.time, a.probability), (b.time, b.probability));
        assert_eq!(a.detection.map(|d| d.time), b.detection.map(|d| d.time));
    }
    assert!(readings.iter().any(|r| r.detection.is_some()));

    // A batch with a frame out of order is refused whole: neither the detector nor
    // the probe's lookback saw any of it, so the next frame reads as on a fresh
    // recogniser (a probe that looks back reads a frame against the ones before it).
    let mut live = open();
    let before = live.stats().frames;
    let late = CameraFrame {
        stamp: Duration::ZERO,
        ..frames[5].clone()
    };
    let err = live.push_cameras(&[&frames[10], &late]).unwrap_err();
    assert!(err.to_string().contains("comes before"), "{err}");
    assert_eq!(live.stats().frames, before);
    // A frame more than the lookback after frame 10: had the refused frame 10 stayed
    // in the window, it would be this one's earlier frame.
    let later = &frames[10 + 60];
    let fresh = open().push_camera(later).unwrap().probability;
    assert_eq!(live.push_camera(later).unwrap().probability, fresh);
}
