//! Recovery searches replayed from a recording: every recovery event's tether and waypoint,
//! on the recorded map, with the planner configured from the recorded graph, searched again
//! in this process. Repeating each search and taking its median removes the scheduling noise
//! of a live run, so this is the figure to compare implementations with.

use std::collections::HashMap;
use std::time::Instant;

use nalgebra::Vector3;
use react_replanner::recovery::{Limits, search_towards};
use react_tether_model::taut::{TautTether, TetherParams};
use shared_types::topics::{MISSION_WAYPOINTS, PLANNER_REFERENCE, TETHER_PATH};
use shared_types::{PlannerReference, TetherPath, WaypointList};

use react_recording::mcap_read::{Loaded, RecordedMessage};
use react_recording::recorded::decode;

use super::BenchError;
use crate::Error;

/// One recovery event searched again.
#[derive(Debug, Clone)]
pub struct ReplayedSearch {
    /// Median time of the repeated search (ms).
    pub ms: f64,
    pub pivots_tried: usize,
    pub soft_limit: bool,
}

/// Replays every recovery event of `loaded`, each search `repeats` times.
pub fn replay(loaded: &Loaded, repeats: usize) -> Result<Vec<ReplayedSearch>, Error> {
    let grid = react_recording::recorded::map(loaded)?;
    let field = grid.view();
    let args = crate::recorded_run::planner_args(loaded)?;
    let seed = loaded
        .run
        .get("seed")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let config = args.config(seed)?;
    let refine = config.refine.ok_or(BenchError::NoRefine)?;
    let plan: WaypointList = loaded
        .messages
        .iter()
        .find(|m| m.topic == MISSION_WAYPOINTS.name)
        .and_then(decode)
        .ok_or(BenchError::NoMissionWaypoints)?;
    let tethers = tethers_by_cause(loaded);

    let mut replayed = Vec::new();
    let mut events = 0;
    for reference in loaded
        .messages
        .iter()
        .filter(|m| m.topic == PLANNER_REFERENCE.name)
        .filter_map(decode::<PlannerReference>)
    {
        if reference.recovery_events <= events {
            continue;
        }
        events = reference.recovery_events;
        let params = args.tether_params(grid.voxel_size);
        let tether = event_tether(&tethers, &reference, events, params)?;
        let waypoint = plan
            .waypoints
            .get(reference.waypoint_index as usize)
            .ok_or(BenchError::NoEventWaypoint {
                event: events,
                index: reference.waypoint_index,
            })?;
        let target = Vector3::from(waypoint.position);
        let clearance = config.clearance + config.tolerance;
        let (ms, found) = median_of(repeats, || {
            let limits = Limits {
                l_max: config.l_max,
                clearance,
                soft_limit: config.soft_limit,
            };
            search_towards(&field, &tether, target, &limits, Some(&refine)).map_err(|source| {
                Error::from(BenchError::EventSearch {
                    event: events,
                    source,
                })
            })
        })?;
        replayed.push(ReplayedSearch {
            ms,
            pivots_tried: found.evaluated,
            soft_limit: found.soft_limit,
        });
    }
    Ok(replayed)
}

/// Tethers by the rov/state they answer; decoded lazily, each one is 50 kB.
fn tethers_by_cause(loaded: &Loaded) -> HashMap<u64, &RecordedMessage> {
    loaded
        .messages
        .iter()
        .filter(|m| m.topic == TETHER_PATH.name)
        .filter_map(|m| Some((react_recording::recorded::cause_seq(m)?, m)))
        .collect()
}

/// The tether of recovery event `events`: the `tether/path` that answers the rov/state of
/// its `reference`.
fn event_tether(
    tethers: &HashMap<u64, &RecordedMessage>,
    reference: &PlannerReference,
    events: u32,
    params: TetherParams,
) -> Result<TautTether, Error> {
    let message = tethers
        .get(&reference.stamp.cause_seq)
        .and_then(|m| decode::<TetherPath>(m));
    let message = message.as_ref().ok_or(BenchError::NoEventTether {
        event: events,
        cause_seq: reference.stamp.cause_seq,
    })?;
    let tether = TautTether::from_message(message, params)
        .ok_or(BenchError::EmptyEventTether { event: events })?;
    Ok(tether)
}

/// Runs `search` `repeats` times (at least once), stopping at its first error: the median
/// time (ms) and the last result.
fn median_of<T>(
    repeats: usize,
    mut search: impl FnMut() -> Result<T, Error>,
) -> Result<(f64, T), Error> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let found = search()?;
        times.push(started.elapsed().as_secs_f64() * 1e3);
        last = Some(found);
    }
    let found = last.expect("at least one repeat");
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], found))
}
