//! The simulated world one step at a time: the vehicle's dynamics, the tether that holds it
//! back (the physical cable, or the taut model with a spring at its length), contact with the
//! scene, and what the camera has seen. The `react-sim` process only wires topics to this.

use nalgebra::Vector3;
use react_sdf::sdf::SdfGrid;
use react_tether_model::taut::{TautTether, TetherParams};

use shared_types::rng::SplitMix64;

use react_camera::{CoverageModel, CoverageTally, Pose};
use react_vehicle::{self as dynamics, Params, VehicleState};

/// The physical tether: the taut-tether model fed with the true trajectory, and a cable of
/// `length` that pulls back along its last segment, stiffly, once the taut path is longer.
pub struct PhysicalTether {
    pub model: TautTether,
    pub length: f64,
    /// Cable stiffness (N/m) and damping along the cable (N·s/m).
    pub stiffness: f64,
    pub damping: f64,
}

impl PhysicalTether {
    pub const STIFFNESS: f64 = 2000.0;
    pub const DAMPING: f64 = 300.0;

    pub fn new(anchor: Vector3<f64>, length: f64, params: TetherParams) -> Self {
        PhysicalTether {
            model: TautTether::new(anchor, params),
            length,
            stiffness: Self::STIFFNESS,
            damping: Self::DAMPING,
        }
    }

    /// The world-frame force on a vehicle at the tether's end moving at `velocity`: zero
    /// while slack, else a spring-damper towards the last bend (or the anchor).
    pub fn force(&self, velocity: Vector3<f64>) -> Vector3<f64> {
        let excess = self.model.length() - self.length;
        let vertices = self.model.vertices();
        if excess <= 0.0 || vertices.len() < 2 {
            return Vector3::zeros();
        }
        let end = vertices[vertices.len() - 1];
        let toward = vertices[vertices.len() - 2] - end;
        let Some(direction) = toward.try_normalize(1e-9) else {
            return Vector3::zeros();
        };
        // Damp only motion that pays out more cable; the cable cannot push.
        let paying_out = (-velocity.dot(&direction)).max(0.0);
        direction * (self.stiffness * excess + self.damping * paying_out)
    }
}

/// The physical cable as the sim's tether: `react-cable` stepped with the vehicle, from the
/// anchor to where it is attached, its pull on the vehicle there. Independent of the taut
/// model the planner uses.
pub struct CableTether {
    pub cable: react_cable::Cable,
    pub anchor: Vector3<f64>,
    /// Where the cable is attached, from the vehicle's centre in its body frame (m).
    pub attach: Vector3<f64>,
}

impl CableTether {
    /// The cable's end tension above which the vehicle's state says the tether is taut (N):
    /// a winch holds 2 N, so a pull well past it is the cable holding the vehicle back.
    pub const TAUT_N: f64 = 10.0;
    /// The longest step of the vehicle and the cable together (s).
    pub const SUBSTEP: f64 = 0.01;

    /// The world-frame force on the vehicle: the pull of the cable's last segment.
    pub fn force(&self) -> Vector3<f64> {
        self.cable.end_force()
    }

    /// Where a point `attach` of the body frame (forward, right, down) is, for a vehicle at
    /// `position` heading `yaw` (roll and pitch are zero in the 4-DOF model).
    pub fn attachment_of(position: Vector3<f64>, yaw: f64, attach: Vector3<f64>) -> Vector3<f64> {
        let (sin, cos) = yaw.sin_cos();
        position
            + Vector3::new(
                cos * attach.x - sin * attach.y,
                sin * attach.x + cos * attach.y,
                attach.z,
            )
    }

    /// The yaw moment of the cable's pull about the vehicle's centre (N·m), for a vehicle
    /// heading `yaw`: the vertical part of r × F, with r from the centre to the attachment.
    pub fn yaw_moment(&self, yaw: f64) -> f64 {
        let r = Self::attachment_of(Vector3::zeros(), yaw, self.attach);
        r.cross(&self.force()).z
    }

    /// Steps the cable over `dt` with its end held where it is attached on the vehicle, at
    /// `vehicle` heading `yaw`.
    pub fn step(
        &mut self,
        dt: f64,
        vehicle: Vector3<f64>,
        yaw: f64,
        map: Option<&SdfGrid>,
        current: Vector3<f64>,
    ) {
        use react_cable::{End, Surroundings};
        let view = map.map(SdfGrid::view);
        let surroundings = Surroundings {
            field: view.as_ref(),
            seabed: None,
            current,
        };
        self.cable.step(
            dt,
            End::Held(self.anchor),
            End::Held(Self::attachment_of(vehicle, yaw, self.attach)),
            &surroundings,
        );
    }
}

/// Contact with the scene: the vehicle as a sphere, pushed out by a stiff penalty force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Radius of the sphere the vehicle fits in (m).
    pub radius: f64,
    pub stiffness: f64,
}

impl Default for Contact {
    /// The BlueROV2's frame is 0.46 x 0.34 x 0.25 m: a sphere of 0.3 m holds it.
    fn default() -> Self {
        Contact {
            radius: 0.3,
            stiffness: 5000.0,
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    pub tether_force: Vector3<f64>,
    pub tether_taut: bool,
    pub collision: bool,
    /// Triangles the camera saw for the first time.
    pub newly_seen: usize,
}

/// What the vehicle's model does not know: a constant current, and seeded random forces.
#[derive(Debug, Clone)]
pub struct Disturbance {
    /// Water velocity, world frame (m/s).
    pub current: Vector3<f64>,
    /// Standard deviation of a random world-frame force, drawn anew each step (N).
    pub force_sigma: f64,
    rng: SplitMix64,
}

impl Disturbance {
    pub fn new(current: Vector3<f64>, force_sigma: f64, seed: u64) -> Self {
        Disturbance {
            current,
            force_sigma,
            rng: SplitMix64::new(seed),
        }
    }

    /// Where the random forces stand (for a checkpoint).
    pub fn rng_state(&self) -> u64 {
        self.rng.state()
    }

    pub fn set_rng_state(&mut self, state: u64) {
        self.rng = SplitMix64::new(state);
    }

    fn force(&mut self) -> Vector3<f64> {
        if self.force_sigma <= 0.0 {
            return Vector3::zeros();
        }
        let mut gaussian = || {
            let u = self.rng.unit().max(1e-300);
            let v = self.rng.unit();
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        Vector3::new(gaussian(), gaussian(), gaussian()) * self.force_sigma
    }
}

pub struct World {
    /// The plant's parameters: those of the controller's model, or deliberately off from
    /// them (model mismatch).
    pub params: Params,
    pub state: VehicleState,
    pub dt: f64,
    pub map: Option<SdfGrid>,
    /// The taut model and a spring at L_phys, a labelled stand-in for a cable.
    pub tether: Option<PhysicalTether>,
    /// The physical cable; when it is there the spring is not.
    pub cable: Option<CableTether>,
    pub contact: Contact,
    pub coverage: Option<CameraCoverage>,
    pub disturbance: Option<Disturbance>,
    /// Steps in which the vehicle touched the scene.
    pub collisions: u64,
    last: StepReport,
}

impl World {
    pub fn new(params: Params, state: VehicleState, dt: f64) -> Self {
        World {
            params,
            state,
            dt,
            map: None,
            tether: None,
            cable: None,
            contact: Contact::default(),
            coverage: None,
            disturbance: None,
            collisions: 0,
            last: StepReport::default(),
        }
    }

    /// What the last step did (forces and flags as the state message reports them).
    pub fn last(&self) -> &StepReport {
        &self.last
    }

    /// Sets what the last step did, as a restored checkpoint says.
    pub fn set_last(&mut self, report: StepReport) {
        self.last = report;
    }

    /// One step under the body-frame command `force` (saturated to the limits), with the
    /// camera tilted `camera_pitch` (rad, positive down) for the coverage of this step.
    pub fn step(&mut self, force: [f64; 4], camera_pitch: f64) -> StepReport {
        let tau = self.params.saturate(force);
        let (sin, cos) = self.state.eta[3].sin_cos();
        let nu = self.state.nu;
        let velocity = Vector3::new(nu[0] * cos - nu[1] * sin, nu[0] * sin + nu[1] * cos, nu[2]);
        let mut report = StepReport::default();
        let mut external = Vector3::zeros();
        if let Some(tether) = &self.tether {
            report.tether_force = tether.force(velocity);
            report.tether_taut = report.tether_force != Vector3::zeros();
            external += report.tether_force;
        }
        if let Some(map) = &self.map {
            let field = map.view();
            let p = self.state.position();
            let d = field.distance(p);
            if d < self.contact.radius {
                report.collision = true;
                let n = field
                    .gradient(p)
                    .try_normalize(1e-9)
                    .unwrap_or_else(Vector3::zeros);
                external += n * self.contact.stiffness * (self.contact.radius - d);
            }
        }
        if report.collision {
            self.collisions += 1;
        }
        let current = match &mut self.disturbance {
            Some(d) => {
                external += d.force();
                d.current
            }
            None => Vector3::zeros(),
        };
        if self.cable.is_some() {
            self.step_with_cable(&tau, external, current, &mut report);
        } else {
            let around = dynamics::Surroundings { external, current };
            self.state =
                dynamics::step(&self.params, &self.state, &tau, &around, self.dt).yaw_wrapped();
        }
        if let (Some(tether), Some(map)) = (&mut self.tether, &self.map) {
            tether.model.update(&map.view(), self.state.position());
        }
        if let Some(coverage) = &mut self.coverage {
            let pose = Pose {
                position: self.state.position(),
                yaw: self.state.eta[3],
                pitch: camera_pitch,
            };
            report.newly_seen = coverage.add(&pose);
        }
        self.last = report;
        report
    }

    /// The vehicle and the cable stepped together in substeps of at most
    /// [`CableTether::SUBSTEP`], the cable's pull of each substep on the vehicle in the next:
    /// a 4 m cable is a spring of EA/L = 5·10⁴ N/m on an 11 kg vehicle, which one 50 ms step
    /// of the pull would drive unstable.
    fn step_with_cable(
        &mut self,
        tau: &[f64; 4],
        external: Vector3<f64>,
        current: Vector3<f64>,
        report: &mut StepReport,
    ) {
        let Some(cable) = &mut self.cable else {
            return;
        };
        let substeps = (self.dt / CableTether::SUBSTEP).ceil().max(1.0) as usize;
        let h = self.dt / substeps as f64;
        let mut pulled = Vector3::zeros();
        for _ in 0..substeps {
            let pull = cable.force();
            pulled += pull / substeps as f64;
            let around = dynamics::Surroundings {
                external: external + pull,
                current,
            };
            // Pulled off the centre, the cable turns the vehicle too.
            let mut tau = *tau;
            tau[3] += cable.yaw_moment(self.state.eta[3]);
            self.state = dynamics::step(&self.params, &self.state, &tau, &around, h).yaw_wrapped();
            let yaw = self.state.eta[3];
            cable.step(h, self.state.position(), yaw, self.map.as_ref(), current);
        }
        report.tether_force = pulled;
        report.tether_taut = cable.cable.end_tension() > CableTether::TAUT_N;
    }

    /// Triangles seen so far, by the sim's metric, and in all (0, 0 without a coverage
    /// model).
    pub fn coverage_counts(&self) -> (usize, usize) {
        self.coverage
            .as_ref()
            .map_or((0, 0), |c| (c.tally.count(), c.model.triangle_count()))
    }
}

/// What the camera has seen of the scene, by the sim's metric (occluded, unless the sim
/// runs without occlusion) and by the paper's.
pub struct CameraCoverage {
    pub model: CoverageModel,
    /// By the model's own metric.
    pub tally: CoverageTally,
    /// By the paper's metric, when the model's is the occluded one.
    pub paper: Option<CoverageTally>,
}

impl CameraCoverage {
    pub fn new(model: CoverageModel) -> Self {
        CameraCoverage {
            tally: CoverageTally::new(&model),
            paper: model.occludes().then(|| CoverageTally::paper(&model)),
            model,
        }
    }

    /// Adds what `pose` sees; returns how many triangles were new by the sim's metric.
    pub fn add(&mut self, pose: &Pose) -> usize {
        match &mut self.paper {
            Some(paper) => CoverageTally::add_to_both(&self.model, pose, paper, &mut self.tally),
            None => self.tally.add(&self.model, pose),
        }
    }

    /// The tally by the paper's metric.
    pub fn paper_tally(&self) -> &CoverageTally {
        self.paper.as_ref().unwrap_or(&self.tally)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vehicle at rest at the origin heading north, its cable (on a winch holding 2 N)
    /// running from an anchor 3 m to its east to `attach` on it, and no thrust: stepped 2 s.
    fn turned_by_the_cable(attach: Vector3<f64>) -> (f64, f64) {
        let mut world = World::new(
            Params::BLUEROV2,
            VehicleState::at_rest([0.0, 0.0, 1.0], 0.0),
            0.05,
        );
        let anchor = Vector3::new(0.0, 3.0, 1.0);
        let start = CableTether::attachment_of(world.state.position(), 0.0, attach);
        let cable = react_cable::Cable::new(
            anchor,
            start,
            (start - anchor).norm(),
            react_cable::CableParams::default(),
        )
        .unwrap()
        .with_payout(react_cable::Payout::winch(10.0))
        .unwrap();
        world.cable = Some(CableTether {
            cable,
            anchor,
            attach,
        });
        for _ in 0..40 {
            world.step([0.0; 4], 0.0);
        }
        let moment = world.cable.as_ref().unwrap().yaw_moment(world.state.eta[3]);
        (world.state.eta[3], moment)
    }

    #[test]
    fn a_cable_pulling_off_the_centre_turns_the_vehicle_and_one_at_the_centre_does_not() {
        // At the centre the pull goes through the centre: no moment, no turn.
        let (yaw, moment) = turned_by_the_cable(Vector3::zeros());
        assert_eq!(moment, 0.0);
        assert!(yaw.abs() < 1e-9, "turned {yaw} rad");
        // At the tail, pulled east: the tail swings east, the nose west (yaw falls, NED).
        let (yaw, moment) = turned_by_the_cable(Vector3::new(-0.3, 0.0, 0.0));
        assert!(yaw < -1e-3, "turned {yaw} rad");
        assert!(moment < 0.0, "moment {moment} N·m");
        // At the nose, the other way.
        let (yaw, _) = turned_by_the_cable(Vector3::new(0.3, 0.0, 0.0));
        assert!(yaw > 1e-3, "turned {yaw} rad");
    }

    #[test]
    fn the_moment_of_a_pull_is_the_lever_arm_across_it() {
        // r = (−0.3, 0, 0) heading north, F = (0, 2, 0): r × F = (0, 0, −0.6); turned by a
        // quarter the same point is at (0, −0.3, 0): r × F = (0, 0, 0).
        let rotated = |yaw: f64| {
            CableTether::attachment_of(Vector3::zeros(), yaw, Vector3::new(-0.3, 0.0, 0.0))
        };
        let f = Vector3::new(0.0, 2.0, 0.0);
        assert!((rotated(0.0).cross(&f).z + 0.6).abs() < 1e-12);
        assert!(rotated(std::f64::consts::FRAC_PI_2).cross(&f).z.abs() < 1e-12);
        assert!(
            (rotated(std::f64::consts::FRAC_PI_2) - Vector3::new(0.0, -0.3, 0.0)).norm() < 1e-12
        );
    }
}
