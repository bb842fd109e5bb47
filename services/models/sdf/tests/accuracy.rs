//! The built grids against closed-form distances: a capped cylinder and a box, at random
//! points within 1 m of their surfaces.

use nalgebra::Vector3;
use react_sdf::build::{BuildParams, Source, build};
use react_sdf::mesh::TriangleMesh;
use react_sdf::scene::primitives::{cuboid, cylinder};
use react_sdf::scene::{Cuboid, Pipe};
use react_sdf::sdf::{DistanceField, line_of_sight};
use shared_types::rng::SplitMix64;

const VOXEL: f64 = 0.05;

struct Shape {
    name: &'static str,
    mesh: TriangleMesh,
    distance: Box<dyn Fn([f64; 3]) -> f64>,
}

fn shapes() -> Vec<Shape> {
    let pipe = Pipe::BASIN;
    let c = Vector3::from(pipe.center);
    let half = Vector3::new(pipe.half_length, 0.0, 0.0);
    let block = Cuboid {
        min: [-0.6, -0.4, 1.0],
        max: [0.7, 0.5, 1.9],
    };
    vec![
        Shape {
            name: "capped cylinder",
            mesh: cylinder(c - half, c + half, pipe.radius),
            distance: Box::new(move |p| pipe.distance(p)),
        },
        Shape {
            name: "box",
            mesh: cuboid(block.min.into(), block.max.into()),
            distance: Box::new(move |p| block.distance(p)),
        },
    ]
}

/// Worst error and the number of wrong signs beyond one voxel of the surface, over random
/// points within 1 m of it.
fn compare(shape: &Shape, grid: &react_sdf::sdf::SdfGrid) -> (f64, usize) {
    let view = grid.view();
    let bounds = shape.mesh.bounds().unwrap().expanded(1.0);
    let mut rng = SplitMix64::new(3);
    let (mut worst, mut wrong_sign, mut tried) = (0.0f64, 0, 0);
    while tried < 20_000 {
        let p = [0, 1, 2].map(|a| rng.range(bounds.min[a], bounds.max[a]));
        let exact = (shape.distance)(p);
        if exact.abs() > 1.0 {
            continue;
        }
        tried += 1;
        let got = view.distance(Vector3::from(p));
        worst = worst.max((got - exact).abs());
        if exact.abs() > VOXEL && got.signum() != exact.signum() {
            wrong_sign += 1;
        }
    }
    (worst, wrong_sign)
}

#[test]
fn the_mesh_built_sdf_is_within_half_a_voxel_of_the_closed_form() {
    for shape in shapes() {
        let params = BuildParams {
            voxel: VOXEL,
            margin: 1.0,
        };
        let built = build(Source::Meshes(std::slice::from_ref(&shape.mesh)), params).unwrap();
        assert!(
            built.signed && built.warnings.is_empty(),
            "{:?}",
            built.warnings
        );
        let (worst, wrong_sign) = compare(&shape, &built.grid);
        eprintln!(
            "mesh-built {}: max error {:.2} voxels",
            shape.name,
            worst / VOXEL
        );
        assert!(
            worst <= 0.5 * VOXEL,
            "{}: max error {worst:.4} m",
            shape.name
        );
        assert_eq!(wrong_sign, 0, "{}", shape.name);
    }
}

/// Points on the surface, about `spacing` apart: the triangles sampled by area.
fn surface_points(mesh: &TriangleMesh, spacing: f64, rng: &mut SplitMix64) -> Vec<[f64; 3]> {
    let mut points = Vec::new();
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t).map(Vector3::from);
        let area = (b - a).cross(&(c - a)).norm() * 0.5;
        let n = (area / (spacing * spacing)).ceil() as usize;
        for _ in 0..n {
            let (mut u, mut v) = (rng.unit(), rng.unit());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let p = a + (b - a) * u + (c - a) * v;
            points.push([p.x, p.y, p.z]);
        }
    }
    points
}

#[test]
fn the_point_cloud_sdf_is_within_one_and_a_half_voxels_of_the_closed_form() {
    let mut rng = SplitMix64::new(11);
    for shape in shapes() {
        let points = surface_points(&shape.mesh, 0.5 * VOXEL, &mut rng);
        let params = BuildParams {
            voxel: VOXEL,
            margin: 1.0,
        };
        let built = build(Source::Points(&points), params).unwrap();
        assert!(built.signed, "{}: {:?}", shape.name, built.warnings);
        let (worst, wrong_sign) = compare(&shape, &built.grid);
        eprintln!(
            "point-cloud {}: max error {:.2} voxels",
            shape.name,
            worst / VOXEL
        );
        assert!(
            worst <= 1.5 * VOXEL,
            "{}: max error {worst:.4} m",
            shape.name
        );
        assert_eq!(wrong_sign, 0, "{}", shape.name);
    }
}

#[test]
fn collision_and_line_of_sight_on_the_mesh_built_pipe() {
    let shape = &shapes()[0];
    let params = BuildParams {
        voxel: VOXEL,
        margin: 1.0,
    };
    let built = build(Source::Meshes(std::slice::from_ref(&shape.mesh)), params).unwrap();
    let field = built.grid.view();
    // 0.65 m from the barrel's surface: a 0.6 m sphere is clear, a 0.7 m one touches.
    let beside = Vector3::new(0.0, 1.0, 1.5);
    assert!(!field.collides(beside, 0.6));
    assert!(field.collides(beside, 0.7));
    assert!(
        field.collides(Vector3::new(0.0, 0.0, 1.5), 0.0),
        "inside the pipe"
    );
    // Across the pipe there is no line of sight; along its side, 0.3 m clear, there is.
    let (a, b) = (Vector3::new(0.0, -1.0, 1.5), Vector3::new(0.0, 1.0, 1.5));
    assert!(!line_of_sight(&field, a, b, 0.1, 0.01));
    let (c, d) = (Vector3::new(-1.5, 0.7, 1.5), Vector3::new(1.5, 0.7, 1.5));
    assert!(line_of_sight(&field, c, d, 0.3, 0.01));
    assert!(!line_of_sight(&field, c, d, 0.4, 0.01));
}
