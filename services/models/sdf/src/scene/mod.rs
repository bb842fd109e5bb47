//! Built-in scenes, generated in code so they need no files: each is a set of closed
//! triangle meshes (the parts), which the map builder, the sim and the coverage planner all
//! use.

pub mod analytic;
mod network;
pub mod primitives;

use nalgebra::Vector3;

pub use analytic::{Cuboid, Pipe};
use primitives::{cuboid, cylinder};

use crate::Error;
use crate::mesh::TriangleMesh;
use crate::sdf::Bounds;

/// The names `scene:NAME` accepts.
pub const BUILTIN: [&str; 3] = ["pipe", "pipe-rack", "pipe-network"];

/// The seed of the built-in `pipe-network`.
pub const NETWORK_SEED: u64 = 7;

/// A scene as closed meshes. Parts may overlap (a tee's branch starts inside its main): the
/// scene is their union.
#[derive(Debug, Clone)]
pub struct Scene {
    pub name: String,
    pub parts: Vec<TriangleMesh>,
}

impl Scene {
    /// `pipe`, `pipe-rack` or `pipe-network`.
    pub fn builtin(name: &str) -> Result<Scene, Error> {
        let parts = match name {
            "pipe" => vec![pipe(Pipe::BASIN)],
            "pipe-rack" => pipe_rack(),
            "pipe-network" => network::pipe_network(NETWORK_SEED, Vector3::new(-3.7, -3.35, 1.0)),
            other => {
                return Err(Error::UnknownScene {
                    name: other.to_string(),
                });
            }
        };
        Ok(Scene {
            name: name.to_string(),
            parts,
        })
    }

    pub fn bounds(&self) -> Bounds {
        let mut all = self.parts.iter().filter_map(TriangleMesh::bounds);
        let first = all.next().expect("a scene has parts");
        all.fold(first, |a, b| Bounds {
            min: [0, 1, 2].map(|k| a.min[k].min(b.min[k])),
            max: [0, 1, 2].map(|k| a.max[k].max(b.max[k])),
        })
    }

    /// The visible surface, for coverage: every part refined to edges of at most `max_edge`,
    /// without the triangles buried inside another part (where a tee's branch enters its
    /// main), which no camera could ever see.
    pub fn surface(&self, max_edge: f64) -> TriangleMesh {
        let fields: Vec<crate::build::MeshField> = self
            .parts
            .iter()
            .map(|p| {
                crate::build::MeshField::new(std::slice::from_ref(p))
                    .expect("built-in parts are closed")
                    .0
            })
            .collect();
        // A centroid outside a part's box cannot be inside the part: the box test spares
        // nearly every distance query of a scene of many parts.
        let boxes: Vec<Option<Bounds>> = self.parts.iter().map(TriangleMesh::bounds).collect();
        let inside_box = |b: &Option<Bounds>, p: [f64; 3]| {
            b.as_ref()
                .is_some_and(|b| (0..3).all(|k| p[k] >= b.min[k] && p[k] <= b.max[k]))
        };
        let mut surface = TriangleMesh::default();
        for (i, part) in self.parts.iter().enumerate() {
            let refined = part.refined(max_edge);
            let mut kept = TriangleMesh::default();
            for t in 0..refined.triangles.len() {
                let [a, b, c] = refined.corners(t);
                let centroid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
                let buried = fields.iter().enumerate().any(|(j, f)| {
                    j != i && inside_box(&boxes[j], centroid) && f.distance(centroid) < -1e-4
                });
                if !buried {
                    let base = kept.vertices.len() as u32;
                    kept.vertices.extend_from_slice(&[a, b, c]);
                    kept.triangles.push([base, base + 1, base + 2]);
                }
            }
            surface.append(&kept);
        }
        surface
    }

    /// All parts in one mesh (parts keep their own vertices).
    pub fn mesh(&self) -> TriangleMesh {
        let mut mesh = TriangleMesh::default();
        for part in &self.parts {
            mesh.append(part);
        }
        mesh
    }
}

fn pipe(pipe: Pipe) -> TriangleMesh {
    let c = Vector3::from(pipe.center);
    let half = Vector3::new(pipe.half_length, 0.0, 0.0);
    cylinder(c - half, c + half, pipe.radius)
}

/// Three parallel pipes, 0.4 m across with 0.3 m gaps, on two saddle beams with legs.
fn pipe_rack() -> Vec<TriangleMesh> {
    let radius = 0.2;
    let depth = 1.5;
    let mut parts: Vec<TriangleMesh> = [-0.7, 0.0, 0.7]
        .iter()
        .map(|&y| {
            cylinder(
                Vector3::new(-1.5, y, depth),
                Vector3::new(1.5, y, depth),
                radius,
            )
        })
        .collect();
    let beam_top = depth + radius;
    for x in [-1.0, 1.0] {
        parts.push(cuboid(
            Vector3::new(x - 0.05, -1.0, beam_top),
            Vector3::new(x + 0.05, 1.0, beam_top + 0.1),
        ));
        for y in [-0.95, 0.95] {
            parts.push(cuboid(
                Vector3::new(x - 0.05, y - 0.05, beam_top + 0.1),
                Vector3::new(x + 0.05, y + 0.05, beam_top + 1.0),
            ));
        }
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::closed_and_outward;

    #[test]
    fn every_builtin_scene_is_made_of_closed_parts() {
        for name in BUILTIN {
            let scene = Scene::builtin(name).unwrap();
            for (i, part) in scene.parts.iter().enumerate() {
                closed_and_outward(part).unwrap_or_else(|e| panic!("{name} part {i}: {e}"));
            }
        }
    }

    #[test]
    fn the_pipe_network_fills_the_study_scene_box() {
        let scene = Scene::builtin("pipe-network").unwrap();
        let b = scene.bounds();
        let size: Vec<f64> = (0..3).map(|a| b.max[a] - b.min[a]).collect();
        for (got, want) in size.iter().zip([7.4, 6.7, 4.1]) {
            assert!(
                (got - want).abs() < 0.4,
                "extent {size:?}, want about 7.4 x 6.7 x 4.1"
            );
        }
        // Straight pipes, elbows and tees of several diameters.
        assert!(scene.parts.len() > 30, "{} parts", scene.parts.len());
    }

    #[test]
    fn the_surface_is_refined_and_drops_what_is_buried() {
        let pipe = Scene::builtin("pipe").unwrap();
        let surface = pipe.surface(0.1);
        assert!((surface.area() - pipe.mesh().area()).abs() < 1e-9);
        for t in 0..surface.triangles.len() {
            let [a, b, c] = surface.corners(t).map(Vector3::from);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                assert!((p - q).norm() <= 0.1 + 1e-12);
            }
        }
        // A tee: the branch's end inside the main is not part of the surface.
        let network = Scene::builtin("pipe-network").unwrap();
        let all: f64 = network.parts.iter().map(|p| p.area()).sum();
        let visible = network.surface(0.2).area();
        assert!(visible < all - 0.01, "{visible} of {all}");
    }

    #[test]
    fn unknown_scenes_are_named_in_the_error() {
        let e = Scene::builtin("pipes").unwrap_err().to_string();
        assert!(e.contains("'pipes'") && e.contains("pipe-rack"), "{e}");
    }
}
