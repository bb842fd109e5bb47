//! Writing a recording: one MCAP channel per topic, the layout as schema, zstd chunks.
//!
//! Schema records carry the topic's [`TypeLayout`] as JSON (encoding [`SCHEMA_ENCODING`]); a
//! message is the exact fixed-layout bytes that crossed shared memory (encoding
//! [`MESSAGE_ENCODING`]), less its trailing zero bytes: a reader pads a message back to the
//! schema's `size` with zeros. Fixed-capacity messages are mostly empty capacity (a 5 m
//! tether uses 1.2 kB of its 50 kB), and dropping the zeros before compression is what lets
//! the recorder keep up with a lockstep graph. An outside reader decodes any channel from its
//! schema alone.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;
use shared_types::TypeLayout;

use crate::Error;

pub use super::format::{
    MESSAGE_ENCODING, RECORDER_METADATA, RUN_METADATA, SCHEMA_ENCODING, without_trailing_zeros,
};

/// A chunk is closed at the latest after this long, so a killed recorder loses at most this
/// much: MCAP readers recover every complete chunk.
const CHUNK_PERIOD: Duration = Duration::from_secs(1);

/// Counts for one topic.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TopicStats {
    pub messages: u64,
    /// Sequence numbers that never arrived: messages overwritten in a full queue.
    pub dropped: u64,
    #[serde(skip)]
    seqs: HashMap<u128, Sequence>,
}

/// One publisher's sequence numbers so far: the newest, and the gaps not yet filled. A
/// message can come late (a bridge sends an event log in the order its history reached
/// it), and fills its gap when it does.
#[derive(Debug, Clone, Default)]
struct Sequence {
    newest: u64,
    missing: std::collections::BTreeSet<u64>,
}

/// Gaps remembered per publisher, at most; older ones stay counted as dropped.
const MISSING_LIMIT: usize = 1024;

impl Sequence {
    /// Takes `seq` in; returns how the count of dropped messages changes.
    fn take(&mut self, seq: u64) -> i64 {
        if seq > self.newest {
            let gap = seq - self.newest - 1;
            if self.newest > 0 {
                for missed in (self.newest + 1..seq).take(MISSING_LIMIT) {
                    self.missing.insert(missed);
                }
                while self.missing.len() > MISSING_LIMIT {
                    self.missing.pop_first();
                }
            }
            let counted = if self.newest > 0 { gap as i64 } else { 0 };
            self.newest = seq;
            return counted;
        }
        if self.missing.remove(&seq) { -1 } else { 0 }
    }
}

pub struct Recording {
    writer: mcap::Writer<BufWriter<File>>,
    /// Channel id, and whether trailing zeros are dropped (fixed-size types only: a
    /// variable-length tail such as the map's grid is kept whole).
    channels: HashMap<&'static str, (u16, bool)>,
    pub stats: BTreeMap<&'static str, TopicStats>,
    viz_channels: HashMap<&'static str, u16>,
    last_chunk: Instant,
}

impl Recording {
    pub fn create(path: &Path) -> Result<Recording, Error> {
        let file = File::create(path).map_err(|source| Error::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4 << 20))
            .profile("react")
            .library(format!("react {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|source| Error::Start {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Recording {
            writer,
            channels: HashMap::new(),
            stats: BTreeMap::new(),
            viz_channels: HashMap::new(),
            last_chunk: Instant::now(),
        })
    }

    pub fn add_topic(&mut self, topic: &'static str, layout: &TypeLayout) -> Result<(), Error> {
        let schema = serde_json::to_vec(layout)?;
        let schema_id = self
            .writer
            .add_schema(&layout.type_name, SCHEMA_ENCODING, &schema)?;
        let trim = layout.trailing.is_none();
        let metadata = BTreeMap::from([
            ("type_name".to_string(), layout.type_name.clone()),
            ("size".to_string(), layout.size.to_string()),
            ("trailing_zeros_dropped".to_string(), trim.to_string()),
        ]);
        let id = self
            .writer
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &metadata)?;
        self.channels.insert(topic, (id, trim));
        self.stats.insert(topic, TopicStats::default());
        Ok(())
    }

    pub fn write_metadata(
        &mut self,
        name: &str,
        fields: BTreeMap<String, String>,
    ) -> Result<(), Error> {
        self.writer.write_metadata(&mcap::records::Metadata {
            name: name.to_string(),
            metadata: fields,
        })?;
        Ok(())
    }

    /// Adds the visualisation channels ([`react_viz`]), with their own schemas.
    pub fn add_viz_channels(&mut self) -> Result<(), Error> {
        for channel in react_viz::channels() {
            let schema_id = self.writer.add_schema(
                &channel.schema_name,
                &channel.schema_encoding,
                &channel.schema,
            )?;
            let id = self.writer.add_channel(
                schema_id,
                channel.topic,
                &channel.message_encoding,
                &BTreeMap::new(),
            )?;
            self.viz_channels.insert(channel.topic, id);
        }
        Ok(())
    }

    /// Writes one visualisation message, received now.
    pub fn write_viz(&mut self, message: &react_viz::VizMessage) -> Result<(), Error> {
        let channel_id = self.viz_channels[message.topic];
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: 0,
                log_time: now_ns(),
                publish_time: message.mission_time_ns,
            },
            &message.bytes,
        )?;
        Ok(())
    }

    /// Writes one message of `topic` from `publisher`, received now.
    pub fn write(
        &mut self,
        topic: &'static str,
        publisher: u128,
        bytes: &[u8],
    ) -> Result<(), Error> {
        let (channel_id, trim) = self.channels[topic];
        // Every message starts with the stamp: seq at byte 0, mission time at byte 8.
        let word = |at: usize| {
            bytes
                .get(at..at + 8)
                .map_or(0, |b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
        };
        let (seq, mission_time) = (word(0), word(8));
        let stats = self
            .stats
            .get_mut(topic)
            .expect("stats exist for every channel");
        stats.messages += 1;
        let change = stats.seqs.entry(publisher).or_default().take(seq);
        stats.dropped = stats.dropped.saturating_add_signed(change);
        let log_time = now_ns();
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: seq as u32,
                log_time,
                publish_time: mission_time,
            },
            if trim {
                without_trailing_zeros(bytes)
            } else {
                bytes
            },
        )?;
        Ok(())
    }

    /// Closes the current chunk if it is older than the chunk period.
    pub fn flush_if_due(&mut self) -> Result<(), Error> {
        if self.last_chunk.elapsed() >= CHUNK_PERIOD {
            self.writer.flush()?;
            self.last_chunk = Instant::now();
        }
        Ok(())
    }

    /// Writes the recorder's statistics and the summary, and closes the file.
    pub fn finish(mut self) -> Result<BTreeMap<&'static str, TopicStats>, Error> {
        let summary: BTreeMap<String, String> = self
            .stats
            .iter()
            .map(|(topic, s)| {
                (
                    topic.to_string(),
                    serde_json::to_string(s).unwrap_or_default(),
                )
            })
            .collect();
        self.write_metadata(RECORDER_METADATA, summary)?;
        self.writer.finish()?;
        Ok(self.stats)
    }
}

/// Wall time (ns since the Unix epoch): MCAP's log time.
fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests {
    use super::Sequence;

    fn dropped(seqs: &[u64]) -> i64 {
        let mut sequence = Sequence::default();
        seqs.iter().map(|&s| sequence.take(s)).sum()
    }

    #[test]
    fn gaps_count_as_dropped_until_a_late_message_fills_them() {
        assert_eq!(dropped(&[1, 2, 3]), 0);
        assert_eq!(dropped(&[1, 4]), 2);
        assert_eq!(dropped(&[1, 4, 2]), 1, "2 came late");
        assert_eq!(dropped(&[1, 4, 2, 3, 5]), 0);
        // A history that reaches the recorder after a newer message, as a bridge may send it.
        assert_eq!(dropped(&[5, 1, 2, 3, 4, 6]), 0);
        // The same message twice (a state sent again) is neither new nor a filled gap.
        assert_eq!(dropped(&[1, 2, 2, 3]), 0);
        assert_eq!(dropped(&[3, 7, 7, 9]), 4);
    }
}
