//! Writing ROS 2 camera bags.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};

use super::{LABELS_KEY, LABELS_METADATA, LIBRARY_PREFIX, RecordingError};
use crate::session::image::{CompressedFormat, RawEncoding};
use crate::session::labels::Label;
use crate::session::ros2;

/// Chunk compression of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// zstd, what rosbag2 writes.
    #[default]
    Zstd,
    /// lz4 frames: faster to write, larger.
    Lz4,
    /// No compression.
    None,
}

/// How a recording is written.
#[derive(Debug, Clone)]
pub struct RecordingOptions {
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// Uncompressed bytes per chunk; smaller chunks make seeks cheaper.
    pub chunk_size: u64,
}

impl Default for RecordingOptions {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::Zstd,
            chunk_size: 1024 * 1024,
        }
    }
}

/// The QoS profile rosbag2 stores for a topic recorded from a reliable, volatile publisher;
/// `ros2 bag play` needs the key to be present.
const OFFERED_QOS: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  \
deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    \
nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    \
nsec: 4294967295\n  avoid_ros_namespace_conventions: false";

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum MessageKind {
    Compressed,
    Raw,
}

struct OpenChannel {
    id: u16,
    kind: MessageKind,
    sequence: u32,
}

/// Writes a camera timeline to `<path>.partial`, then renames it to `path` in
/// [`finish`](RecordingWriter::finish) once it is complete and synced.
pub struct RecordingWriter {
    path: PathBuf,
    temp_path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    schemas: HashMap<MessageKind, u16>,
    channels: HashMap<String, OpenChannel>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl RecordingWriter {
    /// Starts a recording that will appear at `path` when finished.
    pub fn create(
        path: impl AsRef<Path>,
        options: RecordingOptions,
    ) -> Result<Self, RecordingError> {
        let path = path.as_ref().to_path_buf();
        let temp_path = partial_path(&path);
        let file = File::create(&temp_path).map_err(|source| RecordingError::Io {
            path: temp_path.clone(),
            source,
        })?;
        let compression = match options.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
            ChunkCompression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("{LIBRARY_PREFIX} {}", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .chunk_size(Some(options.chunk_size.max(1024)))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|source| RecordingError::Mcap {
                path: temp_path.clone(),
                context: "writing the header".into(),
                source,
            })?;
        Ok(Self {
            path,
            temp_path,
            writer: Some(writer),
            schemas: HashMap::new(),
            channels: HashMap::new(),
            metadata: BTreeMap::new(),
        })
    }

    /// Final path of the recording.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records a JPEG or PNG frame; its log time is its stamp.
    pub fn write_image(
        &mut self,
        topic: &str,
        stamp_ns: i64,
        frame_id: &str,
        format: CompressedFormat,
        bytes: &[u8],
    ) -> Result<(), RecordingError> {
        let log_time = self.stamp_as_log_time(stamp_ns)?;
        self.write_image_logged(topic, log_time, stamp_ns, frame_id, format, bytes)
    }

    /// Records a JPEG or PNG frame received at `log_time_ns` and taken at `stamp_ns`.
    pub fn write_image_logged(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        stamp_ns: i64,
        frame_id: &str,
        format: CompressedFormat,
        bytes: &[u8],
    ) -> Result<(), RecordingError> {
        let data = ros2::encode_compressed_image(stamp_ns, frame_id, format.as_str(), bytes)
            .map_err(|err| self.invalid(format!("topic `{topic}`: {err}")))?;
        self.write_message(topic, MessageKind::Compressed, log_time_ns, &data)
    }

    /// Records an uncompressed `sensor_msgs/msg/Image` frame; its log time is its stamp.
    #[allow(clippy::too_many_arguments)]
    pub fn write_raw_image(
        &mut self,
        topic: &str,
        stamp_ns: i64,
        frame_id: &str,
        encoding: RawEncoding,
        width: u32,
        height: u32,
        pixels: &[u8],
    ) -> Result<(), RecordingError> {
        let log_time = self.stamp_as_log_time(stamp_ns)?;
        let step = width * encoding.bytes_per_pixel();
        if pixels.len() as u64 != u64::from(step) * u64::from(height) {
            return Err(self.invalid(format!(
                "topic `{topic}`: {width}x{height} {} needs {} bytes, got {}",
                encoding.as_str(),
                u64::from(step) * u64::from(height),
                pixels.len()
            )));
        }
        let message = ros2::RawImageRef {
            header: ros2::Header { stamp_ns, frame_id },
            height,
            width,
            encoding: encoding.as_str(),
            is_bigendian: false,
            step,
            data: pixels,
        };
        let data = ros2::encode_raw_image(&message)
            .map_err(|err| self.invalid(format!("topic `{topic}`: {err}")))?;
        self.write_message(topic, MessageKind::Raw, log_time, &data)
    }

    /// Mirrors these labels into the recording (replacing any set before).
    pub fn set_labels(&mut self, labels: &[Label]) -> Result<(), RecordingError> {
        let json = serde_json::to_string(labels)
            .map_err(|err| self.invalid(format!("cannot serialise labels: {err}")))?;
        self.set_metadata(
            LABELS_METADATA,
            BTreeMap::from([(LABELS_KEY.to_string(), json)]),
        );
        Ok(())
    }

    /// Adds a metadata record, written when the recording is finished (one per name).
    pub fn set_metadata(&mut self, name: &str, values: BTreeMap<String, String>) {
        self.metadata.insert(name.to_string(), values);
    }

    /// Writes the metadata, the summary and the footer, syncs the file and moves it to its
    /// final name. Returns the final path.
    pub fn finish(mut self) -> Result<PathBuf, RecordingError> {
        let Some(mut writer) = self.writer.take() else {
            return Err(self.invalid("the recording was already finished".into()));
        };
        let temp = self.temp_path.clone();
        let mcap_error = |context: &str, source| RecordingError::Mcap {
            path: temp.clone(),
            context: context.to_string(),
            source,
        };
        for (name, metadata) in std::mem::take(&mut self.metadata) {
            writer
                .write_metadata(&Metadata { name, metadata })
                .map_err(|e| mcap_error("writing metadata", e))?;
        }
        writer
            .finish()
            .map_err(|e| mcap_error("writing the summary", e))?;
        let io_error = |source| RecordingError::Io {
            path: temp.clone(),
            source,
        };
        let mut buffered = writer.into_inner();
        buffered.flush().map_err(io_error)?;
        let file = buffered
            .into_inner()
            .map_err(|e| io_error(e.into_error()))?;
        file.sync_all().map_err(io_error)?;
        drop(file);
        std::fs::rename(&self.temp_path, &self.path).map_err(|source| RecordingError::Io {
            path: self.path.clone(),
            source,
        })?;
        crate::session::fs::sync_dir_of(&self.path);
        Ok(self.path.clone())
    }

    fn stamp_as_log_time(&self, stamp_ns: i64) -> Result<u64, RecordingError> {
        u64::try_from(stamp_ns)
            .map_err(|_| self.invalid(format!("stamp {stamp_ns} ns is before 1970")))
    }

    fn invalid(&self, reason: String) -> RecordingError {
        RecordingError::Invalid {
            path: self.temp_path.clone(),
            reason,
        }
    }

    fn write_message(
        &mut self,
        topic: &str,
        kind: MessageKind,
        log_time: u64,
        data: &[u8],
    ) -> Result<(), RecordingError> {
        let channel = self.channel(topic, kind)?;
        let header = MessageHeader {
            channel_id: channel.0,
            sequence: channel.1,
            log_time,
            publish_time: log_time,
        };
        let temp = self.temp_path.clone();
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| RecordingError::Invalid {
                path: temp.clone(),
                reason: "the recording was already finished".into(),
            })?;
        writer
            .write_to_known_channel(&header, data)
            .map_err(|source| RecordingError::Mcap {
                path: temp,
                context: format!("writing a message on `{topic}`"),
                source,
            })
    }

    /// Returns the channel id and next sequence number for a topic, registering it on first use.
    fn channel(&mut self, topic: &str, kind: MessageKind) -> Result<(u16, u32), RecordingError> {
        if let Some(open) = self.channels.get_mut(topic) {
            if open.kind != kind {
                let reason = format!(
                    "topic `{topic}` already carries {} messages",
                    kind_schema(open.kind)
                );
                return Err(self.invalid(reason));
            }
            open.sequence = open.sequence.wrapping_add(1);
            return Ok((open.id, open.sequence));
        }
        let temp = self.temp_path.clone();
        let mcap_error = |source| RecordingError::Mcap {
            path: temp.clone(),
            context: format!("registering topic `{topic}`"),
            source,
        };
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| RecordingError::Invalid {
                path: temp.clone(),
                reason: "the recording was already finished".into(),
            })?;
        let schema_id = match self.schemas.get(&kind) {
            Some(&id) => id,
            None => {
                let text = match kind {
                    MessageKind::Compressed => ros2::compressed_image_schema(),
                    MessageKind::Raw => ros2::raw_image_schema(),
                };
                let id = writer
                    .add_schema(kind_schema(kind), "ros2msg", text.as_bytes())
                    .map_err(mcap_error)?;
                self.schemas.insert(kind, id);
                id
            }
        };
        let metadata =
            BTreeMap::from([("offered_qos_profiles".to_string(), OFFERED_QOS.to_string())]);
        let id = writer
            .add_channel(schema_id, topic, "cdr", &metadata)
            .map_err(mcap_error)?;
        self.channels.insert(
            topic.to_string(),
            OpenChannel {
                id,
                kind,
                sequence: 0,
            },
        );
        Ok((id, 0))
    }
}

fn kind_schema(kind: MessageKind) -> &'static str {
    match kind {
        MessageKind::Compressed => ros2::COMPRESSED_IMAGE,
        MessageKind::Raw => ros2::RAW_IMAGE,
    }
}

/// Where a recording is written before it is complete.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}
