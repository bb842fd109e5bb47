//! Camera coverage: which triangles of the scene mesh a camera pose sees, and how much of
//! the scene a sequence of poses has seen.
//!
//! A triangle counts as seen when its centroid is within range, the triangle faces the
//! camera, the centroid projects inside the field of view, and (with occlusion on) no other
//! surface lies between the camera and the centroid (a ray cast against the scene's BVH).
//! The first three are the paper's whole test ([`Metric::Paper`]); with the fourth, a pipe
//! no longer counts as seen through another ([`Metric::Occluded`]).

mod cull;
mod error;

pub use error::Error;

use nalgebra::Vector3;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;
use react_sdf::mesh::TriangleMesh;

/// A pinhole camera looking along the body +x axis.
#[derive(Debug, Clone, Copy, PartialEq, clap::Args)]
pub struct Camera {
    /// Horizontal field of view (degrees).
    #[arg(long, default_value_t = 70.0)]
    pub hfov: f64,
    /// Image width over height (4:3 is 1.333…); written `W:H` on the command line.
    #[arg(long, default_value = "4:3", value_parser = parse_aspect)]
    pub aspect: f64,
    /// Farthest distance at which a surface still counts as inspected (m).
    #[arg(long, default_value_t = 2.0)]
    pub range: f64,
}

impl Default for Camera {
    /// The BlueROV2's camera as the paper models it: 70° horizontal, 4:3, 2 m range.
    fn default() -> Self {
        Camera {
            hfov: 70.0,
            aspect: 4.0 / 3.0,
            range: 2.0,
        }
    }
}

pub fn parse_aspect(text: &str) -> Result<f64, Error> {
    let value = match text.split_once(':') {
        Some((w, h)) => match (w.trim().parse::<f64>(), h.trim().parse::<f64>()) {
            (Ok(w), Ok(h)) if h > 0.0 => w / h,
            _ => f64::NAN,
        },
        None => text.trim().parse().unwrap_or(f64::NAN),
    };
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotAspect {
            text: text.to_string(),
        })
    }
}

impl Camera {
    pub fn check(&self) -> Result<(), Error> {
        if !(self.hfov > 0.0 && self.hfov < 180.0) {
            return Err(Error::Hfov { hfov: self.hfov });
        }
        if !(self.range > 0.0 && self.range.is_finite()) {
            return Err(Error::Range { range: self.range });
        }
        Ok(())
    }

    /// Tangents of the half fields of view: horizontal and vertical.
    fn half_tangents(&self) -> (f64, f64) {
        let h = (self.hfov.to_radians() * 0.5).tan();
        (h, h / self.aspect)
    }
}

/// Where a camera is and where it looks: yaw about +z (down), pitch positive looking down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: Vector3<f64>,
    pub yaw: f64,
    pub pitch: f64,
}

impl Pose {
    /// Forward, right and down axes of the camera in the world (NED).
    pub fn axes(&self) -> [Vector3<f64>; 3] {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let forward = Vector3::new(cp * cy, cp * sy, sp);
        let right = Vector3::new(-sy, cy, 0.0);
        [forward, right, forward.cross(&right)]
    }

    /// The pose at `position` looking at `target` (yaw and pitch from the direction).
    pub fn looking_at(position: Vector3<f64>, target: Vector3<f64>) -> Pose {
        let d = (target - position).normalize();
        Pose {
            position,
            yaw: d.y.atan2(d.x),
            pitch: d.z.clamp(-1.0, 1.0).asin(),
        }
    }
}

/// A pose as the visibility test uses it: its position and axes, and the camera's half
/// field-of-view tangents.
#[derive(Clone, Copy)]
struct View {
    position: Vector3<f64>,
    axes: [Vector3<f64>; 3],
    tan_h: f64,
    tan_v: f64,
}

impl View {
    fn of(pose: &Pose, camera: &Camera) -> View {
        let (tan_h, tan_v) = camera.half_tangents();
        View {
            position: pose.position,
            axes: pose.axes(),
            tan_h,
            tan_v,
        }
    }
}

/// Triangles near each other, with the box that holds their centroids: a pose skips a
/// whole cluster that lies outside its view volume.
struct Cluster {
    min: Vector3<f64>,
    max: Vector3<f64>,
    triangles: Vec<u32>,
}

/// Edge of the cells triangles are clustered by (m).
const CLUSTER_CELL: f64 = 0.5;

/// The scene's triangles prepared for visibility queries.
pub struct CoverageModel {
    camera: Camera,
    clusters: Vec<Cluster>,
    /// The clusters' boxes in a hierarchy, for frustum culling.
    cluster_tree: cull::BoxTree,
    centroids: Vec<Vector3<f64>>,
    /// Unit normals (outward).
    normals: Vec<Vector3<f64>>,
    areas: Vec<f64>,
    /// The sum of `areas`, which the coverage figures divide by every tick.
    total_area: f64,
    occluders: Option<TriMesh>,
}

impl CoverageModel {
    /// With `occlusion`, other surfaces hide what lies behind them (ray casts on a BVH).
    pub fn new(mesh: &TriangleMesh, camera: Camera, occlusion: bool) -> Result<Self, Error> {
        camera.check()?;
        let mut centroids = Vec::with_capacity(mesh.triangles.len());
        let mut normals = Vec::with_capacity(mesh.triangles.len());
        let mut areas = Vec::with_capacity(mesh.triangles.len());
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.corners(t).map(Vector3::from);
            let cross = (b - a).cross(&(c - a));
            centroids.push((a + b + c) / 3.0);
            areas.push(cross.norm() * 0.5);
            normals.push(cross.try_normalize(1e-15).unwrap_or_else(Vector3::zeros));
        }
        let occluders = if occlusion {
            let vertices = mesh
                .vertices
                .iter()
                .map(|v| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32))
                .collect();
            Some(
                TriMesh::new(vertices, mesh.triangles.clone())
                    .map_err(|source| Error::SceneMesh { source })?,
            )
        } else {
            None
        };
        let clusters = clusters(&centroids);
        let boxes: Vec<_> = clusters.iter().map(|c| (c.min, c.max)).collect();
        Ok(CoverageModel {
            camera,
            cluster_tree: cull::BoxTree::new(&boxes),
            clusters,
            centroids,
            normals,
            total_area: areas.iter().sum(),
            areas,
            occluders,
        })
    }

    pub fn triangle_count(&self) -> usize {
        self.centroids.len()
    }

    pub fn total_area(&self) -> f64 {
        self.total_area
    }

    pub fn area(&self, triangle: usize) -> f64 {
        self.areas[triangle]
    }

    /// Whether ray casts let other surfaces hide what lies behind them.
    pub fn occludes(&self) -> bool {
        self.occluders.is_some()
    }

    /// The metric a tally of this model counts by unless told otherwise: the strict one
    /// when the model can cast rays.
    pub fn metric(&self) -> Metric {
        if self.occludes() {
            Metric::Occluded
        } else {
            Metric::Paper
        }
    }

    /// Whether `pose` sees triangle `t`.
    pub fn sees(&self, pose: &Pose, t: usize) -> bool {
        self.sees_from(&View::of(pose, &self.camera), t, self.occludes())
    }

    /// Whether the camera at `view` sees triangle `t`, with `occlusion` if the model can.
    fn sees_from(&self, view: &View, t: usize, occlusion: bool) -> bool {
        self.in_view(view, t).is_some_and(|(towards, distance)| {
            !occlusion || self.unhidden(view.position, towards, distance)
        })
    }

    /// The paper's test of triangle `t` from `view`: its centroid within range and inside
    /// the field of view, the triangle facing the camera. Gives the way to the centroid and
    /// its length when it passes.
    fn in_view(&self, view: &View, t: usize) -> Option<(Vector3<f64>, f64)> {
        let View {
            position,
            axes: [forward, right, down],
            tan_h,
            tan_v,
        } = *view;
        let v = self.centroids[t] - position;
        let distance = v.norm();
        if distance > self.camera.range || distance < 1e-9 {
            return None;
        }
        if self.normals[t].dot(&v) >= 0.0 {
            return None; // Facing away (or seen edge-on).
        }
        let ahead = v.dot(&forward);
        if ahead <= 0.0 || v.dot(&right).abs() > tan_h * ahead || v.dot(&down).abs() > tan_v * ahead
        {
            return None;
        }
        Some((v, distance))
    }

    /// Whether nothing of the scene lies between `origin` and the point `towards` it at
    /// `distance` (always, for a model that casts no rays).
    fn unhidden(&self, origin: Vector3<f64>, towards: Vector3<f64>, distance: f64) -> bool {
        let Some(mesh) = &self.occluders else {
            return true;
        };
        let direction = towards / distance;
        let ray = Ray::new(
            Vector::new(origin.x as f32, origin.y as f32, origin.z as f32),
            Vector::new(direction.x as f32, direction.y as f32, direction.z as f32),
        );
        // Anything hit clearly before the centroid hides it.
        let before = (distance - 1e-3 - distance * 1e-4) as f32;
        mesh.cast_local_ray(&ray, before, false).is_none()
    }

    /// The triangles `pose` sees.
    pub fn seen_by(&self, pose: &Pose) -> Vec<u32> {
        let mut seen = Vec::new();
        self.visit(pose, self.occludes(), |_| false, |t| seen.push(t as u32));
        seen.sort_unstable();
        seen
    }

    /// Calls `hit` for every triangle `pose` sees (with `occlusion` if the model can),
    /// except those `skip` rules out; only the clusters that the view volume may reach are
    /// visited.
    fn visit(
        &self,
        pose: &Pose,
        occlusion: bool,
        skip: impl Fn(usize) -> bool,
        mut hit: impl FnMut(usize),
    ) {
        // The pose's axes and the field of view's tangents once per pose, not per triangle.
        let view = View::of(pose, &self.camera);
        self.cluster_tree.visit(&self.frustum(&view), |c| {
            for &t in &self.clusters[c].triangles {
                let t = t as usize;
                if !skip(t) && self.sees_from(&view, t, occlusion) {
                    hit(t);
                }
            }
        });
    }

    /// How many triangles lie in the clusters the view volume of `pose` may reach: the
    /// triangles a tick tests one by one.
    pub fn triangles_near_view(&self, pose: &Pose) -> usize {
        let view = View::of(pose, &self.camera);
        let mut count = 0;
        self.cluster_tree.visit(&self.frustum(&view), |c| {
            count += self.clusters[c].triangles.len()
        });
        count
    }

    /// The volume the camera at `view` sees, out to its range.
    fn frustum(&self, view: &View) -> cull::Frustum {
        cull::Frustum::new(
            view.position,
            view.axes,
            view.tan_h,
            view.tan_v,
            self.camera.range,
        )
    }
}

/// Triangles grouped by the cell of their centroid.
fn clusters(centroids: &[Vector3<f64>]) -> Vec<Cluster> {
    let mut cells: std::collections::BTreeMap<[i64; 3], Vec<u32>> = Default::default();
    for (t, c) in centroids.iter().enumerate() {
        let key = [0, 1, 2].map(|a| (c[a] / CLUSTER_CELL).floor() as i64);
        cells.entry(key).or_default().push(t as u32);
    }
    cells
        .into_values()
        .map(|triangles| {
            let first = centroids[triangles[0] as usize];
            let (min, max) = triangles
                .iter()
                .map(|&t| centroids[t as usize])
                .fold((first, first), |(lo, hi), c| (lo.inf(&c), hi.sup(&c)));
            Cluster {
                min,
                max,
                triangles,
            }
        })
        .collect()
}

/// Which triangles a tally counts as seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// The paper's: the centroid within range and inside the field of view, the triangle
    /// facing the camera. What lies behind another surface counts too.
    Paper,
    /// The paper's, and nothing of the scene between the camera and the centroid.
    Occluded,
}

/// Triangles seen so far by a sequence of poses.
#[derive(Debug, Clone)]
pub struct CoverageTally {
    metric: Metric,
    seen: Vec<bool>,
    /// `seen` four flags to a hex digit ([`hex_of`]), kept up to date as triangles are seen,
    /// so that a checkpoint every tick copies it instead of packing every triangle again.
    hex: Vec<u8>,
    count: usize,
    area: f64,
}

const HEX_DIGITS: &[u8; 16] = b"0123456789abcdef";

/// Flags four to a hex digit: bit `i` of digit `k` is flag `4k + i`.
pub fn hex_of(flags: &[bool]) -> String {
    let hex: Vec<u8> = flags
        .chunks(4)
        .map(|nibble| {
            let value = nibble
                .iter()
                .enumerate()
                .fold(0usize, |acc, (i, &b)| acc | (usize::from(b) << i));
            HEX_DIGITS[value]
        })
        .collect();
    String::from_utf8(hex).expect("hex digits are ASCII")
}

impl CoverageTally {
    /// A tally by the model's own metric ([`CoverageModel::metric`]).
    pub fn new(model: &CoverageModel) -> Self {
        CoverageTally::by(model, model.metric())
    }

    /// A tally by the paper's metric, whatever the model can do.
    pub fn paper(model: &CoverageModel) -> Self {
        CoverageTally::by(model, Metric::Paper)
    }

    fn by(model: &CoverageModel, metric: Metric) -> Self {
        let seen = vec![false; model.triangle_count()];
        CoverageTally {
            metric,
            hex: hex_of(&seen).into_bytes(),
            seen,
            count: 0,
            area: 0.0,
        }
    }

    /// The metric this tally counts by.
    pub fn metric(&self) -> Metric {
        self.metric
    }

    /// A tally by the model's own metric of the triangles flagged in `seen` (as a
    /// checkpoint holds them).
    pub fn from_seen(model: &CoverageModel, seen: Vec<bool>) -> Result<Self, Error> {
        let mut tally = CoverageTally::new(model);
        tally.restore(model, seen)?;
        Ok(tally)
    }

    /// Takes the triangles flagged in `seen` as the ones seen, by this tally's metric.
    pub fn restore(&mut self, model: &CoverageModel, seen: Vec<bool>) -> Result<(), Error> {
        if seen.len() != model.triangle_count() {
            return Err(Error::SeenCount {
                seen: seen.len(),
                triangles: model.triangle_count(),
            });
        }
        let count = seen.iter().filter(|&&s| s).count();
        let area = (0..seen.len())
            .filter(|&t| seen[t])
            .map(|t| model.area(t))
            .sum();
        *self = CoverageTally {
            metric: self.metric,
            hex: hex_of(&seen).into_bytes(),
            seen,
            count,
            area,
        };
        Ok(())
    }

    /// Adds what `pose` sees; returns how many triangles were new.
    pub fn add(&mut self, model: &CoverageModel, pose: &Pose) -> usize {
        let mut hits = Vec::new();
        let seen = &self.seen;
        let occlusion = self.metric == Metric::Occluded;
        model.visit(pose, occlusion, |t| seen[t], |t| hits.push(t));
        self.mark(model, &hits)
    }

    /// Adds what `pose` sees to `paper`, a tally by the paper's metric, and to `occluded`,
    /// one by the model's, in one visit of the view's clusters: each tally ends as if it
    /// were added to alone, and a triangle seen by both is not tested again. Returns how
    /// many triangles were new to `occluded`.
    pub fn add_to_both(
        model: &CoverageModel,
        pose: &Pose,
        paper: &mut CoverageTally,
        occluded: &mut CoverageTally,
    ) -> usize {
        let (mut new_paper, mut new_occluded) = (Vec::new(), Vec::new());
        let (seen_paper, seen_occluded) = (&paper.seen, &occluded.seen);
        let view = View::of(pose, &model.camera);
        model.cluster_tree.visit(&model.frustum(&view), |c| {
            for &t in &model.clusters[c].triangles {
                let t = t as usize;
                if seen_paper[t] && seen_occluded[t] {
                    continue;
                }
                let Some((towards, distance)) = model.in_view(&view, t) else {
                    continue;
                };
                if !seen_paper[t] {
                    new_paper.push(t);
                }
                if !seen_occluded[t] && model.unhidden(view.position, towards, distance) {
                    new_occluded.push(t);
                }
            }
        });
        paper.mark(model, &new_paper);
        occluded.mark(model, &new_occluded)
    }

    /// Flags `hits` as seen (none seen before); returns how many they are.
    fn mark(&mut self, model: &CoverageModel, hits: &[usize]) -> usize {
        for &t in hits {
            self.seen[t] = true;
            self.area += model.area(t);
            let digit = &mut self.hex[t / 4];
            let value = (*digit as char).to_digit(16).expect("a hex digit") as usize;
            *digit = HEX_DIGITS[value | 1 << (t % 4)];
        }
        self.count += hits.len();
        hits.len()
    }

    pub fn seen(&self) -> &[bool] {
        &self.seen
    }

    /// The seen flags as [`hex_of`] packs them.
    pub fn seen_hex(&self) -> &str {
        std::str::from_utf8(&self.hex).expect("hex digits are ASCII")
    }

    pub fn count(&self) -> usize {
        self.count
    }

    /// Share of the triangles seen, in [0, 1].
    pub fn fraction(&self) -> f64 {
        if self.seen.is_empty() {
            0.0
        } else {
            self.count as f64 / self.seen.len() as f64
        }
    }

    /// Share of the surface area seen, in [0, 1].
    pub fn area_fraction(&self, model: &CoverageModel) -> f64 {
        self.area / model.total_area().max(1e-12)
    }
}
