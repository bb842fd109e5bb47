//! `react record`: subscribes to every topic of a run's namespace and writes them to MCAP.

pub mod format;
pub mod writer;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use shared_types::bus::raw::{RawSubscriber, all_topics};
use shared_types::topics::{GRAPH_RECORDER, ROV_STATE};
use shared_types::{Bus, Flow, Namespace, PlainBytes, RecorderProgress, RovState, Stamp};

use crate::Error;
use crate::pattern::topic_matches;
use writer::{RUN_METADATA, Recording, TopicStats};

/// Polled topics (heartbeats) are drained at least this often.
const POLL: Duration = Duration::from_millis(100);

pub struct RecordOptions<'a> {
    pub namespace: &'a Namespace,
    pub output: &'a Path,
    pub topics: &'a [String],
    /// The graph file of the run and its text, stored in the recording's metadata.
    pub graph_file: Option<&'a Path>,
    pub graph_text: Option<&'a str>,
    /// Also serve the visualisation channels live on this port.
    pub live: Option<u16>,
}

/// Records until SIGINT/SIGTERM, then closes the file; prints the per-topic counts.
pub fn record(options: &RecordOptions) -> Result<(), Error> {
    let mut recording = Recording::create(options.output)?;
    recording.write_metadata(RUN_METADATA, run_metadata(options))?;
    recording.add_viz_channels()?;
    let mut visualiser = react_viz::Visualiser::default();
    let live = options
        .live
        .map(react_viz::live::LiveServer::start)
        .transpose()?;
    let bus = Bus::open_supervised("recorder", options.namespace)?;
    let subscribers = subscribe(&bus, &mut recording, options.topics)?;
    let progress = bus.publisher(&GRAPH_RECORDER)?;
    let mut event_loop = bus.event_loop().tick_every(POLL).serve(&progress);
    for (_, subscriber) in &subscribers {
        event_loop = event_loop.wake_on(subscriber);
    }
    // The newest state recorded, announced so that a lockstep sim waits for the recorder.
    let mut state_seq = 0u64;
    let mut announced = None;
    let mut drain_all = |recording: &mut Recording| -> Result<(), Error> {
        for (topic, subscriber) in &subscribers {
            let mut failure = None;
            subscriber.drain(&mut |origin, bytes| {
                if *topic == ROV_STATE.name
                    && let Some(state) = RovState::from_bytes(bytes)
                {
                    state_seq = state_seq.max(state.stamp.seq);
                }
                if let Err(e) = recording.write(topic, origin, bytes) {
                    failure.get_or_insert(e);
                }
                for message in visualiser.on_message(topic, bytes) {
                    if let Some(live) = &live {
                        live.log(&message);
                    }
                    if let Err(e) = recording.write_viz(&message) {
                        failure.get_or_insert(e);
                    }
                }
            })?;
            if let Some(e) = failure {
                return Err(e);
            }
        }
        if announced != Some(state_seq) {
            announced = Some(state_seq);
            progress.send(&RecorderProgress {
                stamp: Stamp::new(state_seq, 0, state_seq),
                state_seq,
            })?;
        }
        recording.flush_if_due()
    };
    drain_all(&mut recording)?;
    bus.set_ready()?;
    event_loop
        .run(|_| {
            drain_all(&mut recording)?;
            Ok(Flow::Continue)
        })
        .map_err(Error::from_loop)?;
    // Whatever arrived between the last wake-up and the stop.
    drain_all(&mut recording)?;
    let stats = recording.finish()?;
    print_counts(&stats, options.output);
    Ok(())
}

/// A recorded topic's name and its subscriber.
type TopicSubscriber = (&'static str, Box<dyn RawSubscriber>);

/// Adds every topic that one of `patterns` matches to `recording` and subscribes to it, in
/// the order of [`all_topics`]; none matching is an error.
fn subscribe(
    bus: &Bus,
    recording: &mut Recording,
    patterns: &[String],
) -> Result<Vec<TopicSubscriber>, Error> {
    let mut subscribers: Vec<TopicSubscriber> = Vec::new();
    for topic in all_topics() {
        // Its own progress is flow control, not data (and it would read its own bursts).
        let own = topic.name == GRAPH_RECORDER.name;
        if own || !patterns.iter().any(|p| topic_matches(p, topic.name)) {
            continue;
        }
        recording.add_topic(topic.name, &(topic.layout)())?;
        subscribers.push((topic.name, topic.subscribe(bus)?));
    }
    if subscribers.is_empty() {
        return Err(Error::NoTopic {
            patterns: patterns.to_vec(),
        });
    }
    Ok(subscribers)
}

/// Prints how many messages were recorded to `output`, and the topics that dropped some.
fn print_counts(stats: &BTreeMap<&'static str, TopicStats>, output: &Path) {
    let total: u64 = stats.values().map(|s| s.messages).sum();
    let dropped: u64 = stats.values().map(|s| s.dropped).sum();
    eprintln!(
        "recorder: {total} messages on {} topics, {dropped} dropped, to {}",
        stats.values().filter(|s| s.messages > 0).count(),
        output.display()
    );
    for (topic, s) in stats.iter().filter(|(_, s)| s.dropped > 0) {
        eprintln!(
            "recorder: {topic}: {} dropped of {}",
            s.dropped,
            s.messages + s.dropped
        );
    }
}

fn wall_minus_monotonic_ns() -> i64 {
    let wall = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64);
    wall - shared_types::monotonic_ns() as i64
}

fn run_metadata(options: &RecordOptions) -> BTreeMap<String, String> {
    let mut fields = BTreeMap::from([
        ("run_id".to_string(), options.namespace.run_id().to_string()),
        (
            "react_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("iceoryx2_version".to_string(), "0.10.0".to_string()),
        (
            format::WALL_MINUS_MONOTONIC.to_string(),
            wall_minus_monotonic_ns().to_string(),
        ),
    ]);
    for (key, env) in [
        ("clock", shared_types::namespace::CLOCK_ENV),
        ("seed", shared_types::namespace::SEED_ENV),
    ] {
        if let Ok(value) = std::env::var(env) {
            fields.insert(key.to_string(), value);
        }
    }
    if let Some(path) = options.graph_file {
        fields.insert("graph_path".into(), path.display().to_string());
        if let Some(text) = options.graph_text {
            fields.insert("graph".into(), text.to_string());
        }
    }
    fields
}
