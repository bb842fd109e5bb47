//! The sim as a node: the world stepped once per wrench in lockstep, or every `dt` of wall
//! time in realtime, and the state, coverage and physical tether that go out after a step.
//!
//! lockstep: state k goes out, and the sim steps when the wrench with `cause_seq` k arrives;
//! if none arrives within the resend interval (a downstream node restarting), state k is sent
//! again. realtime: the sim steps every `dt` of wall time with the newest wrench.
//!
//! Supervised, the sim saves its world after every step, before the state of that step goes
//! out; a restarted sim goes on from the last step its predecessor took, so a killed sim
//! costs the mission time and nothing else.

use std::time::Duration;

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel};
use react_sdf::map::{BuildOptions, MapSource, coverage_surface, obtain_from};
use react_tether_model::taut::TetherParams;
use react_vehicle::{Params, VehicleState};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Durable;
use shared_types::service::parse_vec3;
use shared_types::{
    ClockMode, Coverage, GraphCommand, PlannerReference, RecorderProgress, RovState, Stamp,
    TetherPath, WakeReason, Wrench,
};

use crate::Error;
use crate::snapshot::WorldSnapshot;
use crate::world::{CableTether, CameraCoverage, Disturbance, PhysicalTether, World};

/// How long lockstep waits for the wrench of a tick before sending the state again.
pub const RESEND_AFTER: Duration = Duration::from_millis(500);
/// In lockstep, how many ticks the sim may run ahead of the recorder. Well inside the
/// recorder's queues (64 tether paths), so a recorder that falls behind slows the mission
/// down instead of losing messages.
const RECORDER_LEAD: u64 = 16;

#[derive(clap::Parser, Debug)]
#[command(version, about = "Simulates the BlueROV2 and publishes rov/state")]
pub struct Args {
    /// Start position (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,-2.5,1.5")]
    pub start: [f64; 3],
    /// Start heading (rad).
    #[arg(long, default_value_t = 0.0)]
    pub yaw: f64,
    /// Step (s).
    #[arg(long, default_value_t = 0.05)]
    pub dt: f64,
    /// The scene, for contact and camera coverage: a built-in name, `scene:NAME`, a mesh or
    /// a scan (as `react-mapping --scene` takes it). Without it the vehicle is in open water.
    #[arg(long)]
    pub scene: Option<String>,
    /// Voxel of the sim's map of the scene (m).
    #[arg(long, default_value_t = 0.05)]
    pub voxel: f64,
    /// Scale of a scene file's coordinates.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Offset added to a scene file's coordinates after scaling (m).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    pub offset: [f64; 3],
    /// Physical tether length L_phys (m): once the taut tether reaches it, it holds the
    /// vehicle back. Unset, the tether exerts no force (as in the paper's simulation).
    #[arg(long)]
    pub tether_length: Option<f64>,
    /// The tether is the physical cable (`react-cable`): weight, drag, contact and friction,
    /// `--tether-length` long, its pull on the vehicle from its last segment. Without it the
    /// tether is the taut model with a spring at `--tether-length` (a stand-in for a cable).
    #[arg(long, requires = "tether_length")]
    pub cable: bool,
    /// Pay the cable out from a winch at the anchor holding 2 N, up to `--tether-length`,
    /// instead of all of it from the start.
    #[arg(long, requires = "cable")]
    pub winch: bool,
    /// The cable's static friction at contacts (kinetic is 0.8 of it).
    #[arg(long, default_value_t = 0.3)]
    pub friction: f64,
    /// The cable's net weight in water (N/m; positive sinks).
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub cable_weight: f64,
    /// Where the cable is attached on the vehicle, from its centre in the body frame (m;
    /// forward, right, down). Off the centre its pull also turns the vehicle. The centre by
    /// default: the missions' figures are measured with it there.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    pub cable_attach: [f64; 3],
    /// Tether deployment point (m, NED); the start position if not given.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    pub anchor: Option<[f64; 3]>,
    /// A constant water current, world frame (m/s).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    pub current: [f64; 3],
    /// Standard deviation of a random force on the vehicle each step (N), seeded by the
    /// graph's seed.
    #[arg(long, default_value_t = 0.0)]
    pub disturbance: f64,
    /// Model mismatch: the simulated vehicle's mass, added mass and damping are off from
    /// the controller's model by this fraction (0.1 = 10 %).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub mismatch: f64,
    #[command(flatten)]
    pub camera: Camera,
    /// Coverage by the paper's metric alone, which counts what lies behind surfaces as seen
    /// too: no occlusion ray casts (faster, optimistic). Otherwise both metrics are sent.
    #[arg(long)]
    pub no_occlusion: bool,
    /// Edge length the scene's surface is refined to for coverage (m).
    #[arg(long, default_value_t = react_sdf::map::COVERAGE_RESOLUTION)]
    pub coverage_resolution: f64,
    /// A saved coverage surface (`react experiment` builds one per scene and resolution)
    /// used instead of building it from `--scene`.
    #[arg(long)]
    pub surface: Option<std::path::PathBuf>,
}

/// The simulated world and where the mission stands in it.
pub struct Sim {
    pub world: World,
    /// The tick whose state goes out next.
    pub tick: u64,
    pub camera_pitch: f64,
    clock: ClockMode,
    started: bool,
    /// The clock started and the first state has not gone out yet.
    announce: bool,
    /// Resumed from a checkpoint, which is saved before a tick's messages go out: the
    /// killed sim may have sent none, some or all of them, so the first announcement sends
    /// them all again.
    resumed: bool,
    /// Realtime: the newest wrench. Lockstep: the wrench answering this tick, once it came.
    latest_force: [f64; 4],
    pending_force: Option<[f64; 4]>,
    /// The recorder's progress, once one announced itself; without one nobody waits.
    recorded: Option<u64>,
}

/// What the checkpoint holds: the world, and where the sim stands in the mission.
#[derive(Serialize, Deserialize)]
pub struct Saved {
    tick: u64,
    camera_pitch: f64,
    world: WorldSnapshot,
}

impl Sim {
    /// The state of the tick about to go out.
    pub fn message(&self) -> RovState {
        let dt = self.world.dt;
        let state = &self.world.state;
        let last = self.world.last();
        let mission_time_ns = ((self.tick - 1) as f64 * dt * 1e9).round() as u64;
        let mut flags = 0;
        if last.collision {
            flags |= RovState::FLAG_COLLISION;
        }
        if last.tether_taut {
            flags |= RovState::FLAG_TETHER_TAUT;
        }
        RovState {
            stamp: Stamp::new(self.tick, mission_time_ns, self.tick),
            position: state.position().into(),
            yaw: state.eta[3],
            velocity: state.nu.xyz().into(),
            yaw_rate: state.nu[3],
            tether_force: last.tether_force.into(),
            flags,
            ..RovState::zeroed()
        }
    }

    fn advance(&mut self, force: [f64; 4]) {
        let report = self.world.step(force, self.camera_pitch);
        if report.collision && self.world.collisions.is_power_of_two() {
            tracing::warn!(
                tick = self.tick,
                steps_in_contact = self.world.collisions,
                "the vehicle touches the scene"
            );
        }
        self.tick += 1;
    }

    /// The camera's coverage so far, with a scene.
    pub fn coverage(&self) -> Option<Coverage> {
        let coverage = self.world.coverage.as_ref()?;
        let total = coverage.model.triangle_count();
        let share = |seen: usize| seen as f64 / total as f64;
        let paper = coverage.paper_tally();
        (total > 0).then(|| Coverage {
            stamp: Stamp::new(self.tick, self.message().stamp.mission_time_ns, self.tick),
            seen_triangles: coverage.tally.count() as u32,
            total_triangles: total as u32,
            fraction: share(coverage.tally.count()),
            area_fraction: coverage.tally.area_fraction(&coverage.model),
            paper_seen_triangles: paper.count() as u32,
            occlusion: u32::from(coverage.model.occludes()),
            paper_fraction: share(paper.count()),
            paper_area_fraction: paper.area_fraction(&coverage.model),
        })
    }
}

/// What the sim does after a wake-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Turn {
    /// Nothing to send.
    Idle,
    /// Stepped: save the node, send what the step produced, and (in lockstep) wait for the
    /// next wrench at most [`RESEND_AFTER`].
    Stepped,
    /// Waiting for the recorder to catch up: wait again.
    Wait,
    /// Send this tick's state (again) and wait for its wrench: the mission clock just
    /// started, or no wrench came in time.
    SendState,
    /// Send all of this tick's messages again, as after a step, and wait for its wrench:
    /// the sim resumed from its checkpoint, and its predecessor may have been killed before
    /// they all went out.
    SendTick,
}

impl Sim {
    /// The sim the arguments describe, at its first tick; checked before the bus is touched.
    pub fn from_args(args: &Args, clock: ClockMode) -> Result<Sim, Error> {
        if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 1.0) {
            return Err(Error::BadDt { dt: args.dt });
        }
        Ok(Sim {
            world: world(args)?,
            tick: 1,
            camera_pitch: 0.0,
            clock,
            started: false,
            announce: false,
            resumed: false,
            latest_force: [0.0; 4],
            pending_force: None,
            recorded: None,
        })
    }

    pub fn clock(&self) -> ClockMode {
        self.clock
    }

    /// The wall time between steps, in realtime.
    pub fn realtime_step(&self) -> Option<Duration> {
        (self.clock == ClockMode::Realtime).then(|| Duration::from_secs_f64(self.world.dt))
    }

    /// Takes a graph command; whether it is the one to stop.
    pub fn on_command(&mut self, command: &GraphCommand) -> bool {
        match command.command {
            GraphCommand::COMMAND_START if !self.started => {
                self.started = true;
                self.announce = true;
                tracing::info!(clock = self.clock.as_str(), "mission clock started");
                false
            }
            GraphCommand::COMMAND_STOP => true,
            _ => false,
        }
    }

    pub fn on_recorder(&mut self, progress: &RecorderProgress) {
        self.recorded = Some(progress.state_seq);
    }

    /// In lockstep only the wrench answering this tick counts; in realtime the newest.
    pub fn on_wrench(&mut self, wrench: &Wrench) {
        match self.clock {
            ClockMode::Lockstep if wrench.stamp.cause_seq == self.tick => {
                self.pending_force = Some(wrench.force)
            }
            ClockMode::Lockstep => {}
            ClockMode::Realtime => self.latest_force = wrench.force,
        }
    }

    /// The camera's tilt, from the reference answering this tick (lockstep) or the newest.
    pub fn on_reference(&mut self, reference: &PlannerReference) {
        if self.clock == ClockMode::Realtime || reference.stamp.cause_seq == self.tick {
            self.camera_pitch = reference.camera_pitch;
        }
    }

    /// Steps if it is time to, after a wake-up for `reason`.
    pub fn turn(&mut self, reason: WakeReason) -> Turn {
        if !self.started {
            return Turn::Idle;
        }
        if std::mem::take(&mut self.announce) {
            return if std::mem::take(&mut self.resumed) {
                Turn::SendTick
            } else {
                Turn::SendState
            };
        }
        match self.clock {
            ClockMode::Lockstep => {
                let recorder_keeps_up = self
                    .recorded
                    .is_none_or(|seq| self.tick < seq + RECORDER_LEAD);
                if let Some(force) = self.pending_force.filter(|_| recorder_keeps_up) {
                    self.pending_force = None;
                    self.advance(force);
                    Turn::Stepped
                } else if self.pending_force.is_some() {
                    Turn::Wait
                } else if reason == WakeReason::Deadline {
                    tracing::warn!(
                        tick = self.tick,
                        "no wrench for this tick; sending the state again"
                    );
                    Turn::SendState
                } else {
                    Turn::Idle
                }
            }
            ClockMode::Realtime if reason == WakeReason::Tick => {
                self.advance(self.latest_force);
                Turn::Stepped
            }
            ClockMode::Realtime => Turn::Idle,
        }
    }

    /// Refuses to go on from a physical cable that has come apart: no real tether stretches
    /// a fifth past its length (that is 4·10⁴ N on the default one), so a cable that does
    /// has left what its solver can follow, and every figure from here on would be wrong.
    pub fn check_cable(&self) -> Result<(), Error> {
        let Some(cable) = &self.world.cable else {
            return Ok(());
        };
        let stretched = cable.cable.stretched_length();
        let longest = cable.cable.longest();
        if stretched.is_finite() && stretched <= 1.2 * longest {
            return Ok(());
        }
        Err(Error::CableDiverged {
            tick: self.tick,
            stretched,
            longest,
        })
    }

    /// Whether the world has a physical tether, whose true path goes out each tick.
    pub fn has_physical_tether(&self) -> bool {
        self.world.tether.is_some() || self.world.cable.is_some()
    }

    /// The physical tether's true path after the last step, if there is one: the cable's
    /// nodes (every k-th when there are more than a message holds) and its length along them,
    /// or the stand-in's taut path.
    pub fn fill_truth(&self, path: &mut TetherPath) {
        let stamp = Stamp::new(self.tick, self.message().stamp.mission_time_ns, self.tick);
        if let Some(cable) = &self.world.cable {
            path.stamp = stamp;
            let nodes = cable.cable.nodes();
            // Every k-th node from the anchor, and the vehicle's end once.
            let every = nodes.len().div_ceil(shared_types::MAX_TETHER_NODES - 1);
            let last = nodes.len() - 1;
            let kept = (0..last).step_by(every).chain(std::iter::once(last));
            let mut count = 0;
            for (slot, i) in path.nodes.iter_mut().zip(kept) {
                let p = nodes[i];
                *slot = [p.x as f32, p.y as f32, p.z as f32];
                count += 1;
            }
            path.node_count = count as u32;
            path.contact_count = 0;
            path.length = cable.cable.stretched_length();
        } else if let Some(tether) = &self.world.tether {
            path.stamp = stamp;
            tether.model.fill(path);
        }
    }
}

impl Durable for Sim {
    type Saved = Saved;
    type Error = Error;

    fn saved(&self) -> Saved {
        Saved {
            tick: self.tick,
            camera_pitch: self.camera_pitch,
            world: WorldSnapshot::of(&self.world),
        }
    }

    fn restore(&mut self, saved: Saved) -> Result<(), Error> {
        saved.world.restore(&mut self.world)?;
        if saved.tick == 0 || !saved.camera_pitch.is_finite() {
            return Err(Error::NotRunning);
        }
        self.tick = saved.tick;
        self.camera_pitch = saved.camera_pitch;
        self.resumed = true;
        tracing::info!(tick = self.tick, "resumed from the last sim's state");
        Ok(())
    }
}

/// The world the arguments describe, checked before the bus is touched.
pub fn world(args: &Args) -> Result<World, Error> {
    if !(args.mismatch > -0.9 && args.mismatch < 10.0) {
        return Err(Error::BadMismatch {
            mismatch: args.mismatch,
        });
    }
    if !(args.disturbance.is_finite() && args.disturbance >= 0.0) {
        return Err(Error::NegativeDisturbance {
            disturbance: args.disturbance,
        });
    }
    let mut world = World::new(
        Params::BLUEROV2.mismatched(args.mismatch),
        VehicleState::at_rest(args.start, args.yaw),
        args.dt,
    );
    if args.current != [0.0; 3] || args.disturbance > 0.0 {
        world.disturbance = Some(Disturbance::new(
            Vector3::from(args.current),
            args.disturbance,
            shared_types::namespace::seed_from_env(),
        ));
    }
    let Some(scene) = &args.scene else {
        if args.tether_length.is_some() {
            return Err(Error::TetherNeedsScene);
        }
        return Ok(world);
    };
    let spec = MapSource::spec_of_scene(scene);
    let options = BuildOptions {
        voxel: args.voxel,
        margin: react_sdf::map::PLANNING_MARGIN,
        scale: args.scale,
        offset: args.offset,
    };
    let scene_error = |source: react_sdf::Error| Error::Scene {
        scene: scene.clone(),
        source,
    };
    let source = MapSource::parse(&spec).map_err(scene_error)?;
    let map = obtain_from(&source, &spec, &options, None).map_err(scene_error)?;
    let surface = match &args.surface {
        Some(path) => react_sdf::cache::load_surface(path).map_err(scene_error)?.1,
        None => {
            shared_types::service::require_positive(
                "--coverage-resolution",
                args.coverage_resolution,
            )?;
            coverage_surface(&source, &options, Some(&map), args.coverage_resolution)
                .map_err(scene_error)?
        }
    };
    let model = CoverageModel::new(&surface, args.camera, !args.no_occlusion)?;
    world.coverage = Some(CameraCoverage::new(model));
    if let Some(length) = args.tether_length {
        shared_types::service::require_positive("--tether-length", length)?;
        let anchor = Vector3::from(args.anchor.unwrap_or(args.start));
        if args.cable {
            world.cable = Some(cable_tether(args, anchor, length)?);
        } else {
            let params = TetherParams {
                clearance: 0.2,
                delta: 0.05,
            };
            world.tether = Some(PhysicalTether::new(anchor, length, params));
        }
    }
    world.map = Some(map.grid);
    Ok(world)
}

/// The physical cable from `anchor` to the start: all `length` of it, or from a winch that
/// pays out up to it.
fn cable_tether(args: &Args, anchor: Vector3<f64>, length: f64) -> Result<CableTether, Error> {
    if !(args.friction.is_finite() && args.friction >= 0.0) {
        return Err(Error::BadFriction {
            friction: args.friction,
        });
    }
    let params = react_cable::CableParams {
        weight_per_m: args.cable_weight,
        ..react_cable::CableParams::default().with_friction(args.friction)
    };
    let attach = Vector3::from(args.cable_attach);
    let start = CableTether::attachment_of(Vector3::from(args.start), args.yaw, attach);
    let span = (start - anchor).norm();
    if length < span {
        return Err(Error::TetherShorterThanStart { length, span });
    }
    let cable = if args.winch {
        react_cable::Cable::new(anchor, start, span.max(0.1), params)?
            .with_payout(react_cable::Payout::winch(length))?
    } else {
        react_cable::Cable::new(anchor, start, length, params)?
    };
    Ok(CableTether {
        cable,
        anchor,
        attach,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn started(mut sim: Sim) -> Sim {
        let start = GraphCommand {
            command: GraphCommand::COMMAND_START,
            ..GraphCommand::zeroed()
        };
        assert!(!sim.on_command(&start));
        sim
    }

    fn fresh() -> Sim {
        Sim::from_args(&Args::parse_from(["react-sim"]), ClockMode::Lockstep).unwrap()
    }

    #[test]
    fn a_resumed_sim_sends_all_of_its_tick_again_and_a_fresh_one_only_its_state() {
        let mut flown = started(fresh());
        assert_eq!(flown.turn(WakeReason::Messages), Turn::SendState);
        flown.on_wrench(&Wrench {
            stamp: Stamp::new(1, 0, flown.tick),
            ..Wrench::zeroed()
        });
        assert_eq!(flown.turn(WakeReason::Messages), Turn::Stepped);

        let mut resumed = fresh();
        resumed.restore(flown.saved()).unwrap();
        assert_eq!(resumed.tick, flown.tick);
        let mut resumed = started(resumed);
        assert_eq!(resumed.turn(WakeReason::Messages), Turn::SendTick);
        assert_eq!(
            resumed.turn(WakeReason::Deadline),
            Turn::SendState,
            "a wrench late again is asked for with the state alone"
        );
    }
}
