//! What a recording's records mean, shared by the writer and every reader: the schema and
//! message encodings, the metadata record names, and how a stored message (its trailing
//! zero bytes dropped) is padded back to its schema's size.

use shared_types::TypeLayout;

pub const SCHEMA_ENCODING: &str = "react.layout.v1+json";
pub const MESSAGE_ENCODING: &str = "react.fixed-layout";
/// Metadata record with the run's graph file, versions and seed.
pub const RUN_METADATA: &str = "react.run";
/// The run metadata's key for the wall clock minus the monotonic one at the recording's
/// start (ns): a message's log time (wall clock, at receipt) less it is its receipt on the
/// monotonic clock that send times use.
pub const WALL_MINUS_MONOTONIC: &str = "wall_minus_monotonic_ns";
/// Metadata record with what the recorder saw and what it lost.
pub const RECORDER_METADATA: &str = "react.recorder";

/// `bytes` up to its last non-zero byte.
pub fn without_trailing_zeros(bytes: &[u8]) -> &[u8] {
    let end = bytes.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    &bytes[..end]
}

/// A stored message padded back to its schema's size.
pub fn restore(layout: &TypeLayout, mut data: Vec<u8>) -> Vec<u8> {
    if layout.trailing.is_none() && data.len() < layout.size {
        data.resize(layout.size, 0);
    }
    data
}
