//! The disentanglement search (REACT's Algorithm 3): when the tether is longer than L_max,
//! find where to go back to so that the way on to the waypoint keeps it within L_max.
//!
//! The pivots are the tether's bends, searched backwards from the vehicle, then the anchor.
//! For each, the candidate path is the retrace along the tether to the pivot (the tether
//! offset out to the path's clearance, a point every [`OFFSET_SPACING`], joined round the
//! obstacle where a straight leg would still cut into it) followed by the shortest path
//! (with clearance) from the pivot to the waypoint; the tether model simulates
//! the candidate from the current tether, and the first pivot whose simulated tether ends
//! within L_max wins — the least backtracking that works. If none does, the limit becomes
//! soft, as in the paper's basin test: the shortest path straight to the waypoint, or, with
//! [`SoftLimit::LeastTether`], whichever of that and the pivots' candidates ends with the
//! shortest tether: over the limit by as little as any way the search knows.
//!
//! [`search_refined`] then refines the chosen path ([`crate::refine`]) and keeps the refined
//! one only if the tether model still ends within L_max along it.

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, SdfRef, line_of_sight, push_out};
use react_tether_model::taut::TautTether;

/// Newton steps that move a tether bend out to a path's larger clearance.
pub const PUSH_STEPS: usize = 8;
/// The way back follows the tether's segments offset out to the path's clearance, a point
/// this often (m).
const OFFSET_SPACING: f64 = 0.25;
/// Pivots tried at most this close together along the tether (m): an arc round a pipe has a
/// bend every 0.2–0.3 m, and neighbouring bends of one arc make the same pivot.
const PIVOT_SPACING: f64 = 0.5;

use crate::refine::{RefineParams, refine};
use react_paths::lattice::Lattice;
use react_paths::paths_to::PathsTo;
use react_paths::shortest::{PathError, rough_between};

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

/// What a recovery must respect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The tether length limit L_max (m).
    pub l_max: f64,
    /// The clearance the vehicle's paths keep (m).
    pub clearance: f64,
    /// Where to go when no pivot keeps the tether within L_max.
    pub soft_limit: SoftLimit,
}

/// Runs the search for `tether` (its vehicle end is where the vehicle is) towards `waypoint`.
pub fn search(
    field: &SdfRef,
    tether: &TautTether,
    waypoint: Vector3<f64>,
    limits: &Limits,
) -> Result<Recovery, PathError> {
    let Limits {
        l_max,
        clearance,
        soft_limit,
    } = *limits;
    let vertices = tether.vertices();
    let vehicle = tether.vehicle();
    let mut paths = PathsTo::new(field, waypoint, clearance)?;
    // Bends from the vehicle back, then the anchor.
    let pivots = (0..vertices.len() - 1).rev();
    let mut evaluated = 0;
    // Under the soft limit: the candidate that ends with the shortest tether.
    let mut shortest_over: Option<(f64, usize, Vec<Vector3<f64>>)> = None;
    // Back along the tether from the vehicle, bend by bend, as far as the pivots have gone;
    // it ends at the last pivot tried.
    let mut way_back: Vec<Vector3<f64>> = Vec::new();
    // Tether length since the last pivot tried.
    let mut since_tried = f64::INFINITY;
    // The tether simulated along `way_back` as far as the last pivot tried: every candidate
    // starts with the retrace to its pivot, which extends the last one's, so each point of
    // the way back is simulated once however many pivots are tried.
    let mut retraced = tether.clone();
    let mut retraced_to = 0;
    for pivot in pivots {
        // A bend lies on the tether's clearance surface; the vehicle's path may want more.
        let from = push_out(field, vertices[pivot], clearance, PUSH_STEPS);
        // Along the tether's segment from the last bend passed, offset out to the path's
        // clearance: the same side of every pipe as the tether itself.
        let (near, far) = (vertices[pivot + 1], vertices[pivot]);
        let start = way_back.last().copied().unwrap_or(vehicle);
        let offset = offset_segment(field, paths.lattice(), clearance, start, (near, far), from);
        way_back.extend(offset);
        since_tried += (far - near).norm();
        if pivot > 0 && since_tried < PIVOT_SPACING {
            continue;
        }
        since_tried = 0.0;
        evaluated += 1;
        let Ok(onward) = paths.rough_from(from) else {
            // No way on from this pivot: try the next one back.
            continue;
        };
        // Back along the tether to the pivot, then on to the waypoint.
        let retrace = &way_back[..way_back.len() - 1];
        for p in &retrace[retraced_to..] {
            retraced.update(field, *p);
        }
        retraced_to = retrace.len();
        match judge(&paths, field, &retraced, retrace, onward, l_max) {
            Judged::Within(path, predicted_length) => {
                return Ok(Recovery {
                    pivot: Some(pivot),
                    path: [&[vehicle], path.as_slice()].concat(),
                    predicted_length,
                    soft_limit: false,
                    evaluated,
                });
            }
            Judged::Over(candidate, length) => {
                if soft_limit == SoftLimit::LeastTether
                    && shortest_over
                        .as_ref()
                        .is_none_or(|(shortest, ..)| length < *shortest)
                {
                    shortest_over = Some((length, pivot, candidate));
                }
            }
        }
    }
    under_soft_limit(&mut paths, field, tether, shortest_over, evaluated)
}

/// The points after `start` of the way back along the tether's segment from `near` to `far`,
/// offset out to the path's clearance a point every [`OFFSET_SPACING`]; it ends at `from`,
/// the bend at `far` pushed out.
fn offset_segment(
    field: &SdfRef,
    lattice: &Lattice,
    clearance: f64,
    start: Vector3<f64>,
    (near, far): (Vector3<f64>, Vector3<f64>),
    from: Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let mut way: Vec<Vector3<f64>> = Vec::new();
    let pieces = ((far - near).norm() / OFFSET_SPACING).ceil().max(1.0) as usize;
    for k in 1..=pieces {
        let on_tether = near + (far - near) * (k as f64 / pieces as f64);
        let out = if k == pieces {
            from
        } else {
            push_out(field, on_tether, clearance, PUSH_STEPS)
        };
        let last = way.last().copied().unwrap_or(start);
        way.extend(leg(lattice, last, out));
    }
    way
}

/// What a pivot's candidate came to.
enum Judged {
    /// The tether ends within L_max: the path after the vehicle, and the predicted length.
    Within(Vec<Vector3<f64>>, f64),
    /// The tether ends over L_max: the candidate after the vehicle, and its predicted length.
    Over(Vec<Vector3<f64>>, f64),
}

/// Judges the candidate that follows `retrace` back to a pivot and then `onward`, with
/// `retraced` the tether simulated along `retrace`.
fn judge(
    paths: &PathsTo,
    field: &SdfRef,
    retraced: &TautTether,
    retrace: &[Vector3<f64>],
    onward: Vec<Vector3<f64>>,
    l_max: f64,
) -> Judged {
    let end = retraced.simulate(field, &onward);
    let candidate = [retrace, &onward].concat();
    if end.length() > l_max {
        return Judged::Over(candidate, end.length());
    }
    // The rough path judged the pivot; the taut one is shorter to fly, and is kept if the
    // tether still ends within L_max along it.
    let taut_onward = paths.taut(onward);
    let taut_end = retraced.simulate(field, &taut_onward);
    let taut = [retrace, &taut_onward].concat();
    if taut_end.length() <= l_max {
        Judged::Within(taut, taut_end.length())
    } else {
        Judged::Within(candidate, end.length())
    }
}

/// No pivot kept the tether within L_max: the shortest path straight to the waypoint, or
/// the candidate over the limit that ends with a shorter tether (`shortest_over`, under
/// [`SoftLimit::LeastTether`]).
fn under_soft_limit(
    paths: &mut PathsTo,
    field: &SdfRef,
    tether: &TautTether,
    shortest_over: Option<(f64, usize, Vec<Vector3<f64>>)>,
    evaluated: usize,
) -> Result<Recovery, PathError> {
    let vehicle = tether.vehicle();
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

/// The points after `from` of the vehicle's way to `to`: straight if the two see each other
/// with the lattice's clearance to within a voxel, else round by the shortest path. The
/// voxel of slack keeps the straight legs that only graze the clearance, as a chord between
/// two points on a pipe does.
///
/// Why the way back is not just the bends pushed out, joined straight: two bends far round
/// a pipe junction may not see each other, and the straight leg between them cuts into the
/// tether's own clearance; the tether model then, rightly, winds the tether the other way
/// round instead of unwinding it. On FC-Planner's pipe a retrace to the anchor made the
/// tether 17.6 m long instead of zero, and no pivot worked. Offsetting the tether itself
/// keeps the way on the tether's side of every pipe, and the legs short, so that a leg that
/// must go round goes round locally, not by another side of the structure.
fn leg(lattice: &Lattice, from: Vector3<f64>, to: Vector3<f64>) -> Vec<Vector3<f64>> {
    let voxel = lattice.field.resolution();
    if line_of_sight(
        lattice.field,
        from,
        to,
        lattice.clearance - voxel,
        voxel * 0.5,
    ) {
        return vec![to];
    }
    match rough_between(lattice, from, to) {
        Ok(path) => path[1..].to_vec(),
        // The vehicle or the bend is inside the path's clearance: as straight as before.
        Err(_) => vec![to],
    }
}

/// The search as the planner runs it: refined when `refine` is given, and towards a waypoint
/// closer to the structure than `clearance` (FC-Planner's hug it) from just outside it,
/// the waypoint itself appended as a last short hop. Refused as a goal, such a waypoint left
/// the vehicle flying on over L_max with no search at all.
pub fn search_towards(
    field: &SdfRef,
    tether: &TautTether,
    waypoint: Vector3<f64>,
    limits: &Limits,
    refine: Option<&RefineParams>,
) -> Result<Recovery, PathError> {
    let clearance = limits.clearance;
    let goal = if field.distance(waypoint) < clearance {
        push_out(field, waypoint, clearance, PUSH_STEPS)
    } else {
        waypoint
    };
    let mut found = match refine {
        Some(params) => search_refined(field, tether, goal, limits, params)?.0,
        None => search(field, tether, goal, limits)?,
    };
    if goal != waypoint {
        found.path.push(waypoint);
    }
    Ok(found)
}

/// [`search`], then the refinement of the chosen path: offset, perturbation and smoothing,
/// collision-checked. The refined path replaces the raw one when the tether simulated along
/// it still ends within L_max (or, under the soft limit, no longer than along the raw one).
pub fn search_refined(
    field: &SdfRef,
    tether: &TautTether,
    waypoint: Vector3<f64>,
    limits: &Limits,
    params: &RefineParams,
) -> Result<(Recovery, bool), PathError> {
    let mut found = search(field, tether, waypoint, limits)?;
    let refined = refine(field, &found.path, limits.clearance, params);
    if refined.attempt.is_none() {
        return Ok((found, false));
    }
    let length = tether.simulate(field, &refined.path[1..]).length();
    let acceptable = if found.soft_limit {
        length <= found.predicted_length + 1e-9
    } else {
        length <= limits.l_max
    };
    // A refinement that turns more sharply than a clear path found (one that already follows
    // the tether's dense bends round a pipe) is no refinement.
    let sharper = crate::refine::max_curvature(&refined.path)
        > crate::refine::max_curvature(&found.path)
        && crate::refine::is_clear(field, &found.path, limits.clearance);
    if !acceptable || sharper {
        return Ok((found, false));
    }
    found.path = refined.path;
    found.predicted_length = length;
    Ok((found, true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use react_sdf::sdf::{Bounds, SdfGrid};

    /// A wall 0.5 m thick, from below the map up to z = 2 m, across the whole map in y: the
    /// only way from one side to the other is over its top.
    fn wall() -> SdfGrid {
        let bounds = Bounds {
            min: [-2.0, -1.0, 0.0],
            max: [2.0, 1.0, 3.5],
        };
        SdfGrid::sample(&bounds, 0.05, |[x, _, z]| {
            let (dx, dz) = (x.abs() - 0.25, z - 2.0);
            if dx > 0.0 && dz > 0.0 {
                dx.hypot(dz)
            } else {
                dx.max(dz)
            }
        })
    }

    fn lowest_clearance(field: &SdfRef, from: Vector3<f64>, way: &[Vector3<f64>]) -> f64 {
        std::iter::once(from)
            .chain(way.iter().copied())
            .collect::<Vec<_>>()
            .windows(2)
            .flat_map(|w| (0..=100).map(move |k| w[0] + (w[1] - w[0]) * (k as f64 / 100.0)))
            .map(|p| field.distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The leg at height `z` from x = −1 m to x = 1 m, across the [`wall`] at 0.45 m
    /// clearance, and the least clearance along it.
    fn leg_over_the_wall(z: f64) -> (Vec<Vector3<f64>>, f64) {
        let grid = wall();
        let field = grid.view();
        let lattice = Lattice::new(&field, 0.45);
        let (from, to) = (Vector3::new(-1.0, 0.0, z), Vector3::new(1.0, 0.0, z));
        let way = leg(&lattice, from, to);
        let lowest = lowest_clearance(&field, from, &way);
        (way, lowest)
    }

    #[test]
    fn a_leg_between_two_sides_of_a_wall_goes_over_it_keeping_the_clearance() {
        let (way, lowest) = leg_over_the_wall(1.0);
        assert_eq!(way.last(), Some(&Vector3::new(1.0, 0.0, 1.0)));
        assert!(way.len() >= 2, "straight through the wall: {way:?}");
        assert!(
            lowest >= 0.45 - 0.05,
            "the way comes {lowest:.3} m from the wall"
        );
        assert!(way.iter().any(|p| p.z > 2.3), "not over the top: {way:?}");
    }

    #[test]
    fn a_leg_that_only_grazes_the_clearance_stays_straight() {
        // Over the top at 0.42 m: within a voxel of the clearance.
        let (way, _) = leg_over_the_wall(2.42);
        assert_eq!(way, vec![Vector3::new(1.0, 0.0, 2.42)]);
        // At 0.3 m it would cut into the clearance: it climbs.
        let (way, lowest) = leg_over_the_wall(2.3);
        assert!(way.len() >= 2, "{way:?}");
        assert!(lowest >= 0.45 - 0.05);
    }
}
