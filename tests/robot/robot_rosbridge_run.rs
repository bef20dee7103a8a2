//! `souschef run --robot ws://...`: the butter session, run headless by the real binary
//! on a robot behind a local rosbridge server (127.0.0.1, rosbridge v2 over WebSocket).
//! The server plays a robot that confirms every action goal, streams JPEG frames of its
//! pan camera, and finishes open-ended heating when it is cancelled. Asserts that every
//! action went over the wire exactly once, in the order the journal sent it (a send
//! refused before the link was up is journalled as not sent, and sent again), that only
//! what the robot confirmed is journalled as done, and that the run reaches the end
//! condition.

use std::io::Cursor;
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::bundled_session::session_copy;
use base64::Engine;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use souschef::app::executor::NOT_SENT;
use souschef::session::journal::{Event, replay};
use tokio::net::TcpListener;
use tokio_tungstenite::tungstenite::Message;

/// The action goals the robot received, as `name arg ...`.
type Goals = Arc<Mutex<Vec<String>>>;

fn pan_jpeg() -> Vec<u8> {
    let image = image::RgbImage::from_fn(320, 240, |x, y| {
        let d = ((x as f32 - 160.0).powi(2) + (y as f32 - 120.0).powi(2)).sqrt();
        if d < 100.0 {
            image::Rgb([40, 40, 44])
        } else {
            image::Rgb([180, 170, 150])
        }
    });
    let mut bytes = Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, image::ImageFormat::Jpeg)
        .unwrap();
    bytes.into_inner()
}

/// Starts the robot's rosbridge server; returns its URL and the goals log.
async fn robot_server() -> (String, Goals) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("ws://{}", listener.local_addr().unwrap());
    let goals: Goals = Arc::default();
    let log = goals.clone();
    tokio::spawn(async move {
        while let Ok((stream, _)) = listener.accept().await {
            tokio::spawn(serve(stream, log.clone()));
        }
    });
    (url, goals)
}

async fn serve(stream: tokio::net::TcpStream, goals: Goals) {
    let Ok(ws) = tokio_tungstenite::accept_async(stream).await else {
        return;
    };
    let (mut sink, mut source) = ws.split();
    let (out, mut outbox) = tokio::sync::mpsc::unbounded_channel::<Value>();
    tokio::spawn(async move {
        while let Some(reply) = outbox.recv().await {
            if sink.send(Message::text(reply.to_string())).await.is_err() {
                return;
            }
        }
    });
    let jpeg = base64::engine::general_purpose::STANDARD.encode(pan_jpeg());
    while let Some(Ok(message)) = source.next().await {
        let Message::Text(text) = message else {
            continue;
        };
        let Ok(op) = serde_json::from_str::<Value>(text.as_str()) else {
            continue;
        };
        match op["op"].as_str().unwrap_or("") {
            "subscribe" if op["type"] == "sensor_msgs/msg/CompressedImage" => {
                // The camera streams at 10 Hz for as long as the connection lasts.
                let out = out.clone();
                let topic = op["topic"].clone();
                let jpeg = jpeg.clone();
                tokio::spawn(async move {
                    for i in 0u64.. {
                        let msg = json!({"op": "publish", "topic": topic, "msg": {
                            "header": {"stamp": {"sec": 1_700_000_000 + i / 10, "nanosec": (i % 10) * 100_000_000}, "frame_id": "pan"},
                            "format": "jpeg",
                            "data": jpeg,
                        }});
                        if out.send(msg).is_err() {
                            return;
                        }
                        tokio::time::sleep(Duration::from_millis(100)).await;
                    }
                });
            }
            "send_action_goal" => {
                let args = &op["args"];
                let mut words = vec![args["action"].as_str().unwrap_or("?").to_string()];
                if let Some(list) = args["arguments"].as_array() {
                    words.extend(list.iter().map(|a| a.as_str().unwrap_or("?").to_string()));
                }
                goals.lock().unwrap().push(words.join(" "));
                let (id, action) = (op["id"].clone(), op["action"].clone());
                let _ = out.send(json!({"op": "action_feedback", "id": id, "action": action,
                    "values": {"progress": 0.5, "message": "halfway"}}));
                if !args["open_ended"].as_bool().unwrap_or(false) {
                    let _ = out.send(json!({"op": "action_result", "id": id, "action": action,
                        "status": 4, "result": true, "values": {"success": true}}));
                }
            }
            "cancel_action_goal" => {
                let _ = out.send(
                    json!({"op": "action_result", "id": op["id"], "action": op["action"],
                    "status": 5, "result": true, "values": {}}),
                );
            }
            _ => {}
        }
    }
}

/// The operator confirms each food state: the robot's frames show an empty pan, so
/// no probe decides the change by itself.
const SCRIPT: &str = concat!(
    include_str!("../scripts/cook-by-eye.script"),
    "\
expect step 5 done
expect not fact (stove-on frying-pan)
expect fact (arm-free arm1)
expect fact (arm-free arm2)
quit
"
);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_butter_session_runs_on_a_rosbridge_robot_with_every_action_sent_once() {
    let (url, goals) = robot_server().await;
    let root = tempfile::tempdir().unwrap();
    let dir = session_copy(root.path());
    let script = root.path().join("run.script");
    std::fs::write(&script, SCRIPT).unwrap();
    let binary = env!("CARGO_BIN_EXE_souschef");
    let session = dir.clone();
    let output = tokio::task::spawn_blocking(move || {
        Command::new(binary)
            .args(["run", "--headless", "--robot", &url, "--session"])
            .arg(&session)
            .arg("--script")
            .arg(&script)
            // No configuration file of the machine's user reaches the run.
            .env_remove("SOUSCHEF_CONFIG")
            .env("XDG_CONFIG_HOME", session.join("config"))
            .output()
            .unwrap()
    })
    .await
    .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the run failed:\n{stderr}\n{stdout}"
    );

    let journal = replay(&dir.join("journal.jsonl")).unwrap();
    let mut sent = Vec::new();
    let mut confirmed = Vec::new();
    for entry in &journal.entries {
        match &entry.event {
            Event::ActionSent { index, action } => sent.push((*index, action.clone())),
            // A send the client refused (the link was not up yet) reached no robot; the
            // executor sends the same action again once it is.
            Event::Other { name, payload } if name == NOT_SENT => {
                let refused = payload["index"].as_u64();
                assert_eq!(sent.last().map(|(i, _)| Some(*i)), Some(refused));
                sent.pop();
            }
            Event::ActionConfirmed { index, action } => confirmed.push((*index, action.clone())),
            Event::ActionFailed { action, reason, .. } => panic!("{action} failed: {reason}"),
            _ => {}
        }
    }
    let received = goals.lock().unwrap().clone();
    let sent_actions: Vec<String> = sent
        .iter()
        .map(|(_, a)| a.trim_matches(['(', ')']).to_string())
        .collect();
    assert_eq!(
        received, sent_actions,
        "the robot received exactly the journalled actions, once each, in order"
    );
    assert_eq!(sent, confirmed, "every sent action was confirmed, in order");
    assert!(
        received.iter().any(|a| a.starts_with("heat butter")),
        "the heat step ran on the robot: {received:?}"
    );
    assert!(
        received.iter().any(|a| a.starts_with("turn-off-stove")),
        "the end condition turned the stove off on the robot: {received:?}"
    );
}
