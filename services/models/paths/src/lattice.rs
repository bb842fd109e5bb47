//! The search lattice over a distance map: nodes every [`LATTICE_VOXELS`] voxels, 26-connected,
//! an edge usable when its ends and its midpoint keep the clearance. Nodes are dense indices,
//! and the distance at every node is looked up once per lattice and kept.

use std::cell::RefCell;

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, SdfRef, line_of_sight};

use crate::path_error::PathError;

/// Lattice spacing in voxels: coarse enough to search fast. Nodes and edge midpoints must keep
/// the clearance, so a passage narrower than the clearance zone plus about one lattice step
/// (15 cm at 5 cm voxels) can be missed and reported unreachable: conservative, never unsafe.
pub const LATTICE_VOXELS: f64 = 3.0;

/// A lattice node: its index, x fastest.
pub type Node = u32;

/// The 26 neighbour offsets and their lengths in lattice steps.
const OFFSETS: [(i32, i32, i32, f64); 26] = {
    let mut out = [(0, 0, 0, 0.0); 26];
    let mut k = 0;
    let mut i = 0;
    while i < 27 {
        let (dx, dy, dz) = (i % 3 - 1, (i / 3) % 3 - 1, i / 9 - 1);
        if dx != 0 || dy != 0 || dz != 0 {
            let squared = dx * dx + dy * dy + dz * dz;
            let length = match squared {
                1 => 1.0,
                2 => std::f64::consts::SQRT_2,
                _ => 1.732_050_807_568_877_2,
            };
            out[k] = (dx, dy, dz, length);
            k += 1;
        }
        i += 1;
    }
    out
};

/// The lattice over one map, for one clearance, with the distances it has looked up.
pub struct Lattice<'a> {
    pub field: &'a SdfRef<'a>,
    pub clearance: f64,
    /// A quarter voxel: the slack of every line-of-sight check.
    pub tolerance: f64,
    origin: Vector3<f64>,
    pub spacing: f64,
    /// Nodes along each axis.
    counts: [i32; 3],
    /// Distance at each node, valid where `known` is set. Both start zeroed, so a large
    /// lattice costs only the pages a search touches.
    distances: RefCell<(Vec<f32>, Vec<bool>)>,
}

impl<'a> Lattice<'a> {
    pub fn new(field: &'a SdfRef<'a>, clearance: f64) -> Self {
        let bounds = field.bounds();
        let spacing = field.resolution() * LATTICE_VOXELS;
        let counts =
            [0, 1, 2].map(|a| ((bounds.max[a] - bounds.min[a]) / spacing).floor() as i32 + 1);
        let nodes = counts.iter().map(|&c| c as usize).product::<usize>();
        Lattice {
            field,
            clearance,
            tolerance: field.resolution() * 0.25,
            origin: Vector3::from(bounds.min),
            spacing,
            counts,
            distances: RefCell::new((vec![0.0; nodes], vec![false; nodes])),
        }
    }

    pub fn node_count(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).product()
    }

    fn coordinates(&self, n: Node) -> (i32, i32, i32) {
        let n = n as i32;
        let (cx, cy) = (self.counts[0], self.counts[1]);
        (n % cx, (n / cx) % cy, n / (cx * cy))
    }

    fn index(&self, (x, y, z): (i32, i32, i32)) -> Option<Node> {
        let [cx, cy, cz] = self.counts;
        (x >= 0 && y >= 0 && z >= 0 && x < cx && y < cy && z < cz)
            .then(|| (x + cx * (y + cy * z)) as Node)
    }

    pub fn at(&self, n: Node) -> Vector3<f64> {
        let (x, y, z) = self.coordinates(n);
        self.origin + Vector3::new(x as f64, y as f64, z as f64) * self.spacing
    }

    /// Distance at node `n`.
    pub fn distance(&self, n: Node) -> f64 {
        let mut cache = self.distances.borrow_mut();
        let (values, known) = &mut *cache;
        let i = n as usize;
        if !known[i] {
            values[i] = self.field.distance(self.at(n)) as f32;
            known[i] = true;
        }
        values[i] as f64
    }

    pub fn free(&self, n: Node) -> bool {
        self.distance(n) >= self.clearance
    }

    /// Whether the edge between free neighbours `n` and `m` keeps the clearance at its
    /// midpoint. The distance changes by at most the way travelled, so two ends that clear
    /// it by more than half the edge (and a voxel's slack) settle it without a lookup.
    fn edge_clear(&self, n: Node, m: Node, length: f64) -> bool {
        let margin = self.distance(n).min(self.distance(m)) - self.clearance;
        margin >= 0.5 * length + self.field.resolution()
            || self.field.distance((self.at(n) + self.at(m)) * 0.5) >= self.clearance
    }

    /// Calls `visit` with each free neighbour of node `n` joined to it by a clear edge, and
    /// the edge's length (m). Symmetric, so a search from the goal serves paths to it.
    pub fn for_each_neighbour(&self, n: Node, mut visit: impl FnMut(Node, f64)) {
        let (x, y, z) = self.coordinates(n);
        for &(dx, dy, dz, steps) in &OFFSETS {
            let Some(m) = self.index((x + dx, y + dy, z + dz)) else {
                continue;
            };
            let length = steps * self.spacing;
            if self.free(m) && self.edge_clear(n, m, length) {
                visit(m, length);
            }
        }
    }

    pub fn sees(&self, a: Vector3<f64>, b: Vector3<f64>) -> bool {
        line_of_sight(
            self.field,
            a,
            b,
            self.clearance - self.tolerance,
            2.0 * self.tolerance,
        )
    }

    /// The nearest free lattice node around `p` that sees it.
    pub fn nearest(&self, p: Vector3<f64>) -> Option<Node> {
        let base = (p - self.origin) / self.spacing;
        let (bx, by, bz) = (
            base.x.floor() as i32,
            base.y.floor() as i32,
            base.z.floor() as i32,
        );
        let mut around: Vec<(f64, Node)> = Vec::with_capacity(64);
        for dx in -1..=2 {
            for dy in -1..=2 {
                for dz in -1..=2 {
                    if let Some(n) = self.index((bx + dx, by + dy, bz + dz))
                        && self.free(n)
                    {
                        around.push(((self.at(n) - p).norm(), n));
                    }
                }
            }
        }
        around.sort_by(|a, b| a.0.total_cmp(&b.0));
        around
            .into_iter()
            .find(|&(_, n)| self.sees(p, self.at(n)))
            .map(|(_, n)| n)
    }

    fn check_on_map(&self, point: Vector3<f64>) -> Result<f64, PathError> {
        let bounds = self.field.bounds();
        if (0..3).any(|a| point[a] < bounds.min[a] || point[a] > bounds.max[a]) {
            return Err(PathError::OutsideMap { point });
        }
        Ok(self.field.distance(point))
    }

    pub fn check_start(&self, start: Vector3<f64>) -> Result<(), PathError> {
        let distance = self.check_on_map(start)?;
        if distance < self.clearance - self.tolerance {
            return Err(PathError::StartInCollision { start, distance });
        }
        Ok(())
    }

    pub fn check_goal(&self, goal: Vector3<f64>) -> Result<(), PathError> {
        let distance = self.check_on_map(goal)?;
        if distance < self.clearance - self.tolerance {
            return Err(PathError::GoalInCollision { goal, distance });
        }
        Ok(())
    }
}
