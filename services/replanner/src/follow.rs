//! Following a planned path (a recovery, the way home): which of its points the vehicle has
//! passed, and which to send the controller.
//!
//! A path's points are [`crate::planner`]'s 0.3 m apart, so that the vehicle keeps to the
//! planned line. Sent one by one, each is a target the controller brakes for (its reference
//! stops at the target), and the vehicle crawled along recovery paths at three quarters of
//! its cruise speed. So the controller gets a carrot: the farthest point within
//! [`CARROT_REACH`] along the path that the vehicle sees with its clearance, and every point
//! before it as well, on a stretch that turns by at most [`MAX_TURN`].
//!
//! Corners must be flown, not cut. A recovery path often goes back round a bend of the
//! tether and returns beside its own way out: the U-turn there is what unwinds the tether,
//! and a vehicle that cut it by a few decimetres came back with the tether still wound
//! (ending at 9.98 m where the model predicted 5.69 m for the path). So the carrot stops at
//! the first corner, and a corner is passed only within the reach tolerance.

use nalgebra::Vector3;
use react_sdf::sdf::{SdfRef, line_of_sight};

/// How far along the path the carrot may be (m): about what the controller's horizon covers
/// at cruise speed (0.5 m/s × 2 s), so that it does not brake before it.
pub const CARROT_REACH: f64 = 1.0;

/// The most a path may turn between the vehicle's next point and the carrot (rad, 30°);
/// a point where it turns more is a corner.
pub const MAX_TURN: f64 = std::f64::consts::PI / 6.0;

/// A point counts as passed within this distance (m) once the vehicle is beyond it along the
/// path, though never within the reach tolerance of it: flying straight to the carrot
/// misses the points on the way by a little.
const PASS_RADIUS: f64 = 0.6;

/// The turn of `path` at point `j` (rad): between the legs into it and out of it; none at
/// the ends.
fn turn_at(path: &[Vector3<f64>], j: usize) -> f64 {
    if j == 0 || j + 1 >= path.len() {
        return 0.0;
    }
    let (into, out) = (path[j] - path[j - 1], path[j + 1] - path[j]);
    if into.norm() < 1e-12 || out.norm() < 1e-12 {
        return 0.0;
    }
    into.angle(&out)
}

/// The index of the first point of `path` from `next` on that the vehicle at `position` has
/// not passed. A point is passed when the vehicle is within `tolerance` of it, or near it and
/// beyond it along the path (a corner only within `tolerance`), or has passed a later one on
/// the same stretch: a vehicle that flew straight to the carrot left the points before it a
/// metre away. The last point must be reached within `tolerance`.
pub fn first_unpassed(
    path: &[Vector3<f64>],
    next: usize,
    position: Vector3<f64>,
    tolerance: f64,
) -> usize {
    let passed = |j: usize, corner: bool| {
        let point = path[j];
        let distance = (point - position).norm();
        let beyond = path
            .get(j + 1)
            .is_some_and(|after| (position - point).dot(&(after - point)) > 0.0);
        distance <= tolerance || (!corner && beyond && distance <= PASS_RADIUS)
    };
    let mut first = next;
    let (mut along, mut turned) = (0.0, 0.0);
    for j in next..path.len() {
        if j > next {
            along += (path[j] - path[j - 1]).norm();
            if along > CARROT_REACH + PASS_RADIUS || turned > MAX_TURN {
                break;
            }
        }
        let turn = turn_at(path, j);
        if passed(j, turn > MAX_TURN) {
            first = j + 1;
        }
        turned += turn;
    }
    first
}

/// The target to send while `path[next]` is the first point not passed: the farthest point
/// within [`CARROT_REACH`] along the path, no further than the first corner, such that it and
/// every point before it are in sight of `position` with `clearance`.
pub fn carrot(
    field: &SdfRef,
    path: &[Vector3<f64>],
    next: usize,
    position: Vector3<f64>,
    clearance: f64,
) -> Vector3<f64> {
    let step = field.voxel_size() * 0.5;
    let mut target = path[next];
    let mut along = 0.0;
    let mut turned = turn_at(path, next);
    for j in next + 1..path.len() {
        along += (path[j] - path[j - 1]).norm();
        if along > CARROT_REACH
            || turned > MAX_TURN
            || !line_of_sight(field, position, path[j], clearance, step)
        {
            break;
        }
        target = path[j];
        turned += turn_at(path, j);
    }
    target
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|i| Vector3::new(i as f64 * 0.3, 0.0, 0.0))
            .collect()
    }

    #[test]
    fn points_behind_the_vehicle_are_passed_and_the_last_must_be_reached() {
        let path = line(5);
        // Beside point 1, 0.4 m off the line and a little past it: 0 and 1 are passed.
        let at = Vector3::new(0.35, 0.4, 0.0);
        assert_eq!(first_unpassed(&path, 0, at, 0.15), 2);
        // Short of point 2 and 0.4 m off: not passed.
        assert_eq!(first_unpassed(&path, 2, at, 0.15), 2);
        // Beyond the last point, but not within the tolerance of it: not reached.
        let past_end = Vector3::new(1.4, 0.0, 0.0);
        assert_eq!(first_unpassed(&path, 3, past_end, 0.15), 4);
        assert_eq!(
            first_unpassed(&path, 3, Vector3::new(1.25, 0.0, 0.0), 0.15),
            5
        );
    }

    #[test]
    fn a_vehicle_at_the_carrot_has_passed_every_point_before_it() {
        let path = line(8);
        // At point 4, 1.2 m along from point 0, none of 0..=3 within the tolerance.
        assert_eq!(first_unpassed(&path, 0, path[4], 0.15), 5);
    }

    #[test]
    fn a_corner_is_passed_only_within_the_tolerance_and_hides_what_lies_beyond_it() {
        // Out along x for 0.6 m, then a U-turn back beside the way out, 0.2 m off.
        let path: Vec<Vector3<f64>> = [[0.0, 0.0], [0.3, 0.0], [0.6, 0.0], [0.6, 0.2], [0.3, 0.2]]
            .iter()
            .map(|&[x, y]| Vector3::new(x, y, 0.0))
            .collect();
        // Between the legs, 0.1 m from points 1 and 4: point 1 (straight on) is passed, but
        // not the corners 2 and 3, nor point 4 behind them.
        let between = Vector3::new(0.3, 0.1, 0.0);
        assert_eq!(first_unpassed(&path, 0, between, 0.15), 2);
        // Just beyond the corner at 2 on its outgoing leg, not within the tolerance: not passed.
        assert_eq!(
            first_unpassed(&path, 2, Vector3::new(0.75, 0.05, 0.0), 0.15),
            2
        );
        assert_eq!(
            first_unpassed(&path, 2, Vector3::new(0.62, 0.02, 0.0), 0.15),
            3
        );
    }

    #[test]
    fn a_point_far_off_to_the_side_is_not_passed_by_being_beyond_it() {
        let path = line(3);
        let far = Vector3::new(0.5, 2.0, 0.0);
        assert_eq!(first_unpassed(&path, 0, far, 0.15), 0);
    }
}
