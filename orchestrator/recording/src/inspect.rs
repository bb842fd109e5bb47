//! `react inspect`: what a recording holds.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::Error;
use crate::mcap_read;

#[derive(Debug, Serialize)]
pub struct TopicSummary {
    pub topic: String,
    pub type_name: String,
    pub messages: u64,
    pub rate_hz: f64,
    pub dropped: u64,
}

#[derive(Debug, Serialize)]
pub struct Inspection {
    pub file: String,
    pub run_id: String,
    pub messages: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    pub duration_s: f64,
    /// Latest mission time of any message (s).
    pub mission_end_s: f64,
    pub truncated: bool,
    pub topics: Vec<TopicSummary>,
}

pub fn inspect(path: &Path) -> Result<Inspection, Error> {
    let loaded = mcap_read::load(path)?;
    let mut per_topic: BTreeMap<&str, (u64, u64, u64)> = BTreeMap::new();
    for m in &loaded.messages {
        let entry = per_topic.entry(&m.topic).or_insert((0, u64::MAX, 0));
        entry.0 += 1;
        entry.1 = entry.1.min(m.log_time);
        entry.2 = entry.2.max(m.log_time);
    }
    // The recording's time range is that of its topics.
    let start = per_topic.values().map(|t| t.1).min().unwrap_or(0);
    let end = per_topic.values().map(|t| t.2).max().unwrap_or(0);
    let dropped_of = |topic: &str| -> u64 {
        loaded
            .recorder
            .get(topic)
            .and_then(|s| serde_json::from_str::<serde_json::Value>(s).ok())
            .and_then(|v| v["dropped"].as_u64())
            .unwrap_or(0)
    };
    let topics = per_topic
        .into_iter()
        .map(|(topic, (count, first, last))| {
            let span = (last - first) as f64 * 1e-9;
            TopicSummary {
                topic: topic.to_string(),
                type_name: loaded
                    .layouts
                    .get(topic)
                    .map(|l| l.type_name.clone())
                    .or_else(|| loaded.encodings.get(topic).map(|e| e.0.clone()))
                    .unwrap_or_default(),
                messages: count,
                rate_hz: if count > 1 && span > 0.0 {
                    (count - 1) as f64 / span
                } else {
                    0.0
                },
                dropped: dropped_of(topic),
            }
        })
        .collect();
    Ok(Inspection {
        file: path.display().to_string(),
        run_id: loaded.run.get("run_id").cloned().unwrap_or_default(),
        messages: loaded.messages.len() as u64,
        start_ns: start,
        end_ns: end,
        duration_s: (end - start) as f64 * 1e-9,
        mission_end_s: loaded
            .messages
            .iter()
            .map(|m| m.publish_time)
            .max()
            .unwrap_or(0) as f64
            * 1e-9,
        truncated: loaded.truncated,
        topics,
    })
}

pub fn print(inspection: &Inspection) {
    println!("file:      {}", inspection.file);
    println!("run:       {}", inspection.run_id);
    println!("messages:  {}", inspection.messages);
    println!(
        "duration:  {:.3} s wall, {:.3} s mission",
        inspection.duration_s, inspection.mission_end_s
    );
    if inspection.truncated {
        println!("note:      the file ends early (recorder killed); shown is every complete chunk");
    }
    println!();
    println!(
        "{:<24} {:<24} {:>10} {:>10} {:>8}",
        "topic", "type", "messages", "rate Hz", "dropped"
    );
    for t in &inspection.topics {
        println!(
            "{:<24} {:<24} {:>10} {:>10.1} {:>8}",
            t.topic, t.type_name, t.messages, t.rate_hz, t.dropped
        );
    }
}

/// Prints every message of the topics matching `pattern` as one JSON object a line, decoded
/// with the recording's own schema.
pub fn echo(path: &Path, pattern: &str, limit: Option<usize>) -> Result<(), Error> {
    let loaded = mcap_read::load(path)?;
    let selected = loaded
        .messages
        .iter()
        .filter(|m| crate::pattern::topic_matches(pattern, &m.topic))
        .take(limit.unwrap_or(usize::MAX));
    let mut out = std::io::stdout().lock();
    for m in selected {
        let value = match loaded.layouts.get(&m.topic) {
            Some(layout) => {
                shared_types::layout::decode(layout, &m.data).map_err(|source| Error::Decode {
                    path: path.to_path_buf(),
                    topic: m.topic.clone(),
                    source,
                })?
            }
            None => foreign(&loaded, &m.topic, &m.data),
        };
        let line =
            serde_json::json!({ "topic": m.topic, "log_time": m.log_time, "message": value });
        match writeln!(out, "{line}") {
            Ok(()) => {}
            // The reader went away (`react echo … | head`): nothing more to print.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            Err(e) => return Err(Error::Stdout(e)),
        }
    }
    Ok(())
}

/// A message of a channel without a layout (the visualisation channels): JSON as it is,
/// anything else (protobuf) as its schema and size.
fn foreign(loaded: &crate::mcap_read::Loaded, topic: &str, data: &[u8]) -> serde_json::Value {
    let (schema, encoding) = loaded.encodings.get(topic).cloned().unwrap_or_default();
    if encoding == "json"
        && let Ok(value) = serde_json::from_slice(data)
    {
        return value;
    }
    serde_json::json!({ "schema": schema, "encoding": encoding, "bytes": data.len() })
}
