//! Fuzz targets for recordings: the MCAP reader behind `inspect`, `echo`, `replay`,
//! `profile` and the benchmarks. The mutation engine is `react_e2e::fuzz`.

use react_e2e::fuzz::{fuzz, one_line};
use shared_types::{GraphEvent, PlainBytes, RovState, Stamp, TetherPath};

use crate::recorder::writer::{MESSAGE_ENCODING, RUN_METADATA, Recording, SCHEMA_ENCODING};

/// A real recording as the recorder writes it: layouts as schemas, trimmed messages,
/// metadata, zstd chunks, a summary.
fn recording() -> Vec<u8> {
    let path = std::env::temp_dir().join(format!("react-fuzz-{}.mcap", std::process::id()));
    let mut recording = Recording::create(&path).unwrap();
    recording
        .add_topic("rov/state", &RovState::layout())
        .unwrap();
    recording
        .add_topic("tether/path", &TetherPath::layout())
        .unwrap();
    recording
        .add_topic("graph/events", &GraphEvent::layout())
        .unwrap();
    recording
        .write_metadata(
            RUN_METADATA,
            [("graph".to_string(), "[graph]\nname = \"x\"\n".to_string())].into(),
        )
        .unwrap();
    for k in 1..=3u64 {
        let state = RovState {
            stamp: Stamp::new(k, k * 50_000_000, k),
            position: [k as f64, 0.5, 1.5],
            ..RovState::zeroed()
        };
        recording.write("rov/state", 1, state.as_bytes()).unwrap();
        let mut path = TetherPath::zeroed();
        path.stamp = Stamp::new(k, k * 50_000_000, k);
        path.node_count = 2;
        path.nodes[1] = [k as f32, 0.5, 1.5];
        recording.write("tether/path", 2, path.as_bytes()).unwrap();
    }
    let event = GraphEvent {
        stamp: Stamp::new(1, 0, 0),
        kind: GraphEvent::KIND_FAULT_INJECTED,
        ..GraphEvent::zeroed()
    };
    recording
        .write("graph/events", 3, event.as_bytes())
        .unwrap();
    recording.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    bytes
}

/// The same kind of file with uncompressed chunks, so that mutations reach the records
/// inside them (in zstd chunks nearly every mutation breaks the compressed stream first).
fn uncompressed_recording() -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut writer = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(256))
        .create(&mut out)
        .unwrap();
    let layout = serde_json::to_vec(&RovState::layout()).unwrap();
    let schema = writer
        .add_schema("react::RovState", SCHEMA_ENCODING, &layout)
        .unwrap();
    let channel = writer
        .add_channel(schema, "rov/state", MESSAGE_ENCODING, &Default::default())
        .unwrap();
    for k in 1..=4u64 {
        let state = RovState {
            stamp: Stamp::new(k, k * 50_000_000, k),
            position: [0.5, k as f64, 1.5],
            ..RovState::zeroed()
        };
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k as u32,
            log_time: k,
            publish_time: k,
        };
        writer
            .write_to_known_channel(
                &header,
                crate::recorder::writer::without_trailing_zeros(state.as_bytes()),
            )
            .unwrap();
    }
    writer.finish().unwrap();
    drop(writer);
    out.into_inner()
}

#[test]
fn recordings() {
    let whole = recording();
    // Cut mid-file, as a recorder killed with SIGKILL leaves it.
    let cut = whole[..whole.len() * 2 / 3].to_vec();
    let plain = uncompressed_recording();
    fuzz("mcap", vec![whole, cut, plain], |bytes| {
        match crate::mcap_read::load_bytes("fuzz.mcap", bytes) {
            Err(e) => one_line(&e.to_string()),
            Ok(loaded) => {
                // What `react echo` does with every message it read (bar the tether paths,
                // whose thousands of nodes would take most of the time budget).
                for message in loaded.messages.iter().filter(|m| m.data.len() < 4096) {
                    if let Some(layout) = loaded.layouts.get(&message.topic) {
                        let _ = shared_types::layout::decode(layout, &message.data);
                    }
                }
                Ok(true)
            }
        }
    });
}
