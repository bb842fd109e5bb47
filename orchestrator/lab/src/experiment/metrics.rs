//! A run's figures, read from its recording: the paper's table columns, and the series the
//! plots draw.

use nalgebra::Vector3;
use serde::Serialize;
use shared_types::topics::{
    MISSION_STATUS, PLANNER_REFERENCE, ROV_STATE, SIM_COVERAGE, SIM_TETHER_TRUTH, TETHER_PATH,
};
use shared_types::{Coverage, MissionStatus, PlannerReference, RovState, TetherPath};

use crate::Error;
use crate::experiment::against_cable::{self, ModelAgainstCable, Tether};
use crate::stats::Percentiles;
use react_recording::mcap_read::{Loaded, RecordedMessage};
use react_recording::recorded::decode;

/// The figures of one run.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    pub planner: String,
    /// Mission time until the last waypoint (s); the whole run if it never got there.
    pub inspection_s: f64,
    /// From the last waypoint home, unwinding the tether (s); `None` if not got home.
    pub recovery_s: Option<f64>,
    pub total_s: f64,
    /// Share of the scene's surface area the camera saw (%), by the sim's metric (with
    /// occlusion unless the sim ran without it): the same for any tessellation fine enough
    /// for the camera.
    pub coverage_percent: f64,
    /// Share of the coverage surface's triangles the camera saw by the paper's metric (%):
    /// the centroid in range and in view, the triangle facing the camera, whatever lies in
    /// between. It depends on how the surface is tessellated, as the paper's figures do.
    pub coverage_paper: f64,
    /// The same share with occlusion: nothing of the scene between the camera and the
    /// centroid (%). `None` when the sim ran without occlusion.
    pub coverage_occluded: Option<f64>,
    /// Longest the tether model (`tether/path`, what the planner sees) got (m).
    pub max_tether_m: f64,
    /// Longest the sim's physical tether (`sim/tether_truth`) got, when it has one (m).
    pub max_physical_tether_m: Option<f64>,
    /// The model's tether when the mission ended (m): near the anchor distance once unwound.
    pub final_tether_m: f64,
    pub l_max_m: f64,
    /// Wraps of the model's tether that left the free end or edge of an obstacle.
    pub tether_slips: u32,
    /// Ticks where the model's length changed by more than the vehicle moved (+2 cm) with
    /// no slip: a taut tether cannot do that, so anything but 0 is a defect of the model.
    pub tether_jumps: u32,
    /// Largest distance of a bend of the model's tether from its clearance surface (m).
    pub max_bend_offset_m: f64,
    pub time_over_l_max_s: f64,
    pub recovery_events: u32,
    /// Each disentanglement search (ms); `None` without one.
    pub replanning_ms: Option<Percentiles>,
    /// The model's tether against the sim's physical cable, when the sim flew one on a
    /// winch.
    pub model_against_cable: Option<ModelAgainstCable>,
    /// Every tick of the planner (ms).
    pub planner_tick_ms: Percentiles,
    /// The planner gave up: no progress for its `--stuck-after`.
    pub stuck: bool,
    /// Home, mission done.
    pub completed: bool,
}

/// How the model's tether changed from one `tether/path` to the next.
#[derive(Debug, Default, PartialEq)]
pub struct TetherContinuity {
    pub slips: u32,
    pub jumps: u32,
    pub max_bend_offset: f64,
}

impl TetherContinuity {
    /// The jumps ([`react_tether_model::continuity::Continuity`]), slips and bend offsets of a
    /// run's `tether/path`, the vehicle end being the polyline's last node.
    pub fn of(paths: impl IntoIterator<Item = TetherPath>) -> Self {
        let mut continuity = react_tether_model::continuity::Continuity::default();
        let mut max_bend_offset: f64 = 0.0;
        for path in paths {
            let count = (path.node_count as usize).min(path.nodes.len());
            let Some(end) = count.checked_sub(1).map(|i| path.nodes[i].map(f64::from)) else {
                continue;
            };
            continuity.record(
                path.length,
                Vector3::from(end),
                path.slips,
                path.slipping != 0,
            );
            max_bend_offset = max_bend_offset.max(path.bend_offset);
        }
        TetherContinuity {
            slips: continuity.slips,
            jumps: continuity.jumps,
            max_bend_offset,
        }
    }
}

/// What the plots draw of a run.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// (mission time s, coverage %).
    pub coverage: Vec<(f64, f64)>,
    /// (mission time s, tether length m).
    pub tether: Vec<(f64, f64)>,
    /// (mission time s, the sim's physical tether's length m), from `sim/tether_truth`.
    pub physical_tether: Vec<(f64, f64)>,
    pub trajectory: Vec<Vector3<f64>>,
    /// The tether when the inspection ended (or at the end, if it never did).
    pub tether_at_inspection_end: Vec<Vector3<f64>>,
}

/// The figures and series of the run recorded in `loaded`, flown by `planner` with `l_max`.
pub fn of_run(loaded: &Loaded, planner: &str, l_max: f64) -> Result<(Metrics, Series), Error> {
    let on = |topic: &'static str| loaded.messages.iter().filter(move |m| m.topic == topic);
    let references: Vec<PlannerReference> = on(PLANNER_REFERENCE.name).filter_map(decode).collect();
    if references.is_empty() {
        return Err(Error::MissionNeverStarted);
    }
    let seconds = |ns: u64| ns as f64 * 1e-9;
    let homing = |r: &&PlannerReference| {
        r.mode == PlannerReference::MODE_RETURN_HOME || r.mode == PlannerReference::MODE_DONE
    };
    let last = mission_time(references.last().expect("not empty"));
    let inspection_end = references.iter().find(homing).map(mission_time);
    let done = references
        .iter()
        .find(|r| r.mode == PlannerReference::MODE_DONE)
        .map(mission_time);
    let time_over = time_over_l_max(&references, l_max);
    let PlannerTicks {
        mut ticks,
        mut searches,
        events,
    } = PlannerTicks::of(&references);
    let coverage_messages: Vec<Coverage> = on(SIM_COVERAGE.name).filter_map(decode).collect();
    let coverage: Vec<(f64, f64)> = coverage_messages
        .iter()
        .map(|c| (seconds(c.stamp.mission_time_ns), c.area_fraction * 100.0))
        .collect();
    let status: Vec<MissionStatus> = on(MISSION_STATUS.name).filter_map(decode).collect();
    let stuck = status
        .last()
        .is_some_and(|s| s.phase == MissionStatus::PHASE_FAILED);
    let continuity = TetherContinuity::of(on(TETHER_PATH.name).filter_map(decode::<TetherPath>));
    let metrics = Metrics {
        planner: planner.to_string(),
        inspection_s: inspection_end.unwrap_or(last),
        recovery_s: inspection_end.zip(done).map(|(start, end)| end - start),
        total_s: done.unwrap_or(last),
        coverage_percent: coverage.last().map_or(0.0, |c| c.1),
        coverage_paper: coverage_messages
            .last()
            .map_or(0.0, |c| c.paper_fraction * 100.0),
        coverage_occluded: coverage_messages
            .last()
            .filter(|c| c.occlusion == 1)
            .map(|c| c.fraction * 100.0),
        max_tether_m: references
            .iter()
            .map(|r| r.tether_length)
            .fold(0.0, f64::max),
        max_physical_tether_m: max_physical_tether(on(SIM_TETHER_TRUTH.name)),
        // At the mission's end, not at the last message: how many ticks the graph runs on
        // after it depends on how fast it is stopped.
        final_tether_m: references
            .iter()
            .find(|r| r.mode == PlannerReference::MODE_DONE)
            .or(references.last())
            .expect("not empty")
            .tether_length,
        l_max_m: l_max,
        tether_slips: continuity.slips,
        tether_jumps: continuity.jumps,
        max_bend_offset_m: continuity.max_bend_offset,
        time_over_l_max_s: time_over,
        recovery_events: events,
        replanning_ms: (!searches.is_empty()).then(|| Percentiles::of(&mut searches)),
        planner_tick_ms: Percentiles::of(&mut ticks),
        model_against_cable: model_against_cable(loaded)?,
        stuck,
        completed: done.is_some() && !stuck,
    };
    let series = series_of(loaded, &references, coverage, inspection_end);
    Ok((metrics, series))
}

/// The taut model against the physical cable, when the recorded graph's sim flew one on a
/// winch (`react-sim --cable --winch`): a winch holding a small tension keeps the cable near
/// taut, so its deployed length is what the model's should be. A cable of fixed length is
/// that long however far the vehicle is, its slack lying in loops, so neither its length nor
/// its lie is the model's to match. An obstacle lies between the two where a ruling between
/// them goes two voxels into the recorded map, when the map is signed.
fn model_against_cable(loaded: &Loaded) -> Result<Option<ModelAgainstCable>, Error> {
    let sim_args = match loaded.run.get("graph") {
        Some(text) => react_supervisor::graph::node_args(text, "react-sim")?.unwrap_or_default(),
        None => Vec::new(),
    };
    if !["--cable", "--winch"]
        .iter()
        .all(|flag| sim_args.iter().any(|a| a == flag))
    {
        return Ok(None);
    }
    let tethers = |topic: &'static str| -> Vec<Tether> {
        loaded
            .messages
            .iter()
            .filter(|m| m.topic == topic)
            .filter_map(decode::<TetherPath>)
            .map(|p| Tether::of(&p))
            .collect()
    };
    // A scan's map may be unsigned (it enclosed no volume): nothing is known to be inside.
    let map = react_recording::recorded::map(loaded)
        .ok()
        .filter(|m| m.values.iter().any(|&v| v < 0.0));
    let view = map.as_ref().map(|m| m.view());
    let depth = 2.0 * map.as_ref().map_or(0.05, |m| m.voxel_size);
    Ok(against_cable::compare(
        &tethers(TETHER_PATH.name),
        &tethers(SIM_TETHER_TRUTH.name),
        view.as_ref(),
        depth,
    ))
}

/// The mission time of a planner reference (s).
fn mission_time(r: &PlannerReference) -> f64 {
    r.stamp.mission_time_ns as f64 * 1e-9
}

/// How long the tether was longer than `l_max` (s), each reference's length holding until
/// the next.
fn time_over_l_max(references: &[PlannerReference], l_max: f64) -> f64 {
    let mut time_over = 0.0;
    for w in references.windows(2) {
        if w[0].tether_length > l_max {
            time_over += mission_time(&w[1]) - mission_time(&w[0]);
        }
    }
    time_over
}

/// The planner's tick times, and the ticks that ran a disentanglement search.
struct PlannerTicks {
    /// Every tick's planning time (ms).
    ticks: Vec<f64>,
    /// The planning time of each tick that raised the recovery event count (ms).
    searches: Vec<f64>,
    /// Recovery events in all.
    events: u32,
}

impl PlannerTicks {
    /// The ticks of `references`, in order.
    fn of(references: &[PlannerReference]) -> Self {
        let mut searches = Vec::new();
        let mut ticks = Vec::with_capacity(references.len());
        let mut events = 0;
        for r in references {
            let ms = r.planning_time_ns as f64 * 1e-6;
            ticks.push(ms);
            if r.recovery_events > events {
                events = r.recovery_events;
                searches.push(ms);
            }
        }
        PlannerTicks {
            ticks,
            searches,
            events,
        }
    }
}

/// The length field of a recorded `TetherPath`, read without decoding its nodes.
fn length_of(m: &RecordedMessage) -> Option<f64> {
    let at = std::mem::offset_of!(TetherPath, length);
    let bytes = m.data.get(at..at + 8)?;
    Some(f64::from_le_bytes(bytes.try_into().ok()?))
}

/// The longest the sim's physical tether got (m), read off the length field of each
/// `sim/tether_truth`; `None` without one.
fn max_physical_tether<'a>(truths: impl Iterator<Item = &'a RecordedMessage>) -> Option<f64> {
    truths.filter_map(length_of).reduce(f64::max)
}

/// What the plots draw of the run in `loaded`, its `coverage` already read and its
/// inspection ended at `inspection_end` (s), if it did.
fn series_of(
    loaded: &Loaded,
    references: &[PlannerReference],
    coverage: Vec<(f64, f64)>,
    inspection_end: Option<f64>,
) -> Series {
    let on = |topic: &'static str| loaded.messages.iter().filter(move |m| m.topic == topic);
    let inspection_end_ns = inspection_end.map(|t| (t * 1e9) as u64);
    let tethers: Vec<TetherPath> = on(TETHER_PATH.name)
        .filter(|m| inspection_end_ns.is_none_or(|end| m.publish_time <= end))
        .filter_map(decode)
        .collect();
    Series {
        coverage,
        tether: references
            .iter()
            .map(|r| (mission_time(r), r.tether_length))
            .collect(),
        physical_tether: on(SIM_TETHER_TRUTH.name)
            .filter_map(|m| {
                let stamp = decode::<shared_types::Stamp>(m)?;
                Some((stamp.mission_time_ns as f64 * 1e-9, length_of(m)?))
            })
            .collect(),
        trajectory: on(ROV_STATE.name)
            .filter_map(decode::<RovState>)
            .map(|s| Vector3::from(s.position))
            .collect(),
        tether_at_inspection_end: tethers
            .last()
            .map(|t| Tether::of(t).nodes)
            .unwrap_or_default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_continuity_of_a_run_is_read_off_its_tether_paths() {
        let path = |end: f32, length: f64, slips: u32, offset: f64| {
            let mut p = TetherPath::zeroed();
            p.node_count = 2;
            p.nodes[1] = [end, 0.0, 0.0];
            (p.length, p.slips, p.bend_offset) = (length, slips, offset);
            p
        };
        let run = [
            path(1.0, 1.0, 0, 0.0),
            path(1.02, 0.9, 0, 0.01),
            path(1.04, 0.5, 1, 0.0),
        ];
        let continuity = TetherContinuity::of(run);
        assert_eq!((continuity.jumps, continuity.slips), (1, 1));
        assert_eq!(continuity.max_bend_offset, 0.01);
    }
}
