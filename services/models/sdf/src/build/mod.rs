//! Building SDF grids: exactly from closed meshes, or from point clouds by a distance
//! transform. Both fill the same grid layout and use all cores.

mod cloud_sdf;
mod edt;
mod mesh_sdf;
pub mod parallel;

use std::time::Instant;

pub use mesh_sdf::MeshField;

use crate::Error;
use crate::load::Input;
use crate::mesh::TriangleMesh;
use crate::sdf::{Bounds, SdfGrid};

/// Where the voxels of a grid lie: voxel (i, j, k)'s centre is `origin + (i, j, k) * voxel`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    pub origin: [f64; 3],
    pub voxel: f64,
    pub dims: [u32; 3],
}

impl GridSpec {
    /// The grid covering `bounds` with voxels of `voxel` (m), at least two per axis; refused
    /// when it would hold more than [`MAX_VOXELS`] (a typo in a voxel size or a scale).
    pub fn covering(bounds: &Bounds, voxel: f64) -> Result<GridSpec, Error> {
        let counts =
            [0, 1, 2].map(|a| ((bounds.max[a] - bounds.min[a]) / voxel).ceil().max(1.0) + 1.0);
        let total: f64 = counts.iter().product();
        if !(voxel > 0.0 && total.is_finite() && total <= MAX_VOXELS as f64) {
            return Err(Error::GridTooLarge {
                voxel,
                extent: [0, 1, 2].map(|a| bounds.max[a] - bounds.min[a]),
                total,
            });
        }
        Ok(GridSpec {
            origin: bounds.min,
            voxel,
            dims: counts.map(|c| c as u32),
        })
    }

    pub fn voxel_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    pub fn centre(&self, i: usize) -> [f64; 3] {
        let [nx, ny, _] = self.dims.map(|d| d as usize);
        let ijk = [i % nx, (i / nx) % ny, i / (nx * ny)];
        [0, 1, 2].map(|a| self.origin[a] + ijk[a] as f64 * self.voxel)
    }

    /// The voxel whose centre is nearest `p`, if `p` is within the grid.
    pub fn nearest_voxel(&self, p: [f64; 3]) -> Option<usize> {
        let mut index = 0;
        let mut stride = 1;
        for (a, c) in p.iter().enumerate() {
            let g = ((c - self.origin[a]) / self.voxel).round();
            if !(g >= 0.0 && g < self.dims[a] as f64) {
                return None;
            }
            index += g as usize * stride;
            stride *= self.dims[a] as usize;
        }
        Some(index)
    }
}

/// Grid size and the free space kept around the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildParams {
    pub voxel: f64,
    pub margin: f64,
}

/// A built grid and what is known of it.
#[derive(Debug, Clone)]
pub struct Built {
    pub grid: SdfGrid,
    /// Whether distances carry a sign (closed meshes, or a scan that encloses volume).
    pub signed: bool,
    pub build_seconds: f64,
    pub warnings: Vec<String>,
}

/// What a map is built from.
pub enum Source<'a> {
    /// Closed meshes whose union is the scene (a built-in scene's parts, or one file mesh).
    Meshes(&'a [TriangleMesh]),
    Points(&'a [[f64; 3]]),
}

impl<'a> From<&'a Input> for Source<'a> {
    fn from(input: &'a Input) -> Self {
        match input {
            Input::Mesh(m) => Source::Meshes(std::slice::from_ref(m)),
            Input::Cloud(c) => Source::Points(&c.points),
        }
    }
}

/// Builds the grid for `source` over its bounds grown by the margin.
pub fn build(source: Source<'_>, params: BuildParams) -> Result<Built, Error> {
    let started = Instant::now();
    let bounds = match &source {
        Source::Meshes(parts) => union_bounds(parts.iter().filter_map(|m| m.bounds())),
        Source::Points(points) => union_bounds(points.iter().map(|&p| Bounds { min: p, max: p })),
    }
    .ok_or(Error::EmptyScene)?;
    let spec = GridSpec::covering(&bounds.expanded(params.margin), params.voxel)?;
    let voxels = spec.voxel_count();
    let (values, signed, warnings) = match source {
        Source::Meshes(parts) => {
            let (field, warnings) = MeshField::new(parts)?;
            let bar = parallel::progress(voxels as u64, "sdf");
            let mut values = vec![0f32; voxels];
            let row = spec.dims[0] as usize;
            // Whole x-rows per piece, so each voxel's index is known from its row's.
            parallel::for_each_chunk(&mut values, row, |r, line| {
                for (x, out) in line.iter_mut().enumerate() {
                    *out = field.distance(spec.centre(r * row + x)) as f32;
                }
                bar.inc(row as u64);
            });
            bar.finish_and_clear();
            (values, field.signed, warnings)
        }
        Source::Points(points) => {
            let field = cloud_sdf::build(points, &spec);
            let warnings = if field.signed {
                Vec::new()
            } else {
                vec![
                    "the scan encloses no volume at this voxel size (or leaks): distances \
                     are unsigned"
                        .to_string(),
                ]
            };
            (field.values, field.signed, warnings)
        }
    };
    Ok(Built {
        grid: SdfGrid {
            origin: spec.origin,
            voxel_size: spec.voxel,
            dims: spec.dims,
            values,
        },
        signed,
        build_seconds: started.elapsed().as_secs_f64(),
        warnings,
    })
}

/// 1 GB of f32 voxels: beyond this a typo in --voxel is more likely than a real need.
pub const MAX_VOXELS: usize = 250_000_000;

fn union_bounds(mut all: impl Iterator<Item = Bounds>) -> Option<Bounds> {
    let first = all.next()?;
    Some(all.fold(first, |a, b| Bounds {
        min: [0, 1, 2].map(|k| a.min[k].min(b.min[k])),
        max: [0, 1, 2].map(|k| a.max[k].max(b.max[k])),
    }))
}

/// Adds obstacle points seen at runtime to `grid`: each voxel's distance becomes the lesser
/// of its own and its distance to the nearest new point, by the same exact distance
/// transform the point-cloud builder uses (so to within a voxel of the points). Points
/// outside the grid are skipped; returns how many were added.
pub fn add_points(grid: &mut SdfGrid, points: &[[f64; 3]]) -> usize {
    let spec = GridSpec {
        origin: grid.origin,
        voxel: grid.voxel_size,
        dims: grid.dims,
    };
    let mut sites = vec![false; spec.voxel_count()];
    let mut added = 0;
    for p in points {
        if let Some(i) = spec.nearest_voxel(*p) {
            sites[i] = true;
            added += 1;
        }
    }
    if added == 0 {
        return 0;
    }
    let squared = edt::squared_distance(&sites, spec.dims.map(|d| d as usize));
    let h = spec.voxel as f32;
    parallel::for_each_chunk(&mut grid.values, 1 << 16, |k, values| {
        let base = k << 16;
        for (i, v) in values.iter_mut().enumerate() {
            *v = v.min(squared[base + i].sqrt() * h);
        }
    });
    added
}
