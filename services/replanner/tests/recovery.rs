//! The disentanglement search on the basin pipe.

use nalgebra::Vector3;
use react_replanner::recovery::{Limits, SoftLimit, search};
use react_sdf::scene::Pipe;
use react_sdf::sdf::SdfGrid;
use react_tether_model::taut::{TautTether, TetherParams};

const CLEARANCE: f64 = 0.2;

/// The search's limits at the tests' clearance.
fn limits(l_max: f64, soft_limit: SoftLimit) -> Limits {
    Limits {
        l_max,
        clearance: CLEARANCE,
        soft_limit,
    }
}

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

    let recovery = search(&field, &tether, waypoint, &limits(l_max, SoftLimit::Direct)).unwrap();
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
        react_paths::shortest::shortest_path(&field, vertices[pivot + 1], waypoint, CLEARANCE);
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
    let recovery = search(&field, &tether, waypoint, &limits(0.5, SoftLimit::Direct)).unwrap();
    assert!(recovery.soft_limit);
    assert_eq!(recovery.pivot, None);
    assert_eq!(recovery.path[0], tether.vehicle());
    // The least-tether choice is never worse than going direct, and its prediction is what
    // the model gives along its path.
    let least = search(
        &field,
        &tether,
        waypoint,
        &limits(0.5, SoftLimit::LeastTether),
    )
    .unwrap();
    assert!(least.soft_limit);
    assert!(least.predicted_length <= recovery.predicted_length + 1e-9);
    let along = tether.simulate(&field, &least.path[1..]).length();
    assert!(
        (along - least.predicted_length).abs() < 1e-9,
        "{along} against {}",
        least.predicted_length
    );
    eprintln!(
        "soft limit: direct {:.3} m, least tether {:.3} m (pivot {:?})",
        recovery.predicted_length, least.predicted_length, least.pivot
    );
    assert_eq!(*recovery.path.last().unwrap(), waypoint);
    // Every pivot was tried, back to the anchor: the first bend from the vehicle, then each
    // one at least half a metre of tether further back (the bends of one arc make one
    // pivot), and the anchor.
    let v = tether.vertices();
    let (mut pivots, mut since) = (0, f64::INFINITY);
    for i in (0..v.len() - 1).rev() {
        since += (v[i + 1] - v[i]).norm();
        if i == 0 || since >= 0.5 {
            (pivots, since) = (pivots + 1, 0.0);
        }
    }
    assert_eq!(recovery.evaluated, pivots, "every pivot was tried");
}

#[test]
fn a_waypoint_inside_the_pipe_is_refused() {
    let grid = pipe_grid();
    let tether = wrapped_tether(&grid);
    let err = search(
        &grid.view(),
        &tether,
        Vector3::new(0.0, 0.0, 1.5),
        &limits(3.0, SoftLimit::Direct),
    )
    .unwrap_err();
    assert!(
        err.to_string().starts_with("goal (0.000, 0.000, 1.500)"),
        "{err}"
    );
}

/// The refinement of the chosen path: same ends, collision-free with the clearance, its
/// sharpest turn well below the raw path's, the tether still within L_max, and reproducible by its seed.
#[test]
fn the_refined_recovery_path_is_smooth_clear_and_still_unwinds() {
    use react_replanner::recovery::search_refined;
    use react_replanner::refine::{RefineParams, is_clear, max_curvature, refine};
    let grid = pipe_grid();
    let field = grid.view();
    let tether = wrapped_tether(&grid);
    let waypoint = Vector3::new(0.0, -1.5, 1.5);
    let (l_max, clearance) = (3.0, 0.45);
    let started = std::time::Instant::now();
    let limits = Limits {
        l_max,
        clearance,
        soft_limit: SoftLimit::Direct,
    };
    let raw = search(&field, &tether, waypoint, &limits).unwrap();
    let searched = started.elapsed();
    let params = RefineParams::default();
    let (refined, used) = search_refined(&field, &tether, waypoint, &limits, &params).unwrap();
    eprintln!(
        "search {searched:?}, search and refinement {:?}",
        started.elapsed() - searched
    );
    assert_eq!(refined.pivot, raw.pivot);
    assert_eq!(refined.path[0], raw.path[0]);
    assert_eq!(refined.path.last(), raw.path.last());
    assert!(is_clear(&field, &refined.path, clearance));
    assert!(
        refined.predicted_length <= l_max,
        "{}",
        refined.predicted_length
    );
    let (before, after) = (max_curvature(&raw.path), max_curvature(&refined.path));
    eprintln!(
        "raw: {} points, sharpest turn {before:.2} /m; refined ({used}): {} points, sharpest \
         turn {after:.2} /m",
        raw.path.len(),
        refined.path.len()
    );
    // Round the pipe the path must still curve (at 0.9 m from its axis, about 1.1 /m):
    // where the raw path has corners well above that, the refinement takes them off. A raw
    // path that already follows the curve (the tether's dense bends round the pipe, offset
    // out) but cuts into the clearance is replaced by a clear one that may curve a little
    // more; a clear one is never replaced by a sharper one.
    assert!(used, "the refinement found no clear path");
    assert!(
        after <= before || !is_clear(&field, &raw.path, clearance),
        "sharper: {after} against {before} /m"
    );
    if before > 2.0 {
        assert!(used, "the refinement found no clear path");
        assert!(
            after < 0.8 * before,
            "not smoother: {after} against {before} /m"
        );
    }
    // Closest approach: the offset keeps the refined path off the clearance surface.
    let closest = refined.path[1..]
        .iter()
        .map(|p| field.distance(*p))
        .fold(f64::INFINITY, f64::min);
    assert!(closest >= clearance, "{closest}");

    // The perturbation is seeded: the same seed gives the same path, another another one.
    let again = refine(&field, &raw.path, clearance, &params);
    let other = refine(
        &field,
        &raw.path,
        clearance,
        &RefineParams { seed: 8, ..params },
    );
    assert_eq!(again.path, refined.path);
    assert_ne!(other.path, refined.path);
}
