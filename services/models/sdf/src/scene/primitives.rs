//! Closed triangle meshes of the shapes pipe structures are made of: tubes along straight or
//! bent centre lines, and boxes. Every mesh is watertight and wound counter-clockwise seen
//! from outside.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::mesh::TriangleMesh;

/// Segments around a tube: a 0.35 m tube deviates from its polygon by 0.4 mm at 64.
pub const TUBE_SEGMENTS: usize = 64;

/// A cross-section of a tube: its centre and an orthonormal frame whose third axis is the
/// direction of travel.
#[derive(Debug, Clone, Copy)]
pub struct Ring {
    pub center: Vector3<f64>,
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
}

impl Ring {
    /// A ring at `center` facing `direction`.
    pub fn facing(center: Vector3<f64>, direction: Vector3<f64>) -> Ring {
        let t = direction.normalize();
        let helper = if t.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = helper.cross(&t).normalize();
        Ring {
            center,
            u,
            v: t.cross(&u),
        }
    }

    fn tangent(&self) -> Vector3<f64> {
        self.u.cross(&self.v)
    }
}

/// A tube of `radius` through `rings` (in order), closed by flat caps at both ends.
pub fn tube(rings: &[Ring], radius: f64, segments: usize) -> TriangleMesh {
    assert!(rings.len() >= 2 && segments >= 3, "a tube needs two rings");
    let mut vertices = Vec::with_capacity(rings.len() * segments + 2);
    for ring in rings {
        for j in 0..segments {
            let angle = std::f64::consts::TAU * j as f64 / segments as f64;
            let p = ring.center + (ring.u * angle.cos() + ring.v * angle.sin()) * radius;
            vertices.push([p.x, p.y, p.z]);
        }
    }
    let at = |ring: usize, j: usize| (ring * segments + j % segments) as u32;
    let mut triangles = Vec::with_capacity(2 * segments * rings.len());
    for i in 0..rings.len() - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    let first = rings[0].center;
    let last = rings[rings.len() - 1].center;
    let start = vertices.len() as u32;
    vertices.push([first.x, first.y, first.z]);
    vertices.push([last.x, last.y, last.z]);
    let end = rings.len() - 1;
    for j in 0..segments {
        triangles.push([start, at(0, j + 1), at(0, j)]);
        triangles.push([start + 1, at(end, j), at(end, j + 1)]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// A straight capped cylinder from `a` to `b`.
pub fn cylinder(a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> TriangleMesh {
    let ring = Ring::facing(a, b - a);
    tube(&[ring, Ring { center: b, ..ring }], radius, TUBE_SEGMENTS)
}

/// An elbow: a tube bent about the axis through `pivot`, starting at `start` (whose frame
/// gives the incoming direction) and turning by `angle` (rad) towards `toward`.
pub fn elbow(start: Ring, pivot: Vector3<f64>, angle: f64, radius: f64) -> TriangleMesh {
    let arm = start.center - pivot;
    let axis = Unit::new_normalize(arm.cross(&start.tangent()));
    let steps = ((angle.abs() / (std::f64::consts::PI / 32.0)).ceil() as usize).max(2);
    let rings: Vec<Ring> = (0..=steps)
        .map(|k| {
            let turn = UnitQuaternion::from_axis_angle(&axis, angle * k as f64 / steps as f64);
            Ring {
                center: pivot + turn * arm,
                u: turn * start.u,
                v: turn * start.v,
            }
        })
        .collect();
    tube(&rings, radius, TUBE_SEGMENTS)
}

/// An axis-aligned box.
pub fn cuboid(min: Vector3<f64>, max: Vector3<f64>) -> TriangleMesh {
    let corner = |k: usize| {
        [
            if k & 1 == 0 { min.x } else { max.x },
            if k & 2 == 0 { min.y } else { max.y },
            if k & 4 == 0 { min.z } else { max.z },
        ]
    };
    let vertices = (0..8).map(corner).collect();
    // Two triangles per face, counter-clockwise seen from outside.
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1], // -z
        [4, 5, 7],
        [4, 7, 6], // +z
        [0, 1, 5],
        [0, 5, 4], // -y
        [2, 6, 7],
        [2, 7, 3], // +y
        [0, 4, 6],
        [0, 6, 2], // -x
        [1, 3, 7],
        [1, 7, 5], // +x
    ];
    TriangleMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::closed_and_outward;

    #[test]
    fn every_primitive_is_closed_and_encloses_its_volume() {
        let start = Ring::facing(Vector3::new(1.0, 0.0, 0.0), Vector3::y());
        let meshes = [
            (
                cylinder(Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0), 0.5),
                std::f64::consts::PI * 0.25 * 2.0,
            ),
            (cuboid(Vector3::zeros(), Vector3::new(1.0, 2.0, 3.0)), 6.0),
            (
                elbow(start, Vector3::zeros(), std::f64::consts::FRAC_PI_2, 0.2),
                // Pappus: cross-section area times the path of its centroid.
                std::f64::consts::PI * 0.04 * std::f64::consts::FRAC_PI_2,
            ),
        ];
        for (mesh, volume) in meshes {
            let enclosed = closed_and_outward(&mesh).expect("closed");
            assert!(
                (enclosed - volume).abs() < 0.01 * volume,
                "{enclosed} vs {volume}"
            );
        }
    }
}
