//! Reading ROS 2 camera bags, intact or damaged.
//!
//! Opening reads the summary section (schemas, channels, chunk indexes) and each chunk's
//! message indexes, which give every topic's timeline without decompressing anything.
//! When the summary is missing or damaged, the file is walked record by record instead,
//! up to the first damage. Chunks are read on demand with positioned reads and kept in a
//! small cache, so scrubbing back and forth costs one decompression per chunk.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap, HashMap, VecDeque};
use std::fs::File;
use std::ops::{Bound, RangeBounds};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use mcap::records::{self};

use super::{LABELS_KEY, LABELS_METADATA, LIBRARY_PREFIX, RecordingError, RecordingWarning};
use crate::session::image::{CompressedFormat, EncodedImage, ImageMessage, RawEncoding};
use crate::session::labels::Label;
use crate::session::{foxglove, ros2};

mod chunks;
mod index;

pub(crate) use chunks::RawCopy;
use chunks::{read_chunk, read_chunk_unchecked, record_name, split_record};

const MAGIC: &[u8] = mcap::MAGIC;
const RECORD_PREFIX: u64 = 9;
const FOOTER_BODY: u64 = 20;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const CACHED_CHUNKS: usize = 4;

/// One schema as stored.
#[derive(Debug, Clone)]
struct SchemaInfo {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// One channel as stored.
#[derive(Debug, Clone)]
struct ChannelInfo {
    topic: String,
    schema_id: u16,
    message_encoding: String,
    metadata: BTreeMap<String, String>,
}

/// Which image message a channel carries, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ImageSchema {
    Compressed,
    Raw,
    FoxgloveCompressed,
    FoxgloveProtobuf,
    FoxgloveJson,
}

/// A message as read from a chunk.
#[derive(Debug, Clone)]
struct RawMessage {
    channel_id: u16,
    sequence: u32,
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
}

/// Where a run of messages lives: a chunk record, or messages outside chunks kept in memory.
#[derive(Debug, Clone)]
enum BlockSource {
    Chunk { offset: u64, length: u64 },
    Loose(Arc<Vec<RawMessage>>),
}

#[derive(Debug, Clone)]
struct Block {
    source: BlockSource,
}

/// A topic's messages in log-time order: (log time, block index).
#[derive(Debug, Default, Clone)]
struct Timeline {
    entries: Vec<(u64, u32)>,
}

/// Summary of one topic of a recording.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct TopicInfo {
    /// Topic name.
    pub name: String,
    /// Schema name (`sensor_msgs/msg/CompressedImage`, ...), empty when the channel has none.
    pub schema: String,
    /// Schema encoding (`ros2msg`, ...).
    pub schema_encoding: String,
    /// Message encoding (`cdr`, ...).
    pub message_encoding: String,
    /// Number of messages.
    pub message_count: u64,
    /// Log time of the first message (ns), if any.
    pub start_ns: Option<u64>,
    /// Log time of the last message (ns), if any.
    pub end_ns: Option<u64>,
    /// Whether souschef can read this topic's messages as camera frames.
    pub is_image: bool,
}

/// An open recording.
pub struct RecordingReader {
    path: PathBuf,
    file: File,
    file_len: u64,
    library: String,
    profile: String,
    schemas: HashMap<u16, SchemaInfo>,
    channels: BTreeMap<u16, ChannelInfo>,
    blocks: Vec<Block>,
    timelines: HashMap<u16, Timeline>,
    metadata: Vec<records::Metadata>,
    warnings: Vec<RecordingWarning>,
    cache: Mutex<VecDeque<(u32, Arc<Vec<RawMessage>>)>>,
}

impl std::fmt::Debug for RecordingReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingReader")
            .field("path", &self.path)
            .field("channels", &self.channels.len())
            .field("blocks", &self.blocks.len())
            .finish()
    }
}

impl RecordingReader {
    /// Opens a recording. A damaged file opens with [`warnings`](Self::warnings) and
    /// whatever could be read before the damage; only an unreadable or non-MCAP file fails.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordingError> {
        let path = path.as_ref().to_path_buf();
        let io_error = |source| RecordingError::Io {
            path: path.clone(),
            source,
        };
        let file = File::open(&path).map_err(io_error)?;
        let file_len = file.metadata().map_err(io_error)?.len();
        let mut reader = RecordingReader {
            path: path.clone(),
            file,
            file_len,
            library: String::new(),
            profile: String::new(),
            schemas: HashMap::new(),
            channels: BTreeMap::new(),
            blocks: Vec::new(),
            timelines: HashMap::new(),
            metadata: Vec::new(),
            warnings: Vec::new(),
            cache: Mutex::new(VecDeque::new()),
        };
        let mut magic = [0u8; 8];
        if file_len < 8 || reader.file.read_exact_at(&mut magic, 0).is_err() || magic != MAGIC {
            return Err(RecordingError::NotMcap { path });
        }
        reader.read_header();
        match reader.read_summary() {
            Ok(true) => {}
            Ok(false) => reader.scan(),
            Err(warning) => {
                reader.warnings.push(warning);
                reader.reset_index();
                reader.scan();
            }
        }
        for timeline in reader.timelines.values_mut() {
            timeline.entries.sort_by_key(|&(time, block)| (time, block));
        }
        Ok(reader)
    }

    /// Path of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Problems met while opening (truncation, damaged summary, unreadable chunks).
    pub fn warnings(&self) -> &[RecordingWarning] {
        &self.warnings
    }

    /// The `library` field of the header (who wrote the file).
    pub fn library(&self) -> &str {
        &self.library
    }

    /// The `profile` field of the header (`ros2` for ROS 2 bags).
    pub fn profile(&self) -> &str {
        &self.profile
    }

    /// Whether souschef wrote this recording.
    pub fn written_by_souschef(&self) -> bool {
        self.library.starts_with(LIBRARY_PREFIX)
    }

    /// Every topic, in channel order.
    pub fn topics(&self) -> Vec<TopicInfo> {
        let mut by_topic: BTreeMap<&str, TopicInfo> = BTreeMap::new();
        let mut order = Vec::new();
        for (id, channel) in &self.channels {
            let schema = self.schemas.get(&channel.schema_id);
            let timeline = self.timelines.get(id);
            let count = timeline.map_or(0, |t| t.entries.len() as u64);
            let start = timeline.and_then(|t| t.entries.first()).map(|e| e.0);
            let end = timeline.and_then(|t| t.entries.last()).map(|e| e.0);
            let info = by_topic.entry(&channel.topic).or_insert_with(|| {
                order.push(channel.topic.clone());
                TopicInfo {
                    name: channel.topic.clone(),
                    schema: schema.map(|s| s.name.clone()).unwrap_or_default(),
                    schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
                    message_encoding: channel.message_encoding.clone(),
                    message_count: 0,
                    start_ns: None,
                    end_ns: None,
                    is_image: self.image_schema(*id).is_some(),
                }
            });
            info.message_count += count;
            info.start_ns = min_option(info.start_ns, start);
            info.end_ns = info.end_ns.max(end);
        }
        order
            .into_iter()
            .filter_map(|name| by_topic.remove(name.as_str()))
            .collect()
    }

    /// Log time of the first message of any topic (ns).
    pub fn start_ns(&self) -> Option<u64> {
        self.timelines
            .values()
            .filter_map(|t| t.entries.first().map(|e| e.0))
            .min()
    }

    /// Log time of the last message of any topic (ns).
    pub fn end_ns(&self) -> Option<u64> {
        self.timelines
            .values()
            .filter_map(|t| t.entries.last().map(|e| e.0))
            .max()
    }

    /// Total number of messages.
    pub fn message_count(&self) -> u64 {
        self.timelines
            .values()
            .map(|t| t.entries.len() as u64)
            .sum()
    }

    /// Metadata records, in file order.
    pub fn metadata(&self) -> &[records::Metadata] {
        &self.metadata
    }

    /// The labels mirrored into the recording (the last labels record wins); empty when
    /// there are none.
    pub fn labels(&self) -> Result<Vec<Label>, RecordingError> {
        let Some(record) = self
            .metadata
            .iter()
            .rev()
            .find(|m| m.name == LABELS_METADATA)
        else {
            return Ok(Vec::new());
        };
        let Some(json) = record.metadata.get(LABELS_KEY) else {
            return Err(RecordingError::Labels {
                path: self.path.clone(),
                reason: format!("no `{LABELS_KEY}` key"),
            });
        };
        serde_json::from_str(json).map_err(|err| RecordingError::Labels {
            path: self.path.clone(),
            reason: err.to_string(),
        })
    }

    /// Log times (ns) of a topic's messages, in order: the frames a scrubber steps through.
    pub fn frame_times(&self, topic: &str) -> Result<Vec<u64>, RecordingError> {
        Ok(self
            .merged_timeline(topic)?
            .into_iter()
            .map(|e| e.0)
            .collect())
    }

    /// Iterates the frames of an image topic whose log time lies in `window` (ns), in
    /// log-time order. A chunk that cannot be read yields one error and iteration goes on.
    pub fn frames(
        &self,
        topic: &str,
        window: impl RangeBounds<u64>,
    ) -> Result<Frames<'_>, RecordingError> {
        let channels = self.image_channels(topic)?;
        let (start, end) = bounds(window);
        let timeline = self.merged_timeline(topic)?;
        let mut first_time: BTreeMap<u32, u64> = BTreeMap::new();
        let lo = timeline.partition_point(|e| e.0 < start);
        for &(time, block) in timeline[lo..]
            .iter()
            .take_while(|e| end.is_none_or(|end| e.0 < end))
        {
            first_time.entry(block).or_insert(time);
        }
        let mut blocks: Vec<(u64, u32)> = first_time.into_iter().map(|(b, t)| (t, b)).collect();
        blocks.sort_unstable();
        Ok(Frames {
            reader: self,
            topic: topic.to_string(),
            channels,
            start,
            end,
            blocks: blocks.into(),
            pending: BinaryHeap::new(),
            order: 0,
        })
    }

    /// The frame shown at log time `at_ns`: the last one logged at or before it (the first
    /// frame when `at_ns` is earlier). `None` when the topic has no messages.
    pub fn frame_at(
        &self,
        topic: &str,
        at_ns: u64,
    ) -> Result<Option<ImageMessage>, RecordingError> {
        let channels = self.image_channels(topic)?;
        let timeline = self.merged_timeline(topic)?;
        let index = timeline.partition_point(|e| e.0 <= at_ns).saturating_sub(1);
        let Some(&(time, block)) = timeline.get(index) else {
            return Ok(None);
        };
        let messages = self.load_block(block)?;
        let message = messages
            .iter()
            .find(|m| m.log_time == time && channels.contains_key(&m.channel_id))
            .ok_or_else(|| RecordingError::Chunk {
                path: self.path.clone(),
                offset: self.block_offset(block),
                reason: format!("the index lists a message at {time} ns that the chunk lacks"),
            })?;
        self.decode(topic, channels[&message.channel_id], message)
            .map(Some)
    }

    /// Reads every chunk once and reports those that cannot be read (bad CRC, bad
    /// compression), in addition to the warnings found when opening.
    pub fn verify(&self) -> Vec<RecordingWarning> {
        let mut warnings = self.warnings.clone();
        for index in 0..self.blocks.len() as u32 {
            if let Err(err) = self.load_block(index) {
                warnings.push(RecordingWarning {
                    offset: Some(self.block_offset(index)),
                    message: err.to_string(),
                });
            }
        }
        warnings
    }

    /// Visits every message of every channel, block by block, undecoded, with what
    /// describes its channel: what a rewrite copies. Stops at the first unreadable block.
    pub(crate) fn for_each_raw(
        &self,
        mut visit: impl FnMut(RawCopy<'_>) -> Result<(), RecordingError>,
    ) -> Result<(), RecordingError> {
        for block in 0..self.blocks.len() as u32 {
            let messages = self.load_block(block)?;
            for message in messages.iter() {
                let Some(channel) = self.channels.get(&message.channel_id) else {
                    continue;
                };
                let schema = self.schemas.get(&channel.schema_id);
                visit(RawCopy {
                    channel_id: message.channel_id,
                    topic: &channel.topic,
                    schema_name: schema.map_or("", |s| s.name.as_str()),
                    schema_encoding: schema.map_or("", |s| s.encoding.as_str()),
                    schema_data: schema.map_or(&[][..], |s| s.data.as_slice()),
                    message_encoding: &channel.message_encoding,
                    metadata: &channel.metadata,
                    log_time: message.log_time,
                    publish_time: message.publish_time,
                    sequence: message.sequence,
                    data: &message.data,
                })?;
            }
        }
        Ok(())
    }

    fn image_schema(&self, channel_id: u16) -> Option<ImageSchema> {
        let channel = self.channels.get(&channel_id)?;
        let schema = self.schemas.get(&channel.schema_id)?;
        match (schema.name.as_str(), channel.message_encoding.as_str()) {
            (ros2::COMPRESSED_IMAGE | "sensor_msgs/CompressedImage", "cdr") => {
                Some(ImageSchema::Compressed)
            }
            (ros2::RAW_IMAGE | "sensor_msgs/Image", "cdr") => Some(ImageSchema::Raw),
            (ros2::FOXGLOVE_COMPRESSED_IMAGE, "cdr") => Some(ImageSchema::FoxgloveCompressed),
            ("foxglove.CompressedImage", "protobuf") => Some(ImageSchema::FoxgloveProtobuf),
            ("foxglove.CompressedImage", "json") => Some(ImageSchema::FoxgloveJson),
            _ => None,
        }
    }

    fn topic_channels(&self, topic: &str) -> Result<Vec<u16>, RecordingError> {
        let ids: Vec<u16> = self
            .channels
            .iter()
            .filter(|(_, c)| c.topic == topic)
            .map(|(id, _)| *id)
            .collect();
        if ids.is_empty() {
            let known: BTreeSet<&str> = self.channels.values().map(|c| c.topic.as_str()).collect();
            let known = known.into_iter().collect::<Vec<_>>().join(", ");
            return Err(RecordingError::UnknownTopic {
                path: self.path.clone(),
                topic: topic.to_string(),
                known: if known.is_empty() {
                    "none".into()
                } else {
                    known
                },
            });
        }
        Ok(ids)
    }

    fn image_channels(&self, topic: &str) -> Result<HashMap<u16, ImageSchema>, RecordingError> {
        let ids = self.topic_channels(topic)?;
        let mut out = HashMap::new();
        for id in ids {
            match self.image_schema(id) {
                Some(kind) => {
                    out.insert(id, kind);
                }
                None => {
                    let channel = &self.channels[&id];
                    let schema = self.schemas.get(&channel.schema_id);
                    return Err(RecordingError::UnsupportedSchema {
                        path: self.path.clone(),
                        topic: topic.to_string(),
                        schema: schema.map_or("(none)".into(), |s| s.name.clone()),
                        encoding: channel.message_encoding.clone(),
                    });
                }
            }
        }
        Ok(out)
    }

    fn merged_timeline(&self, topic: &str) -> Result<Vec<(u64, u32)>, RecordingError> {
        let ids = self.topic_channels(topic)?;
        let mut entries: Vec<(u64, u32)> = ids
            .iter()
            .filter_map(|id| self.timelines.get(id))
            .flat_map(|t| t.entries.iter().copied())
            .collect();
        if ids.len() > 1 {
            entries.sort_unstable();
        }
        Ok(entries)
    }

    fn decode(
        &self,
        topic: &str,
        kind: ImageSchema,
        message: &RawMessage,
    ) -> Result<ImageMessage, RecordingError> {
        let bad = |reason: String| RecordingError::BadMessage {
            path: self.path.clone(),
            topic: topic.to_string(),
            log_time_ns: message.log_time,
            reason,
        };
        let (header, image) = match kind {
            ImageSchema::Compressed | ImageSchema::FoxgloveCompressed => {
                let decoded = if kind == ImageSchema::Compressed {
                    ros2::decode_compressed_image(&message.data)
                } else {
                    ros2::decode_foxglove_compressed_image(&message.data)
                }
                .map_err(|e| bad(e.to_string()))?;
                let format = CompressedFormat::detect(decoded.format, decoded.data)
                    .ok_or_else(|| bad(format!("unsupported image format `{}`", decoded.format)))?;
                let image = EncodedImage::Compressed {
                    format,
                    data: decoded.data.to_vec(),
                };
                (decoded.header, image)
            }
            ImageSchema::FoxgloveProtobuf | ImageSchema::FoxgloveJson => {
                let decoded = if kind == ImageSchema::FoxgloveProtobuf {
                    foxglove::decode_protobuf(&message.data)
                } else {
                    foxglove::decode_json(&message.data)
                }
                .map_err(|e| bad(e.to_string()))?;
                let format = CompressedFormat::detect(&decoded.format, &decoded.data)
                    .ok_or_else(|| bad(format!("unsupported image format `{}`", decoded.format)))?;
                return Ok(ImageMessage {
                    topic: topic.to_string(),
                    log_time_ns: message.log_time,
                    stamp_ns: decoded.stamp_ns,
                    frame_id: decoded.frame_id,
                    image: EncodedImage::Compressed {
                        format,
                        data: decoded.data,
                    },
                });
            }
            ImageSchema::Raw => {
                let decoded =
                    ros2::decode_raw_image(&message.data).map_err(|e| bad(e.to_string()))?;
                let encoding = RawEncoding::parse(decoded.encoding).ok_or_else(|| {
                    bad(format!(
                        "unsupported pixel encoding `{}` (rgb8, bgr8, rgba8, bgra8, mono8)",
                        decoded.encoding
                    ))
                })?;
                let image = EncodedImage::Raw {
                    encoding,
                    width: decoded.width,
                    height: decoded.height,
                    step: decoded.step,
                    data: decoded.data.to_vec(),
                };
                (decoded.header, image)
            }
        };
        Ok(ImageMessage {
            topic: topic.to_string(),
            log_time_ns: message.log_time,
            stamp_ns: header.stamp_ns,
            frame_id: header.frame_id.to_string(),
            image,
        })
    }

    fn block_offset(&self, block: u32) -> u64 {
        match self.blocks.get(block as usize).map(|b| &b.source) {
            Some(BlockSource::Chunk { offset, .. }) => *offset,
            _ => 0,
        }
    }

    /// The messages of one block in log-time order, from the cache when possible.
    fn load_block(&self, index: u32) -> Result<Arc<Vec<RawMessage>>, RecordingError> {
        let Some(block) = self.blocks.get(index as usize) else {
            return Err(RecordingError::Chunk {
                path: self.path.clone(),
                offset: 0,
                reason: format!("no block {index}"),
            });
        };
        let (offset, length) = match &block.source {
            BlockSource::Loose(messages) => return Ok(messages.clone()),
            BlockSource::Chunk { offset, length } => (*offset, *length),
        };
        if let Ok(cache) = self.cache.lock()
            && let Some((_, messages)) = cache.iter().find(|(i, _)| *i == index)
        {
            return Ok(messages.clone());
        }
        let chunk_error = |reason: String| RecordingError::Chunk {
            path: self.path.clone(),
            offset,
            reason,
        };
        let (op, body) = self.read_record_at(offset, length).map_err(chunk_error)?;
        if op != OP_CHUNK {
            return Err(chunk_error(format!(
                "expected a chunk record, found opcode {op:#04x}"
            )));
        }
        let mut parsed = read_chunk(&body).map_err(|e| chunk_error(e.to_string()))?;
        parsed.messages.sort_by_key(|m| m.log_time);
        let messages = Arc::new(parsed.messages);
        if let Ok(mut cache) = self.cache.lock() {
            if cache.len() >= CACHED_CHUNKS {
                cache.pop_back();
            }
            cache.push_front((index, messages.clone()));
        }
        Ok(messages)
    }

    /// Reads the record at `offset` whose total length (prefix included) is `length`.
    fn read_record_at(&self, offset: u64, length: u64) -> Result<(u8, Vec<u8>), String> {
        if length < RECORD_PREFIX || offset.saturating_add(length) > self.file_len {
            return Err(format!(
                "record of {length} bytes does not fit in the file ({} bytes)",
                self.file_len
            ));
        }
        let mut prefix = [0u8; RECORD_PREFIX as usize];
        self.file
            .read_exact_at(&mut prefix, offset)
            .map_err(|e| e.to_string())?;
        let body_len = u64::from_le_bytes(prefix[1..9].try_into().unwrap_or_default());
        if body_len != length - RECORD_PREFIX {
            return Err(format!(
                "record length {body_len} disagrees with the index ({})",
                length - RECORD_PREFIX
            ));
        }
        let mut body = vec![0u8; body_len as usize];
        self.file
            .read_exact_at(&mut body, offset + RECORD_PREFIX)
            .map_err(|e| e.to_string())?;
        Ok((prefix[0], body))
    }
}

fn min_option(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Turns a range of log times into an inclusive start and an exclusive end.
fn bounds(window: impl RangeBounds<u64>) -> (u64, Option<u64>) {
    let start = match window.start_bound() {
        Bound::Included(&s) => s,
        Bound::Excluded(&s) => s.saturating_add(1),
        Bound::Unbounded => 0,
    };
    let end = match window.end_bound() {
        Bound::Included(&e) => e.checked_add(1),
        Bound::Excluded(&e) => Some(e),
        Bound::Unbounded => None,
    };
    (start, end)
}

struct Pending {
    log_time: u64,
    order: u64,
    block: Arc<Vec<RawMessage>>,
    index: usize,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        (self.log_time, self.order) == (other.log_time, other.order)
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.log_time, self.order).cmp(&(other.log_time, other.order))
    }
}

/// The frames of one topic in a time window, in log-time order; see
/// [`RecordingReader::frames`].
pub struct Frames<'r> {
    reader: &'r RecordingReader,
    topic: String,
    channels: HashMap<u16, ImageSchema>,
    start: u64,
    end: Option<u64>,
    /// Blocks still to load: (first log time of the topic in it, block index).
    blocks: VecDeque<(u64, u32)>,
    pending: BinaryHeap<Reverse<Pending>>,
    order: u64,
}

impl Iterator for Frames<'_> {
    type Item = Result<ImageMessage, RecordingError>;

    fn next(&mut self) -> Option<Self::Item> {
        // Blocks may overlap in time: load every block that could hold a message earlier
        // than the earliest one pending before handing that one out.
        while let Some(&(first, block)) = self.blocks.front() {
            let earliest = self.pending.peek().map(|p| p.0.log_time);
            if earliest.is_some_and(|t| t < first) {
                break;
            }
            self.blocks.pop_front();
            match self.reader.load_block(block) {
                Ok(messages) => {
                    for (index, m) in messages.iter().enumerate() {
                        if self.channels.contains_key(&m.channel_id)
                            && m.log_time >= self.start
                            && self.end.is_none_or(|end| m.log_time < end)
                        {
                            self.order += 1;
                            self.pending.push(Reverse(Pending {
                                log_time: m.log_time,
                                order: self.order,
                                block: messages.clone(),
                                index,
                            }));
                        }
                    }
                }
                Err(err) => return Some(Err(err)),
            }
        }
        let Reverse(next) = self.pending.pop()?;
        let message = &next.block[next.index];
        let kind = self.channels[&message.channel_id];
        Some(self.reader.decode(&self.topic, kind, message))
    }
}
