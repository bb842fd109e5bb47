//! Triangle meshes and point clouds as the map builder takes them.

use crate::Error;
use crate::sdf::Bounds;

/// An indexed triangle mesh (m). Closed meshes have their triangles wound counter-clockwise
/// seen from outside, so their normals point out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A mesh whose indices all name a vertex and whose coordinates are all finite.
    pub fn new(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, Error> {
        if let Some(vertex) = vertices
            .iter()
            .position(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::NonFiniteVertex { vertex });
        }
        let n = vertices.len();
        if let Some(t) = triangles
            .iter()
            .position(|t| t.iter().any(|&i| i as usize >= n))
        {
            return Err(Error::BadVertexIndex {
                triangle: t,
                corners: triangles[t],
                vertices: n,
            });
        }
        Ok(TriangleMesh {
            vertices,
            triangles,
        })
    }

    pub fn bounds(&self) -> Option<Bounds> {
        bounds_of(&self.vertices)
    }

    /// The corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// Appends `other`'s triangles, renumbering its vertices.
    pub fn append(&mut self, other: &TriangleMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    pub fn transform(&mut self, transform: &Transform) {
        for v in &mut self.vertices {
            *v = transform.apply(*v);
        }
    }

    /// Surface area (m²).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t).map(nalgebra::Vector3::from);
                (b - a).cross(&(c - a)).norm() * 0.5
            })
            .sum()
    }
}

/// Surface samples of a scan (m), non-finite points already dropped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cloud {
    pub points: Vec<[f64; 3]>,
    /// Points dropped because a coordinate was NaN or infinite (PCL marks invalid returns
    /// of organised clouds with NaN).
    pub dropped: usize,
}

impl Cloud {
    pub fn push(&mut self, p: [f64; 3]) {
        if p.iter().all(|c| c.is_finite()) {
            self.points.push(p);
        } else {
            self.dropped += 1;
        }
    }

    pub fn bounds(&self) -> Option<Bounds> {
        bounds_of(&self.points)
    }

    pub fn transform(&mut self, transform: &Transform) {
        for p in &mut self.points {
            *p = transform.apply(*p);
        }
    }
}

impl FromIterator<[f64; 3]> for Cloud {
    fn from_iter<I: IntoIterator<Item = [f64; 3]>>(iter: I) -> Self {
        let mut cloud = Cloud::default();
        for p in iter {
            cloud.push(p);
        }
        cloud
    }
}

/// `p * scale + offset`: how a file's coordinates are placed in the world (the study's pipe
/// scan is used at 0.1 scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub scale: f64,
    pub offset: [f64; 3],
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        scale: 1.0,
        offset: [0.0; 3],
    };

    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| p[a] * self.scale + self.offset[a])
    }
}

fn bounds_of(points: &[[f64; 3]]) -> Option<Bounds> {
    let first = *points.first()?;
    let mut bounds = Bounds {
        min: first,
        max: first,
    };
    for p in points {
        for (a, &c) in p.iter().enumerate() {
            bounds.min[a] = bounds.min[a].min(c);
            bounds.max[a] = bounds.max[a].max(c);
        }
    }
    Some(bounds)
}

/// Checks that `mesh` is watertight and consistently wound (every edge used once in each
/// direction) with its normals pointing out; returns the enclosed volume (m³).
pub fn closed_and_outward(mesh: &TriangleMesh) -> Result<f64, Error> {
    use std::collections::HashMap;
    let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        if count != 1 || edges.get(&(b, a)) != Some(&1) {
            return Err(Error::NotClosed { from: a, to: b });
        }
    }
    // Divergence theorem: the signed volume of the tetrahedra to the origin.
    let volume: f64 = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t).map(nalgebra::Vector3::from);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum();
    if volume <= 0.0 {
        return Err(Error::FacesInwards { volume });
    }
    Ok(volume)
}

impl TriangleMesh {
    /// The mesh with exactly coincident vertices merged, as triangle soups (STL exports,
    /// OBJ files split at normal seams) need before their topology can be checked.
    pub fn welded(&self) -> TriangleMesh {
        use std::collections::HashMap;
        let mut index: HashMap<[u64; 3], u32> = HashMap::with_capacity(self.vertices.len());
        let mut vertices = Vec::with_capacity(self.vertices.len());
        let remap: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                *index
                    .entry(v.map(|c| (c + 0.0).to_bits()))
                    .or_insert_with(|| {
                        vertices.push(*v);
                        (vertices.len() - 1) as u32
                    })
            })
            .collect();
        let triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        TriangleMesh {
            vertices,
            triangles,
        }
    }
}

/// Writes `mesh` as a Wavefront OBJ file (vertices and triangles only).
pub fn write_obj(path: &std::path::Path, mesh: &TriangleMesh) -> Result<(), Error> {
    use std::io::Write;
    let fail = shared_types::Error::io_at(path);
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(fail)?);
    for v in &mesh.vertices {
        writeln!(out, "v {} {} {}", v[0], v[1], v[2]).map_err(fail)?;
    }
    for t in &mesh.triangles {
        writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).map_err(fail)?;
    }
    Ok(out.flush().map_err(fail)?)
}

impl TriangleMesh {
    /// The mesh with every triangle split (at the midpoint of its longest edge, repeatedly)
    /// until no edge is longer than `max_edge`: for coverage, where a triangle counts as seen
    /// by its centroid, long thin triangles would stand for too much surface. The result
    /// need not be conforming (split edges are not shared), which coverage does not need.
    pub fn refined(&self, max_edge: f64) -> TriangleMesh {
        let mut out = TriangleMesh::default();
        let mut stack: Vec<[[f64; 3]; 3]> =
            (0..self.triangles.len()).map(|t| self.corners(t)).collect();
        while let Some(tri) = stack.pop() {
            let length = |i: usize| {
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            };
            let longest = (0..3)
                .max_by(|&i, &j| length(i).total_cmp(&length(j)))
                .unwrap();
            if length(longest) <= max_edge {
                let base = out.vertices.len() as u32;
                out.vertices.extend_from_slice(&tri);
                out.triangles.push([base, base + 1, base + 2]);
                continue;
            }
            let (a, b, c) = (tri[longest], tri[(longest + 1) % 3], tri[(longest + 2) % 3]);
            let m = [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
            // Both halves keep the winding of the original.
            stack.push([a, m, c]);
            stack.push([m, b, c]);
        }
        out
    }
}
