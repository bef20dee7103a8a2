//! A rosbridge v2 client: reaches a ROS 1 or ROS 2 robot through its `rosbridge_server`
//! WebSocket, JSON over `tokio-tungstenite`.
//!
//! Each ground action is sent one of three ways, chosen in [`CommandChannel`]: as an
//! action goal (`send_action_goal`, with feedback, one `action_result`, and
//! `cancel_action_goal` to finish or stop), as a service call (`call_service`, whose
//! `service_response` confirms), or as a JSON command published on a topic with the
//! robot's replies read from a status topic. Every message carries the PDDL action name
//! and its arguments. Camera frames come from one `sensor_msgs/CompressedImage` topic per
//! vessel view. The connection is kept up with exponential backoff; an action whose
//! outcome was not confirmed before the link dropped is reported failed with that
//! reason, never done. Nothing is marked done unless the robot said so.
//!
//! The network runs on a tokio task; [`RosbridgeRobot`] is the synchronous handle the
//! executor polls.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use base64::Engine;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message;

pub use crate::session::directory::CommandChannel;

pub(crate) use crate::session::directory::is_websocket_url;

use super::{
    ActionId, CameraFrame, Completion, ConnectionState, FrameImage, GroundAction, Robot,
    RobotError, RobotEvent, ViewInfo,
};

/// A camera view served on a `sensor_msgs/CompressedImage` topic.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct RosbridgeView {
    pub name: String,
    pub vessel: String,
    pub topic: String,
}

/// Where the robot is and how to talk to it.
#[derive(Debug, Clone)]
pub struct RosbridgeConfig {
    /// `ws://host:9090`.
    pub url: String,
    pub command: CommandChannel,
    pub views: Vec<RosbridgeView>,
    /// First reconnect delay; doubled after each failed attempt up to `backoff_max`.
    pub backoff_initial: Duration,
    pub backoff_max: Duration,
    /// How long a connection attempt may take.
    pub connect_timeout: Duration,
    /// Minimum gap between camera frames asked of the server (`throttle_rate`).
    pub throttle: Duration,
}

impl RosbridgeConfig {
    /// A configuration with the usual timings for the given server and channel.
    pub fn new(url: &str, command: CommandChannel, views: Vec<RosbridgeView>) -> Self {
        RosbridgeConfig {
            url: url.to_string(),
            command,
            views,
            backoff_initial: Duration::from_millis(250),
            backoff_max: Duration::from_secs(10),
            connect_timeout: Duration::from_secs(5),
            throttle: Duration::from_millis(100),
        }
    }
}

/// A request from the handle to the network task.
#[derive(Debug)]
enum Request {
    Execute { id: ActionId, action: GroundAction },
    Finish { id: ActionId },
    Stop,
}

/// The synchronous face of the client.
pub struct RosbridgeRobot {
    config: RosbridgeConfig,
    requests: mpsc::UnboundedSender<Request>,
    events: mpsc::UnboundedReceiver<RobotEvent>,
    state: Arc<Mutex<ConnectionState>>,
    running: Option<ActionId>,
    task: tokio::task::JoinHandle<()>,
}

impl RosbridgeRobot {
    /// Starts the client on `runtime`; it connects (and reconnects) in the background.
    pub fn connect(
        config: RosbridgeConfig,
        runtime: &tokio::runtime::Handle,
    ) -> Result<Self, RobotError> {
        if !is_websocket_url(&config.url) {
            return Err(RobotError::Config(format!(
                "url: expected ws://host:port, got `{}`",
                config.url
            )));
        }
        let (requests, request_rx) = mpsc::unbounded_channel();
        let (event_tx, events) = mpsc::unbounded_channel();
        let state = Arc::new(Mutex::new(ConnectionState::Connecting { attempt: 1 }));
        let link = Link {
            config: config.clone(),
            requests: request_rx,
            events: event_tx,
            state: state.clone(),
            inflight: None,
            lost: None,
            stop_owed: false,
        };
        let task = runtime.spawn(link.run());
        Ok(RosbridgeRobot {
            config,
            requests,
            events,
            state,
            running: None,
            task,
        })
    }

    fn send(&self, request: Request) -> Result<(), RobotError> {
        self.requests
            .send(request)
            .map_err(|_| RobotError::NotConnected("the rosbridge client has shut down".into()))
    }
}

impl Drop for RosbridgeRobot {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl Robot for RosbridgeRobot {
    fn views(&self) -> Vec<ViewInfo> {
        self.config
            .views
            .iter()
            .map(|v| ViewInfo {
                name: v.name.clone(),
                vessel: v.vessel.clone(),
                topic: v.topic.clone(),
                width: 0,
                height: 0,
                content: None,
                entire: None,
            })
            .collect()
    }

    fn connection(&self) -> ConnectionState {
        self.state
            .lock()
            .map(|s| s.clone())
            .unwrap_or(ConnectionState::Disconnected {
                reason: "connection state unavailable".into(),
            })
    }

    fn execute(
        &mut self,
        _now: Duration,
        id: ActionId,
        action: &GroundAction,
    ) -> Result<(), RobotError> {
        match self.connection() {
            ConnectionState::Connected => {}
            other => return Err(RobotError::NotConnected(format!("{other:?}"))),
        }
        if let Some(running) = self.running {
            return Err(RobotError::Busy {
                running,
                requested: id,
            });
        }
        self.send(Request::Execute {
            id,
            action: action.clone(),
        })?;
        self.running = Some(id);
        Ok(())
    }

    fn finish(&mut self, _now: Duration, id: ActionId) -> Result<(), RobotError> {
        if self.running != Some(id) {
            return Err(RobotError::NotRunning(id));
        }
        self.send(Request::Finish { id })
    }

    fn stop(&mut self, _now: Duration) {
        // A closed channel means the client is gone; there is then nothing to stop.
        let _ = self.send(Request::Stop);
    }

    fn poll(&mut self, _now: Duration) -> Vec<RobotEvent> {
        let mut out = Vec::new();
        while let Ok(event) = self.events.try_recv() {
            match &event {
                RobotEvent::Done { id } | RobotEvent::Failed { id, .. }
                    if self.running == Some(*id) =>
                {
                    self.running = None;
                }
                RobotEvent::Stopped { .. } => self.running = None,
                _ => {}
            }
            out.push(event);
        }
        out
    }
}

/// The goal or call in flight.
#[derive(Debug, Clone)]
struct Inflight {
    id: ActionId,
    /// The interaction id on the wire.
    wire_id: String,
    open_ended: bool,
    /// A finish was asked for: a cancelled result then means done.
    finishing: bool,
    /// A stop was asked for.
    stopping: bool,
    /// Service mode: the open-ended action was confirmed started.
    started: bool,
}

struct Link {
    config: RosbridgeConfig,
    requests: mpsc::UnboundedReceiver<Request>,
    events: mpsc::UnboundedSender<RobotEvent>,
    state: Arc<Mutex<ConnectionState>>,
    inflight: Option<Inflight>,
    /// The goal whose outcome a lost link hid: the robot may still be carrying it out.
    lost: Option<Inflight>,
    /// A stop asked while the link was down: delivered, and only then acknowledged,
    /// once the link is back.
    stop_owed: bool,
}

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Why a session ended.
enum Ended {
    /// The handle was dropped: stop for good.
    Closed,
    /// The link failed; reconnect.
    Lost(String),
}

impl Link {
    fn set_state(&self, state: ConnectionState) {
        if let Ok(mut s) = self.state.lock() {
            *s = state.clone();
        }
        let _ = self.events.send(RobotEvent::Connection(state));
    }

    fn emit(&self, event: RobotEvent) {
        let _ = self.events.send(event);
    }

    async fn run(mut self) {
        let mut attempt: u32 = 1;
        loop {
            self.set_state(ConnectionState::Connecting { attempt });
            let connecting = tokio_tungstenite::connect_async(self.config.url.as_str());
            let reason = match tokio::time::timeout(self.config.connect_timeout, connecting).await {
                Ok(Ok((socket, _))) => {
                    attempt = 1;
                    self.set_state(ConnectionState::Connected);
                    match self.session(socket).await {
                        Ended::Closed => return,
                        Ended::Lost(reason) => reason,
                    }
                }
                Ok(Err(err)) => format!("cannot connect to {}: {err}", self.config.url),
                Err(_) => format!("cannot connect to {}: timed out", self.config.url),
            };
            self.lose_inflight(&reason);
            self.set_state(ConnectionState::Disconnected { reason });
            let delay = self
                .config
                .backoff_initial
                .saturating_mul(1 << (attempt - 1).min(16))
                .min(self.config.backoff_max);
            // Requests that arrive while the link is down are refused, not queued: an
            // action the robot never received must not run later by surprise.
            let sleep = tokio::time::sleep(delay);
            tokio::pin!(sleep);
            loop {
                tokio::select! {
                    _ = &mut sleep => break,
                    request = self.requests.recv() => match request {
                        None => return,
                        Some(request) => self.refuse(request),
                    },
                }
            }
            attempt = attempt.saturating_add(1);
        }
    }

    fn refuse(&mut self, request: Request) {
        match request {
            Request::Execute { id, action } => self.emit(RobotEvent::Failed {
                id,
                reason: format!("{action} was not sent: the robot is not connected"),
            }),
            Request::Finish { id } => self.emit(RobotEvent::Failed {
                id,
                reason: "cannot finish the action: the robot is not connected".into(),
            }),
            // With no goal of ours on the robot, nothing of ours moves: that is
            // acknowledged at once. A goal whose outcome the lost link hid may still
            // run: the stop is owed until it reaches the robot, and the console keeps
            // showing that it is on its way.
            Request::Stop if self.lost.is_none() => self.emit(RobotEvent::Stopped { id: None }),
            Request::Stop => self.stop_owed = true,
        }
    }

    /// What a stop owed from a link outage sends now that the link is back: the end of
    /// the goal whose outcome was lost, if any.
    fn owed_stop_messages(&mut self) -> Vec<Value> {
        if !self.stop_owed {
            return Vec::new();
        }
        match self.lost.take() {
            Some(lost) => vec![self.end_message(&lost.wire_id, "stop")],
            None => match &self.config.command {
                CommandChannel::Topic { command_topic, .. } => vec![json!({
                    "op": "publish", "topic": command_topic,
                    "msg": {"data": json!({"command": "stop"}).to_string()},
                })],
                _ => Vec::new(),
            },
        }
    }

    fn lose_inflight(&mut self, reason: &str) {
        if let Some(inflight) = self.inflight.take() {
            self.lost = Some(inflight.clone());
            self.emit(RobotEvent::Failed {
                id: inflight.id,
                reason: format!("the connection was lost before the robot confirmed the action ({reason}); its outcome is unknown"),
            });
        }
    }

    async fn session(&mut self, mut socket: Socket) -> Ended {
        let mut opening = self.setup_messages();
        opening.extend(self.owed_stop_messages());
        for message in opening {
            if let Err(err) = socket.send(Message::text(message.to_string())).await {
                return Ended::Lost(format!("sending to {}: {err}", self.config.url));
            }
        }
        // The owed stop reached the robot: that is its acknowledgement.
        if std::mem::take(&mut self.stop_owed) {
            self.emit(RobotEvent::Stopped { id: None });
        }
        loop {
            tokio::select! {
                request = self.requests.recv() => {
                    let Some(request) = request else {
                        let _ = socket.close(None).await;
                        return Ended::Closed;
                    };
                    for message in self.request_messages(request) {
                        if let Err(err) = socket.send(Message::text(message.to_string())).await {
                            return Ended::Lost(format!("sending to {}: {err}", self.config.url));
                        }
                    }
                }
                incoming = socket.next() => match incoming {
                    None => return Ended::Lost("the server closed the connection".into()),
                    Some(Err(err)) => return Ended::Lost(format!("reading from {}: {err}", self.config.url)),
                    Some(Ok(Message::Text(text))) => self.dispatch(text.as_str()),
                    Some(Ok(Message::Close(_))) => return Ended::Lost("the server closed the connection".into()),
                    Some(Ok(_)) => {}
                },
            }
        }
    }

    /// Subscriptions and advertisements sent on every (re)connection.
    fn setup_messages(&self) -> Vec<Value> {
        let mut out: Vec<Value> = self
            .config
            .views
            .iter()
            .map(|view| {
                json!({
                    "op": "subscribe",
                    "id": format!("souschef-view-{}", view.name),
                    "topic": view.topic,
                    "type": "sensor_msgs/msg/CompressedImage",
                    "throttle_rate": self.config.throttle.as_millis() as u64,
                    "queue_length": 1,
                })
            })
            .collect();
        if let CommandChannel::Topic {
            command_topic,
            status_topic,
        } = &self.config.command
        {
            out.push(
                json!({"op": "advertise", "topic": command_topic, "type": "std_msgs/msg/String"}),
            );
            out.push(json!({"op": "subscribe", "id": "souschef-status", "topic": status_topic, "type": "std_msgs/msg/String"}));
        }
        out
    }

    fn request_messages(&mut self, request: Request) -> Vec<Value> {
        match request {
            Request::Execute { id, action } => {
                // A new goal supersedes the one a lost link hid.
                self.lost = None;
                if let Some(busy) = &self.inflight {
                    self.emit(RobotEvent::Failed {
                        id,
                        reason: format!(
                            "{action} was not sent: action {} is still running",
                            busy.id
                        ),
                    });
                    return Vec::new();
                }
                let open_ended = action.completion() == Completion::ByExecutor;
                let wire_id = format!("souschef-{id}");
                self.inflight = Some(Inflight {
                    id,
                    wire_id: wire_id.clone(),
                    open_ended,
                    finishing: false,
                    stopping: false,
                    started: false,
                });
                let goal = json!({"action": action.name, "arguments": action.args, "open_ended": open_ended});
                vec![match &self.config.command {
                    CommandChannel::Action { name, action_type } => json!({
                        "op": "send_action_goal", "id": wire_id, "action": name,
                        "action_type": action_type, "args": goal, "feedback": true,
                    }),
                    CommandChannel::Service { name } => json!({
                        "op": "call_service", "id": wire_id, "service": name, "args": goal,
                    }),
                    CommandChannel::Topic { command_topic, .. } => {
                        let mut command = goal;
                        command["id"] = json!(wire_id);
                        json!({"op": "publish", "topic": command_topic, "msg": {"data": command.to_string()}})
                    }
                }]
            }
            Request::Finish { id } => {
                let Some(inflight) = self.inflight.as_mut().filter(|f| f.id == id) else {
                    self.emit(RobotEvent::Failed {
                        id,
                        reason: "no such action is running on the robot".into(),
                    });
                    return Vec::new();
                };
                inflight.finishing = true;
                let wire_id = inflight.wire_id.clone();
                vec![self.end_message(&wire_id, "finish")]
            }
            Request::Stop => {
                // A goal whose outcome a lost link hid may still run: end it too.
                if let Some(lost) = self.lost.take()
                    && self.inflight.is_none()
                {
                    self.emit(RobotEvent::Stopped { id: None });
                    return vec![self.end_message(&lost.wire_id, "stop")];
                }
                let Some(inflight) = self.inflight.as_mut() else {
                    self.emit(RobotEvent::Stopped { id: None });
                    return match &self.config.command {
                        CommandChannel::Topic { command_topic, .. } => vec![json!({
                            "op": "publish", "topic": command_topic,
                            "msg": {"data": json!({"command": "stop"}).to_string()},
                        })],
                        _ => Vec::new(),
                    };
                };
                inflight.stopping = true;
                let wire_id = inflight.wire_id.clone();
                vec![self.end_message(&wire_id, "stop")]
            }
        }
    }

    /// The message that ends the goal in flight (`finish` or `stop`).
    fn end_message(&self, wire_id: &str, what: &str) -> Value {
        match &self.config.command {
            CommandChannel::Action { name, .. } => {
                json!({"op": "cancel_action_goal", "id": wire_id, "action": name})
            }
            CommandChannel::Service { name } => json!({
                "op": "call_service", "id": format!("{wire_id}-{what}"), "service": name,
                "args": {"action": what, "arguments": [wire_id], "open_ended": false},
            }),
            CommandChannel::Topic { command_topic, .. } => json!({
                "op": "publish", "topic": command_topic,
                "msg": {"data": json!({"command": what, "id": wire_id}).to_string()},
            }),
        }
    }

    fn dispatch(&mut self, text: &str) {
        // A peer's message that is not JSON is ignored: rosbridge answers nothing to
        // what it cannot read either.
        let Ok(message) = serde_json::from_str::<Value>(text) else {
            return;
        };
        match message.get("op").and_then(Value::as_str) {
            Some("publish") => self.on_publish(&message),
            Some("action_feedback") => self.on_feedback(&message),
            Some("action_result") => self.on_action_result(&message),
            Some("service_response") => self.on_service_response(&message),
            _ => {}
        }
    }

    fn matching(&self, message: &Value) -> Option<Inflight> {
        let wire_id = message.get("id").and_then(Value::as_str)?;
        self.inflight.clone().filter(|f| f.wire_id == wire_id)
    }

    fn on_publish(&mut self, message: &Value) {
        let Some(topic) = message.get("topic").and_then(Value::as_str) else {
            return;
        };
        let msg = message.get("msg").cloned().unwrap_or(Value::Null);
        if let Some(view) = self.config.views.iter().find(|v| v.topic == topic) {
            if let Some(frame) = decode_compressed_image(&view.name, &msg) {
                self.emit(RobotEvent::Frame(frame));
            }
            return;
        }
        if let CommandChannel::Topic { status_topic, .. } = &self.config.command
            && status_topic == topic
        {
            let Some(status) = msg
                .get("data")
                .and_then(Value::as_str)
                .and_then(|d| serde_json::from_str::<Value>(d).ok())
            else {
                return;
            };
            self.on_status(&status);
        }
    }

    fn on_status(&mut self, status: &Value) {
        let what = status.get("status").and_then(Value::as_str).unwrap_or("");
        let note = status
            .get("message")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        if what == "stopped" && status.get("id").is_none() {
            let id = self.inflight.take().map(|f| f.id);
            self.emit(RobotEvent::Stopped { id });
            return;
        }
        let Some(inflight) = self.matching(status) else {
            return;
        };
        match what {
            "progress" => self.emit(RobotEvent::Progress {
                id: inflight.id,
                fraction: status
                    .get("progress")
                    .and_then(Value::as_f64)
                    .map(|p| p.clamp(0.0, 1.0) as f32),
                note,
            }),
            "done" => self.conclude(&inflight, true, note),
            "failed" => self.conclude(&inflight, false, note),
            "stopped" => {
                self.inflight = None;
                self.emit(RobotEvent::Stopped {
                    id: Some(inflight.id),
                });
            }
            _ => {}
        }
    }

    fn on_feedback(&mut self, message: &Value) {
        let Some(inflight) = self.matching(message) else {
            return;
        };
        let values = message.get("values").cloned().unwrap_or(Value::Null);
        self.emit(RobotEvent::Progress {
            id: inflight.id,
            fraction: values
                .get("progress")
                .and_then(Value::as_f64)
                .map(|p| p.clamp(0.0, 1.0) as f32),
            note: values
                .get("message")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
        });
    }

    fn on_action_result(&mut self, message: &Value) {
        let Some(inflight) = self.matching(message) else {
            return;
        };
        let status = message.get("status").and_then(Value::as_i64).unwrap_or(0);
        let ok = message
            .get("result")
            .and_then(Value::as_bool)
            .unwrap_or(false);
        let values = message.get("values").cloned().unwrap_or(Value::Null);
        let note = match &values {
            Value::String(s) => s.clone(),
            other => other
                .get("message")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
        };
        // GoalStatus: 4 succeeded, 5 canceled, 6 aborted.
        match status {
            4 if ok => self.conclude(&inflight, true, note),
            5 if inflight.stopping => {
                self.inflight = None;
                self.emit(RobotEvent::Stopped {
                    id: Some(inflight.id),
                });
            }
            5 if inflight.finishing => self.conclude(&inflight, true, note),
            5 => self.conclude(
                &inflight,
                false,
                with_default(note, "the robot cancelled the action"),
            ),
            6 => self.conclude(
                &inflight,
                false,
                with_default(note, "the robot aborted the action"),
            ),
            other => self.conclude(
                &inflight,
                false,
                with_default(note, &format!("the action ended with status {other}")),
            ),
        }
    }

    fn on_service_response(&mut self, message: &Value) {
        let Some(wire_id) = message.get("id").and_then(Value::as_str) else {
            return;
        };
        let Some(inflight) = self.inflight.clone() else {
            return;
        };
        let ok = message
            .get("result")
            .and_then(Value::as_bool)
            .unwrap_or(false);
        let values = message.get("values").cloned().unwrap_or(Value::Null);
        let success = ok
            && values
                .get("success")
                .and_then(Value::as_bool)
                .unwrap_or(true);
        let note = match &values {
            Value::String(s) => s.clone(),
            other => other
                .get("message")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
        };
        if wire_id == inflight.wire_id {
            if !success {
                self.conclude(
                    &inflight,
                    false,
                    with_default(note, "the robot refused the action"),
                );
            } else if inflight.open_ended {
                if let Some(f) = self.inflight.as_mut() {
                    f.started = true;
                }
                self.emit(RobotEvent::Progress {
                    id: inflight.id,
                    fraction: None,
                    note: with_default(note, "started"),
                });
            } else {
                self.conclude(&inflight, true, note);
            }
        } else if wire_id == format!("{}-finish", inflight.wire_id) {
            self.conclude(
                &inflight,
                success,
                with_default(note, "the robot could not finish the action"),
            );
        } else if wire_id == format!("{}-stop", inflight.wire_id) {
            self.inflight = None;
            self.emit(RobotEvent::Stopped {
                id: Some(inflight.id),
            });
        }
    }

    fn conclude(&mut self, inflight: &Inflight, done: bool, note: String) {
        self.inflight = None;
        if done {
            self.emit(RobotEvent::Done { id: inflight.id });
        } else {
            self.emit(RobotEvent::Failed {
                id: inflight.id,
                reason: with_default(note, "the robot reported a failure"),
            });
        }
        // The action ended as the stop reached the robot, which then has nothing to
        // cancel and answers nothing more: this outcome is the stop's acknowledgement.
        if inflight.stopping {
            self.emit(RobotEvent::Stopped { id: None });
        }
    }
}

fn with_default(note: String, default: &str) -> String {
    if note.is_empty() {
        default.to_string()
    } else {
        note
    }
}

/// Decodes a `sensor_msgs/CompressedImage` in rosbridge's JSON form (`data` as base64
/// or as a list of bytes); `None` when it is not one.
pub(crate) fn decode_compressed_image(view: &str, msg: &Value) -> Option<CameraFrame> {
    let bytes = match msg.get("data")? {
        Value::String(b64) => base64::engine::general_purpose::STANDARD.decode(b64).ok()?,
        Value::Array(items) => items
            .iter()
            .map(|v| v.as_u64().and_then(|b| u8::try_from(b).ok()))
            .collect::<Option<Vec<u8>>>()?,
        _ => return None,
    };
    let stamp = msg.get("header").and_then(|h| h.get("stamp"));
    let sec = stamp
        .and_then(|s| s.get("sec").or_else(|| s.get("secs")))
        .and_then(Value::as_u64)
        .unwrap_or(0);
    let nanosec = stamp
        .and_then(|s| s.get("nanosec").or_else(|| s.get("nsecs")))
        .and_then(Value::as_u64)
        .unwrap_or(0);
    let format = msg
        .get("format")
        .and_then(Value::as_str)
        .unwrap_or("")
        .to_ascii_lowercase();
    let image = if format.contains("png") || bytes.starts_with(&[0x89, b'P', b'N', b'G']) {
        FrameImage::Png(Arc::new(bytes))
    } else if format.contains("jpeg")
        || format.contains("jpg")
        || bytes.starts_with(&[0xff, 0xd8, 0xff])
        || format.is_empty()
    {
        FrameImage::Jpeg(Arc::new(bytes))
    } else {
        return None;
    };
    Some(CameraFrame {
        view: view.to_string(),
        stamp: Duration::from_secs(sec) + Duration::from_nanos(nanosec.min(999_999_999)),
        image,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_base64_and_list_images_with_stamps() {
        let jpeg = [0xffu8, 0xd8, 0xff, 0xe0, 1, 2];
        let b64 = base64::engine::general_purpose::STANDARD.encode(jpeg);
        let msg = json!({"header": {"stamp": {"sec": 12, "nanosec": 5}, "frame_id": "c"}, "format": "rgb8; jpeg compressed bgr8", "data": b64});
        let frame = decode_compressed_image("pan", &msg).unwrap();
        assert_eq!(frame.stamp, Duration::new(12, 5));
        assert!(matches!(frame.image, FrameImage::Jpeg(ref b) if b.as_slice() == jpeg));
        let png = json!({"format": "png", "data": [137, 80, 78, 71]});
        assert!(matches!(
            decode_compressed_image("pot", &png).unwrap().image,
            FrameImage::Png(_)
        ));
        assert!(decode_compressed_image("pot", &json!({"data": [300]})).is_none());
        assert!(
            decode_compressed_image("pot", &json!({"format": "tiff", "data": "AAAA"})).is_none()
        );
        assert!(decode_compressed_image("pot", &json!({})).is_none());
    }
}
