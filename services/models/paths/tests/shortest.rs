//! Shortest paths with clearance against the analytic optima around the basin pipe.

use nalgebra::Vector3;
use react_paths::shortest::{PathError, path_length, shortest_path};
use react_sdf::scene::Pipe;
use react_sdf::sdf::SdfGrid;

fn pipe_grid() -> SdfGrid {
    let pipe = Pipe::BASIN;
    SdfGrid::sample(&pipe.bounds().expanded(2.5), 0.05, |p| pipe.distance(p))
}

fn check(start: Vector3<f64>, goal: Vector3<f64>, optimum: f64) {
    let grid = pipe_grid();
    let field = grid.view();
    let path = shortest_path(&field, start, goal, 0.3).unwrap();
    let length = path_length(&path);
    let error = (length - optimum) / optimum;
    eprintln!(
        "{start:?} -> {goal:?}: {length:.5} m, optimum {optimum} m, {:+.3} %",
        error * 100.0
    );
    assert!(error.abs() < 0.02, "{length} vs {optimum}");
    assert_eq!(path[0], start);
    assert_eq!(*path.last().unwrap(), goal);
    // Every segment keeps the clearance, within half a voxel.
    for w in path.windows(2) {
        for k in 0..=100 {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / 100.0);
            assert!(field.distance(p) >= 0.3 - 0.025, "{p:?} too close");
        }
    }
}

#[test]
fn along_the_axis_and_over_the_pipe_is_within_2_percent_of_the_optimum() {
    check(
        Vector3::new(-2.0, 0.0, 1.5),
        Vector3::new(2.0, 0.0, 1.5),
        4.52725,
    );
}

#[test]
fn across_the_pipe_is_within_2_percent_of_the_optimum() {
    check(
        Vector3::new(0.0, -2.0, 1.5),
        Vector3::new(0.0, 2.0, 1.5),
        4.21317,
    );
}

#[test]
fn a_free_line_is_the_straight_path() {
    let grid = pipe_grid();
    let path = shortest_path(
        &grid.view(),
        Vector3::new(-2.0, -1.5, 0.5),
        Vector3::new(2.0, -1.5, 0.5),
        0.3,
    )
    .unwrap();
    assert_eq!(path.len(), 2);
}

#[test]
fn ends_in_collision_or_outside_the_map_are_refused_by_name() {
    let grid = pipe_grid();
    let field = grid.view();
    let inside = Vector3::new(0.0, 0.0, 1.5);
    let free = Vector3::new(0.0, -2.0, 1.5);
    let err = shortest_path(&field, inside, free, 0.3).unwrap_err();
    assert!(matches!(err, PathError::StartInCollision { .. }), "{err}");
    assert!(
        err.to_string()
            .starts_with("start (0.000, 0.000, 1.500) is -0.350 m"),
        "{err}"
    );
    let err = shortest_path(&field, free, Vector3::new(0.0, 0.5, 1.5), 0.3).unwrap_err();
    assert!(matches!(err, PathError::GoalInCollision { .. }), "{err}");
    let err = shortest_path(&field, free, Vector3::new(50.0, 0.0, 1.5), 0.3).unwrap_err();
    assert_eq!(
        err.to_string(),
        "(50.000, 0.000, 1.500) lies outside the map"
    );
}
