//! Chunk records: their messages read out, checked or not, and the names of record kinds for warnings.

use std::collections::BTreeMap;

use mcap::records::Record;

use super::{ChannelInfo, OP_CHUNK, RECORD_PREFIX, RawMessage, SchemaInfo};

/// A message copied verbatim with what describes its channel.
pub(crate) struct RawCopy<'a> {
    pub channel_id: u16,
    pub topic: &'a str,
    pub schema_name: &'a str,
    pub schema_encoding: &'a str,
    pub schema_data: &'a [u8],
    pub message_encoding: &'a str,
    pub metadata: &'a BTreeMap<String, String>,
    pub log_time: u64,
    pub publish_time: u64,
    pub sequence: u32,
    pub data: &'a [u8],
}

/// Why a chunk record's messages cannot be read out.
#[derive(Debug, thiserror::Error)]
pub(super) enum ChunkError {
    /// The record is of another kind.
    #[error("not a chunk")]
    NotAChunk,
    /// The mcap library refused the chunk: a bad CRC, bad compression, a record cut short.
    #[error(transparent)]
    Mcap(#[from] mcap::McapError),
}

/// The records found in one chunk.
pub(super) struct ChunkContents {
    pub(super) messages: Vec<RawMessage>,
    pub(super) schemas: Vec<(u16, SchemaInfo)>,
    pub(super) channels: Vec<(u16, ChannelInfo)>,
}

/// Decompresses a chunk record body and collects its records, checking its CRC.
pub(super) fn read_chunk(body: &[u8]) -> Result<ChunkContents, ChunkError> {
    read_chunk_records(body, true)
}

/// Like [`read_chunk`], without the CRC check: to salvage records from a damaged chunk.
pub(super) fn read_chunk_unchecked(body: &[u8]) -> Result<ChunkContents, ChunkError> {
    read_chunk_records(body, false)
}

pub(super) fn read_chunk_records(
    body: &[u8],
    check_crc: bool,
) -> Result<ChunkContents, ChunkError> {
    let Record::Chunk { mut header, data } = mcap::parse_record(OP_CHUNK, body)? else {
        return Err(ChunkError::NotAChunk);
    };
    let mut contents = ChunkContents {
        messages: Vec::new(),
        schemas: Vec::new(),
        channels: Vec::new(),
    };
    if !check_crc {
        // A zero CRC means "not computed" to the chunk reader.
        header.uncompressed_crc = 0;
    }
    let records = mcap::read::ChunkReader::new(header, &data)?;
    for record in records {
        match record? {
            Record::Message { header, data } => contents.messages.push(RawMessage {
                channel_id: header.channel_id,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: data.into_owned(),
            }),
            Record::Schema { header, data } => contents.schemas.push((
                header.id,
                SchemaInfo {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            )),
            Record::Channel(c) => contents.channels.push((
                c.id,
                ChannelInfo {
                    topic: c.topic,
                    schema_id: c.schema_id,
                    message_encoding: c.message_encoding,
                    metadata: c.metadata,
                },
            )),
            _ => {}
        }
    }
    Ok(contents)
}

/// Splits the record at `pos` of a buffer into opcode, body and the next position.
pub(super) fn split_record(bytes: &[u8], pos: usize) -> Option<(u8, &[u8], usize)> {
    let prefix = bytes.get(pos..pos + RECORD_PREFIX as usize)?;
    let len = u64::from_le_bytes(prefix[1..9].try_into().ok()?);
    let start = pos + RECORD_PREFIX as usize;
    let end = start.checked_add(usize::try_from(len).ok()?)?;
    Some((prefix[0], bytes.get(start..end)?, end))
}

pub(super) fn record_name(op: u8) -> &'static str {
    match op {
        0x01 => "a header",
        0x02 => "a footer",
        0x03 => "a schema",
        0x04 => "a channel",
        0x05 => "a message",
        0x06 => "a chunk",
        0x07 => "a message index",
        0x08 => "a chunk index",
        0x09 => "an attachment",
        0x0a => "an attachment index",
        0x0b => "a statistics",
        0x0c => "a metadata",
        0x0d => "a metadata index",
        0x0e => "a summary offset",
        0x0f => "a data-end",
        _ => "an unknown",
    }
}
