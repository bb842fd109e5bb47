//! Built-in scenes, generated in code so they need no files: each is a set of closed
//! triangle meshes (the parts), which the map builder, the sim and the coverage planner all
//! use.

pub mod analytic;
mod network;
pub mod primitives;

use nalgebra::Vector3;

pub use analytic::{Cuboid, Pipe};
use primitives::{cuboid, cylinder};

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
    pub fn builtin(name: &str) -> Result<Scene, String> {
        let parts = match name {
            "pipe" => vec![pipe(Pipe::BASIN)],
            "pipe-rack" => pipe_rack(),
            "pipe-network" => network::pipe_network(NETWORK_SEED, Vector3::new(-3.7, -3.35, 1.0)),
            other => {
                return Err(format!(
                    "unknown scene '{other}': the built-in scenes are {}",
                    BUILTIN.join(", ")
                ));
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
    fn unknown_scenes_are_named_in_the_error() {
        let e = Scene::builtin("pipes").unwrap_err();
        assert!(e.contains("'pipes'") && e.contains("pipe-rack"), "{e}");
    }
}
