//! The taut-tether model (REACT's Algorithm 1): the tether from the anchor to the vehicle as
//! a taut string around the obstacles of a signed distance field.
//!
//! The tether is kept as a polyline of *vertices*: the anchor, the points where it bends
//! around obstacles, and the vehicle. Consecutive vertices always see each other with the
//! tether's clearance. Each update, working back from the vehicle:
//!
//! 1. the vehicle's new position is appended (the vehicle's own path is free space, so the
//!    new piece is too);
//! 2. **shortcut**: a vertex is removed when pulling the tether straight past it crosses no
//!    obstacle — its neighbours see each other, and so does the first neighbour every point
//!    between the vertex and the second (the swept triangle is free: seeing each other alone
//!    would let a wrapped tether jump to the far side of the obstacle);
//! 3. **pull**: a vertex that must stay (its neighbours do not see each other) slides to where
//!    the tether through it is shortest while keeping the clearance: projected gradient
//!    descent on the local length, projected onto the clearance surface. Vertices left in a
//!    cavity or on the far side of a bend are drawn tight this way, and a tether wrapped
//!    around a cylinder settles on the cylinder instead of on the vehicle's wider circle.
//!
//! 4. a vertex stuck off the surface because its neighbour is far round the bend gets a new
//!    neighbour where that segment comes closest to the obstacle, so the tether can fold on.
//!
//! The pass stops at the first vertex that neither went nor moved (upstream of it the tether
//! did not change), and pulls at most [`PULL_WINDOW`] vertex: a normal update touches the last
//! free segment and the last bend. Bends further back were drawn tight while they were the
//! last one. Worst case, a move that unwinds the whole tether removes every vertex in one pass:
//! O(V) swept-triangle checks for V vertices, each O(segment length / voxel) distance queries.
//! [`TautTether::settle`] runs unbounded passes over all vertices, for a final state.
//!
//! δ, the node spacing of the published polyline, is tied to the map: line-of-sight checks
//! advance at least a quarter voxel, and the clearance is enforced to within half a voxel,
//! which is what a grid of that resolution can promise. In a sparse map (a scan with gaps) the
//! tether can slip through a gap narrower than twice the clearance only if the SDF shows it as
//! free; building the SDF with occupancy dilation (issue 3) closes such gaps.

use nalgebra::Vector3;
use react_mapping::sdf::{DistanceField, line_of_sight, push_out};
use shared_types::{MAX_TETHER_CONTACTS, MAX_TETHER_NODES, TetherPath};

/// Backward passes per update at most; a pass that changes nothing ends the update.
pub const MAX_PASSES: usize = 1;
/// Contact vertices next to the vehicle an update may slide; those further back keep their
/// place until the tether unwinds to them (or [`TautTether::settle`] runs).
pub const PULL_WINDOW: usize = 1;
/// Times a blocked pull step is halved before the vertex is left where it is.
const MAX_HALVINGS: usize = 3;
/// Projected-gradient steps per contact vertex and pass.
const PULL_ITERATIONS: usize = 3;

/// Parameters of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherParams {
    /// Distance the tether keeps from every surface (m): its radius plus a margin.
    pub clearance: f64,
    /// Spacing of the nodes of the published polyline (m).
    pub delta: f64,
}

/// The taut tether.
#[derive(Debug, Clone, PartialEq)]
pub struct TautTether {
    params: TetherParams,
    /// Anchor first, vehicle last.
    vertices: Vec<Vector3<f64>>,
}

impl TautTether {
    /// A tether paid out from `anchor` to a vehicle that starts there.
    pub fn new(anchor: Vector3<f64>, params: TetherParams) -> Self {
        TautTether {
            params,
            vertices: vec![anchor, anchor],
        }
    }

    /// A tether through given vertices (anchor first, vehicle last), e.g. as recorded before
    /// a restart. The caller vouches that consecutive vertices see each other.
    pub fn from_vertices(vertices: Vec<Vector3<f64>>, params: TetherParams) -> Option<Self> {
        (vertices.len() >= 2).then_some(TautTether { params, vertices })
    }

    pub fn params(&self) -> TetherParams {
        self.params
    }

    pub fn anchor(&self) -> Vector3<f64> {
        self.vertices[0]
    }

    pub fn vehicle(&self) -> Vector3<f64> {
        *self.vertices.last().expect("at least two vertices")
    }

    /// The anchor, the bends and the vehicle.
    pub fn vertices(&self) -> &[Vector3<f64>] {
        &self.vertices
    }

    /// The bends: vertices between the anchor and the vehicle.
    pub fn contacts(&self) -> &[Vector3<f64>] {
        &self.vertices[1..self.vertices.len() - 1]
    }

    /// Length along the tether (m).
    pub fn length(&self) -> f64 {
        self.vertices.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Net signed turning of the tether about the vertical (rad), summed over its bends:
    /// about ±2π per full wrap around an upright obstacle, back to 0 when unwound.
    pub fn winding(&self) -> f64 {
        let mut total = 0.0;
        let mut previous: Option<Vector3<f64>> = None;
        for w in self.vertices.windows(2) {
            let d = w[1] - w[0];
            if d.x.hypot(d.y) < 1e-9 {
                continue;
            }
            if let Some(p) = previous {
                let cross = p.x * d.y - p.y * d.x;
                let dot = p.x * d.x + p.y * d.y;
                total += cross.atan2(dot);
            }
            previous = Some(d);
        }
        total
    }

    /// The turns the tether makes about the line through `point` along `axis`, signed by the
    /// right-hand rule: the winding of the tether around one obstacle. About 1 after the
    /// vehicle circled an upright pipe once, back to 0 once it unwound.
    pub fn turns_about(&self, point: Vector3<f64>, axis: Vector3<f64>) -> f64 {
        let axis = axis.normalize();
        let across = |p: Vector3<f64>| {
            let r = p - point;
            r - axis * axis.dot(&r)
        };
        self.vertices
            .windows(2)
            .map(|w| {
                let (a, b) = (across(w[0]), across(w[1]));
                axis.dot(&a.cross(&b)).atan2(a.dot(&b))
            })
            .sum::<f64>()
            / std::f64::consts::TAU
    }

    /// The vehicle moved to `rov`: updates the tether.
    pub fn update(&mut self, field: &impl DistanceField, rov: Vector3<f64>) {
        self.advance(field, rov, self.params.delta);
    }

    /// As [`TautTether::update`], splitting the move into pieces of at most `step`.
    fn advance(&mut self, field: &impl DistanceField, rov: Vector3<f64>, step: f64) {
        let previous = self.vehicle();
        // The old vehicle position stays as a vertex; the piece travelled since is free
        // space. A jump longer than the step (a coarse input path) is split, so that the
        // tether follows the vehicle's straight-line motion.
        let pieces = ((rov - previous).norm() / step).ceil().max(1.0) as usize;
        for k in 1..pieces {
            self.vertices
                .push(previous + (rov - previous) * (k as f64 / pieces as f64));
        }
        self.vertices.push(rov);
        let reach = ((rov - previous).norm() / pieces as f64).max(self.params.delta);
        for _ in 0..MAX_PASSES {
            if !self.pass(field, true, reach) {
                break;
            }
        }
    }

    /// Tightens until nothing changes (at most `max_passes` passes); for a final state, where
    /// per-update work need not be bounded. Returns the passes used.
    pub fn settle(&mut self, field: &impl DistanceField, max_passes: usize) -> usize {
        (1..=max_passes)
            .find(|_| !self.pass(field, false, self.params.delta))
            .unwrap_or(max_passes)
    }

    /// Runs the vehicle along `path` from the current state, exactly as the updates of a
    /// real run would: the whole-path simulation the replanner uses to judge a candidate.
    /// Returns the final tether; `self` is unchanged.
    pub fn simulate<'a>(
        &self,
        field: &impl DistanceField,
        path: impl IntoIterator<Item = &'a Vector3<f64>>,
    ) -> TautTether {
        let mut tether = self.clone();
        for p in path {
            tether.update(field, *p);
        }
        tether
    }

    /// One backward pass of shortcut and pull from the vehicle; whether anything changed.
    /// With `stop_when_settled` it stops at the first vertex that neither went nor moved
    /// (upstream of it nothing changed) and pulls at most [`PULL_WINDOW`] vertices; `reach`
    /// is how far a vertex may slide in one pull step (the length of the vehicle's last
    /// step, at least δ).
    fn pass(&mut self, field: &impl DistanceField, stop_when_settled: bool, reach: f64) -> bool {
        let tolerance = field.resolution() * 0.25;
        let clearance = self.params.clearance - tolerance;
        // Sampling at most half a voxel apart with a quarter voxel of slack keeps every segment
        // within half a voxel of the clearance.
        let sees = |a: Vector3<f64>, b: Vector3<f64>| {
            line_of_sight(field, a, b, clearance, 2.0 * tolerance)
        };
        // Fan lines this far apart sweep a triangle finely enough: anything they could miss
        // is narrower than the clearance zone around every obstacle.
        let sweep_step = (self.params.clearance * 0.5).max(tolerance);
        let mut changed = false;
        let mut pulled_here = 0;
        let mut i = self.vertices.len() - 2;
        while i >= 1 {
            let (a, v, e) = (self.vertices[i - 1], self.vertices[i], self.vertices[i + 1]);
            if (v - a).norm() < 1e-9
                || (e - v).norm() < 1e-9
                || sweeps_clear(a, v, e, sweep_step, &sees)
            {
                // Straight from a to e, and straightening it crosses no obstacle: v is not a
                // bend.
                self.vertices.remove(i);
                changed = true;
            } else if stop_when_settled && pulled_here == PULL_WINDOW {
                break;
            } else {
                pulled_here += 1;
                let pulled = self.pull(field, a, v, e, reach, &sees);
                let moved = (pulled - v).norm();
                self.vertices[i] = pulled;
                if moved > tolerance * 0.25 {
                    changed = true;
                } else if field.distance(pulled) > self.params.clearance + tolerance {
                    // Stuck off the surface: a neighbour is so far round the bend that any
                    // step inward would cut the obstacle with the segment to it. Add a
                    // vertex where that segment comes closest to the obstacle, then pull
                    // again: the tether can now fold onto the surface.
                    let (before, after) = ((pulled - a).norm(), (e - pulled).norm());
                    if before.max(after) > 2.0 * self.params.delta {
                        let (from, to) = if after >= before {
                            (pulled, e)
                        } else {
                            (a, pulled)
                        };
                        let split = closest_to_surface(field, from, to);
                        let at = if after >= before { i + 1 } else { i };
                        self.vertices.insert(at, split);
                        if at == i {
                            i += 1;
                        }
                        let (a, e) = (self.vertices[i - 1], self.vertices[i + 1]);
                        self.vertices[i] = self.pull(field, a, pulled, e, reach, &sees);
                        changed = true;
                    } else if stop_when_settled {
                        break;
                    }
                } else if stop_when_settled {
                    // Settled on the surface, and upstream saw no change: it is as taut as
                    // before.
                    break;
                }
            }
            i -= 1;
        }
        changed
    }

    /// Slides contact vertex `v` (between `a` and `e`) to shorten `|a v| + |v e|`, staying at
    /// the clearance and in sight of both neighbours.
    fn pull(
        &self,
        field: &impl DistanceField,
        a: Vector3<f64>,
        mut v: Vector3<f64>,
        e: Vector3<f64>,
        reach: f64,
        sees: &impl Fn(Vector3<f64>, Vector3<f64>) -> bool,
    ) -> Vector3<f64> {
        let clearance = self.params.clearance;
        let step_limit = reach.max(self.params.delta);
        for _ in 0..PULL_ITERATIONS {
            let to_a = a - v;
            let to_e = e - v;
            let (na, ne) = (to_a.norm(), to_e.norm());
            if na < 1e-9 || ne < 1e-9 {
                break;
            }
            // The descent direction of the length: the bisector of the two segments.
            let mut pull = to_a / na + to_e / ne;
            let normal = field.gradient(v);
            let normal_len = normal.norm();
            let d = field.distance(v);
            if normal_len > 1e-9 && d < clearance + step_limit {
                // Near the surface: slide along it (drop the component into the obstacle).
                let n = normal / normal_len;
                let into = pull.dot(&n).min(0.0);
                pull -= n * into;
            }
            let magnitude = pull.norm();
            if magnitude < 1e-6 {
                break;
            }
            let mut step = (magnitude * 0.5 * na.min(ne)).min(step_limit);
            let mut accepted = None;
            // Halve the step until the tether through the new point keeps its clearance.
            for _ in 0..MAX_HALVINGS {
                let candidate = push_out(field, v + pull / magnitude * step, clearance, 4);
                let gained = na + ne - ((a - candidate).norm() + (e - candidate).norm());
                if gained > 0.0 && sees(a, candidate) && sees(candidate, e) {
                    accepted = Some(candidate);
                    break;
                }
                step *= 0.5;
            }
            match accepted {
                Some(candidate) => v = candidate,
                None => break,
            }
        }
        v
    }

    /// The tether a `tether/path` message carries, as vertices: its anchor, its bends and its
    /// vehicle end (the inverse of [`TautTether::fill`], to single precision). Counts beyond
    /// the arrays and bend indices off the node range are ignored; `None` under two nodes.
    pub fn from_message(message: &TetherPath, params: TetherParams) -> Option<Self> {
        let count = (message.node_count as usize).min(message.nodes.len());
        if count < 2 {
            return None;
        }
        let node = |i: usize| {
            let [x, y, z] = message.nodes[i];
            Vector3::new(x as f64, y as f64, z as f64)
        };
        let contacts = (message.contact_count as usize).min(message.contacts.len());
        let mut vertices = vec![node(0)];
        vertices.extend(
            message.contacts[..contacts]
                .iter()
                .map(|&c| c as usize)
                .filter(|&c| c > 0 && c < count - 1)
                .map(node),
        );
        vertices.push(node(count - 1));
        Self::from_vertices(vertices, params)
    }

    /// Fills a `tether/path` message: nodes every δ along the tether (the anchor first, the
    /// vehicle last; cut at the capacity), the bends, the length and the winding.
    pub fn fill(&self, out: &mut TetherPath) {
        let mut nodes: Vec<Vector3<f64>> = vec![self.vertices[0]];
        let mut contacts = Vec::new();
        for (k, w) in self.vertices.windows(2).enumerate() {
            let span = w[1] - w[0];
            let pieces = ((span.norm() / self.params.delta).ceil() as usize).max(1);
            nodes.extend((1..=pieces).map(|j| w[0] + span * (j as f64 / pieces as f64)));
            // The end of every segment but the last is a bend.
            if k + 2 < self.vertices.len() {
                contacts.push(nodes.len() as u32 - 1);
            }
        }
        let count = nodes.len().min(MAX_TETHER_NODES);
        for (slot, p) in out.nodes.iter_mut().zip(&nodes[..count]) {
            *slot = [p.x as f32, p.y as f32, p.z as f32];
        }
        let kept: Vec<u32> = contacts
            .into_iter()
            .filter(|&c| (c as usize) < count)
            .take(MAX_TETHER_CONTACTS)
            .collect();
        out.contacts[..kept.len()].copy_from_slice(&kept);
        out.node_count = count as u32;
        out.contact_count = kept.len() as u32;
        out.length = self.length();
        out.winding = self.winding();
    }
}

/// Whether the tether `a`–`v`–`e` can be pulled straight to `a`–`e` without crossing an
/// obstacle: the segments from `a` to every point of `v`–`e` (spaced `step`), which sweep the
/// triangle, all keep the clearance. Seeing `e` from `a` alone is not enough: the straight line
/// may pass on the other side of an obstacle the tether is wrapped around.
fn sweeps_clear(
    a: Vector3<f64>,
    v: Vector3<f64>,
    e: Vector3<f64>,
    step: f64,
    sees: &impl Fn(Vector3<f64>, Vector3<f64>) -> bool,
) -> bool {
    if !sees(a, e) {
        return false;
    }
    let pieces = ((e - v).norm() / step).ceil() as usize;
    (1..pieces).all(|k| sees(a, v + (e - v) * (k as f64 / pieces as f64)))
}

/// The point of segment `a`–`b` nearest to a surface (sampled), strictly inside the segment.
fn closest_to_surface(
    field: &impl DistanceField,
    a: Vector3<f64>,
    b: Vector3<f64>,
) -> Vector3<f64> {
    const SAMPLES: usize = 16;
    (1..SAMPLES)
        .map(|k| {
            let p = a + (b - a) * (k as f64 / SAMPLES as f64);
            (field.distance(p), p)
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .expect("samples are not empty")
        .1
}
