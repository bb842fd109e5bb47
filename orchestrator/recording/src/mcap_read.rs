//! Reading recordings back: every message with its channel, tolerating a file cut short.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::read::Options;
use shared_types::TypeLayout;

use crate::Error;
use crate::recorder::format::{RECORDER_METADATA, RUN_METADATA, SCHEMA_ENCODING, restore};

/// One recorded message.
#[derive(Debug, Clone)]
pub struct RecordedMessage {
    pub topic: String,
    /// Wall time at receive (ns since the Unix epoch).
    pub log_time: u64,
    /// Mission time of the message (ns).
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// A whole recording in memory.
#[derive(Debug, Default)]
pub struct Loaded {
    pub messages: Vec<RecordedMessage>,
    /// Layout per topic, from the schema records.
    pub layouts: BTreeMap<String, TypeLayout>,
    /// Every channel's schema name and message encoding (the visualisation channels have
    /// Foxglove's schemas, not layouts).
    pub encodings: BTreeMap<String, (String, String)>,
    pub run: BTreeMap<String, String>,
    pub recorder: BTreeMap<String, String>,
    /// The file ended early (a recorder that was killed): what is here is what was complete.
    pub truncated: bool,
}

/// Loads `path`. A truncated file yields every message before the cut.
pub fn load(path: &Path) -> Result<Loaded, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    load_bytes(&path.display().to_string(), &bytes)
}

/// As [`load`], for the bytes of a file named `file` (in errors).
pub fn load_bytes(file: &str, bytes: &[u8]) -> Result<Loaded, Error> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(Error::NoMagic {
            file: file.to_string(),
        });
    }
    let mut loaded = Loaded::default();
    // Only what holds together is handed to the mcap crate (see `mcap_check`).
    let sound = crate::mcap_check::sound_prefix(bytes);
    loaded.truncated = sound < bytes.len();
    let bytes = &bytes[..sound];
    let stream = mcap::MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|source| Error::NotMcap {
            file: file.to_string(),
            source,
        })?;
    for message in stream {
        match message {
            Ok(m) => {
                if let Some(schema) = &m.channel.schema
                    && schema.encoding == SCHEMA_ENCODING
                    && !loaded.layouts.contains_key(&m.channel.topic)
                {
                    let layout: TypeLayout =
                        serde_json::from_slice(&schema.data).map_err(|source| Error::Schema {
                            file: file.to_string(),
                            topic: m.channel.topic.clone(),
                            source,
                        })?;
                    loaded.layouts.insert(m.channel.topic.clone(), layout);
                }
                let data = match loaded.layouts.get(&m.channel.topic) {
                    Some(layout) => restore(layout, m.data.into_owned()),
                    None => m.data.into_owned(),
                };
                if !loaded.encodings.contains_key(&m.channel.topic) {
                    let schema = m.channel.schema.as_ref().map_or("", |s| s.name.as_str());
                    loaded.encodings.insert(
                        m.channel.topic.clone(),
                        (schema.to_string(), m.channel.message_encoding.clone()),
                    );
                }
                loaded.messages.push(RecordedMessage {
                    topic: m.channel.topic.clone(),
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                    data,
                });
            }
            Err(_) => {
                loaded.truncated = true;
                break;
            }
        }
    }
    for record in mcap::read::LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|source| Error::Records {
            file: file.to_string(),
            source,
        })?
    {
        match record {
            Ok(mcap::records::Record::Metadata(m)) if m.name == RUN_METADATA => {
                loaded.run = m.metadata
            }
            Ok(mcap::records::Record::Metadata(m)) if m.name == RECORDER_METADATA => {
                loaded.recorder = m.metadata
            }
            Ok(_) => {}
            Err(_) => {
                loaded.truncated = true;
                break;
            }
        }
    }
    Ok(loaded)
}
