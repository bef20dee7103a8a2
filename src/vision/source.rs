//! Where timelines come from: MCAP recordings (a file, or a rosbag2 directory holding
//! one), or directories of image files. Also the annotation of a recording (`FILE@SECONDS`
//! on the command line, or the labels stored in the recording) and the gazing areas a
//! recording declares (the simulator writes them into its metadata).

use std::path::{Path, PathBuf};

use super::frame::{Frame, decode_batch_for_area, list_frame_dir};
use super::{CropKind, GazingArea, VisionError};
use crate::session::image::{CompressedFormat, EncodedImage};
use crate::session::recording::RecordingReader;

/// Metadata record in which the simulator describes a timeline.
pub(crate) const SIM_METADATA: &str = "souschef.sim";

/// A recording named on the command line, with an optional annotation.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingArg {
    /// The path as given, without the annotation.
    pub path: PathBuf,
    /// `FILE@SECONDS`: the change time, overriding stored labels.
    pub annotation: Option<f64>,
}

impl RecordingArg {
    /// Parses `PATH` or `PATH@SECONDS`.
    pub fn parse(text: &str) -> Result<Self, VisionError> {
        if let Some((path, secs)) = text.rsplit_once('@')
            && !path.is_empty()
        {
            let t: f64 = secs.parse().map_err(|_| VisionError::Input(format!(
                "`{text}`: the annotation after `@` must be seconds from the start, not `{secs}`"
            )))?;
            if !(t.is_finite() && t >= 0.0) {
                return Err(VisionError::Input(format!(
                    "`{text}`: annotation must be 0 or more seconds"
                )));
            }
            return Ok(RecordingArg {
                path: PathBuf::from(path),
                annotation: Some(t),
            });
        }
        Ok(RecordingArg {
            path: PathBuf::from(text),
            annotation: None,
        })
    }

    /// The name used in tables and probe files: the path as given.
    pub fn name(&self) -> String {
        self.path.display().to_string()
    }
}

/// An opened timeline source.
pub enum Source {
    /// An MCAP recording.
    Mcap {
        /// The MCAP file (inside a rosbag2 directory, when one was given).
        file: PathBuf,
        /// The open reader.
        reader: Box<RecordingReader>,
    },
    /// A directory of image files named by their time.
    Frames {
        /// The directory.
        dir: PathBuf,
    },
}

impl Source {
    /// Opens a recording: an `.mcap` file, a directory holding exactly one `.mcap` file
    /// (a rosbag2 bag), or a directory of frames.
    pub fn open(path: &Path) -> Result<Source, VisionError> {
        if path.is_dir() {
            let mcaps: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(|e| VisionError::io(path, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
                .collect();
            return match mcaps.as_slice() {
                [one] => Self::open_mcap(one),
                [] => Ok(Source::Frames {
                    dir: path.to_path_buf(),
                }),
                _ => Err(VisionError::Input(format!(
                    "{}: a rosbag2 directory must hold exactly one .mcap file, found {}",
                    path.display(),
                    mcaps.len()
                ))),
            };
        }
        Self::open_mcap(path)
    }

    fn open_mcap(file: &Path) -> Result<Source, VisionError> {
        let reader = RecordingReader::open(file).map_err(|e| VisionError::Input(e.to_string()))?;
        Ok(Source::Mcap {
            file: file.to_path_buf(),
            reader: Box::new(reader),
        })
    }

    /// The file whose size and time key the embedding cache.
    pub(crate) fn cache_path(&self) -> &Path {
        match self {
            Source::Mcap { file, .. } => file,
            Source::Frames { dir } => dir,
        }
    }

    /// The camera topic: `wanted`, or the only image topic of the recording.
    pub fn topic(&self, wanted: Option<&str>) -> Result<String, VisionError> {
        match self {
            Source::Frames { .. } => Ok(wanted.unwrap_or("frames").to_string()),
            Source::Mcap { reader, file } => {
                let images: Vec<String> = reader
                    .topics()
                    .into_iter()
                    .filter(|t| t.is_image)
                    .map(|t| t.name)
                    .collect();
                match wanted {
                    Some(w) if images.iter().any(|t| t == w) => Ok(w.to_string()),
                    Some(w) => Err(VisionError::Input(format!(
                        "{}: no image topic `{w}`; image topics: {}",
                        file.display(),
                        images.join(", ")
                    ))),
                    None => match images.as_slice() {
                        [one] => Ok(one.clone()),
                        _ => Err(VisionError::Input(format!(
                            "{}: {} image topics ({}); choose one with --topic",
                            file.display(),
                            images.len(),
                            images.join(", ")
                        ))),
                    },
                }
            }
        }
    }

    /// The annotated change time of `state` (seconds from the start) stored in the
    /// recording's labels, if any.
    pub fn stored_annotation(&self, state: &str, topic: &str) -> Result<Option<f64>, VisionError> {
        let Source::Mcap { reader, .. } = self else {
            return Ok(None);
        };
        let labels = reader
            .labels()
            .map_err(|e| VisionError::Input(e.to_string()))?;
        Ok(labels
            .iter()
            .find(|l| l.state == state && (l.topic == topic || l.topic.is_empty()))
            .map(|l| l.at_s))
    }

    /// The states labelled in the recording.
    pub(crate) fn labelled_states(&self) -> Vec<String> {
        match self {
            Source::Mcap { reader, .. } => reader
                .labels()
                .map(|ls| ls.into_iter().map(|l| l.state).collect())
                .unwrap_or_default(),
            Source::Frames { .. } => Vec::new(),
        }
    }

    /// The gazing area of `kind` that the recording declares (the simulator's metadata).
    pub fn declared_gaze(&self, kind: CropKind) -> Option<GazingArea> {
        let Source::Mcap { reader, .. } = self else {
            return None;
        };
        let key = format!("gaze_{kind}");
        reader
            .metadata()
            .iter()
            .rev()
            .filter(|m| m.name == SIM_METADATA)
            .find_map(|m| m.metadata.get(&key))
            .and_then(|text| GazingArea::parse_rect(kind, text).ok())
    }

    /// The vessel the recording films, as the simulator's metadata names it.
    pub(crate) fn declared_vessel(&self) -> Option<String> {
        let Source::Mcap { reader, .. } = self else {
            return None;
        };
        reader
            .metadata()
            .iter()
            .rev()
            .filter(|m| m.name == SIM_METADATA)
            .find_map(|m| m.metadata.get("vessel").cloned())
    }

    /// Number of frames of `topic` (for progress bars).
    pub fn frame_count(&self, topic: &str) -> Result<usize, VisionError> {
        match self {
            Source::Mcap { reader, .. } => reader
                .frame_times(topic)
                .map(|t| t.len())
                .map_err(|e| VisionError::Input(e.to_string())),
            Source::Frames { dir } => Ok(list_frame_dir(dir)?.len()),
        }
    }

    /// Calls `each` with every decoded frame of `topic` in time order, with the gazing
    /// area in the decoded frame's pixels; times are seconds from the recording's first
    /// message. JPEG frames are decoded for `area` and an encoder needing crops of
    /// `need` pixels as the live recogniser decodes them
    /// ([`super::frame::decode_for_area`]), so that a probe is trained on what it will
    /// see. A frame that cannot be read is an error that names it.
    pub(crate) fn for_each_frame(
        &self,
        topic: &str,
        area: Option<&GazingArea>,
        need: Option<u32>,
        each: &mut dyn FnMut(Frame, Option<GazingArea>) -> Result<(), VisionError>,
    ) -> Result<(), VisionError> {
        let mut pending = PendingFrames::new(area, need);
        match self {
            Source::Frames { dir } => {
                for (time, path) in list_frame_dir(dir)? {
                    let bytes = std::fs::read(&path).map_err(|e| VisionError::io(&path, e))?;
                    pending.push(time, bytes, path.display().to_string(), each)?;
                }
                pending.flush(each)
            }
            Source::Mcap { reader, file } => {
                let start = reader.start_ns().unwrap_or(0);
                let frames = reader
                    .frames(topic, ..)
                    .map_err(|e| VisionError::Input(e.to_string()))?;
                for (index, message) in frames.enumerate() {
                    let message = message.map_err(|e| VisionError::Input(e.to_string()))?;
                    let time = message.log_time_ns.saturating_sub(start) as f64 / 1e9;
                    let what = format!("{} frame {index}", file.display());
                    match message.image {
                        EncodedImage::Compressed {
                            format: CompressedFormat::Jpeg,
                            data,
                        } => {
                            pending.push(time, data, what, each)?;
                        }
                        other => {
                            // Frames reach `each` in time order: the JPEGs before this
                            // one first.
                            pending.flush(each)?;
                            let image = other
                                .decode()
                                .map_err(|e| VisionError::Input(format!("{what}: {e}")))?;
                            each(Frame { time, image }, area.cloned())?;
                        }
                    }
                }
                pending.flush(each)
            }
        }
    }
}

/// Frames read from a source but not decoded yet: they are decoded a batch at a time,
/// on all cores ([`decode_batch_for_area`]), and handed on in order.
struct PendingFrames<'a> {
    area: Option<&'a GazingArea>,
    need: Option<u32>,
    times: Vec<f64>,
    jobs: Vec<(Vec<u8>, String)>,
}

impl<'a> PendingFrames<'a> {
    /// Frames decoded together: enough to keep two to four cores busy, few enough that
    /// their pixels stay small.
    const BATCH: usize = 16;

    fn new(area: Option<&'a GazingArea>, need: Option<u32>) -> Self {
        PendingFrames {
            area,
            need,
            times: Vec::with_capacity(Self::BATCH),
            jobs: Vec::with_capacity(Self::BATCH),
        }
    }

    /// Adds a frame, and hands the batch on once it is full.
    fn push(
        &mut self,
        time: f64,
        bytes: Vec<u8>,
        what: String,
        each: &mut dyn FnMut(Frame, Option<GazingArea>) -> Result<(), VisionError>,
    ) -> Result<(), VisionError> {
        self.times.push(time);
        self.jobs.push((bytes, what));
        if self.jobs.len() >= Self::BATCH {
            self.flush(each)?;
        }
        Ok(())
    }

    /// Decodes the frames held and hands them on.
    fn flush(
        &mut self,
        each: &mut dyn FnMut(Frame, Option<GazingArea>) -> Result<(), VisionError>,
    ) -> Result<(), VisionError> {
        let decoded = decode_batch_for_area(&self.jobs, self.area, self.need)?;
        self.jobs.clear();
        for (time, frame) in self.times.drain(..).zip(decoded) {
            let image = frame.image;
            each(Frame { time, image }, frame.area)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recording_arguments_take_an_optional_annotation() {
        let a = RecordingArg::parse("runs/a.mcap@12.5").unwrap();
        assert_eq!(a.path, PathBuf::from("runs/a.mcap"));
        assert_eq!(a.annotation, Some(12.5));
        let b = RecordingArg::parse("b.mcap").unwrap();
        assert_eq!(b.annotation, None);
        assert!(RecordingArg::parse("c.mcap@soon").is_err());
        assert!(RecordingArg::parse("c.mcap@-1").is_err());
    }
}
