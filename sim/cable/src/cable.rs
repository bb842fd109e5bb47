//! The cable and its time step.

use nalgebra::Vector3;
use react_sdf::sdf::DistanceField;

use crate::Error;
use crate::capstan::{self, RestingNode};
use crate::chain::{Chain, ChainSolver};
use crate::contact::{Clear, Obstacles, Touch};
use crate::params::{CableParams, Payout, WATER_DENSITY};

/// The most segments a cable may have (a 3 km cable at the default 3.3 cm).
pub const MAX_SEGMENTS: usize = 100_000;

/// The longest substep (s): short enough for contact and friction to see a node's slide
/// over a 3 cm segment at the speeds of an ROV.
pub const MAX_SUBSTEP: f64 = 0.01;

/// The inertia a node gains per N/m of the geometric stiffness of its segments, times the
/// substep squared (Andrews, Teichmann and Kry 2017): a taut chain of short links is stiff
/// across itself too, which an explicit prediction cannot follow once a transverse wave
/// crosses more than a link per substep; the row sums of that stiffness (twice the diagonal,
/// an upper bound of its eigenvalues) added to the masses keep the substep stable at any
/// tension. Equilibria do not change, as the same mass scales the forces and the projection.
const GEOMETRIC: f64 = 2.0;

/// Rounds of segment projection and contact per substep while nodes slide on a surface:
/// pushing a node out changes the tension its wrap carries, and kinetic friction acts on
/// what that tension presses into the surface, so the two are iterated (Gauss–Seidel
/// between them). Static friction needs no rounds: it holds nodes in the chain solve.
pub const CONTACT_ITERATIONS: usize = 3;

/// Projections per substep at most: the first with every resting node held, and one more
/// after each time friction lets go of a run of them that it cannot hold.
pub const RELEASES: usize = 8;

/// A resting node sliding faster than this along its surface (m/s) is not held still at the
/// start of a substep: it slides on, under kinetic friction, until it slows below it.
pub const STICK_SPEED: f64 = 1e-5;

/// The inertia of a winch's drum, as a mass on the cable's line (kg), and the drag of its
/// bearings and gear (N·s/m): a small reel of the BlueROV2 class, which takes about 0.05 s to
/// spin down.
const DRUM_INERTIA: f64 = 1.0;
const DRUM_DAMPING: f64 = 20.0;

/// How one end of the cable is held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// Held at a point (the anchor, or the vehicle's attachment point), moved there in a
    /// straight line over the step.
    Held(Vector3<f64>),
    /// Free, pulled by a force (N).
    Pulled(Vector3<f64>),
}

/// What the cable moves through.
pub struct Surroundings<'a, F: DistanceField> {
    /// The scene, if the cable can touch it.
    pub field: Option<&'a F>,
    /// Depth of the seabed (m, NED), if any.
    pub seabed: Option<f64>,
    /// The water's velocity (m/s, NED).
    pub current: Vector3<f64>,
}

/// The scene of open water: nothing to touch.
#[derive(Debug, Clone, Copy)]
pub struct NoScene;

impl DistanceField for NoScene {
    fn distance(&self, _: Vector3<f64>) -> f64 {
        f64::INFINITY
    }

    fn resolution(&self) -> f64 {
        1.0
    }
}

impl Surroundings<'static, NoScene> {
    /// Still water with no scene and no seabed.
    pub fn open_water() -> Self {
        Surroundings {
            field: None,
            seabed: None,
            current: Vector3::zeros(),
        }
    }
}

impl<'a, F: DistanceField> Surroundings<'a, F> {
    pub fn scene(field: &'a F) -> Self {
        Surroundings {
            field: Some(field),
            seabed: None,
            current: Vector3::zeros(),
        }
    }
}

/// What a cable is at an instant, beyond its parameters: enough to go on from it bit for bit
/// (a sim's checkpoint).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CableState {
    /// [`Cable::kind`] of the cable saved.
    pub kind: String,
    pub positions: Vec<Vector3<f64>>,
    pub velocities: Vec<Vector3<f64>>,
    pub rest: Vec<f64>,
    pub tension: Vec<f64>,
    pub pull: Vec<f64>,
    pub contacts: usize,
    pub drum_speed: f64,
}

/// A cable from its first node (the deployment point) to its last (the vehicle).
#[derive(Debug, Clone)]
pub struct Cable {
    params: CableParams,
    payout: Payout,
    /// The winch's drum: how fast it pays out (m/s; negative reels in).
    drum_speed: f64,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    /// Rest length of every segment.
    rest: Vec<f64>,
    /// Tension of every segment over the last step (N).
    tension: Vec<f64>,
    /// Tension of every segment in the last substep (N).
    pull: Vec<f64>,
    /// Each segment's Lagrange multiplier over the substep's iterations.
    lambda: Vec<f64>,
    /// What contact did to each node over the substep.
    touches: Vec<Touch>,
    /// Where each node last asked the scene its distance, and the answer.
    clear: Vec<Clear>,
    /// Nodes touching the scene or the seabed at the end of the last step.
    contacts: usize,
    solver: ChainSolver,
    start: Vec<Vector3<f64>>,
    /// Where each node's velocity and forces alone would take it over the substep.
    predicted: Vec<Vector3<f64>>,
    /// The outward normal of what each node rests on while static friction holds it still
    /// over the substep.
    resting: Vec<Option<Vector3<f64>>>,
    inverse_mass: Vec<f64>,
    /// The inverse masses of the chain solve: 0 for the held ends and for nodes at rest.
    chain_mass: Vec<f64>,
    /// A run of resting nodes, for the friction check.
    run: Vec<RestingNode>,
    compliance: Vec<f64>,
}

impl Cable {
    /// A cable of `length` from `anchor` to `end`: straight if it is no longer than the
    /// span, else sagging (in the direction its weight pulls) by as much as its length needs.
    pub fn new(
        anchor: Vector3<f64>,
        end: Vector3<f64>,
        length: f64,
        params: CableParams,
    ) -> Result<Cable, Error> {
        // A bad length or segment length gives a count `with_segments` never gets to: it
        // checks the parameters and the length first.
        let segments = (length / params.segment_length).ceil().clamp(2.0, 1e9) as usize;
        Self::with_segments(anchor, end, length, segments, params)
    }

    /// As [`Cable::new`] with a given number of segments.
    pub fn with_segments(
        anchor: Vector3<f64>,
        end: Vector3<f64>,
        length: f64,
        segments: usize,
        params: CableParams,
    ) -> Result<Cable, Error> {
        params.check()?;
        check_point("anchor", anchor)?;
        check_point("end", end)?;
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::NotPositive {
                name: "length",
                value: length,
            });
        }
        if !(2..=MAX_SEGMENTS).contains(&segments) {
            return Err(Error::Segments { segments });
        }
        let down = if params.weight_per_m < 0.0 {
            -Vector3::z()
        } else {
            Vector3::z()
        };
        let nodes = sagging(anchor, end, length, segments, down);
        Ok(Self::along(nodes, length, params))
    }

    /// A cable of `length` laid along the polyline `nodes` (at least two; its segments
    /// equal).
    fn along(nodes: Vec<Vector3<f64>>, length: f64, params: CableParams) -> Cable {
        let segments = nodes.len() - 1;
        let n = nodes.len();
        Cable {
            params,
            payout: Payout::Fixed,
            drum_speed: 0.0,
            velocities: vec![Vector3::zeros(); n],
            rest: vec![length / segments as f64; segments],
            tension: vec![0.0; segments],
            pull: vec![0.0; segments],
            lambda: vec![0.0; segments],
            touches: Vec::with_capacity(n),
            clear: vec![Clear::UNKNOWN; n],
            contacts: 0,
            solver: ChainSolver::default(),
            start: nodes.clone(),
            predicted: Vec::with_capacity(n),
            resting: Vec::with_capacity(n),
            inverse_mass: vec![0.0; n],
            chain_mass: Vec::with_capacity(n),
            run: Vec::new(),
            compliance: vec![0.0; segments],
            positions: nodes,
        }
    }

    /// A cable laid along `polyline` without stress, in segments of at most the parameters'
    /// segment length: its nodes equally spaced along the polyline, and each segment as long
    /// as the chord between its nodes. Laid round a curve, it is thus a little shorter than
    /// the polyline; segments as long as the arcs they cut would be compressed, and friction
    /// would hold that compression in.
    pub fn laid_along(polyline: &[Vector3<f64>], params: CableParams) -> Result<Cable, Error> {
        params.check()?;
        if polyline.len() < 2 {
            return Err(Error::Segments { segments: 0 });
        }
        for p in polyline {
            check_point("node", *p)?;
        }
        let length: f64 = polyline.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        if length.is_nan() || length <= 0.0 {
            return Err(Error::NotPositive {
                name: "length",
                value: length,
            });
        }
        let segments = (length / params.segment_length).ceil().clamp(2.0, 1e9) as usize;
        if segments > MAX_SEGMENTS {
            return Err(Error::Segments { segments });
        }
        let nodes = equally_spaced(polyline, segments);
        let mut cable = Self::along(nodes, length, params);
        for (rest, pair) in cable.rest.iter_mut().zip(cable.positions.windows(2)) {
            *rest = (pair[1] - pair[0]).norm().max(1e-9);
        }
        Ok(cable)
    }

    /// Advances the cable by `dt`, in substeps of at most [`MAX_SUBSTEP`].
    pub fn step<F: DistanceField>(
        &mut self,
        dt: f64,
        anchor: End,
        end: End,
        surroundings: &Surroundings<F>,
    ) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let substeps = (dt / MAX_SUBSTEP).ceil().max(1.0) as usize;
        let h = dt / substeps as f64;
        let from = [self.positions[0], self.positions[self.positions.len() - 1]];
        self.tension.iter_mut().for_each(|t| *t = 0.0);
        let obstacles = Obstacles {
            field: surroundings.field,
            seabed: surroundings.seabed,
            radius: self.params.contact_radius,
            friction_static: self.params.friction_static,
            friction_kinetic: self.params.friction_kinetic,
        };
        let damping = self.damping(h);
        for s in 1..=substeps {
            let along = s as f64 / substeps as f64;
            let last = self.positions.len() - 1;
            self.prepare(h, anchor, end);
            let (drum, first_rest) = self.turn_drum(h);
            self.accelerate(h, anchor, end, surroundings.current);
            self.start.clone_from(&self.positions);
            for (p, v) in self.positions.iter_mut().zip(&self.velocities) {
                *p += v * h;
            }
            for (i, held) in [(0, anchor), (last, end)] {
                if let End::Held(target) = held {
                    let origin = if i == 0 { from[0] } else { from[1] };
                    self.positions[i] = origin + (target - origin) * along;
                }
            }
            self.touches.clear();
            self.touches
                .extend(self.start.iter().map(|s| Touch::at(*s)));
            self.lambda.iter_mut().for_each(|l| *l = 0.0);
            self.hold_resting(&obstacles);
            let first_segment = self.rest[0];
            for attempt in 1.. {
                self.project(&obstacles, damping, drum);
                if attempt == RELEASES || self.release_slipping(&obstacles, h) == 0 {
                    break;
                }
                self.restart_projection(first_segment);
            }
            if self.drum_overran(h, first_rest) {
                // The chain was solved on a drum that turned faster than it can. Its length
                // is now held at what the drum can pay out, and the chain is projected
                // again on that: left as it was, the first segment would stay stretched by
                // what the drum did not pay out, pull harder the next substep, and run
                // away.
                self.project(&obstacles, 0.0, 0.0);
            }
            for i in 0..=last {
                self.velocities[i] = (self.positions[i] - self.start[i]) / h;
            }
            for ((t, pull), l) in self
                .tension
                .iter_mut()
                .zip(&mut self.pull)
                .zip(&self.lambda)
            {
                *pull = -l / (h * h);
                *t += *pull / substeps as f64;
            }
            self.spool(h, first_rest);
        }
    }

    /// Holds still every free node that starts the substep resting on the scene or the
    /// seabed and not sliding, as static friction would: the chain is solved with it fixed,
    /// and it is let go only if friction cannot hold its run ([`Cable::release_slipping`]). Friction
    /// thus holds exactly what Coulomb's law says, from the tensions of the chain solve,
    /// rather than only what a few rounds of pushing the node out add up to.
    fn hold_resting<F: DistanceField>(&mut self, obstacles: &Obstacles<F>) {
        self.predicted.clone_from(&self.positions);
        self.chain_mass.clone_from(&self.inverse_mass);
        self.resting.clear();
        self.resting.resize(self.positions.len(), None);
        for i in 0..self.positions.len() {
            if self.inverse_mass[i] == 0.0 {
                continue;
            }
            if let Some(normal) = obstacles.resting_normal(self.start[i], &mut self.clear[i]) {
                let v = self.velocities[i];
                if (v - normal * v.dot(&normal)).norm() > STICK_SPEED {
                    continue;
                }
                self.resting[i] = Some(normal);
                self.chain_mass[i] = 0.0;
                self.positions[i] = self.start[i];
            }
        }
    }

    /// Lets go of every run of nodes held at rest that static friction cannot hold: a run
    /// of consecutive resting nodes holds if the tensions at its two ends, from the chain
    /// solve with it held, are within what friction passes along it ([`capstan`]), given
    /// what else pulls each node (its prediction, against where it is held). Returns how
    /// many runs were let go.
    fn release_slipping<F: DistanceField>(&mut self, obstacles: &Obstacles<F>, h: f64) -> usize {
        let last = self.positions.len() - 1;
        let direction = |k: usize| -> Vector3<f64> {
            (self.positions[k + 1] - self.positions[k])
                .try_normalize(1e-12)
                .unwrap_or_else(Vector3::zeros)
        };
        let tension = |k: usize| -self.lambda[k] / (h * h);
        let mut released = 0;
        let mut first = 0;
        while first <= last {
            if self.resting[first].is_none() {
                first += 1;
                continue;
            }
            let mut end = first;
            while end < last && self.resting[end + 1].is_some() {
                end += 1;
            }
            self.run.clear();
            for i in first..=end {
                self.run.push(RestingNode {
                    inward: if i > 0 {
                        direction(i - 1)
                    } else {
                        Vector3::zeros()
                    },
                    onward: if i < last {
                        direction(i)
                    } else {
                        Vector3::zeros()
                    },
                    force: (self.predicted[i] - self.positions[i]) / (self.inverse_mass[i] * h * h),
                    normal: self.resting[i].unwrap_or_else(Vector3::zeros),
                });
            }
            let coming_in = if first > 0 { tension(first - 1) } else { 0.0 };
            let going_on = if end < last { tension(end) } else { 0.0 };
            if !capstan::run_holds(&self.run, coming_in, going_on, obstacles.friction_static) {
                for i in first..=end {
                    self.resting[i] = None;
                    self.chain_mass[i] = self.inverse_mass[i];
                }
                released += 1;
            }
            first = end + 1;
        }
        released
    }

    /// Starts the substep's projection again from the prediction, with the held nodes
    /// where they are held: what the last projection did was for nodes it held still that
    /// it had to let go.
    fn restart_projection(&mut self, first_segment: f64) {
        for (i, p) in self.positions.iter_mut().enumerate() {
            if self.resting[i].is_none() {
                *p = self.predicted[i];
            }
        }
        self.rest[0] = first_segment;
        self.lambda.iter_mut().for_each(|l| *l = 0.0);
        for (touch, start) in self.touches.iter_mut().zip(&self.start) {
            *touch = Touch::at(*start);
        }
    }

    /// Projects the segments onto their lengths and the nodes out of the scene, in
    /// [`CONTACT_ITERATIONS`] rounds at most (fewer when no node slides on anything), the
    /// multipliers going on from round to round. Nodes held at rest stay where they are.
    fn project<F: DistanceField>(&mut self, obstacles: &Obstacles<F>, damping: f64, drum: f64) {
        let last = self.positions.len() - 1;
        for iteration in 0..CONTACT_ITERATIONS {
            self.solver.project(
                &mut self.positions,
                &mut Chain {
                    previous: &self.start,
                    inverse_mass: &self.chain_mass,
                    rest: &mut self.rest,
                    compliance: &self.compliance,
                    damping: if iteration == 0 { damping } else { 0.0 },
                    drum,
                    lambda: &mut self.lambda,
                },
            );
            let mut sliding = 0;
            for i in 0..=last {
                if self.chain_mass[i] > 0.0
                    && obstacles.resolve(
                        &mut self.positions[i],
                        &mut self.touches[i],
                        &mut self.clear[i],
                    )
                {
                    sliding += 1;
                }
            }
            self.contacts = sliding + self.resting.iter().flatten().count();
            if sliding == 0 {
                break;
            }
        }
    }

    /// Holds the drum within its speed over the substep that began with a first segment of
    /// `first_before`; returns whether the chain solve had turned it faster.
    fn drum_overran(&mut self, h: f64, first_before: f64) -> bool {
        let Payout::Winch { speed, .. } = self.payout else {
            return false;
        };
        let turned = (self.rest[0] - first_before) / h;
        if turned.abs() <= speed {
            return false;
        }
        self.drum_speed = turned.clamp(-speed, speed);
        self.rest[0] = first_before + h * self.drum_speed;
        true
    }

    /// Starts a substep of the winch's drum: pulled in by its holding force, slowed by its
    /// bearings, the first segment's length moved by its speed. Returns the drum's inverse
    /// inertia for the chain solve (0 without a winch) and the first segment's length before.
    fn turn_drum(&mut self, h: f64) -> (f64, f64) {
        let first = self.rest[0];
        let Payout::Winch {
            holding_n, speed, ..
        } = self.payout
        else {
            return (0.0, first);
        };
        let coasting = self.drum_speed / (1.0 + h * DRUM_DAMPING / DRUM_INERTIA);
        self.drum_speed = (coasting - h * holding_n / DRUM_INERTIA).clamp(-speed, speed);
        self.rest[0] += h * self.drum_speed;
        (1.0 / DRUM_INERTIA, first)
    }

    /// Ends a substep of the winch: the drum's speed from how far it turned (within its
    /// limit), braked at the shortest and longest deployment, and the first segment split or
    /// merged with the next so that segments stay near their nominal length.
    fn spool(&mut self, h: f64, first_before: f64) {
        let Payout::Winch {
            speed,
            min_length,
            max_length,
            ..
        } = self.payout
        else {
            return;
        };
        self.drum_speed = ((self.rest[0] - first_before) / h).clamp(-speed, speed);
        self.rest[0] = first_before + h * self.drum_speed;
        let deployed = self.deployed_length();
        let over = deployed - max_length;
        let under = min_length - deployed;
        if over > 0.0 || under > 0.0 {
            self.rest[0] -= over.max(0.0) - under.max(0.0);
            self.drum_speed = 0.0;
        }
        let nominal = self.params.segment_length;
        while self.rest[0] > 1.5 * nominal {
            let ratio = (self.rest[0] - nominal) / self.rest[0];
            let node = self.positions[0] + (self.positions[1] - self.positions[0]) * ratio;
            let velocity = self.velocities[0] + (self.velocities[1] - self.velocities[0]) * ratio;
            self.positions.insert(1, node);
            self.velocities.insert(1, velocity);
            self.clear.insert(1, Clear::UNKNOWN);
            self.rest.insert(0, self.rest[0] - nominal);
            self.rest[1] = nominal;
            for per_segment in [&mut self.tension, &mut self.pull, &mut self.lambda] {
                per_segment.insert(0, per_segment[0]);
            }
        }
        while self.rest[0] < 0.5 * nominal && self.rest.len() > 2 {
            self.positions.remove(1);
            self.velocities.remove(1);
            self.clear.remove(1);
            let first = self.rest.remove(0);
            self.rest[0] += first;
            for per_segment in [&mut self.tension, &mut self.pull, &mut self.lambda] {
                per_segment.remove(0);
            }
        }
        // A cable of two segments braked at its shortest keeps a first segment of at least
        // this, however far in the drum was asked to go.
        self.rest[0] = self.rest[0].max(1e-3);
    }

    /// Pays the cable out by `payout` from now on; refuses a winch that cannot be (see
    /// [`Payout::check`]).
    pub fn with_payout(mut self, payout: Payout) -> Result<Self, Error> {
        payout.check()?;
        self.payout = payout;
        Ok(self)
    }

    /// The longest the cable can be: its length, or what its winch pays out at most.
    pub fn longest(&self) -> f64 {
        match self.payout {
            Payout::Fixed => self.deployed_length(),
            Payout::Winch { max_length, .. } => max_length,
        }
    }

    /// What the cable is and how it is paid out, as text: a saved state is for a cable
    /// built alike.
    pub fn kind(&self) -> String {
        format!("{:?} {:?}", self.params, self.payout)
    }

    /// Where the cable is, to go on from later.
    pub fn state(&self) -> CableState {
        CableState {
            kind: self.kind(),
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            rest: self.rest.clone(),
            tension: self.tension.clone(),
            pull: self.pull.clone(),
            contacts: self.contacts,
            drum_speed: self.drum_speed,
        }
    }

    /// Goes on from `state`; refuses one of another kind of cable, or whose parts do not fit
    /// together or are not finite.
    pub fn restore(&mut self, state: CableState) -> Result<(), Error> {
        if state.kind != self.kind() {
            return Err(Error::OtherCable);
        }
        let nodes = state.positions.len();
        let fits = nodes >= 3
            && state.velocities.len() == nodes
            && [&state.rest, &state.tension, &state.pull]
                .iter()
                .all(|v| v.len() == nodes - 1);
        let finite = state
            .positions
            .iter()
            .chain(&state.velocities)
            .all(|p| p.iter().all(|c| c.is_finite()))
            && state.rest.iter().all(|l| l.is_finite() && *l > 0.0)
            && state
                .tension
                .iter()
                .chain(&state.pull)
                .all(|t| t.is_finite())
            && state.drum_speed.is_finite();
        if !(fits && finite) {
            return Err(Error::BadState);
        }
        self.positions = state.positions;
        self.velocities = state.velocities;
        self.rest = state.rest;
        self.tension = state.tension;
        self.pull = state.pull;
        self.lambda = vec![0.0; nodes - 1];
        self.clear = vec![Clear::UNKNOWN; nodes];
        self.contacts = state.contacts;
        self.drum_speed = state.drum_speed;
        Ok(())
    }

    /// The winch's drum speed (m/s; negative reels in).
    pub fn drum_speed(&self) -> f64 {
        self.drum_speed
    }

    /// The masses and compliances of this step, and the held ends' inverse mass of zero.
    fn prepare(&mut self, h: f64, anchor: End, end: End) {
        let n = self.positions.len();
        let per_m = self.params.moving_mass_per_m();
        self.inverse_mass.resize(n, 0.0);
        self.compliance.resize(n - 1, 0.0);
        let geometric = |k: usize| GEOMETRIC * h * h * self.pull[k].abs() / self.rest[k];
        for i in 0..n {
            let before = if i > 0 { self.rest[i - 1] } else { 0.0 };
            let after = if i + 1 < n { self.rest[i] } else { 0.0 };
            let mut mass = per_m * 0.5 * (before + after);
            if i > 0 {
                mass += geometric(i - 1);
            }
            if i + 1 < n {
                mass += geometric(i);
            }
            self.inverse_mass[i] = 1.0 / mass;
        }
        for (held, i) in [(anchor, 0), (end, n - 1)] {
            if matches!(held, End::Held(_)) {
                self.inverse_mass[i] = 0.0;
            }
        }
        for (c, l) in self.compliance.iter_mut().zip(&self.rest) {
            *c = l / (self.params.ea * h * h);
        }
    }

    /// XPBD damping γ = αβ/h with β the critical damping of a nominal segment times the
    /// damping ratio.
    fn damping(&self, h: f64) -> f64 {
        let l = self.params.segment_length;
        self.params.damping_ratio
            * 2.0
            * l
            * (self.params.moving_mass_per_m() / self.params.ea).sqrt()
            / h
    }

    /// Weight, the ends' pulls and drag on every free node's velocity over a substep, drag
    /// implicitly (it cannot reverse a velocity however long the substep).
    fn accelerate(&mut self, h: f64, anchor: End, end: End, current: Vector3<f64>) {
        let n = self.positions.len();
        let p = &self.params;
        // Drag per metre and per m/s, across the cable and along it.
        let drag_across = 0.5 * WATER_DENSITY * p.diameter * p.drag_normal;
        let drag_along =
            0.5 * WATER_DENSITY * std::f64::consts::PI * p.diameter * p.drag_tangential;
        let pull_at = |i: usize| match (i, anchor, end) {
            (0, End::Pulled(pull), _) => pull,
            (i, _, End::Pulled(pull)) if i == n - 1 => pull,
            _ => Vector3::zeros(),
        };
        for i in 0..n {
            let w = self.inverse_mass[i];
            if w == 0.0 {
                continue;
            }
            let length = 0.5
                * (if i > 0 { self.rest[i - 1] } else { 0.0 }
                    + if i + 1 < n { self.rest[i] } else { 0.0 });
            let force = Vector3::new(0.0, 0.0, p.weight_per_m * length) + pull_at(i);
            let v = self.velocities[i] + force * (w * h);
            let tangent = (self.positions[(i + 1).min(n - 1)]
                - self.positions[i.saturating_sub(1)])
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::zeros);
            let relative = v - current;
            let speed_along = relative.dot(&tangent);
            let along = tangent * speed_along;
            let across = relative - along;
            let k_across = drag_across * length * across.norm();
            let k_along = drag_along * length * speed_along.abs();
            self.velocities[i] =
                current + across / (1.0 + h * k_across * w) + along / (1.0 + h * k_along * w);
        }
    }

    pub fn params(&self) -> &CableParams {
        &self.params
    }

    /// The nodes, deployment point first.
    pub fn nodes(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    pub fn velocities(&self) -> &[Vector3<f64>] {
        &self.velocities
    }

    /// Tension of every segment over the last step (N), deployment point first.
    pub fn tensions(&self) -> &[f64] {
        &self.tension
    }

    /// Makes the cable `length` long unstretched, every segment alike, where it lies.
    pub fn set_length(&mut self, length: f64) -> Result<(), Error> {
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::NotPositive {
                name: "length",
                value: length,
            });
        }
        let each = length / self.rest.len() as f64;
        self.rest.iter_mut().for_each(|l| *l = each);
        Ok(())
    }

    /// The unstretched length deployed (m): what a pilot reads off the reel.
    pub fn deployed_length(&self) -> f64 {
        self.rest.iter().sum()
    }

    /// The length along the nodes (m).
    pub fn stretched_length(&self) -> f64 {
        self.positions
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum()
    }

    /// Nodes touching the scene or the seabed.
    pub fn contacts(&self) -> usize {
        self.contacts
    }

    /// The force the cable applies at its last node (N): its last segment's tension, towards
    /// the cable.
    pub fn end_force(&self) -> Vector3<f64> {
        let n = self.positions.len();
        let toward = (self.positions[n - 2] - self.positions[n - 1])
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::zeros);
        toward * self.tension[n - 2].max(0.0)
    }

    /// The tension at the deployment point (N).
    pub fn anchor_tension(&self) -> f64 {
        self.tension[0].max(0.0)
    }

    /// The tension at the last node (N).
    pub fn end_tension(&self) -> f64 {
        self.tension[self.tension.len() - 1].max(0.0)
    }

    /// The fastest node (m/s).
    pub fn max_speed(&self) -> f64 {
        self.velocities.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }

    /// Scales every velocity (the settle's kinetic damping).
    pub(crate) fn damp(&mut self, keep: f64) {
        self.velocities.iter_mut().for_each(|v| *v *= keep);
        self.drum_speed *= keep;
    }
}

fn check_point(which: &'static str, p: Vector3<f64>) -> Result<(), Error> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::NotAPoint {
            which,
            x: p.x,
            y: p.y,
            z: p.z,
        })
    }
}

/// `segments + 1` nodes from `a` to `b` whose polyline is `length` long: straight when the
/// span is no shorter, else a parabola bowed along `down` (the depth found by bisection).
fn sagging(
    a: Vector3<f64>,
    b: Vector3<f64>,
    length: f64,
    segments: usize,
    down: Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let span = b - a;
    // Bow across the span: along `down` less its part along the span (or any normal to a
    // span along `down`).
    let across = match span.try_normalize(1e-9) {
        None => down,
        Some(axis) => (down - axis * down.dot(&axis))
            .try_normalize(1e-9)
            .unwrap_or_else(|| {
                axis.cross(&Vector3::x())
                    .try_normalize(1e-9)
                    .unwrap_or(Vector3::y())
            }),
    };
    let fine = 16 * segments;
    let curve = |sag: f64| -> Vec<Vector3<f64>> {
        (0..=fine)
            .map(|i| {
                let t = i as f64 / fine as f64;
                a + span * t + across * (4.0 * sag * t * (1.0 - t))
            })
            .collect()
    };
    let polyline =
        |nodes: &[Vector3<f64>]| -> f64 { nodes.windows(2).map(|w| (w[1] - w[0]).norm()).sum() };
    let sag = if span.norm() >= length {
        0.0
    } else {
        let (mut lo, mut hi) = (0.0, length);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if polyline(&curve(mid)) < length {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    equally_spaced(&curve(sag), segments)
}

/// `segments + 1` points at equal arc lengths along `polyline`.
fn equally_spaced(polyline: &[Vector3<f64>], segments: usize) -> Vec<Vector3<f64>> {
    let total: f64 = polyline.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mut nodes = Vec::with_capacity(segments + 1);
    let (mut walked, mut piece) = (0.0, 0);
    for i in 0..=segments {
        let target = total * i as f64 / segments as f64;
        while piece + 2 < polyline.len()
            && walked + (polyline[piece + 1] - polyline[piece]).norm() < target
        {
            walked += (polyline[piece + 1] - polyline[piece]).norm();
            piece += 1;
        }
        let d = polyline[piece + 1] - polyline[piece];
        let t = ((target - walked) / d.norm().max(1e-12)).clamp(0.0, 1.0);
        nodes.push(polyline[piece] + d * t);
    }
    nodes
}
