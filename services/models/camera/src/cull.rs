//! Frustum culling: the surface's triangle clusters in a bounding-volume hierarchy, so that
//! a pose visits only the clusters its view volume (the field-of-view pyramid cut off at the
//! camera's range) can reach, in time that grows with what it sees and not with the size of
//! the surface.

use nalgebra::Vector3;

/// The view volume of one pose.
pub(crate) struct Frustum {
    apex: Vector3<f64>,
    range: f64,
    /// Outward normals of the four sides and of the plane through the apex facing back: a
    /// point is outside where its offset from the apex has a positive dot product with one.
    planes: [Vector3<f64>; 5],
}

impl Frustum {
    /// The volume seen from `apex` along `axes` (forward, right, down) with half-angle
    /// tangents `tan_h` and `tan_v`, out to `range`.
    pub(crate) fn new(
        apex: Vector3<f64>,
        [forward, right, down]: [Vector3<f64>; 3],
        tan_h: f64,
        tan_v: f64,
        range: f64,
    ) -> Frustum {
        Frustum {
            apex,
            range,
            planes: [
                right - forward * tan_h,
                -right - forward * tan_h,
                down - forward * tan_v,
                -down - forward * tan_v,
                -forward,
            ],
        }
    }

    /// Whether the box `[min, max]` may hold a point of the volume: false only when it lies
    /// wholly beyond the range or wholly outside one of the planes.
    fn may_meet(&self, min: &Vector3<f64>, max: &Vector3<f64>) -> bool {
        let center = (min + max) * 0.5 - self.apex;
        let half = (max - min) * 0.5;
        let nearest_gap = center.abs() - half;
        if nearest_gap.map(|g| g.max(0.0)).norm() > self.range {
            return false;
        }
        self.planes
            .iter()
            .all(|n| n.dot(&center) - n.abs().dot(&half) <= 0.0)
    }
}

/// A node of the hierarchy: the box of everything below it, and either two children or a
/// run of leaves.
struct Node {
    min: Vector3<f64>,
    max: Vector3<f64>,
    /// Inner node: the index of its first child (the second follows the first's subtree).
    /// Leaf: the start of its run in `order`.
    first: u32,
    /// Leaves in the run (0 for an inner node).
    count: u32,
    /// Inner node: the index of its second child.
    second: u32,
}

/// Items (boxes) in a bounding-volume hierarchy, split at the median of the longest axis.
pub(crate) struct BoxTree {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

/// Items a leaf holds at most.
const LEAF_SIZE: usize = 4;

impl BoxTree {
    pub(crate) fn new(boxes: &[(Vector3<f64>, Vector3<f64>)]) -> BoxTree {
        let mut tree = BoxTree {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1),
            order: (0..boxes.len() as u32).collect(),
        };
        if !boxes.is_empty() {
            tree.build(boxes, 0, boxes.len());
        }
        tree
    }

    /// Builds the subtree over `order[start..end]` and returns its node's index.
    fn build(&mut self, boxes: &[(Vector3<f64>, Vector3<f64>)], start: usize, end: usize) -> u32 {
        let run = &mut self.order[start..end];
        let (mut min, mut max) = boxes[run[0] as usize];
        for &i in run.iter() {
            let (lo, hi) = &boxes[i as usize];
            min = min.inf(lo);
            max = max.sup(hi);
        }
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            min,
            max,
            first: start as u32,
            count: (end - start) as u32,
            second: 0,
        });
        if end - start <= LEAF_SIZE {
            return index;
        }
        let axis = (max - min).imax();
        let middle = (end - start) / 2;
        let center = |i: &u32| {
            let (lo, hi) = &boxes[*i as usize];
            lo[axis] + hi[axis]
        };
        run.select_nth_unstable_by(middle, |a, b| center(a).total_cmp(&center(b)));
        let first = self.build(boxes, start, start + middle);
        let second = self.build(boxes, start + middle, end);
        let node = &mut self.nodes[index as usize];
        node.first = first;
        node.second = second;
        node.count = 0;
        index
    }

    /// Calls `visit` with every item in a leaf whose box may meet `frustum`.
    pub(crate) fn visit(&self, frustum: &Frustum, mut visit: impl FnMut(usize)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if !frustum.may_meet(&node.min, &node.max) {
                continue;
            }
            if node.count > 0 {
                let run = node.first as usize..(node.first + node.count) as usize;
                for &item in &self.order[run] {
                    visit(item as usize);
                }
            } else {
                stack.push(node.second);
                stack.push(node.first);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a point is inside the volume, by the camera model's own test.
    fn inside(f: &Frustum, p: Vector3<f64>) -> bool {
        let v = p - f.apex;
        v.norm() <= f.range && f.planes.iter().all(|n| n.dot(&v) <= 0.0)
    }

    #[test]
    fn no_box_holding_a_point_of_the_volume_is_culled() {
        let mut rng = shared_types::rng::SplitMix64::new(11);
        let mut unit = || rng.unit() * 2.0 - 1.0;
        let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
        let frustum = Frustum::new(Vector3::zeros(), axes, 0.7, 0.5, 2.0);
        let mut culled = 0;
        for _ in 0..20_000 {
            let center = Vector3::new(unit() * 3.0, unit() * 3.0, unit() * 3.0);
            let half = Vector3::new(unit().abs(), unit().abs(), unit().abs()) * 0.4;
            let (min, max) = (center - half, center + half);
            let meets = frustum.may_meet(&min, &max);
            culled += usize::from(!meets);
            if !meets {
                // Sample the box: none of its points may lie inside.
                for a in 0..5 {
                    for b in 0..5 {
                        for c in 0..5 {
                            let t = Vector3::new(a as f64, b as f64, c as f64) / 4.0;
                            let p = min + (max - min).component_mul(&t);
                            assert!(!inside(&frustum, p), "{p} culled in {min} {max}");
                        }
                    }
                }
            }
        }
        assert!(culled > 10_000, "the test culls most boxes: {culled}");
    }

    #[test]
    fn the_tree_visits_exactly_the_items_a_scan_of_every_box_would() {
        let mut rng = shared_types::rng::SplitMix64::new(3);
        let mut coord = || rng.unit() * 20.0 - 10.0;
        let boxes: Vec<_> = (0..2_000)
            .map(|_| {
                let c = Vector3::new(coord(), coord(), coord());
                (c - Vector3::repeat(0.2), c + Vector3::repeat(0.2))
            })
            .collect();
        let tree = BoxTree::new(&boxes);
        for k in 0..50 {
            let yaw = k as f64 * 0.4;
            let forward = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
            let right = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
            let apex = Vector3::new(coord() * 0.5, coord() * 0.5, coord() * 0.5);
            let frustum = Frustum::new(apex, [forward, right, Vector3::z()], 0.7, 0.5, 4.0);
            let mut visited = Vec::new();
            tree.visit(&frustum, |i| visited.push(i));
            visited.sort_unstable();
            let scanned: Vec<usize> = (0..boxes.len())
                .filter(|&i| frustum.may_meet(&boxes[i].0, &boxes[i].1))
                .collect();
            // The tree may visit a few extra boxes of a leaf it enters, never fewer.
            for i in &scanned {
                assert!(visited.binary_search(i).is_ok(), "box {i} missed");
            }
            assert!(visited.len() <= scanned.len() + 4 * LEAF_SIZE * 8);
        }
    }
}
