//! The shared backward search behind Algorithm 3's pivot loop: its cost-to-go field is exact
//! however many starts retargeted it, and its paths keep the clearance.

use nalgebra::Vector3;
use react_paths::paths_to::PathsTo;
use react_paths::shortest::{PathError, path_length, shortest_path};
use react_sdf::scene::Pipe;
use react_sdf::sdf::SdfGrid;
use shared_types::rng::SplitMix64;

const CLEARANCE: f64 = 0.3;

fn pipe_grid() -> SdfGrid {
    let pipe = Pipe::BASIN;
    SdfGrid::sample(&pipe.bounds().expanded(1.5), 0.05, |p| pipe.distance(p))
}

/// Random points of the map's free space, beyond the clearance.
fn free_points(grid: &SdfGrid, count: usize, seed: u64) -> Vec<Vector3<f64>> {
    let field = grid.view();
    let bounds = field.bounds();
    let mut rng = SplitMix64::new(seed);
    let mut points = Vec::new();
    while points.len() < count {
        let p = Vector3::from([0, 1, 2].map(|a| rng.range(bounds.min[a], bounds.max[a])));
        if field.distance(p) > CLEARANCE + 0.05 {
            points.push(p);
        }
    }
    points
}

#[test]
fn the_cost_to_go_matches_a_fresh_dijkstra_for_every_start_in_any_order() {
    let grid = pipe_grid();
    let field = grid.view();
    let goal = Vector3::new(0.0, 1.2, 1.5);
    let mut shared = PathsTo::new(&field, goal, CLEARANCE).unwrap();
    let root = shared.lattice().nearest(goal).unwrap();
    for start in free_points(&grid, 40, 11) {
        let Some(node) = shared.lattice().nearest(start) else {
            continue;
        };
        let lattice = shared.lattice();
        // The oracle: pathfinding's Dijkstra over the same lattice, from scratch.
        let oracle = pathfinding::directed::dijkstra::dijkstra(
            &root,
            |&n| {
                let mut next = Vec::new();
                lattice.for_each_neighbour(n, |m, length| next.push((m, (length * 1e6) as u64)));
                next
            },
            |&n| n == node,
        )
        .map(|(_, micrometres)| micrometres as f64 * 1e-6);
        let cost = shared.cost_to_go(node).unwrap();
        match (cost, oracle) {
            (Some(cost), Some(oracle)) => {
                // Each edge's cost is rounded to a micrometre in the oracle.
                assert!(
                    (cost - oracle).abs() < 1e-3,
                    "{start:?}: {cost} vs {oracle}"
                );
            }
            (cost, oracle) => assert_eq!(cost.is_some(), oracle.is_some(), "{start:?}"),
        }
    }
}

#[test]
fn shared_paths_keep_the_clearance_and_match_single_queries() {
    let grid = pipe_grid();
    let field = grid.view();
    let goal = Vector3::new(0.0, -1.2, 1.5);
    let mut shared = PathsTo::new(&field, goal, CLEARANCE).unwrap();
    for start in free_points(&grid, 25, 5) {
        let path = shared.rough_from(start).unwrap();
        assert_eq!(path[0], start);
        assert_eq!(*path.last().unwrap(), goal);
        for w in path.windows(2) {
            for k in 0..=50 {
                let p = w[0] + (w[1] - w[0]) * (k as f64 / 50.0);
                assert!(field.distance(p) >= CLEARANCE - 0.025, "{p:?} too close");
            }
        }
        let taut = path_length(&shared.taut(path.clone()));
        let single = path_length(&shortest_path(&field, start, goal, CLEARANCE).unwrap());
        assert!(
            taut <= path_length(&path) + 1e-9,
            "pulling taut made it longer"
        );
        assert!(
            (taut - single).abs() <= 0.02 * single,
            "{start:?}: shared {taut} vs single {single}"
        );
    }
}

#[test]
fn ends_in_collision_are_refused() {
    let grid = pipe_grid();
    let field = grid.view();
    let inside = Vector3::new(0.0, 0.0, 1.5);
    let free = Vector3::new(0.0, -1.5, 1.5);
    assert!(matches!(
        PathsTo::new(&field, inside, CLEARANCE).err(),
        Some(PathError::GoalInCollision { .. })
    ));
    let mut paths = PathsTo::new(&field, free, CLEARANCE).unwrap();
    assert!(matches!(
        paths.rough_from(inside),
        Err(PathError::StartInCollision { .. })
    ));
}
