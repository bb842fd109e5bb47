//! The disentanglement search on the basin pipe.

use nalgebra::Vector3;
use react_mapping::scene::Pipe;
use react_mapping::sdf::SdfGrid;
use react_replanner::recovery::search;
use react_tether::taut::{TautTether, TetherParams};

const CLEARANCE: f64 = 0.2;

fn pipe_grid() -> SdfGrid {
    let pipe = Pipe::BASIN;
    SdfGrid::sample(&pipe.bounds().expanded(2.5), 0.05, |p| pipe.distance(p))
}

/// A tether from beside the pipe, wrapped once round its barrel by a vehicle that circled it
/// at 0.8 m from the axis and came back to where it started the circle.
fn wrapped_tether(grid: &SdfGrid) -> TautTether {
    let field = grid.view();
    let anchor = Vector3::new(0.0, -2.5, 1.5);
    let mut tether = TautTether::new(
        anchor,
        TetherParams {
            clearance: CLEARANCE,
            delta: 0.05,
        },
    );
    let start = Vector3::new(0.0, -0.8, 1.5);
    for k in 1..=50 {
        tether.update(&field, anchor + (start - anchor) * (k as f64 / 50.0));
    }
    let n = 260;
    for k in 1..=n {
        // Round the x axis: from -y, over the top (-z in NED), to +y, under, back to -y.
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        tether.update(
            &field,
            Vector3::new(0.0, -0.8 * a.cos(), 1.5 - 0.8 * a.sin()),
        );
    }
    tether
}

fn turns_about_the_pipe(tether: &TautTether) -> f64 {
    tether.turns_about(Vector3::new(0.0, 0.0, 1.5), Vector3::x())
}

#[test]
fn a_wrapped_tether_is_unwound_by_retracing_to_a_pivot() {
    let grid = pipe_grid();
    let field = grid.view();
    let tether = wrapped_tether(&grid);
    assert!(
        turns_about_the_pipe(&tether).abs() > 0.9,
        "the set-up wraps once"
    );
    let wrapped = tether.length();
    let waypoint = Vector3::new(0.0, -1.5, 1.5);
    let l_max = 3.0;
    assert!(wrapped > l_max + 1.0, "wrapped tether {wrapped} m");

    let recovery = search(&field, &tether, waypoint, l_max, CLEARANCE).unwrap();
    assert!(!recovery.soft_limit);
    let pivot = recovery.pivot.unwrap();
    assert!(
        recovery.predicted_length <= l_max,
        "{}",
        recovery.predicted_length
    );
    assert_eq!(recovery.path[0], tether.vehicle());
    assert_eq!(*recovery.path.last().unwrap(), waypoint);

    // Followed step by step from the vehicle, the path leaves the tether unwound and within
    // L_max: the prediction holds.
    let mut followed = tether.clone();
    for leg in recovery.path.windows(2) {
        for k in 1..=20 {
            followed.update(&field, leg[0] + (leg[1] - leg[0]) * (k as f64 / 20.0));
        }
    }
    assert!(
        followed.length() <= l_max,
        "followed: {} m",
        followed.length()
    );
    assert!(
        turns_about_the_pipe(&followed).abs() < 0.1,
        "still wound {}",
        turns_about_the_pipe(&followed)
    );

    // The pivot is the nearest to the vehicle that works: from the next bend towards the
    // vehicle, going straight on to the waypoint keeps the wrap.
    let vertices = tether.vertices();
    assert!(
        pivot + 1 < vertices.len() - 1,
        "pivot {pivot} of {}",
        vertices.len()
    );
    let nearer =
        TautTether::from_vertices(vertices[..=pivot + 1].to_vec(), tether.params()).unwrap();
    let direct =
        react_replanner::shortest::shortest_path(&field, vertices[pivot + 1], waypoint, CLEARANCE);
    if let Ok(path) = direct {
        assert!(
            nearer.simulate(&field, &path[1..]).length() > l_max,
            "a nearer pivot would have done"
        );
    }
    eprintln!(
        "wrapped {wrapped:.2} m, pivot {pivot} of {} vertices, predicted {:.2} m, followed {:.2} m, {} pivots tried",
        vertices.len(),
        recovery.predicted_length,
        followed.length(),
        recovery.evaluated
    );
}

#[test]
fn below_the_shortest_possible_tether_the_limit_becomes_soft() {
    let grid = pipe_grid();
    let field = grid.view();
    let tether = wrapped_tether(&grid);
    let waypoint = Vector3::new(0.0, -1.5, 1.5);
    // The anchor is 1 m from the waypoint: no tether there can be shorter.
    let recovery = search(&field, &tether, waypoint, 0.5, CLEARANCE).unwrap();
    assert!(recovery.soft_limit);
    assert_eq!(recovery.pivot, None);
    assert_eq!(recovery.path[0], tether.vehicle());
    assert_eq!(*recovery.path.last().unwrap(), waypoint);
    assert!(
        recovery.evaluated >= tether.vertices().len() - 1,
        "every pivot was tried"
    );
}

#[test]
fn a_waypoint_inside_the_pipe_is_refused() {
    let grid = pipe_grid();
    let tether = wrapped_tether(&grid);
    let err = search(
        &grid.view(),
        &tether,
        Vector3::new(0.0, 0.0, 1.5),
        3.0,
        CLEARANCE,
    )
    .unwrap_err();
    assert!(
        err.to_string().starts_with("goal (0.000, 0.000, 1.500)"),
        "{err}"
    );
}
