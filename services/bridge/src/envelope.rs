//! What travels with every message between hosts: a fixed 56-byte envelope, sent as the
//! Zenoh attachment, beside the message's own bytes.
//!
//! The envelope carries the digest of the sender's message layout, so that hosts running
//! different builds refuse each other's messages instead of misreading them, and a
//! sequence number per topic and bridge, so that a latched message asked for again after a
//! restart, or received both live and as a late joiner's answer, is delivered once.

use shared_types::bus::raw::AnyTopic;
use shared_types::digest::Fnv1a;

use crate::Error;

const MAGIC: [u8; 4] = *b"RXB1";
/// The payload is zstd-compressed (the map).
const FLAG_COMPRESSED: u32 = 1;
pub const ENVELOPE_BYTES: usize = 56;

/// The envelope of one forwarded message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Envelope {
    /// [`layout_digest`] of the topic's message type on the sending host.
    pub layout: u64,
    /// Which bridge process sent it: a restarted bridge numbers its messages afresh.
    pub incarnation: u64,
    /// The sender's count of messages on this topic, from 1.
    pub seq: u64,
    /// The length of the message's bytes before compression.
    pub size: u32,
    pub compressed: bool,
    /// The iceoryx2 publisher that sent it on its host: a topic many publish (heartbeats)
    /// is sent on by as many publishers on the receiving host, so that each sender's
    /// sequence stays whole.
    pub origin: u128,
}

impl Envelope {
    pub fn encode(&self) -> [u8; ENVELOPE_BYTES] {
        let mut out = [0u8; ENVELOPE_BYTES];
        out[0..4].copy_from_slice(&MAGIC);
        let flags = if self.compressed { FLAG_COMPRESSED } else { 0 };
        out[4..8].copy_from_slice(&flags.to_le_bytes());
        out[8..16].copy_from_slice(&self.layout.to_le_bytes());
        out[16..24].copy_from_slice(&self.incarnation.to_le_bytes());
        out[24..32].copy_from_slice(&self.seq.to_le_bytes());
        out[32..36].copy_from_slice(&self.size.to_le_bytes());
        out[40..56].copy_from_slice(&self.origin.to_le_bytes());
        out
    }

    pub fn decode(topic: &str, bytes: &[u8]) -> Result<Envelope, Error> {
        let bad = |why: &str| Error::BadEnvelope {
            topic: topic.to_string(),
            why: why.to_string(),
        };
        if bytes.len() != ENVELOPE_BYTES {
            return Err(bad(&format!(
                "{} bytes, expected {ENVELOPE_BYTES}",
                bytes.len()
            )));
        }
        if bytes[0..4] != MAGIC {
            return Err(bad("not a react-bridge envelope"));
        }
        let word = |range: std::ops::Range<usize>| {
            u64::from_le_bytes(bytes[range].try_into().expect("an 8-byte range"))
        };
        let flags = u32::from_le_bytes(bytes[4..8].try_into().expect("a 4-byte range"));
        if flags & !FLAG_COMPRESSED != 0 {
            return Err(bad(&format!("unknown flags {flags:#x}")));
        }
        Ok(Envelope {
            layout: word(8..16),
            incarnation: word(16..24),
            seq: word(24..32),
            size: u32::from_le_bytes(bytes[32..36].try_into().expect("a 4-byte range")),
            compressed: flags & FLAG_COMPRESSED != 0,
            origin: u128::from_le_bytes(bytes[40..56].try_into().expect("a 16-byte range")),
        })
    }
}

/// A digest of a topic's message layout: its type name, size, alignment and every field's
/// name, offset and type. Two builds agree on it exactly when they lay the message out alike.
pub fn layout_digest(topic: &AnyTopic) -> u64 {
    let layout = (topic.layout)();
    let text = serde_json::to_vec(&layout).expect("a layout always serialises");
    Fnv1a::default().bytes(&text).finish()
}

/// The message's bytes as they go on the wire: the map compressed, everything else as is.
pub fn pack(compress: bool, bytes: &[u8]) -> Result<Vec<u8>, Error> {
    if compress {
        // Level 1: a 16 MB SDF compresses about as well as at higher levels (its far field
        // is smooth) and in a fraction of the time.
        zstd::bulk::compress(bytes, 1).map_err(|source| Error::Compress { source })
    } else {
        Ok(bytes.to_vec())
    }
}

/// Checks a received message against this host's layout of `topic` and returns its bytes.
pub fn unpack(
    topic: &AnyTopic,
    local_layout: u64,
    envelope: &Envelope,
    payload: &[u8],
) -> Result<Vec<u8>, Error> {
    if envelope.layout != local_layout {
        let layout = (topic.layout)();
        return Err(Error::LayoutMismatch {
            topic: topic.name.to_string(),
            type_name: layout.type_name,
            size: layout.size,
            their_size: envelope.size,
        });
    }
    let bytes = if envelope.compressed {
        zstd::bulk::decompress(payload, envelope.size as usize).map_err(|source| {
            Error::Decompress {
                topic: topic.name.to_string(),
                source,
            }
        })?
    } else {
        payload.to_vec()
    };
    if bytes.len() != envelope.size as usize {
        return Err(Error::BadEnvelope {
            topic: topic.name.to_string(),
            why: format!(
                "{} bytes arrived, the envelope says {}",
                bytes.len(),
                envelope.size
            ),
        });
    }
    Ok(bytes)
}

/// Delivers each message of a topic once, in order, per sending bridge.
#[derive(Debug, Default)]
pub struct Dedup {
    /// The incarnation and the last sequence number delivered.
    last: Option<(u64, u64)>,
}

impl Dedup {
    /// Whether `envelope`'s message is new: a later one of the same bridge, or the first of
    /// a new bridge process.
    pub fn is_new(&mut self, envelope: &Envelope) -> bool {
        match self.last {
            Some((incarnation, seq))
                if incarnation == envelope.incarnation && envelope.seq <= seq =>
            {
                false
            }
            _ => {
                self.last = Some((envelope.incarnation, envelope.seq));
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::bus::raw::{all_topics, find_topic};

    fn envelope() -> Envelope {
        Envelope {
            layout: 0x0123_4567_89ab_cdef,
            incarnation: 42,
            seq: 7,
            size: 232,
            compressed: true,
            origin: 0xfeed_beef_0000_0000_0000_0000_1234_5678,
        }
    }

    #[test]
    fn an_envelope_reads_back_as_it_was_written() {
        let e = envelope();
        assert_eq!(Envelope::decode("rov/state", &e.encode()).unwrap(), e);
        let plain = Envelope {
            compressed: false,
            ..e
        };
        assert_eq!(
            Envelope::decode("rov/state", &plain.encode()).unwrap(),
            plain
        );
    }

    #[test]
    fn a_damaged_envelope_is_refused_naming_the_topic() {
        let good = envelope().encode();
        let mut wrong_magic = good;
        wrong_magic[0] = b'X';
        let mut wrong_flags = good;
        wrong_flags[4] = 0x80;
        for bytes in [&good[..55], &wrong_magic[..], &wrong_flags[..]] {
            let err = Envelope::decode("rov/state", bytes)
                .unwrap_err()
                .to_string();
            assert!(err.starts_with("topic 'rov/state'"), "{err}");
            assert!(!err.contains('\n'), "{err}");
        }
    }

    #[test]
    fn every_topic_has_its_own_layout_digest() {
        let digests: std::collections::HashSet<u64> =
            all_topics().iter().map(layout_digest).collect();
        // tether/path and sim/tether_truth share their message type, and so their layout.
        assert_eq!(digests.len(), all_topics().len() - 1);
    }

    #[test]
    fn a_message_of_another_layout_is_refused_with_one_line_naming_the_topic() {
        let topic = find_topic("rov/state").unwrap();
        let local = layout_digest(&topic);
        let theirs = Envelope {
            layout: local ^ 1,
            size: 240,
            compressed: false,
            ..envelope()
        };
        let err = unpack(&topic, local, &theirs, &[0; 240])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("'rov/state'") && err.contains("react::RovState"),
            "{err}"
        );
        assert!(!err.contains('\n'), "{err}");
    }

    #[test]
    fn the_map_crosses_compressed_and_arrives_exactly() {
        let topic = find_topic("map/sdf").unwrap();
        let local = layout_digest(&topic);
        // A smooth far field, as an SDF's is.
        let bytes: Vec<u8> = (0..400_000u32)
            .flat_map(|i| ((i / 1000) as f32 * 0.05).to_le_bytes())
            .collect();
        let packed = pack(true, &bytes).unwrap();
        assert!(packed.len() * 10 < bytes.len(), "{} bytes", packed.len());
        let e = Envelope {
            layout: local,
            size: bytes.len() as u32,
            ..envelope()
        };
        assert_eq!(unpack(&topic, local, &e, &packed).unwrap(), bytes);
        let short = Envelope {
            compressed: false,
            ..e
        };
        assert!(unpack(&topic, local, &short, &bytes[..100]).is_err());
    }

    #[test]
    fn each_message_is_delivered_once_and_a_restarted_sender_is_heard() {
        let mut dedup = Dedup::default();
        let at = |incarnation, seq| Envelope {
            incarnation,
            seq,
            ..envelope()
        };
        assert!(dedup.is_new(&at(1, 1)));
        assert!(!dedup.is_new(&at(1, 1)), "the same message twice");
        assert!(dedup.is_new(&at(1, 2)));
        assert!(!dedup.is_new(&at(1, 1)), "an older one late");
        assert!(
            dedup.is_new(&at(2, 1)),
            "a restarted bridge starts again from 1"
        );
    }
}
