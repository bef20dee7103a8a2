//! The index of a recording: its summary section when intact, else a walk record by record up to the first damage.

use std::os::unix::fs::FileExt;
use std::sync::Arc;

use mcap::records::{self, Record};

use crate::session::recording::RecordingWarning;

use super::{
    Block, BlockSource, ChannelInfo, FOOTER_BODY, MAGIC, OP_CHUNK, OP_MESSAGE, RECORD_PREFIX,
    RawMessage, RecordingReader, SchemaInfo, read_chunk, read_chunk_unchecked, record_name,
    split_record,
};

impl RecordingReader {
    pub(super) fn warn(&mut self, offset: Option<u64>, message: impl Into<String>) {
        self.warnings.push(RecordingWarning {
            offset,
            message: message.into(),
        });
    }

    pub(super) fn reset_index(&mut self) {
        self.schemas.clear();
        self.channels.clear();
        self.blocks.clear();
        self.timelines.clear();
        self.metadata.clear();
    }

    pub(super) fn read_header(&mut self) {
        let mut prefix = [0u8; RECORD_PREFIX as usize];
        if self.file.read_exact_at(&mut prefix, 8).is_err() || prefix[0] != 0x01 {
            return;
        }
        let len = u64::from_le_bytes(prefix[1..9].try_into().unwrap_or_default());
        if len > 1 << 20 || 8 + RECORD_PREFIX + len > self.file_len {
            return;
        }
        let mut body = vec![0u8; len as usize];
        if self
            .file
            .read_exact_at(&mut body, 8 + RECORD_PREFIX)
            .is_err()
        {
            return;
        }
        if let Ok(Record::Header(header)) = mcap::parse_record(0x01, &body) {
            self.library = header.library;
            self.profile = header.profile;
        }
    }

    /// Reads the index from the summary section. `Ok(false)` when the file has no usable
    /// summary (cut short, or written without one); `Err` when the summary is damaged.
    pub(super) fn read_summary(&mut self) -> Result<bool, RecordingWarning> {
        let tail = 8 + RECORD_PREFIX + FOOTER_BODY;
        if self.file_len < 8 + tail {
            self.warn(
                Some(self.file_len),
                "the file ends before its footer (cut short?); reading it record by record",
            );
            return Ok(false);
        }
        let mut end = vec![0u8; tail as usize];
        let footer_offset = self.file_len - tail;
        if self.file.read_exact_at(&mut end, footer_offset).is_err()
            || &end[tail as usize - 8..] != MAGIC
            || end[0] != 0x02
        {
            self.warn(
                Some(self.file_len),
                "no footer and end magic at the end of the file (cut short while writing?); \
                 reading it record by record up to the damage",
            );
            return Ok(false);
        }
        let footer = match mcap::parse_record(0x02, &end[9..9 + FOOTER_BODY as usize]) {
            Ok(Record::Footer(footer)) => footer,
            _ => return Ok(false),
        };
        if footer.summary_start == 0 {
            return Ok(false);
        }
        let damaged = |message: String| RecordingWarning {
            offset: Some(footer.summary_start),
            message: format!(
                "summary section damaged ({message}); reading the file record by record"
            ),
        };
        if footer.summary_start >= footer_offset {
            return Err(damaged("it starts past the footer".into()));
        }
        let mut summary = vec![0u8; (footer_offset - footer.summary_start) as usize];
        self.file
            .read_exact_at(&mut summary, footer.summary_start)
            .map_err(|e| damaged(e.to_string()))?;
        let mut chunk_indexes = Vec::new();
        let mut metadata_indexes = Vec::new();
        let mut pos = 0usize;
        while pos < summary.len() {
            let (op, body, next) = split_record(&summary, pos).ok_or_else(|| {
                damaged(format!(
                    "a record at byte {} runs past it",
                    footer.summary_start + pos as u64
                ))
            })?;
            match mcap::parse_record(op, body) {
                Ok(Record::Schema { header, data }) => {
                    self.schemas.insert(
                        header.id,
                        SchemaInfo {
                            name: header.name,
                            encoding: header.encoding,
                            data: data.into_owned(),
                        },
                    );
                }
                Ok(Record::Channel(channel)) => {
                    self.channels.insert(
                        channel.id,
                        ChannelInfo {
                            topic: channel.topic,
                            schema_id: channel.schema_id,
                            message_encoding: channel.message_encoding,
                            metadata: channel.metadata,
                        },
                    );
                }
                Ok(Record::ChunkIndex(index)) => chunk_indexes.push(index),
                Ok(Record::MetadataIndex(index)) => metadata_indexes.push(index),
                Ok(_) => {}
                Err(err) => {
                    return Err(damaged(format!(
                        "record at byte {}: {err}",
                        footer.summary_start + pos as u64
                    )));
                }
            }
            pos = next;
        }
        let has_loose_messages = chunk_indexes.is_empty() && self.has_data_records();
        if has_loose_messages {
            return Err(damaged("messages outside chunks are not indexed".into()));
        }
        chunk_indexes.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        for index in &chunk_indexes {
            self.index_chunk(index).map_err(&damaged)?;
        }
        if self
            .timelines
            .keys()
            .any(|id| !self.channels.contains_key(id))
        {
            // The summary does not repeat every channel: the data section has them.
            self.reset_index();
            return Ok(false);
        }
        for index in metadata_indexes {
            match self.read_record_at(index.offset, index.length) {
                Ok((op, body)) => match mcap::parse_record(op, &body) {
                    Ok(Record::Metadata(m)) => self.metadata.push(m),
                    _ => self.warn(
                        Some(index.offset),
                        format!("metadata record `{}` is unreadable", index.name),
                    ),
                },
                Err(err) => self.warn(
                    Some(index.offset),
                    format!("metadata record `{}`: {err}", index.name),
                ),
            }
        }
        Ok(true)
    }

    /// Whether the data section holds anything after the header (used to tell an empty
    /// recording from one whose messages lie outside chunks).
    pub(super) fn has_data_records(&self) -> bool {
        let mut prefix = [0u8; RECORD_PREFIX as usize];
        let mut pos = 8u64;
        while self.file.read_exact_at(&mut prefix, pos).is_ok() {
            match prefix[0] {
                OP_MESSAGE | OP_CHUNK => return true,
                0x0f | 0x02 => return false,
                _ => {}
            }
            let len = u64::from_le_bytes(prefix[1..9].try_into().unwrap_or_default());
            pos = pos.saturating_add(RECORD_PREFIX).saturating_add(len);
        }
        false
    }

    /// Adds one chunk from its index, reading its message indexes for the timelines.
    pub(super) fn index_chunk(&mut self, index: &records::ChunkIndex) -> Result<(), String> {
        let block = self.blocks.len() as u32;
        if index.chunk_start_offset.saturating_add(index.chunk_length) > self.file_len {
            return Err(format!(
                "chunk index points past the end of the file (chunk at byte {})",
                index.chunk_start_offset
            ));
        }
        if index.message_index_offsets.is_empty() && index.uncompressed_size > 0 {
            return Err(format!(
                "chunk at byte {} has no message indexes",
                index.chunk_start_offset
            ));
        }
        self.blocks.push(Block {
            source: BlockSource::Chunk {
                offset: index.chunk_start_offset,
                length: index.chunk_length,
            },
        });
        if index.message_index_length == 0 {
            return Ok(());
        }
        let start = index.chunk_start_offset + index.chunk_length;
        let mut bytes = vec![0u8; index.message_index_length as usize];
        self.file
            .read_exact_at(&mut bytes, start)
            .map_err(|e| format!("message indexes at byte {start}: {e}"))?;
        let mut pos = 0;
        while pos < bytes.len() {
            let (op, body, next) = split_record(&bytes, pos).ok_or_else(|| {
                format!("message index at byte {} is cut short", start + pos as u64)
            })?;
            if let Ok(Record::MessageIndex(mi)) = mcap::parse_record(op, body) {
                let timeline = self.timelines.entry(mi.channel_id).or_default();
                timeline
                    .entries
                    .extend(mi.records.iter().map(|e| (e.log_time, block)));
            }
            pos = next;
        }
        Ok(())
    }

    /// Walks the data section record by record, indexing chunks by decompressing them,
    /// and stops at the first damage with a warning that says where.
    pub(super) fn scan(&mut self) {
        let mut pos = 8u64;
        let mut loose: Vec<RawMessage> = Vec::new();
        loop {
            if pos == self.file_len {
                self.warn(
                    Some(pos),
                    "the file ends without a data-end record (cut short?)",
                );
                break;
            }
            if pos + RECORD_PREFIX > self.file_len {
                self.warn(
                    Some(pos),
                    format!(
                        "the file ends inside a record prefix ({} of 9 bytes); the rest is lost",
                        self.file_len - pos
                    ),
                );
                break;
            }
            let mut prefix = [0u8; RECORD_PREFIX as usize];
            if let Err(err) = self.file.read_exact_at(&mut prefix, pos) {
                self.warn(Some(pos), format!("read failed: {err}"));
                break;
            }
            let op = prefix[0];
            let len = u64::from_le_bytes(prefix[1..9].try_into().unwrap_or_default());
            let available = self.file_len - pos - RECORD_PREFIX;
            if len > available {
                self.warn(
                    Some(pos),
                    format!(
                        "the file ends inside {} record of {len} bytes ({available} present); \
                         everything from here on is lost",
                        record_name(op)
                    ),
                );
                break;
            }
            let mut body = vec![0u8; len as usize];
            if let Err(err) = self.file.read_exact_at(&mut body, pos + RECORD_PREFIX) {
                self.warn(Some(pos), format!("read failed: {err}"));
                break;
            }
            if op != OP_MESSAGE && !loose.is_empty() {
                self.push_loose(std::mem::take(&mut loose));
            }
            match op {
                OP_CHUNK => match read_chunk(&body) {
                    Ok(chunk) => {
                        for (id, schema) in chunk.schemas {
                            self.schemas.entry(id).or_insert(schema);
                        }
                        for (id, channel) in chunk.channels {
                            self.channels.entry(id).or_insert(channel);
                        }
                        let block = self.blocks.len() as u32;
                        self.blocks.push(Block {
                            source: BlockSource::Chunk {
                                offset: pos,
                                length: len + RECORD_PREFIX,
                            },
                        });
                        for m in &chunk.messages {
                            let timeline = self.timelines.entry(m.channel_id).or_default();
                            timeline.entries.push((m.log_time, block));
                        }
                    }
                    Err(reason) => {
                        // Keep the chunk's schema and channel records when only its CRC
                        // is wrong: later chunks refer to them.
                        if let Ok(salvaged) = read_chunk_unchecked(&body) {
                            for (id, schema) in salvaged.schemas {
                                self.schemas.entry(id).or_insert(schema);
                            }
                            for (id, channel) in salvaged.channels {
                                self.channels.entry(id).or_insert(channel);
                            }
                        }
                        self.warn(
                            Some(pos),
                            format!("chunk skipped, its messages are lost: {reason}"),
                        );
                    }
                },
                0x0f | 0x02 => break,
                _ => match mcap::parse_record(op, &body) {
                    Ok(Record::Message { header, data }) => loose.push(RawMessage {
                        channel_id: header.channel_id,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: data.into_owned(),
                    }),
                    Ok(Record::Schema { header, data }) => {
                        self.schemas.entry(header.id).or_insert(SchemaInfo {
                            name: header.name,
                            encoding: header.encoding,
                            data: data.into_owned(),
                        });
                    }
                    Ok(Record::Channel(c)) => {
                        self.channels.entry(c.id).or_insert(ChannelInfo {
                            topic: c.topic,
                            schema_id: c.schema_id,
                            message_encoding: c.message_encoding,
                            metadata: c.metadata,
                        });
                    }
                    Ok(Record::Metadata(m)) => self.metadata.push(m),
                    Ok(_) => {}
                    Err(err) => self.warn(
                        Some(pos),
                        format!("{} record skipped: {err}", record_name(op)),
                    ),
                },
            }
            pos += RECORD_PREFIX + len;
        }
        if !loose.is_empty() {
            self.push_loose(loose);
        }
    }

    pub(super) fn push_loose(&mut self, mut messages: Vec<RawMessage>) {
        messages.sort_by_key(|m| m.log_time);
        let block = self.blocks.len() as u32;
        for m in &messages {
            let timeline = self.timelines.entry(m.channel_id).or_default();
            timeline.entries.push((m.log_time, block));
        }
        self.blocks.push(Block {
            source: BlockSource::Loose(Arc::new(messages)),
        });
    }
}
