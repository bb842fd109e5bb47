//! `react bench camera`: what one camera pose costs against the triangles near its view,
//! on `pipe-network`'s surface refined to several edge lengths (about 0.1 M, 1 M and 4 M
//! triangles by default). The same poses look at every surface: at the inspection distance
//! along the normals of the coarsest one, looking back at it.

use std::time::Instant;

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel, Pose};
use react_sdf::build::MeshField;
use react_sdf::mesh::TriangleMesh;
use react_sdf::scene::Scene;

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

/// The figures of one surface.
#[derive(Debug, serde::Serialize)]
pub struct SurfaceFigures {
    pub edge_m: f64,
    pub triangles: usize,
    /// Per pose: the time to find what it sees, with occlusion (µs).
    pub pose_us: Percentiles,
    /// Per pose: triangles in the clusters the view volume reaches, tested one by one.
    pub near_view: Percentiles,
    /// Per pose: triangles seen.
    pub seen: Percentiles,
    /// All poses' time over all their triangles near the view (ns).
    pub ns_per_triangle_near_view: f64,
}

/// Measures `poses` poses on the surface refined to each of `edges`.
pub fn run(edges: &[f64], poses: usize, json: bool) -> Result<(), Error> {
    let setting = |what: &str| Error::Bench(BenchError::CameraSetting { what: what.into() });
    if edges.is_empty() || edges.iter().any(|e| !(e.is_finite() && *e >= 0.02)) {
        return Err(setting("--edges: one or more lengths of at least 0.02 m"));
    }
    let scene = Scene::builtin("pipe-network")?;
    let coarsest = edges.iter().copied().fold(0.0, f64::max);
    let views = poses_around(&scene, &scene.surface(coarsest), poses)?;
    if views.is_empty() {
        return Err(setting("--poses: no pose clear of the structure"));
    }
    let mut figures = Vec::new();
    for &edge in edges {
        let surface = scene.surface(edge);
        let model = CoverageModel::new(&surface, Camera::default(), true)?;
        figures.push(measure(&model, edge, &views));
    }
    let ratio = match (figures.first(), figures.last()) {
        (Some(a), Some(b)) => b.ns_per_triangle_near_view / a.ns_per_triangle_near_view,
        _ => f64::NAN,
    };
    if json {
        println!(
            "{}",
            serde_json::json!({
                "poses": views.len(),
                "surfaces": figures,
                "last_over_first_per_triangle": ratio,
            })
        );
        return Ok(());
    }
    println!(
        "camera pose on pipe-network ({} poses, medians):",
        views.len()
    );
    println!(
        "{:>8} {:>11} {:>10} {:>11} {:>9} {:>12}",
        "edge m", "triangles", "pose µs", "near view", "seen", "ns/triangle"
    );
    for f in &figures {
        println!(
            "{:>8.3} {:>11} {:>10.1} {:>11.0} {:>9.0} {:>12.1}",
            f.edge_m,
            f.triangles,
            f.pose_us.p50,
            f.near_view.p50,
            f.seen.p50,
            f.ns_per_triangle_near_view
        );
    }
    println!("cost per triangle near the view, last surface over first: {ratio:.2}×");
    Ok(())
}

fn measure(model: &CoverageModel, edge: f64, views: &[Pose]) -> SurfaceFigures {
    let mut times = Vec::with_capacity(views.len());
    let mut near = Vec::with_capacity(views.len());
    let mut seen = Vec::with_capacity(views.len());
    let (mut total_ns, mut total_near) = (0.0, 0.0);
    for pose in views {
        let started = Instant::now();
        let count = model.seen_by(pose).len();
        let ns = started.elapsed().as_secs_f64() * 1e9;
        let n = model.triangles_near_view(pose) as f64;
        times.push(ns * 1e-3);
        near.push(n);
        seen.push(count as f64);
        total_ns += ns;
        total_near += n;
    }
    SurfaceFigures {
        edge_m: edge,
        triangles: model.triangle_count(),
        pose_us: Percentiles::of(&mut times),
        near_view: Percentiles::of(&mut near),
        seen: Percentiles::of(&mut seen),
        ns_per_triangle_near_view: total_ns / total_near.max(1.0),
    }
}

/// Up to `count` poses spread over `surface`, 1 m out along the normals where that is at
/// least 0.5 m from every part, each looking back at its triangle.
fn poses_around(scene: &Scene, surface: &TriangleMesh, count: usize) -> Result<Vec<Pose>, Error> {
    let (field, _) = MeshField::new(&scene.parts)?;
    let step = (surface.triangles.len() / count.max(1)).max(1);
    let mut poses = Vec::new();
    for t in (0..surface.triangles.len()).step_by(step) {
        let [a, b, c] = surface.corners(t).map(Vector3::from);
        let Some(normal) = (b - a).cross(&(c - a)).try_normalize(1e-12) else {
            continue;
        };
        let centroid = (a + b + c) / 3.0;
        let at = centroid + normal;
        if field.distance([at.x, at.y, at.z]) >= 0.5 {
            poses.push(Pose::looking_at(at, centroid));
        }
        if poses.len() == count {
            break;
        }
    }
    Ok(poses)
}
