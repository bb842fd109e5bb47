//! The taut-tether model against closed forms, and its invariants over random trajectories.

use nalgebra::Vector3;
use react_sdf::scene::Pipe;
use react_sdf::sdf::{Analytic, DistanceField, SdfGrid};
use react_tether_model::taut::{TautTether, TetherParams};

const PARAMS: TetherParams = TetherParams {
    clearance: 0.1,
    delta: 0.05,
};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// An upright cylinder of radius `r` about the z axis through the origin, 10 m tall.
fn upright_cylinder(r: f64) -> impl Fn(Vector3<f64>) -> f64 {
    move |p: Vector3<f64>| {
        let radial = p.x.hypot(p.y) - r;
        let axial = p.z.abs() - 5.0;
        let outside = radial.max(0.0).hypot(axial.max(0.0));
        outside + radial.max(axial).min(0.0)
    }
}

/// Every segment keeps the clearance, less half a voxel.
fn assert_clear(tether: &TautTether, field: &impl DistanceField, clearance: f64) {
    for w in tether.vertices().windows(2) {
        let steps = ((w[1] - w[0]).norm() / 0.002).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / steps as f64);
            let d = field.distance(p);
            assert!(
                d >= clearance - field.resolution() / 2.0,
                "tether at {p:?} is {d} m from a surface (clearance {clearance})"
            );
        }
    }
}

/// The vehicle's circle of radius `r` about z, starting at angle 0, `turns` times (negative:
/// clockwise), in steps of about 2 cm.
fn circle(r: f64, turns: f64) -> Vec<Vector3<f64>> {
    let n = (turns.abs() * std::f64::consts::TAU * r / 0.02).ceil() as usize;
    (1..=n)
        .map(|k| {
            let a = turns * std::f64::consts::TAU * k as f64 / n as f64;
            v(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

#[test]
fn without_obstacles_the_length_is_the_straight_distance() {
    let free = Analytic {
        distance: |_| 100.0,
        resolution: 0.05,
    };
    let anchor = v(0.0, 0.0, 0.0);
    let mut tether = TautTether::new(anchor, PARAMS);
    let mut state = 12345u64;
    for _ in 0..500 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let r = |s: u64, k: u32| ((s >> k) % 2000) as f64 / 100.0 - 10.0;
        let p = v(r(state, 0), r(state, 16), r(state, 32));
        tether.update(&free, p);
        assert!((tether.length() - (p - anchor).norm()).abs() < 1e-9);
        assert_eq!(tether.vertices().len(), 2);
    }
}

#[test]
fn circling_an_upright_cylinder_wraps_to_the_closed_form_length_and_circling_back_unwinds() {
    let radius = 0.5;
    let field = Analytic {
        distance: upright_cylinder(radius),
        resolution: 0.05,
    };
    let anchor = v(3.0, 0.0, 0.0);
    let mut tether = TautTether::new(anchor, PARAMS);
    // In to 1 m from the axis, then once around counter-clockwise.
    for k in 1..=100 {
        tether.update(
            &field,
            anchor + (v(1.0, 0.0, 0.0) - anchor) * (k as f64 / 100.0),
        );
    }
    for p in circle(1.0, 1.0) {
        tether.update(&field, p);
        assert_clear(&tether, &field, PARAMS.clearance);
    }
    let live = tether.length();
    tether.settle(&field, 1000);
    // Closed form: tangent from the anchor, arc on the cylinder grown by the clearance,
    // tangent to the vehicle; both lie on the +x axis, so the arc is a full turn less the
    // two tangent angles.
    let rho = radius + PARAMS.clearance;
    let (a, p) = (3.0f64, 1.0f64);
    let arc = std::f64::consts::TAU - (rho / a).acos() - (rho / p).acos();
    let expected = (a * a - rho * rho).sqrt() + rho * arc + (p * p - rho * rho).sqrt();
    let error = (tether.length() - expected).abs() / expected;
    eprintln!(
        "wrapped: {} m settled ({:.3} %), {live} m as updated ({:.3} %), closed form {expected} m",
        tether.length(),
        error * 100.0,
        (live - expected).abs() / expected * 100.0
    );
    assert!(
        (live - expected).abs() / expected < 0.01,
        "as updated: {live} vs {expected}"
    );
    assert!(
        error < 0.01,
        "length {} vs closed form {expected} ({:.2} %)",
        tether.length(),
        error * 100.0
    );
    assert!(
        (tether.turns_about(Vector3::zeros(), Vector3::z()) - 1.0).abs() < 0.02,
        "wraps once"
    );
    assert!(tether.winding() > 3.5, "turning {}", tether.winding());
    assert_clear(&tether, &field, PARAMS.clearance);

    // The other way round: unwinds back to the straight line.
    for p in circle(1.0, -1.0) {
        tether.update(&field, p);
        assert_clear(&tether, &field, PARAMS.clearance);
    }
    tether.settle(&field, 1000);
    assert!(
        (tether.length() - 2.0).abs() < 1e-6,
        "unwound length {}",
        tether.length()
    );
    assert!(tether.turns_about(Vector3::zeros(), Vector3::z()).abs() < 0.02);
    assert!(tether.contacts().is_empty());
}

#[test]
fn a_path_over_the_pipe_gives_the_geodesic_length() {
    let pipe = Pipe::BASIN;
    let grid = SdfGrid::sample(&pipe.bounds().expanded(2.5), 0.05, |p| pipe.distance(p));
    let field = grid.view();
    let params = TetherParams {
        clearance: 0.3,
        delta: 0.05,
    };
    let anchor = v(0.0, -2.0, 1.5);
    let mut tether = TautTether::new(anchor, params);
    // Up (NED: z decreases), across above the pipe, down on the far side.
    let corners = [
        anchor,
        v(0.0, -2.0, 0.3),
        v(0.0, 2.0, 0.3),
        v(0.0, 2.0, 1.5),
    ];
    for leg in corners.windows(2) {
        for k in 1..=100 {
            tether.update(&field, leg[0] + (leg[1] - leg[0]) * (k as f64 / 100.0));
            assert_clear(&tether, &field, params.clearance);
        }
    }
    tether.settle(&field, 1000);
    let geodesic = 4.21317;
    let error = (tether.length() - geodesic).abs() / geodesic;
    eprintln!(
        "over the pipe: {} m, geodesic {geodesic} m, error {:.3} %",
        tether.length(),
        error * 100.0
    );
    assert!(
        error < 0.01,
        "length {} vs geodesic {geodesic} ({:.2} %)",
        tether.length(),
        error * 100.0
    );
}

#[test]
fn over_random_trajectories_the_tether_stays_between_its_bounds_and_clear() {
    let pipe = Pipe::BASIN;
    let grid = SdfGrid::sample(&pipe.bounds().expanded(2.0), 0.05, |p| pipe.distance(p));
    let field = grid.view();
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for trajectory in 0..30 {
        let anchor = v(-2.5, -1.5 + next() * 3.0, 0.8 + next() * 1.4);
        let mut tether = TautTether::new(anchor, params);
        let (mut rov, mut travelled) = (anchor, 0.0);
        let mut heading = v(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
        for _ in 0..400 {
            // A smooth random walk that keeps out of the pipe and inside the map.
            heading = (heading + v(next() - 0.5, next() - 0.5, next() - 0.5) * 0.6).normalize();
            let step = rov + heading * 0.04;
            let inside_map = step.x.abs() < 3.0 && step.y.abs() < 2.0 && (step.z - 1.5).abs() < 2.0;
            if !inside_map || field.distance(step) < params.clearance + 0.05 {
                heading = -heading;
                continue;
            }
            travelled += (step - rov).norm();
            rov = step;
            tether.update(&field, rov);
            let length = tether.length();
            assert!(
                length <= travelled + 1e-9,
                "trajectory {trajectory}: tether {length} longer than the path {travelled}"
            );
            assert!(
                length >= (rov - anchor).norm() - 1e-9,
                "trajectory {trajectory}: shorter than the straight line"
            );
            assert!((tether.vehicle() - rov).norm() < 1e-12);
        }
        assert_clear(&tether, &field, params.clearance);
    }
}

#[test]
fn a_whole_candidate_path_is_simulated_from_the_current_tether() {
    let field = Analytic {
        distance: upright_cylinder(0.5),
        resolution: 0.05,
    };
    let mut tether = TautTether::new(v(3.0, 0.0, 0.0), PARAMS);
    tether.update(&field, v(1.0, 0.0, 0.0));
    let path = circle(1.0, 1.0);
    let simulated = tether.simulate(&field, &path);
    // The model itself is unchanged; the simulated one wrapped, and ends where the path does.
    assert!((tether.length() - 2.0).abs() < 1e-9);
    assert_eq!(simulated.vehicle(), *path.last().unwrap());
    assert!(simulated.length() > 5.5, "{}", simulated.length());
    // It is exactly what updating along the path gives.
    let mut stepped = tether.clone();
    for p in &path {
        stepped.update(&field, *p);
    }
    assert_eq!(simulated, stepped);
}

/// A segment threaded between two upright pipes, resting on the clearance surface of the
/// one below it and of the one above it, from the anchor to a bend left hanging in free
/// space. Pushed off either pipe alone, the segment would be pressed into the other; the
/// bend must still be pulled tight, with both pipes supporting the tether.
#[test]
fn a_segment_resting_on_two_pipes_takes_a_support_on_each() {
    let r = 0.3;
    // How far the segment comes to each pipe's surface: inside the clearance, within the
    // half voxel a segment may dip, and not level, so that one is the closest.
    let (below, above) = (v(0.0, -(r + 0.092), 0.0), v(1.0, r + 0.09, 0.0));
    let field = Analytic {
        distance: move |p: Vector3<f64>| {
            let from = |c: Vector3<f64>| (p.x - c.x).hypot(p.y - c.y) - r;
            from(below).min(from(above))
        },
        resolution: 0.05,
    };
    let (anchor, bend, vehicle) = (v(-1.0, 0.0, 0.0), v(3.0, 0.0, 0.0), v(3.0, 2.0, 0.0));
    let mut tether = TautTether::from_vertices(vec![anchor, bend, vehicle], PARAMS).unwrap();
    let initial = tether.length();
    tether.settle(&field, 200);
    let offset = tether.bend_offset(&field);
    assert!(
        offset <= 0.5 * field.resolution(),
        "a bend is {offset} m off the clearance surface: {:?}",
        tether.vertices()
    );
    assert_clear(&tether, &field, PARAMS.clearance);
    assert!(
        tether.length() < initial - 0.5,
        "the tether is {} m, {initial} m before settling",
        tether.length()
    );
}
