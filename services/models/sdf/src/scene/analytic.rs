//! Closed-form signed distances of the shapes built-in scenes are made of: the reference the
//! mesh and point-cloud builders are tested against, and exact fields for unit tests.

use crate::sdf::Bounds;

/// The paper's basin pipe: a horizontal cylinder 0.7 m across and 2.5 m long, along x,
/// at 1.5 m depth (NED, z down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pipe {
    pub center: [f64; 3],
    pub radius: f64,
    pub half_length: f64,
}

impl Pipe {
    pub const BASIN: Pipe = Pipe {
        center: [0.0, 0.0, 1.5],
        radius: 0.35,
        half_length: 1.25,
    };

    /// Exact signed distance to the capped cylinder (negative inside).
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let local = [
            p[0] - self.center[0],
            p[1] - self.center[1],
            p[2] - self.center[2],
        ];
        let axial = local[0].abs() - self.half_length;
        let radial = (local[1] * local[1] + local[2] * local[2]).sqrt() - self.radius;
        let outside = (axial.max(0.0).powi(2) + radial.max(0.0).powi(2)).sqrt();
        let inside = axial.max(radial).min(0.0);
        outside + inside
    }

    pub fn bounds(&self) -> Bounds {
        let [x, y, z] = self.center;
        Bounds {
            min: [x - self.half_length, y - self.radius, z - self.radius],
            max: [x + self.half_length, y + self.radius, z + self.radius],
        }
    }
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cuboid {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Cuboid {
    /// Exact signed distance to the box (negative inside).
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let q = [0, 1, 2].map(|a| {
            let center = 0.5 * (self.min[a] + self.max[a]);
            let half = 0.5 * (self.max[a] - self.min[a]);
            (p[a] - center).abs() - half
        });
        let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
        let inside = q[0].max(q[1]).max(q[2]).min(0.0);
        outside + inside
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Cuboid;
    use crate::sdf::SdfGrid;
    use nalgebra::Vector3;

    #[test]
    fn distance_matches_closed_forms_on_each_region() {
        let pipe = Pipe::BASIN;
        // Beside the barrel.
        assert!((pipe.distance([0.0, 1.0, 1.5]) - 0.65).abs() < 1e-12);
        // Beyond the flat cap, on the axis.
        assert!((pipe.distance([2.0, 0.0, 1.5]) - 0.75).abs() < 1e-12);
        // Off the rim: distance to the circular edge.
        let d = pipe.distance([1.55, 0.75, 1.5]);
        assert!((d - (0.3f64.powi(2) + 0.4f64.powi(2)).sqrt()).abs() < 1e-12);
        // Inside, on the axis: nearest surface is the barrel.
        assert!((pipe.distance([0.0, 0.0, 1.5]) + 0.35).abs() < 1e-12);
    }

    #[test]
    fn box_distance_matches_closed_forms() {
        let b = Cuboid {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 2.0, 3.0],
        };
        assert!((b.distance([0.5, 1.0, 1.5]) + 0.5).abs() < 1e-12);
        assert!((b.distance([2.0, 1.0, 1.5]) - 1.0).abs() < 1e-12);
        assert!((b.distance([2.0, 3.0, 1.5]) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_trilinear_grid_agrees_with_the_exact_distance_away_from_edges() {
        let pipe = Pipe::BASIN;
        let grid = SdfGrid::sample(&pipe.bounds().expanded(1.0), 0.05, |p| pipe.distance(p));
        let view = grid.view();
        for p in [[0.3, 0.9, 1.2], [-2.0, 0.1, 1.6], [0.0, 0.0, 0.6]] {
            let exact = pipe.distance(p);
            let approx = view.distance(Vector3::from(p));
            assert!((exact - approx).abs() < 0.01, "{p:?}: {exact} vs {approx}");
        }
    }
}
