//! A surface mesh from a grid, by surface nets (`fast-surface-nets`): how a scanned scene
//! gets triangles for coverage evaluation and display.

use fast_surface_nets::ndshape::RuntimeShape;
use fast_surface_nets::{SurfaceNetsBuffer, surface_nets};

use crate::mesh::TriangleMesh;
use crate::sdf::SdfGrid;

/// The level set `distance == iso` of `grid` as triangles (m), wound with normals towards
/// increasing distance. For a signed grid `iso` is 0; an unsigned one (a scan that does not
/// enclose volume) has no zero crossing, and a small positive `iso` gives a thin shell.
pub fn extract(grid: &SdfGrid, iso: f32) -> TriangleMesh {
    let [nx, ny, nz] = grid.dims;
    let shifted: Vec<f32> = grid.values.iter().map(|v| v - iso).collect();
    let shape = RuntimeShape::<u32, 3>::new([nx, ny, nz]);
    let mut buffer = SurfaceNetsBuffer::default();
    surface_nets(
        &shifted,
        &shape,
        [0; 3],
        [nx - 1, ny - 1, nz - 1],
        &mut buffer,
    );
    let h = grid.voxel_size;
    let vertices = buffer
        .positions
        .iter()
        .map(|p| [0, 1, 2].map(|a| grid.origin[a] + p[a] as f64 * h))
        .collect();
    let triangles = buffer
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    TriangleMesh {
        vertices,
        triangles,
    }
}
