//! Shortest paths through free space that keep a clearance, on the SDF.
//!
//! A* on a lattice over the map (26-connected, spacing three voxels, Euclidean heuristic) finds
//! the way round the obstacles; the lattice path is then pulled taut with the tether model —
//! a shortest path with clearance *is* a taut string — which makes it any-angle and hugs the
//! clearance surface as the exact optimum does, instead of following the lattice.

use nalgebra::Vector3;
use react_mapping::sdf::{DistanceField, SdfRef, line_of_sight};
use react_tether::taut::{TautTether, TetherParams};

/// Why there is no path.
#[derive(Debug, Clone, PartialEq)]
pub enum PathError {
    StartInCollision { start: Vector3<f64>, distance: f64 },
    GoalInCollision { goal: Vector3<f64>, distance: f64 },
    OutsideMap { point: Vector3<f64> },
    Unreachable,
}

impl std::fmt::Display for PathError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = |v: &Vector3<f64>| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
        match self {
            PathError::StartInCollision { start, distance } => {
                write!(
                    f,
                    "start {} is {distance:.3} m from a surface, inside the clearance",
                    p(start)
                )
            }
            PathError::GoalInCollision { goal, distance } => {
                write!(
                    f,
                    "goal {} is {distance:.3} m from a surface, inside the clearance",
                    p(goal)
                )
            }
            PathError::OutsideMap { point } => write!(f, "{} lies outside the map", p(point)),
            PathError::Unreachable => write!(f, "no path keeps the clearance from start to goal"),
        }
    }
}

impl std::error::Error for PathError {}

/// Lattice spacing in voxels: coarse enough to search fast. Nodes and edge midpoints must keep
/// the clearance, so a passage narrower than the clearance zone plus about one lattice step
/// (15 cm at 5 cm voxels) can be missed and reported unreachable: conservative, never unsafe.
const LATTICE_VOXELS: f64 = 3.0;
/// Passes that pull the lattice path taut.
const SMOOTHING_PASSES: usize = 30;

/// The shortest path from `start` to `goal` keeping `clearance` from every surface.
pub fn shortest_path(
    field: &SdfRef,
    start: Vector3<f64>,
    goal: Vector3<f64>,
    clearance: f64,
) -> Result<Vec<Vector3<f64>>, PathError> {
    let bounds = field.bounds();
    for point in [start, goal] {
        if (0..3).any(|a| point[a] < bounds.min[a] || point[a] > bounds.max[a]) {
            return Err(PathError::OutsideMap { point });
        }
    }
    let tolerance = field.resolution() * 0.25;
    let (ds, dg) = (field.distance(start), field.distance(goal));
    if ds < clearance - tolerance {
        return Err(PathError::StartInCollision {
            start,
            distance: ds,
        });
    }
    if dg < clearance - tolerance {
        return Err(PathError::GoalInCollision { goal, distance: dg });
    }
    if line_of_sight(field, start, goal, clearance - tolerance, 2.0 * tolerance) {
        return Ok(vec![start, goal]);
    }

    let h = field.resolution() * LATTICE_VOXELS;
    let origin = Vector3::from(bounds.min);
    let size = [0, 1, 2].map(|a| ((bounds.max[a] - bounds.min[a]) / h).floor() as i32);
    let at = |n: (i32, i32, i32)| origin + Vector3::new(n.0 as f64, n.1 as f64, n.2 as f64) * h;
    let free = |n: (i32, i32, i32)| {
        n.0 >= 0
            && n.1 >= 0
            && n.2 >= 0
            && n.0 <= size[0]
            && n.1 <= size[1]
            && n.2 <= size[2]
            && field.distance(at(n)) >= clearance
    };
    // The lattice nodes nearest the ends that see them.
    let nearest = |p: Vector3<f64>| {
        let base = (p - origin) / h;
        let (bx, by, bz) = (
            base.x.floor() as i32,
            base.y.floor() as i32,
            base.z.floor() as i32,
        );
        let mut best: Option<((i32, i32, i32), f64)> = None;
        for dx in -1..=2 {
            for dy in -1..=2 {
                for dz in -1..=2 {
                    let n = (bx + dx, by + dy, bz + dz);
                    let d = (at(n) - p).norm();
                    if free(n)
                        && best.is_none_or(|(_, b)| d < b)
                        && line_of_sight(field, p, at(n), clearance - tolerance, 2.0 * tolerance)
                    {
                        best = Some((n, d));
                    }
                }
            }
        }
        best.map(|(n, _)| n)
    };
    let from = nearest(start).ok_or(PathError::Unreachable)?;
    let to = nearest(goal).ok_or(PathError::Unreachable)?;
    let goal_point = at(to);
    // Costs in micrometres: pathfinding wants an integer, totally ordered cost.
    let cost = |a: Vector3<f64>, b: Vector3<f64>| ((a - b).norm() * 1e6) as u64;
    let (lattice_path, _) = pathfinding::directed::astar::astar(
        &from,
        |&n| {
            let here = at(n);
            let mut next = Vec::with_capacity(26);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let m = (n.0 + dx, n.1 + dy, n.2 + dz);
                        if m != n && free(m) && field.distance((here + at(m)) * 0.5) >= clearance {
                            next.push((m, cost(here, at(m))));
                        }
                    }
                }
            }
            next
        },
        |&n| cost(at(n), goal_point),
        |&n| n == to,
    )
    .ok_or(PathError::Unreachable)?;

    let mut points = Vec::with_capacity(lattice_path.len() + 2);
    points.push(start);
    points.extend(lattice_path.into_iter().map(at));
    points.push(goal);
    // Pull it taut: the tether model keeps the clearance and slides along surfaces.
    let params = TetherParams {
        clearance,
        delta: field.resolution(),
    };
    let mut taut = TautTether::from_vertices(points, params).ok_or(PathError::Unreachable)?;
    taut.settle(field, SMOOTHING_PASSES);
    Ok(taut.vertices().to_vec())
}

/// Length of a polyline (m).
pub fn path_length(points: &[Vector3<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}
