//! `react replay`: republishes a recording onto the bus, byte for byte, at the recorded pace.

use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};

use shared_types::bus::raw::{RawPublisher, find_topic};
use shared_types::{Bus, Flow, Namespace};

use crate::Error;
use crate::mcap_read;
use crate::pattern::topic_matches;

/// Messages sent back to back before the replay lets subscribers catch up (1 ms).
const MAX_BURST: usize = 32;

pub struct ReplayOptions<'a> {
    pub file: &'a Path,
    pub namespace: &'a Namespace,
    pub topics: &'a [String],
    /// Playback speed; 0 publishes as fast as possible.
    pub rate: f64,
    /// Time to wait for subscribers before the first message, and to serve latched topics
    /// after the last.
    pub linger: Duration,
}

/// Replays and returns the number of messages published.
pub fn replay(options: &ReplayOptions) -> Result<u64, Error> {
    let loaded = mcap_read::load(options.file)?;
    let bus = Bus::open_supervised("replay", options.namespace)?;
    let mut publishers: HashMap<String, Box<dyn RawPublisher>> = HashMap::new();
    for m in &loaded.messages {
        if publishers.contains_key(&m.topic)
            || !options.topics.iter().any(|p| topic_matches(p, &m.topic))
        {
            continue;
        }
        let topic = find_topic(&m.topic).ok_or_else(|| Error::UnknownTopic {
            path: options.file.to_path_buf(),
            topic: m.topic.clone(),
        })?;
        publishers.insert(m.topic.clone(), topic.publish(&bus)?);
    }
    let selected: Vec<_> = loaded
        .messages
        .iter()
        .filter(|m| publishers.contains_key(&m.topic))
        .collect();
    let first_log = selected.first().map_or(0, |m| m.log_time);
    let mut next = 0usize;
    let mut sent = 0u64;
    let mut started: Option<Instant> = None;
    let mut finished_at: Option<Instant> = None;
    let mut event_loop = bus.event_loop().tick_every(Duration::from_millis(1));
    for publisher in publishers.values() {
        event_loop = event_loop.serve(publisher.as_ref());
    }
    bus.set_ready()?;
    let opened = Instant::now();
    event_loop
        .run(|_| {
            if opened.elapsed() < options.linger {
                return Ok(Flow::Continue);
            }
            let start = *started.get_or_insert_with(Instant::now);
            let mut burst = 0;
            while let Some(m) = selected.get(next) {
                // Unpaced playback still comes in bursts a subscriber's queue can hold, one
                // burst a tick, so a recorder on the other side loses nothing.
                if burst == MAX_BURST {
                    break;
                }
                burst += 1;
                if options.rate > 0.0 {
                    let due = Duration::from_nanos(
                        ((m.log_time - first_log) as f64 / options.rate) as u64,
                    );
                    if start.elapsed() < due {
                        break;
                    }
                }
                publishers[&m.topic].send_bytes(&m.data)?;
                sent += 1;
                next += 1;
            }
            if next == selected.len() {
                let done = *finished_at.get_or_insert_with(Instant::now);
                if done.elapsed() >= options.linger {
                    return Ok(Flow::Stop);
                }
            }
            Ok(Flow::Continue)
        })
        .map_err(Error::from_loop)?;
    Ok(sent)
}
