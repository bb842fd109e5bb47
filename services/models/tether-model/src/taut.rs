//! The taut-tether model (REACT's Algorithm 1): the quasi-static state of a weightless,
//! frictionless, inextensible tether from the anchor to the vehicle, as a locally shortest
//! path through the free space of a signed distance field.
//!
//! # The state
//!
//! The tether is a polyline of *vertices*: the anchor, the bends, and the vehicle. With `h`
//! the map's voxel and `c` the clearance, the model keeps three invariants:
//!
//! - **Segments are clear**: every segment keeps `c − h/2` from every surface (a line of
//!   sight sphere-traced at `c − h/4`, each step leaving no point below `c − h/2`; for a
//!   clearance under two voxels `c − c/4`, and on maps coarser than 5 cm `c − 2.5 cm`).
//! - **The tether moves only through free space**: every change — a vertex removed, moved or
//!   added — sweeps triangles that keep `c − h` (at least `c/2`) from every surface. That is what keeps a
//!   wrap wrapped: a straight line that happens to be clear on the far side of a pipe is not
//!   reachable without sweeping through the pipe.
//! - **Length only shortens, except where the vehicle pulls**: every move of a vertex is
//!   accepted only if it shortens the tether.
//!
//! # Relaxing one vertex
//!
//! A vertex `p` between `a` and `e` ([`TautTether::relax`]) is, in this order:
//!
//! 1. **removed** if the triangle `a p e` is clear (pulling the tether straight sweeps
//!    nothing). A few probes along the bisector and the chord `a e` reject most real bends
//!    with a handful of distance queries before the full sweep is tried.
//! 2. **slid along the surface** if it lies on the clearance surface and the tether presses
//!    it there: the step is Heron's reflection point in the tangent plane (where the bisector
//!    of the turn is the surface normal, the optimum of `|a p| + |p e|` on a plane), projected
//!    back onto the surface; a few such steps converge like Newton's method.
//! 3. **pulled towards the chord** if it hangs in free space (or the tether lifts it off):
//!    as far as the swept triangles stay clear.
//! 4. **supported by a new vertex** when neither move is possible because one of its
//!    segments grazes the surface: a vertex is added where that segment comes closest to
//!    the surface, projected onto it (a vertex at every place the segment rests on, when
//!    pushing it off one would press it into another, as between two pipes), and the
//!    vertex is relaxed again at once. An arc around
//!    an obstacle so gets as many vertices as the clearance tolerance needs — chords that sag
//!    at most `h/2` — and no vertex stays where the vehicle was.
//!
//! A settled tether therefore has every bend on the clearance surface with the bisector of
//! its turn along the surface normal, and is locally shortest.
//!
//! # Work per update
//!
//! [`TautTether::update`] appends the vehicle's new position (a long move split into pieces
//! of at most δ) and relaxes backwards from the vehicle until a vertex stays put, moving or
//! adding at most [`END_BUDGET`] vertices; it then relaxes [`SWEEP_BUDGET`] more at a cursor
//! that walks the whole tether, so that bends far from the vehicle converge too. While the
//! tether shortens faster than the vehicle moves (a snap in progress) it runs up to
//! [`SNAP_PASSES`] more such rounds, so that a snap completes in the update that starts it.
//! Removals are not counted: every vertex removed was added once, so they are amortised O(1)
//! per vertex added. The bound per update is thus O((1 + SNAP_PASSES) · (END_BUDGET +
//! SWEEP_BUDGET) + pieces) relaxations, each O(segment length / h) distance queries
//! (sphere-traced, so far fewer in open water); an ordinary update makes two or three.
//! [`TautTether::settle`] runs whole passes until nothing moves: the fixed point the
//! incremental updates approach.
//!
//! # Slips
//!
//! A taut tether's length changes at most as fast as the vehicle moves, except when a wrap
//! leaves the free end or edge of an obstacle and snaps shorter. An update whose tether
//! shortened by more than the vehicle moved (plus half a voxel, at most 2 cm), mostly by
//! bends on the surface sliding off or letting go, is logged as a slip ([`TautTether::slips`], [`TautTether::last_slip`]);
//! consecutive slipping updates are one slip. Any other change faster than the vehicle is a
//! defect of the model, and experiments count those as `tether_jumps`.
//!
//! # A vehicle inside the clearance zone
//!
//! The vehicle may come closer to a surface than the tether's clearance. It is then joined
//! by a straight link to the model's end: where the line from the vehicle to the last bend
//! leaves the zone (so that link and last segment are one straight line), else the end kept
//! where it was while the link is short and free, else the vehicle's projection onto the
//! clearance surface. The same link joins an anchor inside the zone to the model.
//!
//! δ, the node spacing of the published polyline, is also the longest piece a vehicle move
//! is split into. In a sparse map (a scan with gaps) the tether can slip through a gap only
//! if the SDF shows it as free.

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, line_of_sight};
use shared_types::{MAX_TETHER_CONTACTS, MAX_TETHER_NODES, TetherPath};

/// Vertices next to the vehicle one update may move or support (removals are not counted).
pub const END_BUDGET: usize = 20;
/// A vertex that moved less than this many voxels leaves its upstream neighbour to the
/// cursor that walks the whole tether.
const PROPAGATE: f64 = 0.02;
/// Vertices relaxed per update at the cursor that walks the whole tether.
pub const SWEEP_BUDGET: usize = 2;
/// Extra passes an update may spend completing a snap.
pub const SNAP_PASSES: usize = 8;
/// Heron steps per relaxation in an update; [`TautTether::settle`] allows more.
const SLIDE_STEPS: usize = 3;
const SETTLE_SLIDE_STEPS: usize = 8;
/// Segments keep the clearance less this many voxels.
const SEGMENT_SLACK: f64 = 0.5;
/// The deepest a segment may dip into the clearance on a coarse map (m). A support lifts a
/// dipping segment back onto the clearance surface, which lengthens it; on a 10 cm map a
/// half-voxel dip lengthened the tether faster than the vehicle moved by more than the 2 cm
/// by which a jump is told.
const MAX_SEGMENT_GAP: f64 = 0.025;
/// Swept triangles keep the clearance less this many voxels.
const SWEEP_SLACK: f64 = 1.0;
/// Supports a hanging vertex may take in one relaxation.
const SUPPORTS: usize = 4;
/// Moves a hanging vertex may make in one relaxation.
const PULL_MOVES: usize = 8;
/// Times a rejected move is halved before it is given up.
const HALVINGS: usize = 4;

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
    /// Where the relaxation of the whole tether goes on at the next update.
    cursor: usize,
    /// The first vertex that may move: 1, or 2 once an anchor inside the clearance zone is
    /// joined by a straight link to its projection onto the clearance surface.
    head: usize,
    /// The last vertex is the vehicle inside the clearance zone, joined by a straight link
    /// to the model's end on the clearance surface.
    tail_linked: bool,
    slips: u32,
    last_slip: Option<Vector3<f64>>,
    /// The last update was part of a slip.
    slipping: bool,
}

/// What relaxing one vertex did.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Relaxed {
    /// The vertex went: the tether is straight past it.
    Removed,
    /// The vertex moved by this much (m).
    Moved(f64),
    /// A vertex was added before (`true`) or after it.
    Supported { before: bool },
    /// It cannot move until a neighbour does.
    Stuck,
    /// It is where it should be.
    Settled,
}

/// What one attempt to move a vertex did.
enum Step {
    Moved(f64),
    /// Already at its optimum.
    Converged,
    /// Every step was refused: a segment or a sweep would cut the clearance.
    Blocked,
}

/// The tolerances of one map, derived from its resolution.
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    /// Voxel size h.
    h: f64,
    clearance: f64,
}

impl Tolerances {
    fn of(field: &impl DistanceField, clearance: f64) -> Self {
        Tolerances {
            h: field.resolution(),
            clearance,
        }
    }

    /// How far inside the clearance a segment may dip: half a voxel, less for a clearance
    /// under two voxels so that the sweeps below it still have room, and at most
    /// [`MAX_SEGMENT_GAP`].
    fn segment_gap(&self) -> f64 {
        (SEGMENT_SLACK * self.h)
            .min(0.25 * self.clearance)
            .min(MAX_SEGMENT_GAP)
    }

    /// What every segment keeps from every surface.
    fn segment_floor(&self) -> f64 {
        self.clearance - self.segment_gap()
    }

    /// The line-of-sight level that proves a segment keeps [`Tolerances::segment_floor`].
    fn segment_level(&self) -> f64 {
        self.segment_floor() + 0.5 * self.sample_step()
    }

    /// Line-of-sight samples at most this far apart: a segment whose samples keep `L`
    /// keeps `L − step/2` everywhere, distance being 1-Lipschitz.
    fn sample_step(&self) -> f64 {
        self.segment_gap()
    }

    /// What every swept triangle keeps from every surface: never less than half the
    /// clearance, so that a sweep cannot step over a wall thinner than its samples.
    fn sweep_floor(&self) -> f64 {
        self.clearance - (SWEEP_SLACK * self.h).min(0.5 * self.clearance)
    }

    /// Where a vertex is put on the clearance surface: a hair outside, so that its own
    /// segments start clear.
    fn surface_level(&self) -> f64 {
        self.clearance + 0.01 * self.h
    }

    /// A vertex this close to the clearance surface lies on it.
    fn on_surface(&self, distance: f64) -> bool {
        (distance - self.clearance).abs() <= 0.25 * self.h
    }
}

impl TautTether {
    /// A tether paid out from `anchor` to a vehicle that starts there.
    pub fn new(anchor: Vector3<f64>, params: TetherParams) -> Self {
        Self::with_vertices(vec![anchor, anchor], params)
    }

    fn with_vertices(vertices: Vec<Vector3<f64>>, params: TetherParams) -> Self {
        TautTether {
            params,
            vertices,
            cursor: 0,
            head: 1,
            tail_linked: false,
            slips: 0,
            last_slip: None,
            slipping: false,
        }
    }

    /// A tether through given vertices (anchor first, vehicle last), e.g. as recorded before
    /// a restart. The caller vouches that consecutive vertices see each other.
    pub fn from_vertices(vertices: Vec<Vector3<f64>>, params: TetherParams) -> Option<Self> {
        (vertices.len() >= 2).then(|| Self::with_vertices(vertices, params))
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
        polyline_length(&self.vertices)
    }

    /// Slips so far: wraps that left the free end or edge of an obstacle.
    pub fn slips(&self) -> u32 {
        self.slips
    }

    /// Where the last slip released the tether (the bend that went), if any.
    pub fn last_slip(&self) -> Option<Vector3<f64>> {
        self.last_slip
    }

    /// Whether the last update was part of a slip.
    pub fn slipping(&self) -> bool {
        self.slipping
    }

    /// Carries the slip log over from an earlier state of the same tether (a checkpoint).
    pub fn with_slips(mut self, slips: u32, last_slip: Option<Vector3<f64>>) -> Self {
        self.slips = slips;
        self.last_slip = last_slip;
        self
    }

    /// The largest distance of a bend from the clearance surface (m): 0 for a tether that is
    /// taut to the map's resolution; a bend left hanging in free space shows here.
    pub fn bend_offset(&self, field: &impl DistanceField) -> f64 {
        self.contacts()
            .iter()
            .map(|&p| (field.distance(p) - self.params.clearance).abs())
            .fold(0.0, f64::max)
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
    ///
    /// A vehicle (or an anchor) inside the clearance zone is joined by a straight link to
    /// its projection onto the clearance surface, and the model runs between those.
    pub fn update(&mut self, field: &impl DistanceField, rov: Vector3<f64>) {
        let tol = Tolerances::of(field, self.params.clearance);
        let length_before = self.length();
        let motion = (rov - self.vehicle()).norm();
        self.unlink_tail();
        self.link_head(field, &tol);
        let previous = self.vertices.len() - 1;
        // A tether rebuilt from vertices (a message, a checkpoint) may end inside the zone.
        if previous >= self.head && field.distance(self.vertices[previous]) < tol.segment_level() {
            self.vertices[previous] = onto_surface(field, &tol, self.vertices[previous]);
        }
        let from = self.vertices[previous];
        let target = self.end_target(field, &tol, rov, previous);
        // A jump longer than δ (a coarse input path) is split, so that the tether follows
        // the vehicle's straight-line motion and catches on what that motion passes.
        let pieces = ((target - from).norm() / self.params.delta).ceil().max(1.0) as usize;
        let mut shortening = Shortening::default();
        shortening.touch(from);
        for k in 1..=pieces {
            let point = if k == pieces {
                target
            } else {
                outside_zone(
                    field,
                    &tol,
                    from + (target - from) * (k as f64 / pieces as f64),
                )
            };
            self.vertices.push(point);
            shortening.touch(point);
            self.tighten_from_vehicle(field, &mut shortening);
        }
        self.sweep(field, SWEEP_BUDGET, &mut shortening);
        // A tether that shortened faster than the vehicle moved is snapping to a new rest: a
        // taut tether gets there at once, so the snap is carried through in this update
        // rather than spread over the next ones.
        for _ in 0..SNAP_PASSES {
            let before = self.length();
            if length_before - before - motion <= slip_excess(field) {
                break;
            }
            self.tighten_from_vehicle(field, &mut shortening);
            self.sweep(field, SWEEP_BUDGET, &mut shortening);
            if before - self.length() < 0.01 * field.resolution() {
                break;
            }
        }
        if (rov - target).norm() > 0.0 {
            self.link_tail(field, &tol, rov);
        }
        let faster = length_before - self.length() - motion;
        self.log_slip(field, faster, &shortening);
    }

    /// Where the model's end, vertex `previous`, goes for a vehicle at `rov`: the vehicle
    /// itself, or for a vehicle inside the clearance zone the point its link starts from.
    fn end_target(
        &self,
        field: &impl DistanceField,
        tol: &Tolerances,
        rov: Vector3<f64>,
        previous: usize,
    ) -> Vector3<f64> {
        let from = self.vertices[previous];
        if field.distance(rov) < tol.clearance {
            // Inside the zone: aim at where the line to the last bend leaves it (see
            // `link_tail`), else at the projection.
            // Failing that, the model's end stays where it is while the link to it is short
            // and free, so that the length changes no faster than the vehicle moves; only
            // then is the end put at the projection.
            let bend = self.vertices[previous.saturating_sub(1).max(self.head - 1)];
            zone_exit(field, tol, rov, bend)
                .filter(|&exit| segment_clear(field, tol, bend, exit))
                .or_else(|| {
                    let keeps = previous >= self.head
                        && (from - rov).norm() <= tol.clearance
                        && link_free(field, tol, from, rov);
                    keeps.then_some(from)
                })
                .unwrap_or_else(|| onto_surface(field, tol, rov))
        } else {
            rov
        }
    }

    /// Logs a slip when the update shortened the tether by `faster` more than the vehicle
    /// moved; consecutive slipping updates are one slip.
    fn log_slip(&mut self, field: &impl DistanceField, faster: f64, shortening: &Shortening) {
        // A slip: the tether shortened faster than the vehicle moved, and mostly by bends
        // that lay on the surface sliding off it or letting go (not by a bend hanging in free
        // space snapping tight, which a taut model never has).
        let slipped = faster > slip_excess(field)
            && shortening.by_supported >= shortening.by_hanging
            && shortening.largest.is_some();
        if slipped {
            if !self.slipping {
                self.slips += 1;
            }
            self.last_slip = shortening.largest.map(|(_, at)| at);
        }
        self.slipping = slipped;
    }

    /// Joins a vehicle inside the clearance zone to the model's end. The end is moved to where
    /// the straight line from the vehicle to the last bend leaves the zone, if the tether
    /// from the bend to there is clear: then the link and the last segment are one straight
    /// line, and the length changes no faster than the vehicle moves inside the zone (the
    /// projection along the gradient can slide round a convex feature faster than that).
    fn link_tail(&mut self, field: &impl DistanceField, tol: &Tolerances, rov: Vector3<f64>) {
        let end = self.vertices.len() - 1;
        let bend = self.vertices[end - 1];
        if let Some(exit) = zone_exit(field, tol, rov, bend)
            && segment_clear(field, tol, bend, exit)
        {
            self.vertices[end] = exit;
        }
        self.vertices.push(rov);
        self.tail_linked = true;
    }

    /// Drops the link to a vehicle inside the clearance zone: the model's end is last again.
    fn unlink_tail(&mut self) {
        if self.tail_linked {
            self.vertices.pop();
            self.tail_linked = false;
        }
    }

    /// Joins an anchor inside the clearance zone to its projection onto the clearance
    /// surface, once; the projection is fixed, like the anchor.
    fn link_head(&mut self, field: &impl DistanceField, tol: &Tolerances) {
        let anchor = self.vertices[0];
        if self.head == 1 && field.distance(anchor) < tol.segment_level() {
            self.vertices.insert(1, onto_surface(field, tol, anchor));
            self.head = 2;
        }
    }

    /// The last vertex the model moves: the vertex before the vehicle's end.
    fn last_free(&self) -> usize {
        self.vertices.len() - 2 - usize::from(self.tail_linked)
    }

    /// Relaxes backwards from the vehicle until a vertex is where it should be.
    fn tighten_from_vehicle(&mut self, field: &impl DistanceField, shortening: &mut Shortening) {
        let mut i = self.last_free();
        let mut budget = END_BUDGET;
        while i >= self.head && budget > 0 {
            match self.relax(field, i, SLIDE_STEPS, shortening) {
                Relaxed::Removed => i -= 1,
                Relaxed::Moved(by) if by < PROPAGATE * field.resolution() => break,
                Relaxed::Moved(_) | Relaxed::Stuck => {
                    budget -= 1;
                    i -= 1;
                }
                Relaxed::Supported { .. } => {
                    budget -= 1;
                    i -= 1;
                }
                Relaxed::Settled => break,
            }
        }
    }

    /// Relaxes `budget` vertices at the cursor, which walks from the vehicle to the anchor
    /// and starts again.
    fn sweep(&mut self, field: &impl DistanceField, budget: usize, shortening: &mut Shortening) {
        for _ in 0..budget {
            let last = self.last_free();
            if last < self.head {
                return;
            }
            if self.cursor < self.head || self.cursor > last {
                self.cursor = last;
            }
            let i = self.cursor;
            self.relax(field, i, SLIDE_STEPS, shortening);
            self.cursor = i - 1;
        }
    }

    /// Tightens until nothing changes (at most `max_passes` passes over every vertex); for a
    /// final state, where per-update work need not be bounded. Returns the passes used.
    pub fn settle(&mut self, field: &impl DistanceField, max_passes: usize) -> usize {
        let still = 0.01 * field.resolution();
        let tol = Tolerances::of(field, self.params.clearance);
        self.link_head(field, &tol);
        let mut shortening = Shortening::default();
        for pass in 1..=max_passes {
            let mut changed = false;
            let mut i = self.last_free();
            while i >= self.head && i <= self.last_free() {
                match self.relax(field, i, SETTLE_SLIDE_STEPS, &mut shortening) {
                    Relaxed::Removed => changed = true,
                    Relaxed::Moved(by) => changed |= by > still,
                    Relaxed::Supported { .. } => changed = true,
                    Relaxed::Stuck | Relaxed::Settled => {}
                }
                i -= 1;
            }
            if !changed {
                return pass;
            }
        }
        max_passes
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

    /// Relaxes interior vertex `i` (see the module documentation).
    fn relax(
        &mut self,
        field: &impl DistanceField,
        i: usize,
        slide_steps: usize,
        shortening: &mut Shortening,
    ) -> Relaxed {
        self.relax_with(field, i, slide_steps, shortening, true)
    }

    /// [`TautTether::relax`], adding a support where the vertex is blocked if `may_support`.
    fn relax_with(
        &mut self,
        field: &impl DistanceField,
        i: usize,
        slide_steps: usize,
        shortening: &mut Shortening,
        may_support: bool,
    ) -> Relaxed {
        let tol = Tolerances::of(field, self.params.clearance);
        let (a, p, e) = (self.vertices[i - 1], self.vertices[i], self.vertices[i + 1]);
        let (to_a, to_e) = (a - p, e - p);
        let (na, ne) = (to_a.norm(), to_e.norm());
        let on_surface = tol.on_surface(field.distance(p));
        // A vertex hangs if it was off the surface before this update moved it: left behind
        // by an earlier update. One this update put or moved there is part of its motion.
        let supported = on_surface || shortening.touched(p);
        // A vertex on the chord of its neighbours changes nothing by going (and re-sampling
        // the chord could fail on a sample its two segments missed).
        let on_chord = (closest_on_segment(a, e, p) - p).norm() < 0.01 * tol.h;
        if na < 1e-9 || ne < 1e-9 || on_chord || straightens(field, &tol, a, p, e) {
            self.vertices.remove(i);
            shortening.note(na + ne - (e - a).norm(), supported, p);
            return Relaxed::Removed;
        }
        let pull = to_a / na + to_e / ne;
        let normal = unit(field.gradient(p));
        let pressed = on_surface && normal.is_some_and(|n| pull.dot(&n) < 0.0);
        let step = match normal {
            Some(n) if pressed => self.slide(field, &tol, i, n, slide_steps),
            _ => self.pull_towards_chord(field, &tol, i),
        };
        let moved = match step {
            Step::Moved(by) => {
                let now = self.vertices[i];
                shortening.note(na + ne - (a - now).norm() - (e - now).norm(), supported, p);
                shortening.touch(now);
                // A hanging vertex pulled as far as it goes and still hanging rests on a
                // segment that grazes the surface: support it now, or it is left where it is.
                let hanging = !pressed && !tol.on_surface(field.distance(now));
                if !hanging || !may_support {
                    return Relaxed::Moved(by);
                }
                by
            }
            Step::Converged => return Relaxed::Settled,
            Step::Blocked if !may_support => return Relaxed::Stuck,
            Step::Blocked => 0.0,
        };
        // Supported, the vertex is relaxed again at once with its new neighbour (left for
        // later, the new vertex would go first, as its segments were within the tolerance
        // before); while it still hangs, it may take another support.
        let mut vertex = i;
        let mut first = None;
        for _ in 0..SUPPORTS {
            let Some((before, added)) = self.support(field, &tol, vertex) else {
                break;
            };
            let first_added = if before { vertex } else { vertex + 1 };
            for support in first_added..first_added + added {
                shortening.touch(self.vertices[support]);
            }
            vertex = if before { vertex + added } else { vertex };
            first.get_or_insert(before);
            match self.relax_with(field, vertex, slide_steps, shortening, false) {
                Relaxed::Removed => return Relaxed::Moved(na.min(ne)),
                _ if tol.on_surface(field.distance(self.vertices[vertex])) => break,
                _ => {}
            }
        }
        match first {
            Some(before) => Relaxed::Supported { before },
            None if moved > 0.0 => Relaxed::Moved(moved),
            None => Relaxed::Stuck,
        }
    }

    /// Slides a vertex the tether presses onto the clearance surface towards where the
    /// bisector of its turn is the surface normal.
    fn slide(
        &mut self,
        field: &impl DistanceField,
        tol: &Tolerances,
        i: usize,
        mut normal: Vector3<f64>,
        steps: usize,
    ) -> Step {
        let (a, e) = (self.vertices[i - 1], self.vertices[i + 1]);
        let start = self.vertices[i];
        let mut p = start;
        let converged = 0.01 * tol.h;
        for step in 0..steps {
            let Some(mut delta) = heron_step(a, p, e, normal) else {
                break;
            };
            let limit = 0.5 * (a - p).norm().min((e - p).norm());
            if delta.norm() > limit {
                delta *= limit / delta.norm();
            }
            if delta.norm() < converged {
                break;
            }
            let before = (a - p).norm() + (e - p).norm();
            let mut accepted = None;
            for _ in 0..HALVINGS {
                let candidate = onto_surface(field, tol, p + delta);
                let after = (a - candidate).norm() + (e - candidate).norm();
                if after < before - 1e-12 && moves_clear(field, tol, a, p, candidate, e) {
                    accepted = Some(candidate);
                    break;
                }
                delta *= 0.5;
            }
            let Some(candidate) = accepted else {
                if step == 0 {
                    return Step::Blocked;
                }
                break;
            };
            p = candidate;
            self.vertices[i] = p;
            match unit(field.gradient(p)) {
                Some(n) => normal = n,
                None => break,
            }
        }
        let moved = (p - start).norm();
        if moved < converged {
            Step::Converged
        } else {
            Step::Moved(moved)
        }
    }

    /// Moves a vertex that hangs in free space (or that the tether lifts off the surface)
    /// towards the chord of its neighbours, as far as the swept triangles stay clear: the
    /// tether snaps across in one go, as a taut one does, until it lies on whatever the
    /// chord would cut. Returns `Blocked` if it could not move at all.
    fn pull_towards_chord(
        &mut self,
        field: &impl DistanceField,
        tol: &Tolerances,
        i: usize,
    ) -> Step {
        let (a, e) = (self.vertices[i - 1], self.vertices[i + 1]);
        let start = self.vertices[i];
        let mut p = start;
        'moves: for _ in 0..PULL_MOVES {
            let chord = closest_on_segment(a, e, p);
            if (chord - p).norm() < 0.01 * tol.h {
                break;
            }
            let before = (a - p).norm() + (e - p).norm();
            let mut t = 1.0;
            for _ in 0..=HALVINGS {
                let mut candidate = p + (chord - p) * t;
                if field.distance(candidate) < tol.clearance {
                    candidate = onto_surface(field, tol, candidate);
                }
                let after = (a - candidate).norm() + (e - candidate).norm();
                if after < before - 1e-12 && moves_clear(field, tol, a, p, candidate, e) {
                    p = candidate;
                    continue 'moves;
                }
                t *= 0.5;
            }
            break;
        }
        self.vertices[i] = p;
        match (p - start).norm() {
            0.0 if (closest_on_segment(a, e, p) - p).norm() < 0.01 * tol.h => Step::Converged,
            0.0 => Step::Blocked,
            moved => Step::Moved(moved),
        }
    }

    /// A vertex that can neither go nor move: one of its segments dips towards the surface.
    /// Adds a vertex on the surface where that segment comes closest to it, or, when the
    /// segment rests on surfaces in several places (between two pipes, pushing it off one
    /// presses it into the other), one at every place at once. Returns whether they went
    /// before the vertex, and how many.
    fn support(
        &mut self,
        field: &impl DistanceField,
        tol: &Tolerances,
        i: usize,
    ) -> Option<(bool, usize)> {
        let (a, p, e) = (self.vertices[i - 1], self.vertices[i], self.vertices[i + 1]);
        let before = closest_to_surface(field, tol, a, p);
        let after = closest_to_surface(field, tol, p, e);
        let (grazing, is_before) = match (before, after) {
            (Some(b), Some(f)) if b.1 <= f.1 => (b.0, true),
            (_, Some(f)) => (f.0, false),
            (Some(b), None) => (b.0, true),
            (None, None) => return None,
        };
        let (from, to) = if is_before { (a, p) } else { (p, e) };
        let at = if is_before { i } else { i + 1 };
        let support = onto_surface(field, tol, grazing);
        if supports_clear(field, tol, from, to, &[(grazing, support)]) {
            self.vertices.insert(at, support);
            return Some((is_before, 1));
        }
        let mut rests = Vec::new();
        dips(field, tol, from, to, |g, _| {
            rests.push((g, onto_surface(field, tol, g)));
        });
        if rests.len() < 2 || !supports_clear(field, tol, from, to, &rests) {
            return None;
        }
        let added = rests.len();
        self.vertices
            .splice(at..at, rests.into_iter().map(|(_, support)| support));
        Some((is_before, added))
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
        let last_slip = (message.slips > 0).then(|| Vector3::from(message.slip_at.map(f64::from)));
        Self::from_vertices(vertices, params).map(|t| t.with_slips(message.slips, last_slip))
    }

    /// Fills a `tether/path` message: nodes every δ along the tether (the anchor first, the
    /// vehicle last; cut at the capacity), the bends, the length, the winding and the slips.
    /// The bend offset needs the map: see [`TautTether::bend_offset`].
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
        out.slips = self.slips;
        out.slipping = u32::from(self.slipping);
        out.slip_at = self
            .last_slip
            .map_or([0.0; 3], |p| [p.x as f32, p.y as f32, p.z as f32]);
    }
}

/// What shortened the tether in one update.
#[derive(Default)]
struct Shortening {
    /// Where this update put or moved vertices.
    touched: Vec<Vector3<f64>>,
    /// By bends the tether pressed onto the surface, sliding or letting go (m).
    by_supported: f64,
    /// By vertices hanging in free space, drawn tight (m).
    by_hanging: f64,
    /// The supported bend that shortened the tether most, by how much and where it was.
    largest: Option<(f64, Vector3<f64>)>,
}

impl Shortening {
    fn touch(&mut self, p: Vector3<f64>) {
        self.touched.push(p);
    }

    fn touched(&self, p: Vector3<f64>) -> bool {
        self.touched.contains(&p)
    }

    fn note(&mut self, by: f64, supported: bool, at: Vector3<f64>) {
        if !supported {
            self.by_hanging += by;
            return;
        }
        self.by_supported += by;
        if self.largest.is_none_or(|(most, _)| by > most) {
            self.largest = Some((by, at));
        }
    }
}

/// How much faster than the vehicle moved the tether must shorten in one update to count
/// as a slip: half a voxel, at most the 2 cm by which experiments tell a jump.
fn slip_excess(field: &impl DistanceField) -> f64 {
    (0.5 * field.resolution()).min(0.02)
}

fn polyline_length(vertices: &[Vector3<f64>]) -> f64 {
    vertices.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

fn unit(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n > 1e-9).then(|| v / n)
}

/// The step from `p` to Heron's point in the plane through `p` normal to `normal`: where
/// `|a x| + |x e|` is least for `x` on that plane (the reflection of `e` joined to `a`).
/// `None` when a neighbour lies on or below the plane, where the plane says nothing.
fn heron_step(
    a: Vector3<f64>,
    p: Vector3<f64>,
    e: Vector3<f64>,
    normal: Vector3<f64>,
) -> Option<Vector3<f64>> {
    let (ha, he) = ((a - p).dot(&normal), (e - p).dot(&normal));
    let (a_in, e_in) = (a - normal * ha, e - normal * he);
    if ha <= 1e-9 || he <= 1e-9 {
        // Fall back on the projected descent direction of the length.
        let pull = unit(a - p)? + unit(e - p)?;
        let tangential = pull - normal * pull.dot(&normal);
        let shorter = (a - p).norm().min((e - p).norm());
        return Some(tangential * 0.25 * shorter);
    }
    let x = a_in + (e_in - a_in) * (ha / (ha + he));
    Some(x - p)
}

/// `p` moved along the distance gradient onto the clearance surface (Newton's method on the
/// distance; a few steps, as the gradient of a distance field has unit length).
fn onto_surface(field: &impl DistanceField, tol: &Tolerances, mut p: Vector3<f64>) -> Vector3<f64> {
    let target = tol.surface_level();
    for _ in 0..6 {
        let d = field.distance(p);
        if (d - target).abs() < 0.005 * tol.h {
            break;
        }
        let Some(n) = unit(field.gradient(p)) else {
            break;
        };
        p += n * (target - d);
    }
    p
}

/// Where the straight line from `inside` (in the clearance zone) towards `to` first reaches
/// the clearance surface, refined by bisection to a hundredth of a voxel; `None` if the line
/// meets an obstacle first or never leaves the zone. The link from the vehicle may run inside
/// the zone, close along a surface, but never into the structure.
fn zone_exit(
    field: &impl DistanceField,
    tol: &Tolerances,
    inside: Vector3<f64>,
    to: Vector3<f64>,
) -> Option<Vector3<f64>> {
    let span = to - inside;
    let length = span.norm();
    if length < 1e-9 {
        return None;
    }
    let direction = span.normalize();
    let level = tol.surface_level();
    let step = 0.25 * tol.h;
    let mut t = 0.0;
    loop {
        let d = field.distance(inside + direction * t);
        if d >= level {
            break;
        }
        if d < 0.0 || t >= length {
            return None;
        }
        t = (t + step).min(length);
    }
    let (mut low, mut high) = ((t - step).max(0.0), t);
    while high - low > 0.01 * tol.h {
        let mid = 0.5 * (low + high);
        if field.distance(inside + direction * mid) < level {
            low = mid;
        } else {
            high = mid;
        }
    }
    Some(inside + direction * high)
}

/// Whether the straight link from `a` to `b` stays out of every obstacle (sampled a quarter
/// voxel apart): the link to a vehicle inside the clearance zone may enter the zone, not
/// the structure.
fn link_free(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    b: Vector3<f64>,
) -> bool {
    let samples = ((b - a).norm() / (0.25 * tol.h)).ceil().max(1.0) as usize;
    (0..=samples).all(|k| field.distance(a + (b - a) * (k as f64 / samples as f64)) > 0.0)
}

/// `p`, or its projection onto the clearance surface if it lies inside the clearance zone.
fn outside_zone(field: &impl DistanceField, tol: &Tolerances, p: Vector3<f64>) -> Vector3<f64> {
    if field.distance(p) < tol.clearance {
        onto_surface(field, tol, p)
    } else {
        p
    }
}

fn segment_clear(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    b: Vector3<f64>,
) -> bool {
    line_of_sight(field, a, b, tol.segment_level(), tol.sample_step())
}

/// Whether the triangle `apex`, `q1`, `q2` keeps `c − h` from every surface. A sub-triangle
/// of base width `w` is clear when both its sides keep `c − h + w/2` (every point of it is
/// within w/2 of a side, and distance is 1-Lipschitz); otherwise its base is halved, down to
/// half a voxel.
fn fan_clear(
    field: &impl DistanceField,
    tol: &Tolerances,
    apex: Vector3<f64>,
    q1: Vector3<f64>,
    q2: Vector3<f64>,
) -> bool {
    let floor = tol.sweep_floor();
    let slack = 0.5 * tol.sample_step();
    let side = |q: Vector3<f64>, w: f64| {
        // Line of sight at L keeps the side above L − step/2.
        line_of_sight(field, apex, q, floor + 0.5 * w + slack, tol.sample_step())
    };
    let narrowest = (0.5 * certified_width(tol)).max(0.0625 * tol.h);
    // Depth-first over the halvings: the depth is log2(width / narrowest), a few dozen at
    // most, so recursion needs no heap. The two halves of a base share their middle side at
    // the same width: the first half hands it to the second (`side_x`; returned, the far
    // side if it was tested).
    fn clear(
        x: Vector3<f64>,
        y: Vector3<f64>,
        side_x: Option<bool>,
        narrowest: f64,
        side: &impl Fn(Vector3<f64>, f64) -> bool,
    ) -> (bool, Option<bool>) {
        let w = (y - x).norm();
        let side_y = side_x.unwrap_or_else(|| side(x, w)).then(|| side(y, w));
        if side_y == Some(true) {
            return (true, side_y);
        }
        if w <= narrowest {
            return (false, side_y);
        }
        let m = (x + y) * 0.5;
        let (first, side_m) = clear(x, m, None, narrowest, side);
        (first && clear(m, y, side_m, narrowest, side).0, side_y)
    }
    clear(q1, q2, None, narrowest, &side).0
}

/// The widest triangle whose two sides from the apex, both clear segments, prove it clear:
/// they keep `c − SEGMENT_SLACK·h`, and no point of it is further than half its width from
/// them.
fn certified_width(tol: &Tolerances) -> f64 {
    (2.0 * (tol.segment_floor() - tol.sweep_floor())).max(0.0)
}

/// Whether the tether `a p e` can be pulled straight: the triangle it sweeps is clear.
fn straightens(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    p: Vector3<f64>,
    e: Vector3<f64>,
) -> bool {
    let (to_a, to_e) = (a - p, e - p);
    let shorter = to_a.norm().min(to_e.norm());
    // Cheap rejections first: points inside the triangle along the bisector of the turn,
    // then the chord. A real bend fails one of them within a few queries.
    let bisector = (to_a.normalize() + to_e.normalize()) * 0.5;
    let floor = tol.sweep_floor();
    let mut t = tol.h;
    while t < shorter {
        if field.distance(p + bisector * t) < floor {
            return false;
        }
        t *= 2.0;
    }
    segment_clear(field, tol, a, e)
        && ((e - p).norm() <= certified_width(tol) || fan_clear(field, tol, a, p, e))
}

/// Whether moving vertex `p` (between `a` and `e`) to `to` keeps its segments clear and
/// sweeps only clear space.
fn moves_clear(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    p: Vector3<f64>,
    to: Vector3<f64>,
    e: Vector3<f64>,
) -> bool {
    let certified = certified_width(tol);
    segment_clear(field, tol, a, to)
        && segment_clear(field, tol, to, e)
        && ((to - p).norm() <= certified
            || (fan_clear(field, tol, a, p, to) && fan_clear(field, tol, e, p, to)))
}

fn closest_on_segment(a: Vector3<f64>, b: Vector3<f64>, p: Vector3<f64>) -> Vector3<f64> {
    let span = b - a;
    let length2 = span.norm_squared();
    if length2 < 1e-18 {
        return a;
    }
    a + span * ((p - a).dot(&span) / length2).clamp(0.0, 1.0)
}

/// Where segment `a`–`b` rests on a surface between its ends, with its distance: the lowest
/// of its [`dips`].
fn closest_to_surface(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    b: Vector3<f64>,
) -> Option<(Vector3<f64>, f64)> {
    let mut lowest: Option<(Vector3<f64>, f64)> = None;
    dips(field, tol, a, b, |at, distance| {
        if lowest.is_none_or(|(_, d)| distance < d) {
            lowest = Some((at, distance));
        }
    });
    lowest
}

/// Visits, in order from `a`, every dip of segment `a`–`b` towards a surface (a local
/// minimum of the distance, sampled a quarter voxel apart and at least half a voxel from
/// either end) that comes within a quarter voxel of the clearance surface, with its
/// distance. An end on the surface does not hide a dip level with it; a segment leaving a
/// bend tangentially, whose distance only grows from the end, has none. None either on a
/// segment too short to take another vertex.
fn dips(
    field: &impl DistanceField,
    tol: &Tolerances,
    a: Vector3<f64>,
    b: Vector3<f64>,
    mut visit: impl FnMut(Vector3<f64>, f64),
) {
    let length = (b - a).norm();
    if length < tol.h {
        return;
    }
    let samples = ((length / (0.25 * tol.h)).ceil() as usize).max(4);
    let point = |k: usize| a + (b - a) * (k as f64 / samples as f64);
    let margin = (((0.5 * tol.h / length) * samples as f64).ceil() as usize).max(1);
    let (spacing, level) = (length / samples as f64, tol.clearance + 0.25 * tol.h);
    // A window of three samples slides along the segment. No sample within
    // `(here − level)/√3` of a sample can come below the level, the trilinear interpolant of
    // a distance grid changing by at most a voxel per voxel along each axis: those are
    // skipped.
    let mut k = margin;
    let (mut before, mut here) = (field.distance(point(k - 1)), field.distance(point(k)));
    while k <= samples - margin {
        let skip = ((here - level) / (3f64.sqrt() * spacing)).floor() as usize;
        if skip >= 2 {
            k += skip - 1;
            if k > samples - margin {
                break;
            }
            (before, here) = (field.distance(point(k - 1)), field.distance(point(k)));
            continue;
        }
        let after = field.distance(point(k + 1));
        let dip = here <= before && here <= after && (here < before || here < after);
        if dip && here < level {
            visit(point(k), here);
        }
        (before, here) = (here, after);
        k += 1;
    }
}

/// Whether replacing segment `from`–`to` by the chain through `rests` (each a point of the
/// segment and the support it takes, in order from `from`) keeps the clearance: every new
/// segment is clear, and so are the triangles the segment sweeps on its way out to them.
fn supports_clear(
    field: &impl DistanceField,
    tol: &Tolerances,
    from: Vector3<f64>,
    to: Vector3<f64>,
    rests: &[(Vector3<f64>, Vector3<f64>)],
) -> bool {
    let (Some(&(first_grazing, first)), Some(&(last_grazing, last))) =
        (rests.first(), rests.last())
    else {
        return segment_clear(field, tol, from, to);
    };
    segment_clear(field, tol, from, first)
        && rests
            .windows(2)
            .all(|w| segment_clear(field, tol, w[0].1, w[1].1))
        && segment_clear(field, tol, last, to)
        && fan_clear(field, tol, from, first_grazing, first)
        && rests.windows(2).all(|w| {
            let ((g0, s0), (g1, s1)) = (w[0], w[1]);
            fan_clear(field, tol, s0, g0, g1) && fan_clear(field, tol, s1, g1, s0)
        })
        && fan_clear(field, tol, to, last_grazing, last)
}
