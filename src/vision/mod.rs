//! Food state recognition: frames and gazing-area crops, image encoders (CLIP through
//! ONNX Runtime, and a built-in feature extractor), the embedding cache, the
//! logistic-regression probe, the streaming change detector and its evaluation.
//!
//! The pipeline is `Frame -> GazingArea::view -> Encoder::encode -> Probe::probability
//! -> Detector::push`. Nothing here knows the recording file format: a frame is a
//! timestamp and an RGB image, so the same code runs on MCAP recordings, directories of
//! image files and the simulator's in-memory frames.

pub mod bench;
pub mod cache;
pub mod dataset;
pub mod detector;
pub mod embed;
pub mod encoder;
pub mod eval;
pub mod familiarity;

pub mod fetch;
pub mod frame;
pub mod gaze;
pub mod live;
pub mod lookback;
pub mod probe;
pub mod probe_check;
pub mod source;
pub mod training;

pub use dataset::{LabelledTimeline, TrainingSet};
pub use detector::{DecisionRule, Detection, Detector, DetectorConfig};
pub use encoder::{Encoder, EncoderSpec};
pub use frame::Frame;
pub use gaze::{CropKind, CropView, GazingArea};
pub use live::{LiveOptions, LiveRecogniser, ProbeIndex, Reading, TrainedProbe, trained_probes};
pub use probe::{Probe, ProbeOptions};

use std::path::PathBuf;

/// Everything that can go wrong while recognising food states.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// An image could not be decoded.
    #[error("cannot decode image {what}: {source}")]
    Decode {
        /// Which image (file or frame index).
        what: String,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// A gazing area does not fit the frame or is malformed.
    #[error("gazing area {area}: {reason}")]
    Gaze {
        /// The gazing area as written.
        area: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An encoder specification (`builtin`, `clip:PATH`) is not understood.
    #[error("encoder `{spec}`: {reason}")]
    EncoderSpec {
        /// The specification as given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No ONNX Runtime shared library is named anywhere.
    #[error(
        "the clip encoder needs ONNX Runtime, and none is given: {}",
        runtime_advice(*.min_minor)
    )]
    NoRuntimeLibrary {
        /// The lowest minor version of ONNX Runtime that works.
        min_minor: u32,
    },
    /// ONNX Runtime's shared library could not be loaded.
    #[error("cannot load ONNX Runtime from `{path}`: {reason}. {}", runtime_advice(*.min_minor))]
    RuntimeLibrary {
        /// The path that was tried.
        path: String,
        /// Why loading failed.
        reason: String,
        /// The lowest minor version of ONNX Runtime that works.
        min_minor: u32,
    },
    /// The ONNX model does not look like an image encoder.
    #[error("model {path}: {reason}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// ONNX Runtime failed while running or loading a model.
    #[error("onnxruntime: {0}")]
    Runtime(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A probe or cache file is malformed.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Training data cannot produce a probe (for example only one class).
    #[error("training data: {0}")]
    Training(String),
    /// Embeddings of different sizes or from different encoders were mixed.
    #[error("embedding mismatch: {0}")]
    Mismatch(String),
    /// A model download failed.
    #[error("download {url}: {reason}")]
    Download {
        /// The address.
        url: String,
        /// What went wrong.
        reason: String,
    },
    /// A state cannot be recognised live (no probe, no view, no gazing area).
    #[error("no recogniser for `{state}`: {reason}")]
    NoRecogniser {
        /// The state asked for.
        state: String,
        /// Why there is none.
        reason: String,
    },
    /// An input that cannot be used: a recording, an annotation, an option or a
    /// detector setting; the text names it and says why.
    #[error("{0}")]
    Input(String),
}

impl From<crate::session::directory::EncoderSpecError> for VisionError {
    fn from(err: crate::session::directory::EncoderSpecError) -> Self {
        VisionError::EncoderSpec {
            spec: err.spec,
            reason: err.reason,
        }
    }
}

/// Where to name ONNX Runtime's library, for the errors that lack one.
fn runtime_advice(min_minor: u32) -> String {
    format!(
        "Set ORT_DYLIB_PATH to the full path of libonnxruntime.so (version 1.{min_minor} or newer; the PyPI `onnxruntime` wheel ships it under onnxruntime/capi/) or set `onnxruntime = \"PATH\"` under [vision] in the souschef config file"
    )
}

impl VisionError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        VisionError::Io {
            path: path.into(),
            source,
        }
    }
}
