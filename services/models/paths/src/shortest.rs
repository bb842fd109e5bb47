//! Shortest paths through free space that keep a clearance, on the SDF.
//!
//! A* on a lattice over the map (26-connected, spacing three voxels, Euclidean heuristic) finds
//! the way round the obstacles, and string pulling (each point joined to the farthest one it
//! sees) makes it any-angle: the *rough* path. Pulling that taut with the tether model — a
//! shortest path with clearance *is* a taut string — makes it hug the clearance surface as
//! the exact optimum does.
//!
//! The lattice is in [`crate::lattice`]; many starts to one goal, as Algorithm 3's pivots
//! ask, are served by [`crate::paths_to::PathsTo`], which judges candidates on rough paths
//! (the tether simulated along one ends where it would along the taut one: it pulls itself
//! taut) and pulls only the chosen one taut.

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, SdfRef};
use react_tether_model::taut::{TautTether, TetherParams};

use crate::lattice::Lattice;
pub use crate::path_error::PathError;

/// Passes that pull a rough path taut.
const SMOOTHING_PASSES: usize = 30;

/// The shortest path from `start` to `goal` keeping `clearance` from every surface. For many
/// starts to one goal, [`crate::paths_to::PathsTo`] shares the work.
pub fn shortest_path(
    field: &SdfRef,
    start: Vector3<f64>,
    goal: Vector3<f64>,
    clearance: f64,
) -> Result<Vec<Vector3<f64>>, PathError> {
    let lattice = Lattice::new(field, clearance);
    let rough = rough_between(&lattice, start, goal)?;
    Ok(pull_taut(&lattice, rough))
}

/// The any-angle path from `start` to `goal` on `lattice`: A*, string-pulled. Its segments
/// keep the lattice's clearance; its bends are not yet on the clearance surface.
pub fn rough_between(
    lattice: &Lattice,
    start: Vector3<f64>,
    goal: Vector3<f64>,
) -> Result<Vec<Vector3<f64>>, PathError> {
    lattice.check_start(start)?;
    lattice.check_goal(goal)?;
    if lattice.sees(start, goal) {
        return Ok(vec![start, goal]);
    }
    let from = lattice.nearest(start).ok_or(PathError::Unreachable)?;
    let to = lattice.nearest(goal).ok_or(PathError::Unreachable)?;
    let goal_point = lattice.at(to);
    let (lattice_path, _) = pathfinding::directed::astar::astar(
        &from,
        |&n| {
            let mut next = Vec::with_capacity(26);
            lattice.for_each_neighbour(n, |m, length| next.push((m, micrometres(length))));
            next
        },
        |&n| micrometres((lattice.at(n) - goal_point).norm()),
        |&n| n == to,
    )
    .ok_or(PathError::Unreachable)?;
    let mut points = Vec::with_capacity(lattice_path.len() + 2);
    points.push(start);
    points.extend(lattice_path.into_iter().map(|n| lattice.at(n)));
    points.push(goal);
    Ok(pull_strings(&points, |a, b| lattice.sees(a, b)))
}

/// Costs in micrometres: pathfinding wants an integer, totally ordered cost.
fn micrometres(length: f64) -> u64 {
    (length * 1e6) as u64
}

/// `path` pulled taut with the tether model, which keeps the clearance and slides the bends
/// onto the clearance surface; the ends stay where they are.
pub(crate) fn pull_taut(lattice: &Lattice, path: Vec<Vector3<f64>>) -> Vec<Vector3<f64>> {
    let params = TetherParams {
        clearance: lattice.clearance,
        delta: lattice.field.resolution(),
    };
    match TautTether::from_vertices(path.clone(), params) {
        Some(mut taut) => {
            taut.settle(lattice.field, SMOOTHING_PASSES);
            taut.vertices().to_vec()
        }
        None => path,
    }
}

/// String pulling: each kept point joined to the farthest later point it sees, so that the
/// path cuts every corner the free space allows. The ends are kept.
pub(crate) fn pull_strings(
    points: &[Vector3<f64>],
    sees: impl Fn(Vector3<f64>, Vector3<f64>) -> bool,
) -> Vec<Vector3<f64>> {
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    let mut kept = vec![first];
    let mut anchor = first;
    for j in 1..points.len().saturating_sub(1) {
        if !sees(anchor, points[j + 1]) {
            anchor = points[j];
            kept.push(anchor);
        }
    }
    if points.len() > 1 {
        kept.push(points[points.len() - 1]);
    }
    kept
}

/// Length of a polyline (m).
pub fn path_length(points: &[Vector3<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}
