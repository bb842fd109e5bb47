//! The disentanglement search (REACT's Algorithm 3): when the tether is longer than L_max,
//! find where to go back to so that the way on to the waypoint keeps it within L_max.
//!
//! The pivots are the tether's bends, searched backwards from the vehicle, then the anchor.
//! For each, the candidate path is the retrace along the tether to the pivot followed by the
//! shortest path (with clearance) from the pivot to the waypoint; the tether model simulates
//! the candidate from the current tether, and the first pivot whose simulated tether ends
//! within L_max wins — the least backtracking that works. If none does, the limit becomes
//! soft, as in the paper's basin test: the shortest path straight to the waypoint, or, with
//! [`SoftLimit::LeastTether`], whichever of that and the pivots' candidates ends with the
//! shortest tether: over the limit by as little as any way the search knows.
//!
//! [`search_refined`] then refines the chosen path ([`crate::refine`]) and keeps the refined
//! one only if the tether model still ends within L_max along it.

use nalgebra::Vector3;
use react_mapping::sdf::{SdfRef, push_out};
use react_tether::taut::TautTether;

/// Newton steps that move a tether bend out to a path's larger clearance.
pub const PUSH_STEPS: usize = 8;

use crate::paths_to::PathsTo;
use crate::refine::{RefineParams, refine};
use crate::shortest::PathError;

/// Where to go when no pivot keeps the tether within L_max.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum SoftLimit {
    /// The shortest path straight to the waypoint (the paper).
    #[default]
    Direct,
    /// The candidate, direct or by a pivot, that ends with the shortest tether.
    LeastTether,
}

/// The outcome of one search.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// Index into the tether's vertices of the chosen pivot; `None` when heading straight
    /// for the waypoint under the soft limit.
    pub pivot: Option<usize>,
    /// The path to follow, from the vehicle to the waypoint.
    pub path: Vec<Vector3<f64>>,
    /// Tether length at the end of the path, as the model predicts it (m).
    pub predicted_length: f64,
    /// No pivot kept the tether within L_max: heading straight for the waypoint.
    pub soft_limit: bool,
    /// Pivots tried.
    pub evaluated: usize,
}

/// Runs the search for `tether` (its vehicle end is where the vehicle is) towards `waypoint`.
pub fn search(
    field: &SdfRef,
    tether: &TautTether,
    waypoint: Vector3<f64>,
    l_max: f64,
    clearance: f64,
    soft_limit: SoftLimit,
) -> Result<Recovery, PathError> {
    let vertices = tether.vertices();
    let vehicle = tether.vehicle();
    let mut paths = PathsTo::new(field, waypoint, clearance)?;
    // Bends from the vehicle back, then the anchor.
    let pivots = (0..vertices.len() - 1).rev();
    let mut evaluated = 0;
    // Under the soft limit: the candidate that ends with the shortest tether.
    let mut shortest_over: Option<(f64, usize, Vec<Vector3<f64>>)> = None;
    for pivot in pivots {
        evaluated += 1;
        // A bend lies on the tether's clearance surface; the vehicle's path may want more.
        let from = push_out(field, vertices[pivot], clearance, PUSH_STEPS);
        let Ok(onward) = paths.rough_from(from) else {
            // No way on from this pivot: try the next one back.
            continue;
        };
        // Back along the tether to the pivot, then on to the waypoint.
        let retrace: Vec<Vector3<f64>> = vertices[pivot + 1..vertices.len() - 1]
            .iter()
            .rev()
            .map(|v| push_out(field, *v, clearance, PUSH_STEPS))
            .collect();
        let candidate = [retrace.as_slice(), &onward].concat();
        let end = tether.simulate(field, &candidate);
        if end.length() > l_max {
            if soft_limit == SoftLimit::LeastTether
                && shortest_over
                    .as_ref()
                    .is_none_or(|(length, ..)| end.length() < *length)
            {
                shortest_over = Some((end.length(), pivot, candidate));
            }
            continue;
        }
        // The rough path judged the pivot; the taut one is shorter to fly, and is kept if the
        // tether still ends within L_max along it.
        let taut = [retrace.as_slice(), &paths.taut(onward)].concat();
        let taut_end = tether.simulate(field, &taut);
        let (path, predicted_length) = if taut_end.length() <= l_max {
            (taut, taut_end.length())
        } else {
            (candidate, end.length())
        };
        return Ok(Recovery {
            pivot: Some(pivot),
            path: [&[vehicle], path.as_slice()].concat(),
            predicted_length,
            soft_limit: false,
            evaluated,
        });
    }
    let rough = paths.rough_from(vehicle)?;
    let path = paths.taut(rough);
    let predicted_length = tether.simulate(field, &path[1..]).length();
    if let Some((length, pivot, candidate)) = shortest_over
        && length < predicted_length
    {
        return Ok(Recovery {
            pivot: Some(pivot),
            path: [&[vehicle], candidate.as_slice()].concat(),
            predicted_length: length,
            soft_limit: true,
            evaluated,
        });
    }
    Ok(Recovery {
        pivot: None,
        path,
        predicted_length,
        soft_limit: true,
        evaluated,
    })
}

/// [`search`], then the refinement of the chosen path: offset, perturbation and smoothing,
/// collision-checked. The refined path replaces the raw one when the tether simulated along
/// it still ends within L_max (or, under the soft limit, no longer than along the raw one).
pub fn search_refined(
    field: &SdfRef,
    tether: &TautTether,
    waypoint: Vector3<f64>,
    l_max: f64,
    clearance: f64,
    soft_limit: SoftLimit,
    params: &RefineParams,
) -> Result<(Recovery, bool), PathError> {
    let mut found = search(field, tether, waypoint, l_max, clearance, soft_limit)?;
    let refined = refine(field, &found.path, clearance, params);
    if refined.attempt.is_none() {
        return Ok((found, false));
    }
    let length = tether.simulate(field, &refined.path[1..]).length();
    let acceptable = if found.soft_limit {
        length <= found.predicted_length + 1e-9
    } else {
        length <= l_max
    };
    if !acceptable {
        return Ok((found, false));
    }
    found.path = refined.path;
    found.predicted_length = length;
    Ok((found, true))
}
