//! Rewriting a souschef recording with new labels: MCAP cannot be amended in place, so the
//! messages are copied verbatim into a new file that replaces the old one atomically.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};

use super::writer::partial_path;
use super::{LABELS_KEY, LABELS_METADATA, LIBRARY_PREFIX, RecordingError, RecordingReader};
use crate::session::labels::Label;

/// Replaces the labels mirrored in a recording souschef wrote. Refuses files souschef did
/// not write and damaged files (a copy would silently drop their unreadable part).
pub fn rewrite_labels(path: &Path, labels: &[Label]) -> Result<(), RecordingError> {
    let reader = RecordingReader::open(path)?;
    let invalid = |reason: String| RecordingError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    if !reader.written_by_souschef() {
        return Err(invalid(format!(
            "written by `{}`, not souschef: its labels stay in labels.toml only",
            reader.library()
        )));
    }
    let warnings = reader.verify();
    if let Some(first) = warnings.first() {
        return Err(invalid(format!(
            "the recording is damaged ({first}); its labels stay in labels.toml only"
        )));
    }
    let json = serde_json::to_string(labels)
        .map_err(|err| invalid(format!("cannot serialise labels: {err}")))?;
    let temp = partial_path(path);
    let io_error = |source| RecordingError::Io {
        path: temp.clone(),
        source,
    };
    let mcap_error = |context: &str, source| RecordingError::Mcap {
        path: temp.clone(),
        context: context.to_string(),
        source,
    };
    let file = File::create(&temp).map_err(io_error)?;
    let mut writer = mcap::WriteOptions::new()
        .profile(reader.profile())
        .library(format!("{LIBRARY_PREFIX} {}", env!("CARGO_PKG_VERSION")))
        .create(BufWriter::with_capacity(1 << 20, file))
        .map_err(|e| mcap_error("writing the header", e))?;
    let mut schemas: HashMap<(String, String), u16> = HashMap::new();
    let mut channels: HashMap<u16, u16> = HashMap::new();
    reader.for_each_raw(|message| {
        let channel = match channels.get(&message.channel_id) {
            Some(&id) => id,
            None => {
                let key = (
                    message.schema_name.to_string(),
                    message.schema_encoding.to_string(),
                );
                let schema = match schemas.get(&key) {
                    Some(&id) => id,
                    None if message.schema_name.is_empty() => 0,
                    None => {
                        let id = writer
                            .add_schema(
                                message.schema_name,
                                message.schema_encoding,
                                message.schema_data,
                            )
                            .map_err(|e| mcap_error("copying a schema", e))?;
                        schemas.insert(key, id);
                        id
                    }
                };
                let id = writer
                    .add_channel(
                        schema,
                        message.topic,
                        message.message_encoding,
                        message.metadata,
                    )
                    .map_err(|e| mcap_error("copying a channel", e))?;
                channels.insert(message.channel_id, id);
                id
            }
        };
        let header = MessageHeader {
            channel_id: channel,
            sequence: message.sequence,
            log_time: message.log_time,
            publish_time: message.publish_time,
        };
        writer
            .write_to_known_channel(&header, message.data)
            .map_err(|e| mcap_error("copying a message", e))
    })?;
    for record in reader
        .metadata()
        .iter()
        .filter(|m| m.name != LABELS_METADATA)
    {
        writer
            .write_metadata(record)
            .map_err(|e| mcap_error("copying metadata", e))?;
    }
    let labels_record = Metadata {
        name: LABELS_METADATA.to_string(),
        metadata: BTreeMap::from([(LABELS_KEY.to_string(), json)]),
    };
    writer
        .write_metadata(&labels_record)
        .map_err(|e| mcap_error("writing labels", e))?;
    writer
        .finish()
        .map_err(|e| mcap_error("writing the summary", e))?;
    let mut buffered = writer.into_inner();
    buffered.flush().map_err(io_error)?;
    let file = buffered
        .into_inner()
        .map_err(|e| io_error(e.into_error()))?;
    file.sync_all().map_err(io_error)?;
    drop(file);
    drop(reader);
    std::fs::rename(&temp, path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    crate::session::fs::sync_dir_of(path);
    Ok(())
}
