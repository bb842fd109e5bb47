//! Recovery searches replayed from a recording: every recovery event's tether and waypoint,
//! on the recorded map, with the planner configured from the recorded graph, searched again
//! in this process. Repeating each search and taking its median removes the scheduling noise
//! of a live run, so this is the figure to compare implementations with.

use std::collections::HashMap;
use std::time::Instant;

use clap::Parser;
use nalgebra::Vector3;
use react_mapping::sdf::SdfGrid;
use react_replanner::recovery::search_refined;
use react_replanner::settings::PlannerArgs;
use react_tether::taut::TautTether;
use shared_types::{PlainBytes, PlannerReference, SdfHeader, TetherPath, WaypointList};

use crate::mcap_read::{Loaded, RecordedMessage};

/// One recovery event searched again.
#[derive(Debug, Clone)]
pub struct ReplayedSearch {
    /// Median time of the repeated search (ms).
    pub ms: f64,
    pub pivots_tried: usize,
    pub soft_limit: bool,
}

#[derive(Parser, Debug)]
struct ReplannerCommandLine {
    #[command(flatten)]
    planner: PlannerArgs,
}

/// The `stamp.cause_seq` of a recorded message (every message starts with its stamp), read
/// without decoding the rest.
fn cause_seq(message: &RecordedMessage) -> Option<u64> {
    let offset = std::mem::offset_of!(shared_types::Stamp, cause_seq);
    let bytes = message.data.get(offset..offset + 8)?;
    Some(u64::from_le_bytes(bytes.try_into().ok()?))
}

/// A fixed-layout message from its recorded bytes.
pub fn decode<T: PlainBytes>(message: &RecordedMessage) -> Option<T> {
    let mut bytes = message.data.clone();
    bytes.resize(size_of::<T>(), 0);
    T::from_bytes(&bytes)
}

/// Replays every recovery event of `loaded`, each search `repeats` times.
pub fn replay(loaded: &Loaded, repeats: usize) -> Result<Vec<ReplayedSearch>, String> {
    let grid = recorded_map(loaded)?;
    let field = grid.view();
    let args = recorded_planner_args(loaded)?;
    let seed = loaded
        .run
        .get("seed")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let config = args.config(seed)?;
    let refine = config
        .refine
        .ok_or("the recorded replanner ran with --no-refine")?;
    let plan: WaypointList = loaded
        .messages
        .iter()
        .find(|m| m.topic == "mission/waypoints")
        .and_then(decode)
        .ok_or("the recording has no mission/waypoints")?;
    // Tethers by the rov/state they answer; decoded lazily, each one is 50 kB.
    let tethers: HashMap<u64, &RecordedMessage> = loaded
        .messages
        .iter()
        .filter(|m| m.topic == "tether/path")
        .filter_map(|m| Some((cause_seq(m)?, m)))
        .collect();

    let mut replayed = Vec::new();
    let mut events = 0;
    for reference in loaded
        .messages
        .iter()
        .filter(|m| m.topic == "planner/reference")
        .filter_map(decode::<PlannerReference>)
    {
        if reference.recovery_events <= events {
            continue;
        }
        events = reference.recovery_events;
        let message = tethers
            .get(&reference.stamp.cause_seq)
            .and_then(|m| decode::<TetherPath>(m));
        let message = message.as_ref().ok_or_else(|| {
            format!(
                "recovery event {events}: no tether/path answers rov/state seq {}",
                reference.stamp.cause_seq
            )
        })?;
        let tether = TautTether::from_message(message, args.tether_params(grid.voxel_size))
            .ok_or_else(|| format!("recovery event {events}: an empty tether"))?;
        let waypoint = plan
            .waypoints
            .get(reference.waypoint_index as usize)
            .ok_or_else(|| {
                format!(
                    "recovery event {events}: no waypoint {}",
                    reference.waypoint_index
                )
            })?;
        let target = Vector3::from(waypoint.position);
        let clearance = config.clearance + config.tolerance;
        let mut times = Vec::with_capacity(repeats);
        let mut last = None;
        for _ in 0..repeats.max(1) {
            let started = Instant::now();
            let found = search_refined(&field, &tether, target, config.l_max, clearance, &refine)
                .map_err(|e| format!("recovery event {events}: {e}"))?;
            times.push(started.elapsed().as_secs_f64() * 1e3);
            last = Some(found.0);
        }
        let found = last.expect("at least one repeat");
        times.sort_by(f64::total_cmp);
        replayed.push(ReplayedSearch {
            ms: times[times.len() / 2],
            pivots_tried: found.evaluated,
            soft_limit: found.soft_limit,
        });
    }
    Ok(replayed)
}

/// The map the run planned on: the recorded `map/sdf` (its header, then its voxels).
fn recorded_map(loaded: &Loaded) -> Result<SdfGrid, String> {
    let message = loaded
        .messages
        .iter()
        .find(|m| m.topic == "map/sdf")
        .ok_or("the recording has no map/sdf")?;
    let header_len = size_of::<SdfHeader>();
    let header = message
        .data
        .get(..header_len)
        .and_then(SdfHeader::from_bytes)
        .ok_or("map/sdf: shorter than its header")?;
    let values: Vec<f32> = message.data[header_len..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("chunks of 4")))
        .collect();
    if values.len() != header.voxel_count() {
        return Err(format!(
            "map/sdf: {} voxels recorded for dims {:?}",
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

/// The recorded graph's `react-replanner` flags, parsed as the replanner parses them.
fn recorded_planner_args(loaded: &Loaded) -> Result<PlannerArgs, String> {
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
