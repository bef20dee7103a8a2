use super::*;
use std::sync::Mutex;

use super::watch::frames_to_recognise;
use crate::app::clock::ScaledClock;
use crate::app::effect::Message;
use crate::app::runtime::channel;
use crate::recipe::{Atom, Scene};
use crate::robot::rosbridge::CommandChannel;
use crate::robot::rosbridge::RosbridgeConfig;
use crate::robot::sim::DEFAULT_EPOCH;
use crate::robot::{CameraFrame, ViewInfo};
use crate::session::directory::{RobotConfig, ViewConfig};
use crate::session::journal::replay;
use crate::session::labels::{LabelSet, LabelSource};
use crate::vision::VisionError;

fn bundled_scene() -> (Scene, BTreeSet<Atom>) {
    let text = crate::recipe::bundled::scene_text("butter-sunny-side-up", "person-set").unwrap();
    let scene = Scene::parse(text, "scene.pddl").unwrap();
    let init = scene.init.iter().cloned().collect();
    (scene, init)
}

/// The butter already in the lit pan, so heating is the next action: the task and
/// its starting facts.
fn butter_in_the_lit_pan() -> (KitchenTask, BTreeSet<String>) {
    let (scene, mut init) = bundled_scene();
    init.insert(Atom::new("in", &["butter", "frying-pan"]));
    init.insert(Atom::new("stove-on", &["frying-pan"]));
    let task = kitchen_task(&scene, &init).unwrap();
    (task, init.iter().map(ToString::to_string).collect())
}

fn next_report(inbox: &mut tokio::sync::mpsc::UnboundedReceiver<Message>) -> Report {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match inbox.try_recv() {
            Ok(Message::Report(report)) => return report,
            Ok(_) => {}
            Err(_) => {
                assert!(Instant::now() < deadline, "no report from the kitchen");
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

fn setup(dir: &std::path::Path) -> ExecutionSetup {
    ExecutionSetup {
        clock: Arc::new(ScaledClock::new(20.0)),
        journal: Arc::new(SharedJournal::new(dir.join("journal.jsonl"))),
        recognition: Arc::new(NoRecognition),
        robot: RobotBackend::Simulated,
        sim: SimConfig::default(),
        faults: Vec::new(),
        session_dir: dir.to_path_buf(),
        first_index: 7,
    }
}

#[test]
fn a_recogniser_slower_than_the_camera_reads_only_the_newest_frames() {
    // Not measured yet, or keeping up: every frame that arrived.
    assert_eq!(frames_to_recognise(5, None, 8), 5);
    assert_eq!(frames_to_recognise(40, Some(1500.0), 64), 40);
    // 40 frames a second: half a second of work is 20 frames.
    assert_eq!(frames_to_recognise(30, Some(40.0), 8), 20);
    // 12 frames a second: 6 frames would fit, but a batch is 8.
    assert_eq!(frames_to_recognise(30, Some(12.0), 8), 8);
    assert_eq!(frames_to_recognise(3, Some(12.0), 8), 3);
    assert_eq!(frames_to_recognise(0, Some(12.0), 8), 0);
}

/// Recognition with one probe, `melt` of the butter, whose watches `watch` makes.
struct OneProbe(Box<dyn Fn() -> Box<dyn Watch> + Send + Sync>);

impl Recognisers for OneProbe {
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)> {
        (ingredient, state)
            .eq(&("butter", "melt"))
            .then(|| ("melt".to_string(), Duration::from_secs(600)))
    }
}

impl Recognition for OneProbe {
    fn watch(&self, _probe: &str, _view: &ViewInfo) -> Result<Box<dyn Watch>, RecognitionError> {
        Ok((self.0)())
    }
}

/// A kitchen heating the butter (approved), watched by `recognition`.
fn heating_with(
    dir: &std::path::Path,
    recognition: OneProbe,
) -> (ExecutionPort, tokio::sync::mpsc::UnboundedReceiver<Message>) {
    heating_at(dir, recognition, 20.0)
}

/// [`heating_with`] on a kitchen `speed` times faster than real time.
fn heating_at(
    dir: &std::path::Path,
    recognition: OneProbe,
    speed: f64,
) -> (ExecutionPort, tokio::sync::mpsc::UnboundedReceiver<Message>) {
    let (task, atoms) = butter_in_the_lit_pan();
    let (reporter, mut inbox) = channel();
    let mut setup = setup(dir);
    setup.clock = Arc::new(ScaledClock::new(speed));
    setup.recognition = Arc::new(recognition);
    let port = ExecutionPort::spawn(setup, reporter.clone());
    port.start(task, atoms);
    next_report(&mut inbox);
    port.execute(
        0,
        0,
        &GroundAction::parse("(heat butter frying-pan melt)").unwrap(),
        false,
        &reporter,
    );
    (port, inbox)
}

/// A recogniser that takes 60 ms a call and says it manages 4 frames a second:
/// slower than the simulated camera on a clock 20 times faster than real time.
struct SlowWatch {
    batches: Arc<Mutex<Vec<usize>>>,
}

impl Watch for SlowWatch {
    fn encoder(&self) -> String {
        "slow".into()
    }
    fn threshold(&self) -> f64 {
        0.5
    }
    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, RecognitionError> {
        std::thread::sleep(Duration::from_millis(60));
        let mut batches = self.batches.lock().unwrap();
        batches.push(frames.len());
        let declare = batches.len() == 6;
        Ok((0..frames.len())
            .map(|i| Reading {
                probability: if declare { 0.9 } else { 0.1 },
                changed: declare && i + 1 == frames.len(),
                familiar: true,
                crop: None,
            })
            .collect())
    }
    fn max_batch(&self) -> usize {
        1
    }
    fn frames_per_second(&self) -> Option<f64> {
        Some(4.0)
    }
}

/// A recogniser that cannot read every fifth frame of the simulated camera
/// (10 frames a second) and refuses any batch holding one, as a corrupt JPEG
/// makes the live recogniser do; it declares the change at its 30th reading.
struct FlakyWatch {
    read: Arc<Mutex<Vec<Duration>>>,
}

fn unreadable(frame: &CameraFrame) -> bool {
    (frame.stamp.as_millis() / 100).is_multiple_of(5)
}

impl Watch for FlakyWatch {
    fn encoder(&self) -> String {
        "flaky".into()
    }
    fn threshold(&self) -> f64 {
        0.5
    }
    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, RecognitionError> {
        // Slow batches, so that frames pile up between polls.
        if frames.len() > 1 {
            std::thread::sleep(Duration::from_millis(60));
        }
        if let Some(bad) = frames.iter().find(|f| unreadable(f)) {
            return Err(
                VisionError::Input(format!("frame at {:?} cannot be decoded", bad.stamp)).into(),
            );
        }
        let mut read = self.read.lock().unwrap();
        Ok(frames
            .iter()
            .map(|f| {
                read.push(f.stamp);
                let declare = read.len() == 30;
                Reading {
                    probability: if declare { 0.9 } else { 0.1 },
                    changed: declare,
                    familiar: true,
                    crop: None,
                }
            })
            .collect())
    }
    fn max_batch(&self) -> usize {
        8
    }
    fn frames_per_second(&self) -> Option<f64> {
        None
    }
}

#[test]
fn a_frame_that_cannot_be_read_costs_only_itself() {
    let dir = tempfile::tempdir().unwrap();
    let read = Arc::new(Mutex::new(Vec::new()));
    let shared = read.clone();
    let (_port, mut inbox) = heating_with(
        dir.path(),
        OneProbe(Box::new(move || {
            Box::new(FlakyWatch {
                read: shared.clone(),
            })
        })),
    );
    let (mut errors, mut confidences) = (0, 0);
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        assert!(
            Instant::now() < deadline,
            "no change declared: {confidences} readings, {errors} errors"
        );
        match next_report(&mut inbox) {
            Report::Log { error: true, text } => {
                assert!(text.contains("cannot be decoded"), "{text}");
                errors += 1;
            }
            Report::Confidence { .. } => confidences += 1,
            Report::ActionDone { .. } => break,
            _ => {}
        }
    }
    let read = read.lock().unwrap().clone();
    // Readings up to the declaring one reach the screen, and no further.
    assert_eq!(confidences, 30);
    // Frame i (100 ms apart) cannot be decoded when i is a multiple of 5. On a loaded
    // machine frames may also go unread on purpose (a recogniser behind the camera
    // reads the newest; the camera's backlog is bounded), so the test asks what holds
    // whatever the timing: no unreadable frame gave a reading, unreadable frames were
    // reported, and reading went on past them to the declaration.
    let got: Vec<u128> = read[..30].iter().map(|t| t.as_millis() / 100).collect();
    assert!(got.windows(2).all(|w| w[0] < w[1]), "{got:?}");
    assert!(got.iter().all(|i| !i.is_multiple_of(5)), "{got:?}");
    let unreadable_passed = (got[0]..got[29]).filter(|i| i.is_multiple_of(5)).count();
    assert!(unreadable_passed >= 5, "{got:?}");
    assert!(errors >= 1, "{errors} errors");
    // An unreadable frame does not stop the next one from being read.
    let next_to_unreadable = got.iter().filter(|i| (*i % 5) == 1).count();
    assert!(next_to_unreadable >= 1, "{got:?}");
}

#[test]
fn a_recogniser_behind_the_camera_skips_old_frames_and_still_declares() {
    let dir = tempfile::tempdir().unwrap();
    let batches = Arc::new(Mutex::new(Vec::new()));
    let shared = batches.clone();
    let (_port, mut inbox) = heating_with(
        dir.path(),
        OneProbe(Box::new(move || {
            Box::new(SlowWatch {
                batches: shared.clone(),
            })
        })),
    );
    let mut told = false;
    let mut confidences = 0;
    let mut times = Vec::new();
    let mut declared_at = None;
    loop {
        match next_report(&mut inbox) {
            Report::Log { error: false, text } if text.contains("slower than the camera") => {
                told = true;
            }
            Report::Log { error: true, text } => panic!("{text}"),
            Report::Confidence { t, .. } => {
                confidences += 1;
                times.push(t);
            }
            Report::ChangeDetected { t } => declared_at = Some(t),
            Report::ActionDone { .. } => break,
            _ => {}
        }
    }
    let batches = batches.lock().unwrap().clone();
    assert!(told, "the operator is told that frames are skipped");
    // Frames read together are still placed at their own times, so the curve
    // rises frame by frame, and the change is at the frame that declared it.
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert_eq!(declared_at, times.last().copied());
    // Half a second of work at 4 frames a second: never more than 2 frames a call,
    // however many arrived while the previous call ran.
    assert!(batches.iter().all(|&n| (1..=2).contains(&n)), "{batches:?}");
    assert_eq!(batches.len(), 6, "the declaring call ends the watch");
    assert_eq!(confidences, batches.iter().sum::<usize>());
}

/// A recogniser slower than the camera (30 ms a call, 4 frames a second) that
/// declares the change far too early: at its first frame 35 s into the kitchen's
/// run (the butter melts after about 50 s).
struct EarlyWatch;

impl Watch for EarlyWatch {
    fn encoder(&self) -> String {
        "early".into()
    }
    fn threshold(&self) -> f64 {
        0.5
    }
    fn push_batch(&mut self, frames: &[&CameraFrame]) -> Result<Vec<Reading>, RecognitionError> {
        std::thread::sleep(Duration::from_millis(30));
        Ok(frames
            .iter()
            .map(|f| {
                let declare = f.stamp >= DEFAULT_EPOCH + Duration::from_secs(35);
                Reading {
                    probability: if declare { 0.9 } else { 0.1 },
                    changed: declare,
                    familiar: true,
                    crop: None,
                }
            })
            .collect())
    }
    fn max_batch(&self) -> usize {
        1
    }
    fn frames_per_second(&self) -> Option<f64> {
        Some(4.0)
    }
}

#[test]
fn an_early_detection_under_load_leaves_a_recording_holding_its_true_change() {
    let dir = tempfile::tempdir().unwrap();
    // At 5 times real time, a stall of the loaded driver shorter than 2 s loses
    // no frame (the camera keeps CAMERA_BACKLOG of kitchen time).
    let (_port, mut inbox) =
        heating_at(dir.path(), OneProbe(Box::new(|| Box::new(EarlyWatch))), 5.0);
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut recorded = None;
    while recorded.is_none() {
        assert!(Instant::now() < deadline, "the recording never ended");
        match next_report(&mut inbox) {
            Report::Log { error: false, text } if text.starts_with("recorded ") => {
                recorded = Some(text);
            }
            Report::Log { error: true, text } => panic!("{text}"),
            _ => {}
        }
    }
    let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
    let detected_ns = journal
        .entries
        .iter()
        .find_map(|e| match &e.event {
            Event::Detection { log_time_ns, .. } => *log_time_ns,
            _ => None,
        })
        .expect("the early detection is journalled");
    let truth = journal
        .entries
        .iter()
        .find_map(|e| match &e.event {
            Event::Other { name, payload } if name == TRUE_CHANGE_EVENT => Some(payload.clone()),
            _ => None,
        })
        .expect("the butter melted within the recording's tail");
    let truth_ns = truth["stamp_ns"].as_u64().unwrap();
    assert!(truth_ns > detected_ns, "the detection was early");
    // The melt came within the longest tail, so the recording holds it.
    assert!(
        (truth_ns - detected_ns) as f64 / 1e9 < RECORDING_TAIL_MAX_S - 1.0,
        "{truth}"
    );
    assert_eq!(truth["recorded"], true, "{truth}");
    let name = truth["recording"].as_str().unwrap();
    let labels = LabelSet::load(&dir.path().join("labels.toml")).unwrap();
    let label = labels.for_recording(name)[0].clone();
    assert_eq!(
        (label.stamp_ns, label.source),
        (truth_ns, LabelSource::Simulator)
    );
    let reader = crate::session::recording::RecordingReader::open(dir.path().join(name)).unwrap();
    let (start, end) = (reader.start_ns().unwrap(), reader.end_ns().unwrap());
    assert!(
        (start..=end).contains(&truth_ns),
        "label at {truth_ns} ns, frames {start}..={end} ns"
    );
    assert!(
        end >= truth_ns + 900_000_000,
        "filmed a second past the change"
    );
}

#[test]
fn a_session_names_its_robot_and_a_url_overrides_it() {
    let views = vec![ViewConfig {
        name: "pan".into(),
        vessel: "frying-pan".into(),
        topic: "/kitchen/pan/image/compressed".into(),
        width: 320,
        height: 240,
        content: None,
        entire: None,
    }];
    let backend = RobotBackend::for_session(None, &views, None).unwrap();
    assert!(matches!(backend, RobotBackend::Simulated));

    let section = RobotConfig {
        backend: "rosbridge".into(),
        url: Some("ws://robot:9090".into()),
        command: Some(CommandChannel::Service {
            name: "/cook".into(),
        }),
    };
    let Ok(RobotBackend::Rosbridge(config)) =
        RobotBackend::for_session(Some(&section), &views, None)
    else {
        panic!("the session names a rosbridge robot");
    };
    assert_eq!(config.url, "ws://robot:9090");
    assert_eq!(
        config.command,
        CommandChannel::Service {
            name: "/cook".into()
        }
    );
    assert_eq!(config.views[0].topic, "/kitchen/pan/image/compressed");
    assert_eq!(config.views[0].vessel, "frying-pan");

    // A url on the command line reaches a rosbridge robot with the default action.
    let Ok(RobotBackend::Rosbridge(config)) =
        RobotBackend::for_session(None, &views, Some("ws://127.0.0.1:9"))
    else {
        panic!("a url chooses rosbridge");
    };
    assert_eq!(config.url, "ws://127.0.0.1:9");
    assert_eq!(config.command, CommandChannel::default());

    let err = RobotBackend::for_session(None, &views, Some("http://robot")).unwrap_err();
    assert_eq!(
        err,
        BackendError::NotWebSocket {
            url: "http://robot".into()
        }
    );
}

#[test]
fn an_unreachable_robot_runs_nothing_and_still_stops() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, init) = bundled_scene();
    let task = kitchen_task(&scene, &init).unwrap();
    let atoms: BTreeSet<String> = init.iter().map(ToString::to_string).collect();
    let (reporter, mut inbox) = channel();
    let mut setup = setup(dir.path());
    // Nothing listens on port 9 of the loopback: the client keeps retrying.
    let config = RosbridgeConfig::new("ws://127.0.0.1:9", CommandChannel::default(), vec![]);
    setup.robot = RobotBackend::Rosbridge(config);
    let port = ExecutionPort::spawn(setup, reporter.clone());
    port.start(task, atoms);
    assert_eq!(
        next_report(&mut inbox),
        Report::Connection(Connection::Connecting)
    );
    // The approved action waits for the robot instead of being marked done.
    port.execute(
        0,
        0,
        &GroundAction::parse("(move-to stove kitchen)").unwrap(),
        true,
        &reporter,
    );
    let until = Instant::now() + Duration::from_millis(400);
    while Instant::now() < until {
        if let Ok(Message::Report(report)) = inbox.try_recv() {
            assert!(
                !matches!(report, Report::ActionDone { .. }),
                "nothing is done that the robot did not confirm"
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    port.stop(&reporter);
    while !matches!(next_report(&mut inbox), Report::Stopped { .. }) {}
    let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
    assert!(
        !journal
            .entries
            .iter()
            .any(|e| matches!(e.event, Event::ActionConfirmed { .. }))
    );
}

#[test]
fn approved_actions_run_through_the_executor_and_are_journalled_first() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, init) = bundled_scene();
    let task = kitchen_task(&scene, &init).unwrap();
    let atoms: BTreeSet<String> = init.iter().map(ToString::to_string).collect();
    let (reporter, mut inbox) = channel();
    let port = ExecutionPort::spawn(setup(dir.path()), reporter.clone());
    port.start(task, atoms);
    assert_eq!(
        next_report(&mut inbox),
        Report::Connection(Connection::Connected)
    );
    port.execute(
        0,
        0,
        &GroundAction::parse("(turn-on-stove frying-pan arm1)").unwrap(),
        false,
        &reporter,
    );
    assert_eq!(
        next_report(&mut inbox),
        Report::ActionStarted { step: 0, action: 0 }
    );
    match next_report(&mut inbox) {
        Report::ActionDone {
            step: 0,
            action: 0,
            facts,
        } => assert!(
            facts.contains(&"(stove-on frying-pan)".to_string()),
            "{facts:?}"
        ),
        other => panic!("{other:?}"),
    }
    // The confirmation was on disk before the report, numbered after the journal's
    // earlier actions.
    let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
    assert_eq!(
        journal.last_confirmed(),
        Some((7, "(turn-on-stove frying-pan arm1)"))
    );
    // An action the kitchen refuses fails with its reason and offers a re-plan.
    port.execute(
        1,
        0,
        &GroundAction::parse("(fetch-water arm1)").unwrap(),
        false,
        &reporter,
    );
    let failed = (0..4).any(|_| {
        matches!(next_report(&mut inbox),
            Report::ActionFailed { step: 1, action: 0, reason } if !reason.is_empty())
    });
    assert!(failed, "an impossible action must fail");
    // A stop is confirmed even with nothing running, and journalled.
    port.stop(&reporter);
    assert!((0..4).any(|_| matches!(next_report(&mut inbox), Report::Stopped { .. })));
    let journal = replay(&dir.path().join("journal.jsonl")).unwrap();
    assert!(journal.resume_point().stopped);
}

#[test]
fn a_visual_wait_without_a_recogniser_asks_the_operator_and_marks_need_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (task, atoms) = butter_in_the_lit_pan();
    let (reporter, mut inbox) = channel();
    let port = ExecutionPort::spawn(setup(dir.path()), reporter.clone());
    port.start(task, atoms);
    next_report(&mut inbox);
    port.execute(
        0,
        0,
        &GroundAction::parse("(heat butter frying-pan melt)").unwrap(),
        false,
        &reporter,
    );
    let asked = (0..4).find_map(|_| match next_report(&mut inbox) {
        Report::NeedsConfirmation { target, reason } => Some((target, reason)),
        _ => None,
    });
    let (target, reason) = asked.expect("the operator is asked");
    assert_eq!(target, "melt");
    assert!(reason.contains("no recogniser"), "{reason}");
    assert!(matches!(port.mark(1.0), Err(MarkError::NoRecording)));
    port.confirm();
    assert!((0..4).any(|_| matches!(
        next_report(&mut inbox),
        Report::ActionDone {
            step: 0,
            action: 0,
            ..
        }
    )));
}
