//! Exact signed distance to closed triangle meshes, with parry3d's oriented `TriMesh`: the
//! nearest surface point by its BVH, the sign by the angle-weighted pseudo-normal of the
//! nearest feature (face, edge or vertex), which is exact for closed, outward-wound meshes.

use parry3d::math::Vector;
use parry3d::query::PointQuery;
use parry3d::shape::{TriMesh, TriMeshFlags};

use crate::Error;
use crate::mesh::{TriangleMesh, closed_and_outward};
use crate::sdf::Bounds;

/// One part of a scene, ready for queries.
pub struct MeshField {
    parts: Vec<Part>,
    /// Whether every part is closed, so distances carry a sign.
    pub signed: bool,
}

struct Part {
    mesh: TriMesh,
    bounds: Bounds,
    signed: bool,
}

impl MeshField {
    /// Prepares `parts` (their union is the scene). A part that is not closed and outward
    /// wound gets unsigned distances; the reason is returned beside the field.
    pub fn new(parts: &[TriangleMesh]) -> Result<(MeshField, Vec<String>), Error> {
        let mut warnings = Vec::new();
        let mut prepared = Vec::with_capacity(parts.len());
        for (i, part) in parts.iter().enumerate() {
            let welded = part.welded();
            let signed = match closed_and_outward(&welded) {
                Ok(_) => true,
                Err(e) => {
                    warnings.push(format!("part {i}: {e}; its distances are unsigned"));
                    false
                }
            };
            let vertices = welded
                .vertices
                .iter()
                .map(|v| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32))
                .collect();
            let flags = if signed {
                TriMeshFlags::ORIENTED
            } else {
                TriMeshFlags::empty()
            };
            let Some(bounds) = welded.bounds() else {
                continue;
            };
            let mesh = TriMesh::with_flags(vertices, welded.triangles.clone(), flags)
                .map_err(|source| Error::MeshPart { part: i, source })?;
            prepared.push(Part {
                mesh,
                bounds,
                signed,
            });
        }
        if prepared.is_empty() {
            return Err(Error::NoTriangles);
        }
        let signed = prepared.iter().all(|p| p.signed);
        Ok((
            MeshField {
                parts: prepared,
                signed,
            },
            warnings,
        ))
    }

    /// Signed distance at `p` (m) to the union of the parts: the minimum over parts, nearest
    /// box first, skipping those whose box is already farther than the best so far.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let q = Vector::new(p[0] as f32, p[1] as f32, p[2] as f32);
        let mut order: Vec<(f64, usize)> = self
            .parts
            .iter()
            .enumerate()
            .map(|(i, part)| (box_distance(&part.bounds, p), i))
            .collect();
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = f64::INFINITY;
        for (lower_bound, i) in order {
            if lower_bound >= best {
                break;
            }
            let part = &self.parts[i];
            let projection = part.mesh.project_local_point(q, false);
            let gap = (q - projection.point).length() as f64;
            let d = if part.signed && projection.is_inside {
                -gap
            } else {
                gap
            };
            best = best.min(d);
        }
        best
    }
}

/// Distance from `p` to the box (0 inside): a lower bound on the distance to what it holds.
fn box_distance(b: &Bounds, p: [f64; 3]) -> f64 {
    (0..3)
        .map(|a| (b.min[a] - p[a]).max(p[a] - b.max[a]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt()
}
