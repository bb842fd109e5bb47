//! Signed distance from a point cloud: occupancy, an exact Euclidean distance transform to
//! the occupied voxels, and the sign from a flood fill of the free space from the grid's
//! border (what the flood cannot reach is inside).

use super::GridSpec;
use super::edt::squared_distance;

/// What the flood fill found.
pub struct CloudField {
    pub values: Vec<f32>,
    /// Whether any voxel was found inside: `false` when the scan does not enclose a volume
    /// (or leaks at this resolution), and then every distance is positive.
    pub signed: bool,
}

/// Voxels a gap must exceed for the flood fill to pass: a scan's point spacing leaves
/// one-voxel holes that would otherwise let the outside in.
const SEAL: usize = 1;

pub fn build(points: &[[f64; 3]], spec: &GridSpec) -> CloudField {
    let dims = spec.dims.map(|d| d as usize);
    let n = dims.iter().product();
    let mut occupied = vec![false; n];
    for p in points {
        if let Some(i) = spec.nearest_voxel(*p) {
            occupied[i] = true;
        }
    }
    let distance = squared_distance(&occupied, dims);
    let outside = flood_outside(&occupied, &distance, dims);
    let mut signed = false;
    let values = (0..n)
        .map(|i| {
            let d = distance[i].sqrt() * spec.voxel as f32;
            if outside[i] || occupied[i] {
                d
            } else {
                signed = true;
                -d
            }
        })
        .collect();
    CloudField { values, signed }
}

/// Voxels reachable from the border without coming within `SEAL` voxels of an occupied one,
/// then grown by `SEAL` voxels back towards the surface.
fn flood_outside(occupied: &[bool], squared: &[f32], [nx, ny, nz]: [usize; 3]) -> Vec<bool> {
    let open = |i: usize| squared[i] > (SEAL * SEAL) as f32;
    let mut outside = vec![false; occupied.len()];
    let mut stack = Vec::new();
    let index = |x: usize, y: usize, z: usize| x + nx * (y + ny * z);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let border =
                    x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1;
                let i = index(x, y, z);
                if border && open(i) {
                    outside[i] = true;
                    stack.push(i);
                }
            }
        }
    }
    let neighbours = |i: usize| {
        let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
        let mut out = [usize::MAX; 6];
        if x > 0 {
            out[0] = i - 1;
        }
        if x + 1 < nx {
            out[1] = i + 1;
        }
        if y > 0 {
            out[2] = i - nx;
        }
        if y + 1 < ny {
            out[3] = i + nx;
        }
        if z > 0 {
            out[4] = i - nx * ny;
        }
        if z + 1 < nz {
            out[5] = i + nx * ny;
        }
        out
    };
    while let Some(i) = stack.pop() {
        for j in neighbours(i) {
            if j != usize::MAX && !outside[j] && open(j) {
                outside[j] = true;
                stack.push(j);
            }
        }
    }
    // Grow back over the sealed band, never through the surface itself.
    let mut frontier: Vec<usize> = (0..outside.len()).filter(|&i| outside[i]).collect();
    for _ in 0..SEAL {
        let mut next = Vec::new();
        for &i in &frontier {
            for j in neighbours(i) {
                if j != usize::MAX && !outside[j] && !occupied[j] {
                    outside[j] = true;
                    next.push(j);
                }
            }
        }
        frontier = next;
    }
    outside
}
