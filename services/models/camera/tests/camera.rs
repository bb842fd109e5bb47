//! The camera coverage model against closed forms: the footprint of the field of view on a
//! wall, range, facing, and the shadow of an occluder.

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel, CoverageTally, Metric, Pose};
use react_sdf::mesh::TriangleMesh;
use react_sdf::scene::primitives::cuboid;

/// A 4 x 4 m wall in the plane x = 1 (normal -x, facing a camera at the origin), in
/// triangles of 2 cm.
fn wall(x: f64) -> TriangleMesh {
    TriangleMesh {
        vertices: vec![
            [x, -2.0, -2.0],
            [x, 2.0, -2.0],
            [x, 2.0, 2.0],
            [x, -2.0, 2.0],
        ],
        // Counter-clockwise seen from -x: normal -x.
        triangles: vec![[0, 3, 2], [0, 2, 1]],
    }
    .refined(0.02)
}

fn seen_area(model: &CoverageModel, pose: &Pose) -> f64 {
    model
        .seen_by(pose)
        .iter()
        .map(|&t| model.area(t as usize))
        .sum()
}

const AHEAD: Pose = Pose {
    position: Vector3::new(0.0, 0.0, 0.0),
    yaw: 0.0,
    pitch: 0.0,
};

#[test]
fn the_footprint_on_a_wall_is_the_field_of_view_rectangle() {
    let camera = Camera::default();
    let plate = wall(1.0);
    let model = CoverageModel::new(&plate, camera, true).unwrap();
    // At 1 m, 70° horizontally and 4:3: 2 tan 35° by 2 tan 35° · 3/4.
    let w = 2.0 * 35f64.to_radians().tan();
    let expected = w * w * 0.75;
    let got = seen_area(&model, &AHEAD);
    assert!(
        (got - expected).abs() < 0.02 * expected,
        "{got} vs {expected}"
    );
    // Looking down by 30°, the footprint moves down (+z) the wall: its centre is at z = tan 30°.
    let tilted = Pose {
        pitch: 30f64.to_radians(),
        ..AHEAD
    };
    let seen = model.seen_by(&tilted);
    let mean_z: f64 = seen
        .iter()
        .map(|&t| {
            let c = plate.corners(t as usize);
            (c[0][2] + c[1][2] + c[2][2]) / 3.0
        })
        .sum::<f64>()
        / seen.len() as f64;
    assert!(mean_z > 0.4, "footprint centre at z = {mean_z}");
}

#[test]
fn out_of_range_and_backfaces_are_not_seen() {
    let camera = Camera::default();
    // The wall at 3 m is beyond the 2 m range.
    let far = CoverageModel::new(&wall(3.0), camera, true).unwrap();
    assert!(far.seen_by(&AHEAD).is_empty());
    // From behind the wall (it faces -x, the camera looks at it from +x).
    let model = CoverageModel::new(&wall(1.0), camera, true).unwrap();
    let behind = Pose {
        position: Vector3::new(2.0, 0.0, 0.0),
        yaw: std::f64::consts::PI,
        pitch: 0.0,
    };
    assert!(model.seen_by(&behind).is_empty());
    // Looking away.
    let away = Pose {
        yaw: std::f64::consts::PI,
        ..AHEAD
    };
    assert!(model.seen_by(&away).is_empty());
}

#[test]
fn an_occluder_casts_its_shadow_only_with_occlusion_on() {
    // A 0.2 m cube halfway to the wall hides a 0.4 m square of it (similar triangles).
    let mut scene = wall(1.0);
    let cube = cuboid(Vector3::new(0.4, -0.1, -0.1), Vector3::new(0.6, 0.1, 0.1));
    scene.append(&cube.refined(0.02));
    let camera = Camera::default();
    let open = CoverageModel::new(&scene, camera, false).unwrap();
    let occluded = CoverageModel::new(&scene, camera, true).unwrap();
    let wall_only = |m: &CoverageModel| -> f64 {
        m.seen_by(&AHEAD)
            .iter()
            .filter(|&&t| {
                let c = scene.corners(t as usize);
                (c[0][0] - 1.0).abs() < 1e-9
            })
            .map(|&t| m.area(t as usize))
            .sum()
    };
    let shadow = wall_only(&open) - wall_only(&occluded);
    // The near face at x = 0.4 projects to 0.5 m on the wall, the far face at 0.6 to 0.33 m:
    // the shadow is the larger, 0.5 x 0.5 m.
    assert!((shadow - 0.25).abs() < 0.03, "shadow {shadow} m²");
    // The cube's own front face is seen either way.
    let mut tally = CoverageTally::new(&occluded);
    tally.add(&occluded, &AHEAD);
    assert!(tally.count() > 0 && tally.fraction() < 1.0);
    // The paper's metric on the occluding model counts the shadow as seen, as the model
    // without occlusion does, triangle for triangle.
    let mut paper = CoverageTally::paper(&occluded);
    paper.add(&occluded, &AHEAD);
    let mut open_tally = CoverageTally::new(&open);
    open_tally.add(&open, &AHEAD);
    assert_eq!(paper.metric(), Metric::Paper);
    assert_eq!(tally.metric(), Metric::Occluded);
    assert_eq!(paper.seen(), open_tally.seen());
    let shadow_area =
        (paper.area_fraction(&occluded) - tally.area_fraction(&occluded)) * occluded.total_area();
    assert!((shadow_area - shadow).abs() < 1e-9, "{shadow_area} m²");
    // What the strict metric sees, the paper's sees too.
    assert!(tally.seen().iter().zip(paper.seen()).all(|(o, p)| !o || *p));
}

/// Worked by hand: a 2 x 2 m plate at x = 1 in 4 x 4 squares of 0.5 m, each split into two
/// triangles along its diagonal, seen from the origin looking along +x. The field of view
/// reaches |y| ≤ tan 35° = 0.7002 and |z| ≤ 0.7002 · 3/4 = 0.5252 on the plate. Centroids sit
/// at a third and two thirds across each square: the lower triangles at y ∈ {−0.667,
/// −0.167, 0.333, 0.833} (3 inside) and z ∈ {−0.833, −0.333, 0.167, 0.667} (2 inside), the
/// upper ones at y ∈ {−0.833, −0.333, 0.167, 0.667} (3) and z ∈ {−0.667, −0.167, 0.333,
/// 0.833} (2): 6 + 6 = 12 of 32 triangles, exactly 0.375.
#[test]
fn a_plate_seen_from_a_known_pose_gives_the_hand_computed_fraction() {
    let h = 0.5;
    let mut plate = TriangleMesh::default();
    for i in 0..4 {
        for j in 0..4 {
            let (y0, z0) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
            let base = plate.vertices.len() as u32;
            plate.vertices.extend_from_slice(&[
                [1.0, y0, z0],
                [1.0, y0 + h, z0],
                [1.0, y0 + h, z0 + h],
                [1.0, y0, z0 + h],
            ]);
            // Wound to face -x, towards the camera.
            plate.triangles.push([base, base + 2, base + 1]);
            plate.triangles.push([base, base + 3, base + 2]);
        }
    }
    let model = CoverageModel::new(&plate, Camera::default(), true).unwrap();
    let mut tally = CoverageTally::new(&model);
    tally.add(&model, &AHEAD);
    assert_eq!(tally.count(), 12);
    assert_eq!(tally.fraction(), 0.375);
}

#[test]
fn the_packed_flags_follow_every_pose_and_a_restored_tally_is_the_same() {
    let plate = wall(1.0);
    let model = CoverageModel::new(&plate, Camera::default(), true).unwrap();
    let mut tally = CoverageTally::new(&model);
    for (i, yaw) in [-0.6, -0.2, 0.0, 0.3, 0.7].into_iter().enumerate() {
        let pose = Pose {
            yaw,
            pitch: 0.1 * i as f64,
            ..AHEAD
        };
        tally.add(&model, &pose);
        assert_eq!(tally.seen_hex(), react_camera::hex_of(tally.seen()));
    }
    assert!(tally.count() > 0);
    let restored = CoverageTally::from_seen(&model, tally.seen().to_vec()).unwrap();
    assert_eq!(restored.seen_hex(), tally.seen_hex());
    assert_eq!(restored.count(), tally.count());
    assert!((restored.area_fraction(&model) - tally.area_fraction(&model)).abs() < 1e-12);
}

#[test]
fn culling_by_the_view_volume_drops_no_triangle_a_pose_sees() {
    // A pipe network seen from poses all round it: what the culled search finds is what a
    // test of every triangle finds.
    let scene = react_sdf::scene::Scene::builtin("pipe-network").unwrap();
    let surface = scene.surface(0.4);
    let model = CoverageModel::new(&surface, Camera::default(), true).unwrap();
    let mut checked = 0;
    for t in (0..surface.triangles.len()).step_by(surface.triangles.len() / 40) {
        let [a, b, c] = surface.corners(t).map(Vector3::from);
        let normal = (b - a).cross(&(c - a)).normalize();
        let centroid = (a + b + c) / 3.0;
        for (distance, turn) in [(0.8, 0.0), (1.5, 0.5), (1.9, -0.7)] {
            let mut pose = Pose::looking_at(centroid + normal * distance, centroid);
            pose.yaw += turn;
            let culled = model.seen_by(&pose);
            let every: Vec<u32> = (0..model.triangle_count())
                .filter(|&t| model.sees(&pose, t))
                .map(|t| t as u32)
                .collect();
            assert_eq!(culled, every, "pose {pose:?}");
            checked += usize::from(!every.is_empty());
        }
    }
    assert!(checked > 40, "most poses see something: {checked}");
}

/// One visit for both metrics leaves each tally as adding to it alone does, pose after
/// pose, seen flags, counts and areas alike.
#[test]
fn both_tallies_in_one_visit_are_each_as_if_added_alone() {
    let mut scene = wall(1.0);
    let cube = cuboid(Vector3::new(0.4, -0.1, -0.1), Vector3::new(0.6, 0.1, 0.1));
    scene.append(&cube.refined(0.02));
    let model = CoverageModel::new(&scene, Camera::default(), true).unwrap();
    let (mut paper, mut occluded) = (CoverageTally::paper(&model), CoverageTally::new(&model));
    let (mut paper_alone, mut occluded_alone) = (paper.clone(), occluded.clone());
    for k in 0..12 {
        let pose = Pose {
            position: Vector3::new(-0.05 * k as f64, 0.1 * (k % 5) as f64 - 0.2, 0.0),
            yaw: 0.08 * (k % 4) as f64 - 0.12,
            pitch: 0.05 * (k % 3) as f64,
        };
        let new = CoverageTally::add_to_both(&model, &pose, &mut paper, &mut occluded);
        paper_alone.add(&model, &pose);
        assert_eq!(new, occluded_alone.add(&model, &pose), "pose {k}");
        assert_eq!(paper.seen(), paper_alone.seen(), "pose {k}");
        assert_eq!(occluded.seen(), occluded_alone.seen(), "pose {k}");
        assert_eq!(
            paper.area_fraction(&model),
            paper_alone.area_fraction(&model)
        );
        assert_eq!(occluded.seen_hex(), occluded_alone.seen_hex());
    }
    assert!(paper.count() > occluded.count() && occluded.count() > 0);
}
