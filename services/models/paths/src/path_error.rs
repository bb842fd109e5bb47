//! Why a shortest path with clearance does not exist: shared by the lattice, which checks
//! starts and goals, and the searches over it.

use nalgebra::Vector3;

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
