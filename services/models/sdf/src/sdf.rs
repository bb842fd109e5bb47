//! Dense signed distance grids and their queries.

use nalgebra::Vector3;
use shared_types::SdfHeader;

use crate::Error;

/// Axis-aligned box (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Bounds {
    /// The box grown by `margin` on every side.
    pub fn expanded(&self, margin: f64) -> Bounds {
        Bounds {
            min: self.min.map(|v| v - margin),
            max: self.max.map(|v| v + margin),
        }
    }
}

/// An owned grid, as built offline.
#[derive(Debug, Clone, PartialEq)]
pub struct SdfGrid {
    pub origin: [f64; 3],
    pub voxel_size: f64,
    pub dims: [u32; 3],
    /// x fastest, then y, then z.
    pub values: Vec<f32>,
}

impl SdfGrid {
    /// Samples `distance` at every voxel centre of a grid covering `bounds` (analytic fields
    /// in tests and benchmarks; panics on a grid too large to hold).
    pub fn sample(bounds: &Bounds, voxel_size: f64, distance: impl Fn([f64; 3]) -> f64) -> SdfGrid {
        let spec = crate::build::GridSpec::covering(bounds, voxel_size).expect("a grid that fits");
        let (dims, origin) = (spec.dims, spec.origin);
        let mut values = Vec::with_capacity(dims.iter().map(|&d| d as usize).product());
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let p = [
                        origin[0] + i as f64 * voxel_size,
                        origin[1] + j as f64 * voxel_size,
                        origin[2] + k as f64 * voxel_size,
                    ];
                    values.push(distance(p) as f32);
                }
            }
        }
        SdfGrid {
            origin,
            voxel_size,
            dims,
            values,
        }
    }

    /// The header that describes this grid on `map/sdf`.
    pub fn header(&self) -> SdfHeader {
        SdfHeader {
            origin: self.origin,
            voxel_size: self.voxel_size,
            dims: self.dims,
            ..SdfHeader::zeroed()
        }
    }

    /// The grid of a recorded `map/sdf` message (its header, then its voxels).
    pub fn from_message_bytes(bytes: &[u8]) -> Result<SdfGrid, Error> {
        let (header, values) = shared_types::bus::decode_map_message(bytes)?;
        Ok(SdfGrid {
            origin: header.origin,
            voxel_size: header.voxel_size,
            dims: header.dims,
            values,
        })
    }

    pub fn view(&self) -> SdfRef<'_> {
        SdfRef::over(self.origin, self.voxel_size, self.dims, &self.values)
    }
}

/// A grid borrowed from wherever it lies: an [`SdfGrid`] or a received `map/sdf` sample.
#[derive(Debug, Clone, Copy)]
pub struct SdfRef<'a> {
    origin: [f64; 3],
    voxel_size: f64,
    inverse_voxel: f64,
    /// Largest cell index per axis (`dims - 2`), and strides of y and z in `values`.
    last_cell: [usize; 3],
    strides: [usize; 3],
    values: &'a [f32],
}

impl<'a> SdfRef<'a> {
    /// Wraps a received map, checking that the slice holds exactly the header's voxels.
    pub fn new(header: &SdfHeader, values: &'a [f32]) -> Result<Self, Error> {
        if header.voxel_count() != values.len() {
            return Err(Error::GridLength {
                dims: header.dims,
                need: header.voxel_count(),
                have: values.len(),
            });
        }
        if !(header.voxel_size > 0.0 && header.voxel_size.is_finite()) {
            return Err(Error::GridVoxelSize {
                voxel_size: header.voxel_size,
            });
        }
        if header.dims.iter().any(|&d| d < 2) {
            return Err(Error::GridTooThin { dims: header.dims });
        }
        Ok(SdfRef::over(
            header.origin,
            header.voxel_size,
            header.dims,
            values,
        ))
    }

    /// A view of a grid already known to be consistent (at least 2 voxels per axis, the
    /// slice as long as the dims say).
    fn over(origin: [f64; 3], voxel_size: f64, dims: [u32; 3], values: &'a [f32]) -> Self {
        let [nx, ny, _] = dims.map(|d| d as usize);
        SdfRef {
            origin,
            voxel_size,
            inverse_voxel: 1.0 / voxel_size,
            last_cell: dims.map(|d| (d as usize).saturating_sub(2)),
            strides: [1, nx, nx * ny],
            values,
        }
    }

    pub fn values(&self) -> &'a [f32] {
        self.values
    }

    pub fn voxel_size(&self) -> f64 {
        self.voxel_size
    }

    /// The box the grid covers, from the first voxel centre to the last.
    pub fn bounds(&self) -> Bounds {
        let count = |a: usize| (self.last_cell[a] + 1) as f64;
        Bounds {
            min: self.origin,
            max: [0, 1, 2].map(|a| self.origin[a] + count(a) * self.voxel_size),
        }
    }

    /// The cell containing `p` (clamped to the grid): its corner values, x fastest, and the
    /// position within it in [0, 1]³.
    // Inlined into every query: the tether model makes millions of them, and a call that
    // returns the corners through memory costs as much as the interpolation.
    #[inline(always)]
    fn cell(&self, p: Vector3<f64>) -> ([f64; 8], [f64; 3]) {
        let mut origin = 0;
        let mut frac = [0.0; 3];
        for a in 0..3 {
            // Clamped to the grid (NaN to its first voxel), whose far border is the far
            // corner of the last cell: non-negative and small, so truncation to 32 bits is
            // floor, far cheaper than the software `floor` of the baseline x86-64 target or
            // a conversion to 64 unsigned bits.
            let g = ((p[a] - self.origin[a]) * self.inverse_voxel)
                .max(0.0)
                .min(self.last_cell[a] as f64 + 1.0);
            let i = (g as u32 as usize).min(self.last_cell[a]);
            frac[a] = g - i as f64;
            origin += i * self.strides[a];
        }
        let [_, dy, dz] = self.strides;
        // One bounds check for the whole cell: its farthest corner.
        let cell = &self.values[origin..=origin + 1 + dy + dz];
        let v = |offset: usize| cell[offset] as f64;
        let corners = [
            v(0),
            v(1),
            v(dy),
            v(1 + dy),
            v(dz),
            v(1 + dz),
            v(dy + dz),
            v(1 + dy + dz),
        ];
        (corners, frac)
    }

    /// Trilinear distance at `p` (m); points outside the grid are clamped to its border.
    #[inline]
    pub fn distance(&self, p: Vector3<f64>) -> f64 {
        let (c, [fx, fy, fz]) = self.cell(p);
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let c00 = lerp(c[0], c[1], fx);
        let c10 = lerp(c[2], c[3], fx);
        let c01 = lerp(c[4], c[5], fx);
        let c11 = lerp(c[6], c[7], fx);
        lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz)
    }

    /// Gradient of the trilinear interpolant at `p`, from the same eight voxels.
    pub fn gradient(&self, p: Vector3<f64>) -> Vector3<f64> {
        let (c, [fx, fy, fz]) = self.cell(p);
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let gx = lerp(
            lerp(c[1] - c[0], c[3] - c[2], fy),
            lerp(c[5] - c[4], c[7] - c[6], fy),
            fz,
        );
        let gy = lerp(
            lerp(c[2] - c[0], c[3] - c[1], fx),
            lerp(c[6] - c[4], c[7] - c[5], fx),
            fz,
        );
        let gz = lerp(
            lerp(c[4] - c[0], c[5] - c[1], fx),
            lerp(c[6] - c[2], c[7] - c[3], fx),
            fy,
        );
        Vector3::new(gx, gy, gz) / self.voxel_size
    }
}

/// A signed distance field to query: a grid, or an analytic scene in tests.
pub trait DistanceField {
    /// Signed distance at `p` (m): negative inside obstacles.
    fn distance(&self, p: Vector3<f64>) -> f64;

    /// The spacing below which the field carries no detail (a grid's voxel).
    fn resolution(&self) -> f64;

    /// Whether a sphere of `radius` at `p` touches or enters an obstacle (a point inside one
    /// always collides): the vehicle-against-scene test.
    fn collides(&self, p: Vector3<f64>, radius: f64) -> bool {
        self.distance(p) < radius
    }

    /// Gradient of the distance (unit length away from surfaces), by central differences at
    /// half the resolution.
    fn gradient(&self, p: Vector3<f64>) -> Vector3<f64> {
        let h = self.resolution() * 0.5;
        let axis = |a: usize| {
            let mut e = Vector3::zeros();
            e[a] = h;
            (self.distance(p + e) - self.distance(p - e)) / (2.0 * h)
        };
        Vector3::new(axis(0), axis(1), axis(2))
    }
}

impl DistanceField for SdfRef<'_> {
    #[inline]
    fn distance(&self, p: Vector3<f64>) -> f64 {
        SdfRef::distance(self, p)
    }

    fn gradient(&self, p: Vector3<f64>) -> Vector3<f64> {
        SdfRef::gradient(self, p)
    }

    fn resolution(&self) -> f64 {
        self.voxel_size
    }
}

/// An analytic field: a distance function and the resolution to treat it at.
pub struct Analytic<F: Fn(Vector3<f64>) -> f64> {
    pub distance: F,
    pub resolution: f64,
}

impl<F: Fn(Vector3<f64>) -> f64> DistanceField for Analytic<F> {
    fn distance(&self, p: Vector3<f64>) -> f64 {
        (self.distance)(p)
    }

    fn resolution(&self) -> f64 {
        self.resolution
    }
}

/// Whether the segment `a`–`b` keeps at least `clearance` from every surface, by sphere
/// tracing: each step advances by the free distance the field guarantees, never less than
/// `min_step`, so free space is crossed in a few queries.
pub fn line_of_sight(
    field: &impl DistanceField,
    a: Vector3<f64>,
    b: Vector3<f64>,
    clearance: f64,
    min_step: f64,
) -> bool {
    let span = b - a;
    let length = span.norm();
    if length < 1e-12 {
        return field.distance(a) >= clearance;
    }
    let direction = span / length;
    let mut t = 0.0;
    loop {
        let d = field.distance(a + direction * t);
        if d < clearance {
            return false;
        }
        if t >= length {
            return true;
        }
        t = (t + (d - clearance).max(min_step)).min(length);
    }
}

/// `p` moved out along the distance gradient until it keeps `clearance` from every surface
/// (at most `steps` Newton steps; a point already clear is returned as is). The gradient of
/// a distance field has unit length, so each step lands close to the clearance surface.
pub fn push_out(
    field: &impl DistanceField,
    mut p: Vector3<f64>,
    clearance: f64,
    steps: usize,
) -> Vector3<f64> {
    for _ in 0..steps {
        let d = field.distance(p);
        if d >= clearance {
            break;
        }
        let g = field.gradient(p);
        let n = g.norm();
        if n < 1e-9 {
            break;
        }
        p += g / n * (clearance - d + 1e-6);
    }
    p
}
