//! The robot interface and its backends: the simulated kitchen (heat physics, camera
//! renderer) that is the default, and a rosbridge client for real robots; the symbolic
//! world both the executor and the simulator advance; and the ground truth that only a
//! simulator can offer.
//!
//! A [`Robot`] runs one ground action at a time. It is driven by its caller's clock:
//! every call takes `now`, the time since the session started, and [`Robot::poll`]
//! returns what happened since the last poll (progress, done or failed, connection
//! changes, camera frames). The simulator advances its world to `now`, so tests and
//! the headless runner run faster than real time; the rosbridge client drains what its
//! network task received.

pub mod rosbridge;
pub mod sim;
pub mod world;

use std::fmt;
use std::sync::Arc;
use std::time::Duration;

use image::RgbImage;

use crate::pddl::ground::GroundAtom;
pub use crate::recipe::vocabulary::Completion;
use crate::recipe::vocabulary::{ActionKind, Vocabulary};

/// Identifies one action sent to a robot; every event about it carries the same id.
pub(crate) type ActionId = u64;

/// A ground action of the kitchen domain as a robot receives it: name and arguments.
#[derive(Debug, Clone, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct GroundAction {
    /// Action name, lower case (e.g. `turn-on-stove`).
    pub name: String,
    /// Object names bound to its parameters, lower case.
    pub args: Vec<String>,
}

impl GroundAction {
    /// An action from its name and arguments, lower-cased as PDDL names are.
    pub fn new<S: AsRef<str>>(name: &str, args: &[S]) -> Self {
        GroundAction {
            name: name.to_ascii_lowercase(),
            args: args
                .iter()
                .map(|a| a.as_ref().to_ascii_lowercase())
                .collect(),
        }
    }

    /// Parses the IPC plan form `(name arg ...)`; `None` when it is not one.
    pub fn parse(text: &str) -> Option<Self> {
        let form = GroundAtom::parse(text)?;
        Some(GroundAction {
            name: form.predicate,
            args: form.args,
        })
    }

    /// What the kitchen domain says this action is; `None` for a name it lacks.
    pub fn kind(&self) -> Option<&'static ActionKind> {
        Vocabulary::kitchen().kind(&self.name)
    }

    /// How this action ends: the open-ended cooking actions run until the executor
    /// finishes them; every other action (and one the domain lacks) ends itself.
    pub fn completion(&self) -> Completion {
        self.kind().map_or(Completion::ByRobot, |k| k.completion)
    }

    /// The target state of an open-ended cooking action (its state argument).
    pub(crate) fn target_state(&self) -> Option<&str> {
        self.kind()?.target_of(&self.args)
    }

    /// The ingredient an open-ended cooking action works on.
    pub fn ingredient(&self) -> Option<&str> {
        self.kind()?.food_of(&self.args)
    }

    /// The vessel an open-ended cooking action cooks in.
    pub fn vessel(&self) -> Option<&str> {
        self.kind()?.vessel_of(&self.args)
    }
}

impl fmt::Display for GroundAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        write!(f, ")")
    }
}

/// Whether the robot can be talked to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConnectionState {
    /// Commands can be sent and events arrive.
    Connected,
    /// Trying to (re)connect; `attempt` counts from 1.
    Connecting { attempt: u32 },
    /// No connection and none being attempted right now.
    Disconnected { reason: String },
}

impl ConnectionState {
    /// True when commands can be sent.
    pub(crate) fn is_connected(&self) -> bool {
        matches!(self, ConnectionState::Connected)
    }
}

/// The pixels of one camera frame, decoded or as the robot sent them.
#[derive(Debug, Clone)]
pub enum FrameImage {
    /// Decoded RGB pixels.
    Rgb(Arc<RgbImage>),
    /// A rendered picture that the camera sends as JPEG (the simulator's): encoded
    /// once, by the first consumer that reads the bytes.
    Rendered(Arc<RenderedFrame>),
    /// JPEG bytes as received.
    Jpeg(Arc<Vec<u8>>),
    /// PNG bytes as received.
    Png(Arc<Vec<u8>>),
}

/// What a frame holds to be read: compressed bytes to decode, or pixels.
#[derive(Debug, Clone, Copy)]
pub enum FrameContents<'a> {
    /// JPEG or PNG bytes.
    Encoded(&'a [u8]),
    /// Decoded pixels.
    Raw(&'a RgbImage),
}

impl FrameImage {
    /// What the frame holds to be read. A rendered picture is read as the JPEG it is
    /// sent as (encoded on the first call), or as its pixels should it not encode.
    pub fn contents(&self) -> FrameContents<'_> {
        match self {
            FrameImage::Rgb(pixels) => FrameContents::Raw(pixels),
            FrameImage::Jpeg(bytes) | FrameImage::Png(bytes) => FrameContents::Encoded(bytes),
            FrameImage::Rendered(rendered) => match rendered.jpeg() {
                Ok(bytes) => FrameContents::Encoded(bytes),
                Err(_) => FrameContents::Raw(rendered.pixels()),
            },
        }
    }
}

/// A rendered picture as a camera sends it, JPEG at `quality`. A simulated kitchen
/// renders every view at the camera's rate, but the recogniser and the recorder read
/// one watched view: encoding on first read spares the others, which at ten times
/// real time is most of the simulator's work.
#[derive(Debug)]
pub struct RenderedFrame {
    pixels: RgbImage,
    quality: u8,
    jpeg: std::sync::OnceLock<Result<Vec<u8>, String>>,
}

impl RenderedFrame {
    /// A picture to be sent as JPEG at `quality` (1-100).
    pub fn new(pixels: RgbImage, quality: u8) -> Self {
        RenderedFrame {
            pixels,
            quality,
            jpeg: std::sync::OnceLock::new(),
        }
    }

    /// The pixels as rendered, before JPEG's loss.
    pub fn pixels(&self) -> &RgbImage {
        &self.pixels
    }

    /// The JPEG bytes the camera sends, encoded on the first call; the encoder's
    /// error when the picture cannot be encoded.
    pub fn jpeg(&self) -> Result<&[u8], &str> {
        self.jpeg
            .get_or_init(|| encode_jpeg(&self.pixels, self.quality).map_err(|e| e.to_string()))
            .as_ref()
            .map(Vec::as_slice)
            .map_err(String::as_str)
    }
}

/// `image` as JPEG at `quality`.
pub(crate) fn encode_jpeg(image: &RgbImage, quality: u8) -> Result<Vec<u8>, image::ImageError> {
    let mut jpeg = Vec::with_capacity(16 * 1024);
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, quality).encode_image(image)?;
    Ok(jpeg)
}

/// One timestamped frame of a vessel view.
#[derive(Debug, Clone)]
pub struct CameraFrame {
    /// Name of the view (see [`ViewInfo::name`]).
    pub view: String,
    /// Capture time as a ROS stamp: time since the UNIX epoch.
    pub stamp: Duration,
    pub image: FrameImage,
}

/// A pixel rectangle `[x0, x1) x [y0, y1)` in a view's image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PixelRect {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

/// A camera view of one vessel, with the gazing areas that recognition crops.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViewInfo {
    /// Short name, e.g. `pan` or `pot`.
    pub name: String,
    /// The vessel it films (a PDDL object name).
    pub vessel: String,
    /// The topic the frames are recorded under.
    pub topic: String,
    pub width: u32,
    pub height: u32,
    /// Where the food is (the paper's better gazing area), when known.
    pub content: Option<PixelRect>,
    /// The whole vessel, when known.
    pub entire: Option<PixelRect>,
}

/// Something a robot reports.
#[derive(Debug, Clone)]
pub enum RobotEvent {
    /// The action advanced; `fraction` is in [0, 1] when the robot knows it.
    Progress {
        id: ActionId,
        fraction: Option<f32>,
        note: String,
    },
    /// The robot confirmed the action complete.
    Done { id: ActionId },
    /// The action did not complete; the reason is the robot's own words.
    Failed { id: ActionId, reason: String },
    /// A stop was carried out; `id` is the action it cancelled, if one was running.
    Stopped { id: Option<ActionId> },
    /// The connection changed.
    Connection(ConnectionState),
    /// A camera frame.
    Frame(CameraFrame),
}

/// What can go wrong when asking a robot to do something.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("the robot is not connected ({0})")]
    NotConnected(String),
    #[error("action {running} is still running; {requested} cannot start before it ends")]
    Busy {
        running: ActionId,
        requested: ActionId,
    },
    #[error("no action with id {0} is running")]
    NotRunning(ActionId),
    #[error("cannot send {action}: {reason}")]
    Unsupported { action: String, reason: String },
    #[error("robot configuration: {0}")]
    Config(String),
}

/// A food state change as the simulator knows it happened: the ground truth that
/// recognition is judged against.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueChange {
    /// The ingredient that changed (`butter`).
    pub ingredient: String,
    /// The vessel it is in (`frying-pan`).
    pub vessel: String,
    /// The state reached, as labels name it (`melted-butter`).
    pub state: String,
    /// The ROS stamp of the moment it happened.
    pub stamp: Duration,
}

/// A cooking robot: one action at a time, stop at any time, and its camera views.
pub trait Robot: Send {
    /// The camera views this robot films.
    fn views(&self) -> Vec<ViewInfo>;
    /// The current connection state.
    fn connection(&self) -> ConnectionState;
    /// Starts `action` under `id`. Events about it arrive through [`Robot::poll`].
    fn execute(
        &mut self,
        now: Duration,
        id: ActionId,
        action: &GroundAction,
    ) -> Result<(), RobotError>;
    /// Ends the running open-ended action `id` successfully (its target state was
    /// reached); the robot confirms with [`RobotEvent::Done`].
    fn finish(&mut self, now: Duration, id: ActionId) -> Result<(), RobotError>;
    /// Stops at once: cancels the running action and any motion.
    fn stop(&mut self, now: Duration);
    /// What happened up to `now` since the previous poll.
    fn poll(&mut self, now: Duration) -> Vec<RobotEvent>;
    /// The oracle of a simulated kitchen, which knows when the food really changed; a
    /// real robot has none.
    fn ground_truth(&self) -> Option<&dyn GroundTruth> {
        None
    }
}

/// What only a simulator knows: when each food state change really happened, which
/// recognition is judged against and recordings are labelled with.
pub trait GroundTruth {
    /// The true state changes so far.
    fn true_changes(&self) -> Vec<TrueChange>;
    /// The true state changes so far and those still to come within `horizon` if the
    /// kitchen is left as it is now (no further action): a pan whose burner went off
    /// keeps its heat a while, and what cooks in it goes on setting.
    fn true_changes_left_alone(&self, horizon: Duration) -> Vec<TrueChange>;
}

/// A boxed robot is a robot, so drivers can choose the backend at run time.
impl<R: Robot + ?Sized> Robot for Box<R> {
    fn views(&self) -> Vec<ViewInfo> {
        (**self).views()
    }
    fn connection(&self) -> ConnectionState {
        (**self).connection()
    }
    fn execute(
        &mut self,
        now: Duration,
        id: ActionId,
        action: &GroundAction,
    ) -> Result<(), RobotError> {
        (**self).execute(now, id, action)
    }
    fn finish(&mut self, now: Duration, id: ActionId) -> Result<(), RobotError> {
        (**self).finish(now, id)
    }
    fn stop(&mut self, now: Duration) {
        (**self).stop(now)
    }
    fn poll(&mut self, now: Duration) -> Vec<RobotEvent> {
        (**self).poll(now)
    }
    fn ground_truth(&self) -> Option<&dyn GroundTruth> {
        (**self).ground_truth()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_ipc_actions() {
        let action = GroundAction::parse(" (HEAT butter frying-pan melt) ").unwrap();
        assert_eq!(action.name, "heat");
        assert_eq!(action.args, vec!["butter", "frying-pan", "melt"]);
        assert_eq!(action.to_string(), "(heat butter frying-pan melt)");
        assert_eq!(action.completion(), Completion::ByExecutor);
        assert_eq!(action.target_state(), Some("melt"));
        assert_eq!(action.ingredient(), Some("butter"));
        assert!(GroundAction::parse("heat butter").is_none());
        assert!(GroundAction::parse("(a (b))").is_none());
        assert!(GroundAction::parse("()").is_none());
    }

    #[test]
    fn target_states_come_from_the_state_parameter() {
        let stir_fry = GroundAction::new(
            "stir-fry",
            &[
                "broccoli",
                "frying-pan",
                "spatula",
                "twenty-seconds",
                "stove",
                "arm1",
                "arm2",
            ],
        );
        assert_eq!(stir_fry.target_state(), Some("twenty-seconds"));
        let cook = GroundAction::new("cook", &["egg", "cooked-egg"]);
        assert_eq!(cook.target_state(), Some("cooked-egg"));
        let stir = GroundAction::new(
            "stir",
            &["water", "spoon", "pot", "vortexed-water", "stove", "arm1"],
        );
        assert_eq!(stir.target_state(), Some("vortexed-water"));
        let walk = GroundAction::new("move-to", &["stove", "kitchen"]);
        assert_eq!(walk.completion(), Completion::ByRobot);
        assert_eq!(walk.target_state(), None);
    }
}
