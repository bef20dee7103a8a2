//! The rosbridge client against a local WebSocket server on 127.0.0.1 that speaks the
//! rosbridge v2 protocol: subscriptions and published camera frames, action goals with
//! feedback, results and cancellation, service calls and responses, topic commands
//! with advertise and publish, and a dropped connection that the client survives
//! without marking an unconfirmed action done or sending it twice.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use base64::Engine;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use souschef::robot::rosbridge::{CommandChannel, RosbridgeConfig, RosbridgeRobot, RosbridgeView};
use souschef::robot::{ConnectionState, FrameImage, GroundAction, Robot, RobotEvent};
use tokio::net::TcpListener;
use tokio_tungstenite::tungstenite::Message;

const JPEG: [u8; 6] = [0xff, 0xd8, 0xff, 0xe0, 0x10, 0x20];

/// Every op the server received, with the connection number it came on.
type Log = Arc<Mutex<Vec<(usize, Value)>>>;

/// Starts the fake rosbridge; returns its URL and the log.
async fn fake_rosbridge() -> (String, Log) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("ws://{}", listener.local_addr().unwrap());
    let log: Log = Arc::default();
    let server_log = log.clone();
    tokio::spawn(async move {
        let mut connection = 0;
        while let Ok((stream, _)) = listener.accept().await {
            connection += 1;
            let log = server_log.clone();
            tokio::spawn(serve(stream, connection, log));
        }
    });
    (url, log)
}

async fn serve(stream: tokio::net::TcpStream, connection: usize, log: Log) {
    let Ok(mut ws) = tokio_tungstenite::accept_async(stream).await else {
        return;
    };
    while let Some(Ok(message)) = ws.next().await {
        let Message::Text(text) = message else {
            continue;
        };
        let op: Value = serde_json::from_str(text.as_str()).unwrap();
        log.lock().unwrap().push((connection, op.clone()));
        let mut replies = Vec::new();
        match op["op"].as_str().unwrap_or("") {
            "subscribe" if op["type"] == "sensor_msgs/msg/CompressedImage" => {
                for i in 0..2 {
                    replies.push(json!({"op": "publish", "topic": op["topic"], "msg": {
                        "header": {"stamp": {"sec": 1_700_000_000 + i, "nanosec": 0}, "frame_id": "cam"},
                        "format": "jpeg",
                        "data": base64::engine::general_purpose::STANDARD.encode(JPEG),
                    }}));
                }
            }
            "send_action_goal" => {
                let id = op["id"].clone();
                let action = op["action"].clone();
                match op["args"]["action"].as_str().unwrap_or("") {
                    "move-to" if connection == 1 => {
                        // The link drops before the robot answers.
                        let _ = ws.close(None).await;
                        return;
                    }
                    "transfer" => replies.push(json!({"op": "action_result", "id": id, "action": action, "status": 6, "result": false, "values": "the gripper slipped"})),
                    name => {
                        replies.push(json!({"op": "action_feedback", "id": id, "action": action, "values": {"progress": 0.5, "message": format!("{name} halfway")}}));
                        if !op["args"]["open_ended"].as_bool().unwrap_or(false) {
                            replies.push(json!({"op": "action_result", "id": id, "action": action, "status": 4, "result": true, "values": {"success": true}}));
                        }
                    }
                }
            }
            "cancel_action_goal" => {
                replies.push(json!({"op": "action_result", "id": op["id"], "action": op["action"], "status": 5, "result": true, "values": {}}));
            }
            "call_service" => {
                let refuse = op["args"]["action"] == "transfer";
                replies.push(json!({"op": "service_response", "id": op["id"], "service": op["service"], "result": true,
                    "values": {"success": !refuse, "message": if refuse { "no bowl" } else { "" }}}));
            }
            "publish" if op["topic"] == "/souschef/command" => {
                let command: Value =
                    serde_json::from_str(op["msg"]["data"].as_str().unwrap()).unwrap();
                let status = json!({"id": command["id"], "status": "done", "message": ""});
                replies.push(json!({"op": "publish", "topic": "/souschef/status", "msg": {"data": status.to_string()}}));
            }
            _ => {}
        }
        for reply in replies {
            if ws.send(Message::text(reply.to_string())).await.is_err() {
                return;
            }
        }
    }
}

fn config(url: &str, command: CommandChannel) -> RosbridgeConfig {
    let mut config = RosbridgeConfig::new(
        url,
        command,
        vec![RosbridgeView {
            name: "pan".into(),
            vessel: "frying-pan".into(),
            topic: "/camera/pan/compressed".into(),
        }],
    );
    config.backoff_initial = Duration::from_millis(20);
    config
}

fn action_channel() -> CommandChannel {
    CommandChannel::Action {
        name: "/souschef/execute".into(),
        action_type: "souschef_msgs/action/Execute".into(),
    }
}

/// Polls until `done` says the events so far are enough (or 5 s pass).
async fn poll_until(
    robot: &mut RosbridgeRobot,
    done: impl Fn(&[RobotEvent]) -> bool,
) -> Vec<RobotEvent> {
    let start = Instant::now();
    let mut events = Vec::new();
    while start.elapsed() < Duration::from_secs(5) {
        events.extend(robot.poll(Duration::ZERO));
        if done(&events) {
            return events;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    panic!("timed out; events so far: {events:?}");
}

fn ended(id: u64) -> impl Fn(&[RobotEvent]) -> bool {
    move |events| {
        events.iter().any(|e| matches!(e, RobotEvent::Done { id: i } | RobotEvent::Failed { id: i, .. } if *i == id))
    }
}

fn connected(events: &[RobotEvent]) -> bool {
    events
        .iter()
        .any(|e| matches!(e, RobotEvent::Connection(ConnectionState::Connected)))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn action_goals_feedback_results_cancel_and_camera_frames() {
    let (url, log) = fake_rosbridge().await;
    let mut robot = RosbridgeRobot::connect(
        config(&url, action_channel()),
        &tokio::runtime::Handle::current(),
    )
    .unwrap();
    let events = poll_until(&mut robot, |e| {
        e.iter()
            .filter(|e| matches!(e, RobotEvent::Frame(_)))
            .count()
            >= 2
    })
    .await;
    assert!(connected(&events));
    let frame = events
        .iter()
        .find_map(|e| match e {
            RobotEvent::Frame(f) => Some(f.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(frame.view, "pan");
    assert_eq!(frame.stamp, Duration::from_secs(1_700_000_000));
    assert!(matches!(frame.image, FrameImage::Jpeg(ref b) if b.as_slice() == JPEG));

    let pour = GroundAction::new("pour", &["butter", "frying-pan", "arm1", "stove"]);
    robot.execute(Duration::ZERO, 1, &pour).unwrap();
    let events = poll_until(&mut robot, ended(1)).await;
    assert!(events.iter().any(|e| matches!(e, RobotEvent::Progress { id: 1, fraction: Some(f), note } if (*f - 0.5).abs() < 1e-6 && note == "pour halfway")));
    assert!(matches!(events.last(), Some(RobotEvent::Done { id: 1 })));
    let goal = log
        .lock()
        .unwrap()
        .iter()
        .find(|(_, op)| op["op"] == "send_action_goal")
        .unwrap()
        .1
        .clone();
    assert_eq!(goal["action"], "/souschef/execute");
    assert_eq!(goal["action_type"], "souschef_msgs/action/Execute");
    assert_eq!(goal["args"]["action"], "pour");
    assert_eq!(
        goal["args"]["arguments"],
        json!(["butter", "frying-pan", "arm1", "stove"])
    );
    assert_eq!(goal["feedback"], true);

    // An open-ended action runs until finished; the robot's cancelled result confirms it.
    let heat = GroundAction::new("heat", &["butter", "frying-pan", "melt"]);
    robot.execute(Duration::ZERO, 2, &heat).unwrap();
    poll_until(&mut robot, |e| {
        e.iter()
            .any(|e| matches!(e, RobotEvent::Progress { id: 2, .. }))
    })
    .await;
    assert!(
        robot.execute(Duration::ZERO, 3, &pour).is_err(),
        "one action at a time"
    );
    robot.finish(Duration::ZERO, 2).unwrap();
    let events = poll_until(&mut robot, ended(2)).await;
    assert!(matches!(events.last(), Some(RobotEvent::Done { id: 2 })));
    assert!(
        log.lock()
            .unwrap()
            .iter()
            .any(|(_, op)| op["op"] == "cancel_action_goal" && op["id"] == "souschef-2")
    );

    // Aborted goals fail with the robot's reason.
    let transfer = GroundAction::new("transfer", &["egg", "bowl", "frying-pan", "arm1", "stove"]);
    robot.execute(Duration::ZERO, 4, &transfer).unwrap();
    let events = poll_until(&mut robot, ended(4)).await;
    assert!(
        matches!(events.last(), Some(RobotEvent::Failed { id: 4, reason }) if reason == "the gripper slipped")
    );

    // Stop cancels the running action.
    robot.execute(Duration::ZERO, 5, &heat).unwrap();
    poll_until(&mut robot, |e| {
        e.iter()
            .any(|e| matches!(e, RobotEvent::Progress { id: 5, .. }))
    })
    .await;
    robot.stop(Duration::ZERO);
    let events = poll_until(&mut robot, |e| {
        e.iter().any(|e| matches!(e, RobotEvent::Stopped { .. }))
    })
    .await;
    assert!(
        events
            .iter()
            .any(|e| matches!(e, RobotEvent::Stopped { id: Some(5) }))
    );
    assert!(
        !events
            .iter()
            .any(|e| matches!(e, RobotEvent::Done { id: 5 })),
        "a stopped action is not done"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_link_fails_the_unconfirmed_action_and_reconnects() {
    let (url, log) = fake_rosbridge().await;
    let mut robot = RosbridgeRobot::connect(
        config(&url, action_channel()),
        &tokio::runtime::Handle::current(),
    )
    .unwrap();
    poll_until(&mut robot, connected).await;
    let walk = GroundAction::new("move-to", &["stove", "kitchen"]);
    robot.execute(Duration::ZERO, 7, &walk).unwrap();
    let events = poll_until(&mut robot, ended(7)).await;
    assert!(
        matches!(events.iter().find(|e| matches!(e, RobotEvent::Failed { .. })), Some(RobotEvent::Failed { id: 7, reason }) if reason.contains("outcome is unknown")),
        "{events:?}"
    );
    assert!(!events.iter().any(|e| matches!(e, RobotEvent::Done { .. })));
    // Back again: the camera is subscribed anew and the action was not sent twice.
    poll_until(&mut robot, connected).await;
    assert_eq!(robot.connection(), ConnectionState::Connected);
    let start = Instant::now();
    while log
        .lock()
        .unwrap()
        .iter()
        .filter(|(c, op)| *c == 2 && op["op"] == "subscribe")
        .count()
        == 0
    {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "no subscription after reconnecting"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let goals = log
        .lock()
        .unwrap()
        .iter()
        .filter(|(_, op)| op["op"] == "send_action_goal")
        .count();
    assert_eq!(goals, 1, "the unconfirmed action is not resent");
    // The next action goes out on the new connection and completes.
    robot.execute(Duration::ZERO, 8, &walk).unwrap();
    let events = poll_until(&mut robot, ended(8)).await;
    assert!(matches!(events.last(), Some(RobotEvent::Done { id: 8 })));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stop_after_a_dropped_link_ends_the_goal_whose_outcome_was_lost() {
    let (url, log) = fake_rosbridge().await;
    let mut robot = RosbridgeRobot::connect(
        config(&url, action_channel()),
        &tokio::runtime::Handle::current(),
    )
    .unwrap();
    poll_until(&mut robot, connected).await;
    let walk = GroundAction::new("move-to", &["stove", "kitchen"]);
    robot.execute(Duration::ZERO, 7, &walk).unwrap();
    poll_until(&mut robot, ended(7)).await;
    // The robot may still be walking: the stop, asked while the link is down or just
    // back, reaches it as the end of that goal, and only then is acknowledged.
    robot.stop(Duration::ZERO);
    poll_until(&mut robot, |e| {
        e.iter().any(|e| matches!(e, RobotEvent::Stopped { .. }))
    })
    .await;
    let start = Instant::now();
    let cancelled = || {
        log.lock()
            .unwrap()
            .iter()
            .any(|(c, op)| *c == 2 && op["op"] == "cancel_action_goal" && op["id"] == "souschef-7")
    };
    while !cancelled() {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "the lost goal was never ended: {:?}",
            log.lock().unwrap()
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn service_calls_and_topic_commands_are_confirmed_by_the_robot() {
    let (url, log) = fake_rosbridge().await;
    let mut robot = RosbridgeRobot::connect(
        config(
            &url,
            CommandChannel::Service {
                name: "/souschef/run".into(),
            },
        ),
        &tokio::runtime::Handle::current(),
    )
    .unwrap();
    poll_until(&mut robot, connected).await;
    let pour = GroundAction::new("pour", &["egg", "frying-pan", "arm1", "stove"]);
    robot.execute(Duration::ZERO, 1, &pour).unwrap();
    assert!(matches!(
        poll_until(&mut robot, ended(1)).await.last(),
        Some(RobotEvent::Done { id: 1 })
    ));
    let transfer = GroundAction::new("transfer", &["egg", "bowl", "frying-pan", "arm1", "stove"]);
    robot.execute(Duration::ZERO, 2, &transfer).unwrap();
    assert!(
        matches!(poll_until(&mut robot, ended(2)).await.last(), Some(RobotEvent::Failed { id: 2, reason }) if reason == "no bowl")
    );
    let cook = GroundAction::new("cook", &["egg", "cooked-egg"]);
    robot.execute(Duration::ZERO, 3, &cook).unwrap();
    let started = poll_until(&mut robot, |e| {
        e.iter()
            .any(|e| matches!(e, RobotEvent::Progress { id: 3, .. }))
    })
    .await;
    assert!(
        !started.iter().any(|e| matches!(e, RobotEvent::Done { .. })),
        "started is not done"
    );
    robot.finish(Duration::ZERO, 3).unwrap();
    assert!(matches!(
        poll_until(&mut robot, ended(3)).await.last(),
        Some(RobotEvent::Done { id: 3 })
    ));
    let finish_call = log
        .lock()
        .unwrap()
        .iter()
        .find(|(_, op)| op["op"] == "call_service" && op["args"]["action"] == "finish")
        .map(|(_, op)| op.clone())
        .unwrap();
    assert_eq!(finish_call["args"]["arguments"], json!(["souschef-3"]));
    drop(robot);

    let topics = CommandChannel::Topic {
        command_topic: "/souschef/command".into(),
        status_topic: "/souschef/status".into(),
    };
    let mut robot =
        RosbridgeRobot::connect(config(&url, topics), &tokio::runtime::Handle::current()).unwrap();
    poll_until(&mut robot, connected).await;
    // The status subscription must be in place before the command goes out.
    let start = Instant::now();
    while !log
        .lock()
        .unwrap()
        .iter()
        .any(|(_, op)| op["op"] == "subscribe" && op["topic"] == "/souschef/status")
    {
        assert!(start.elapsed() < Duration::from_secs(5));
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    robot.execute(Duration::ZERO, 9, &pour).unwrap();
    assert!(matches!(
        poll_until(&mut robot, ended(9)).await.last(),
        Some(RobotEvent::Done { id: 9 })
    ));
    let log = log.lock().unwrap();
    assert!(log.iter().any(|(_, op)| op["op"] == "advertise"
        && op["topic"] == "/souschef/command"
        && op["type"] == "std_msgs/msg/String"));
    let command = log
        .iter()
        .find(|(_, op)| op["op"] == "publish")
        .map(|(_, op)| op.clone())
        .unwrap();
    let data: Value = serde_json::from_str(command["msg"]["data"].as_str().unwrap()).unwrap();
    assert_eq!(data["action"], "pour");
    assert_eq!(data["id"], "souschef-9");
}

#[test]
fn a_url_that_is_not_a_websocket_is_a_configuration_error() {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let result = RosbridgeRobot::connect(
        config("http://127.0.0.1:9", action_channel()),
        runtime.handle(),
    );
    assert!(matches!(result, Err(souschef::robot::RobotError::Config(m)) if m.contains("ws://")));
}
