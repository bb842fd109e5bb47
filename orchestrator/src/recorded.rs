//! Reading back what a recording says about its run: fixed-layout messages, the map the run
//! planned on, and how the recorded graph configured the replanner.

use clap::Parser;
use react_replanner::settings::PlannerArgs;
use react_sdf::sdf::SdfGrid;
use shared_types::{PlainBytes, SdfHeader};

use crate::mcap_read::{Loaded, RecordedMessage};

/// The `stamp.cause_seq` of a recorded message (every message starts with its stamp), read
/// without decoding the rest.
pub fn cause_seq(message: &RecordedMessage) -> Option<u64> {
    let offset = std::mem::offset_of!(shared_types::Stamp, cause_seq);
    let bytes = message.data.get(offset..offset + 8)?;
    Some(u64::from_le_bytes(bytes.try_into().ok()?))
}

/// A fixed-layout message from its recorded bytes (stored without their trailing zeros), or
/// the leading part of one: a `Stamp` from any message, as every message starts with it.
pub fn decode<T: PlainBytes>(message: &RecordedMessage) -> Option<T> {
    let size = size_of::<T>();
    let mut bytes = message.data[..message.data.len().min(size)].to_vec();
    bytes.resize(size, 0);
    T::from_bytes(&bytes)
}

/// The map the run planned on: the recorded `map/sdf`.
pub fn map(loaded: &Loaded) -> Result<SdfGrid, String> {
    let message = loaded
        .messages
        .iter()
        .find(|m| m.topic == "map/sdf")
        .ok_or("the recording has no map/sdf")?;
    grid(&message.data)
}

/// A `map/sdf` message as the recorder sees it: its header, then its voxels (f32, little
/// endian).
pub fn grid(bytes: &[u8]) -> Result<SdfGrid, String> {
    let header_len = size_of::<SdfHeader>();
    let header = bytes
        .get(..header_len)
        .and_then(SdfHeader::from_bytes)
        .ok_or("map/sdf: shorter than its header")?;
    let values: Vec<f32> = bytes[header_len..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("chunks of 4")))
        .collect();
    if values.len() != header.voxel_count() {
        return Err(format!(
            "map/sdf: {} voxels for dims {:?}",
            values.len(),
            header.dims
        ));
    }
    Ok(SdfGrid {
        origin: header.origin,
        voxel_size: header.voxel_size,
        dims: header.dims,
        values,
    })
}

#[derive(Parser, Debug)]
struct ReplannerCommandLine {
    #[command(flatten)]
    planner: PlannerArgs,
}

/// The recorded graph's `react-replanner` flags, parsed as the replanner parses them.
pub fn planner_args(loaded: &Loaded) -> Result<PlannerArgs, String> {
    let text = loaded
        .run
        .get("graph")
        .ok_or("the recording does not carry its graph")?;
    let args = crate::graph::node_args(text, "react-replanner")?
        .ok_or("the recorded graph has no react-replanner node")?;
    ReplannerCommandLine::try_parse_from(std::iter::once("react-replanner".to_string()).chain(args))
        .map(|c| c.planner)
        .map_err(|e| format!("the recorded replanner's flags: {}", e.to_string().trim()))
}
