//! `react-sim`: the simulated vehicle. Publishes `rov/state` and steps on `control/wrench`.
//!
//! lockstep: state k goes out, and the sim steps when the wrench with `cause_seq` k arrives;
//! if none arrives within the resend interval (a downstream node restarting), state k is sent
//! again. realtime: the sim steps every `dt` of wall time with the newest wrench.
//!
//! With `--scene`, the vehicle touches the scene (reported in `rov/state` flags, pushed back
//! by contact forces) and its camera's coverage goes out on `sim/coverage`; with
//! `--tether-length` too, the physical tether holds it back once taut at that length, and
//! its true path goes out on `sim/tether_truth`.
//!
//! Supervised, the sim saves its world to the run's checkpoint after every step, before the
//! state of that step goes out; a restarted sim goes on from the last step its predecessor
//! took, so a killed sim costs the mission time and nothing else.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel, CoverageTally};
use react_sdf::map::{BuildOptions, MapSource, coverage_surface, obtain_from};
use react_sim::snapshot::WorldSnapshot;
use react_sim::world::{Disturbance, PhysicalTether, World};
use react_tether_model::taut::TetherParams;
use react_vehicle::{Params, VehicleState};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Checkpoint;
use shared_types::service::{Rejections, parse_vec3, run_main};
use shared_types::topics::{
    CONTROL_WRENCH, GRAPH_COMMAND, GRAPH_RECORDER, PLANNER_REFERENCE, ROV_STATE, SIM_COVERAGE,
    SIM_TETHER_TRUTH,
};
use shared_types::{
    Bus, ClockMode, Coverage, Flow, GraphCommand, RovState, Stamp, Valid, WakeReason,
};

/// How long lockstep waits for the wrench of a tick before sending the state again.
const RESEND_AFTER: Duration = Duration::from_millis(500);
/// In lockstep, how many ticks the sim may run ahead of the recorder. Well inside the
/// recorder's queues (64 tether paths), so a recorder that falls behind slows the mission
/// down instead of losing messages.
const RECORDER_LEAD: u64 = 16;

#[derive(Parser, Debug)]
#[command(version, about = "Simulates the BlueROV2 and publishes rov/state")]
struct Args {
    /// Start position (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,-2.5,1.5")]
    start: [f64; 3],
    /// Start heading (rad).
    #[arg(long, default_value_t = 0.0)]
    yaw: f64,
    /// Step (s).
    #[arg(long, default_value_t = 0.05)]
    dt: f64,
    /// The scene, for contact and camera coverage: a built-in name, `scene:NAME`, a mesh or
    /// a scan (as `react-mapping --scene` takes it). Without it the vehicle is in open water.
    #[arg(long)]
    scene: Option<String>,
    /// Voxel of the sim's map of the scene (m).
    #[arg(long, default_value_t = 0.05)]
    voxel: f64,
    /// Scale of a scene file's coordinates.
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Offset added to a scene file's coordinates after scaling (m).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    offset: [f64; 3],
    /// Physical tether length L_phys (m): once the taut tether reaches it, it holds the
    /// vehicle back. Unset, the tether exerts no force (as in the paper's simulation).
    #[arg(long)]
    tether_length: Option<f64>,
    /// Tether deployment point (m, NED); the start position if not given.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    anchor: Option<[f64; 3]>,
    /// A constant water current, world frame (m/s).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    current: [f64; 3],
    /// Standard deviation of a random force on the vehicle each step (N), seeded by the
    /// graph's seed.
    #[arg(long, default_value_t = 0.0)]
    disturbance: f64,
    /// Model mismatch: the simulated vehicle's mass, added mass and damping are off from
    /// the controller's model by this fraction (0.1 = 10 %).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    mismatch: f64,
    #[command(flatten)]
    camera: Camera,
    /// Count what lies behind surfaces as seen too: no occlusion ray casts (faster, optimistic).
    #[arg(long)]
    no_occlusion: bool,
}

struct Sim {
    world: World,
    tick: u64,
    camera_pitch: f64,
}

/// What the checkpoint holds: the world, and where the sim stands in the mission.
#[derive(Serialize, Deserialize)]
struct Saved {
    tick: u64,
    camera_pitch: f64,
    world: WorldSnapshot,
}

impl Sim {
    fn message(&self) -> RovState {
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

    fn save(&self, checkpoint: Option<&Checkpoint>) -> Result<(), String> {
        let Some(checkpoint) = checkpoint else {
            return Ok(());
        };
        checkpoint.save(&Saved {
            tick: self.tick,
            camera_pitch: self.camera_pitch,
            world: WorldSnapshot::of(&self.world),
        })
    }

    /// Goes on from the checkpoint, if a sim of this run saved one.
    fn resume(&mut self, checkpoint: Option<&Checkpoint>) -> Result<(), String> {
        let Some(saved) = checkpoint.map(|c| c.load::<Saved>()).transpose()?.flatten() else {
            return Ok(());
        };
        let fail = |e: String| format!("{}: {e}", checkpoint.expect("loaded").path().display());
        saved.world.restore(&mut self.world).map_err(fail)?;
        if saved.tick == 0 || !saved.camera_pitch.is_finite() {
            return Err(fail("not a state of a running sim".into()));
        }
        self.tick = saved.tick;
        self.camera_pitch = saved.camera_pitch;
        tracing::info!(tick = self.tick, "resumed from the last sim's state");
        Ok(())
    }

    fn coverage(&self) -> Option<Coverage> {
        let (seen, total) = self.world.coverage_counts();
        (total > 0).then(|| Coverage {
            stamp: Stamp::new(self.tick, self.message().stamp.mission_time_ns, self.tick),
            seen_triangles: seen as u32,
            total_triangles: total as u32,
            fraction: seen as f64 / total as f64,
        })
    }
}

/// The world the arguments describe, checked before the bus is touched.
fn world(args: &Args) -> Result<World, String> {
    if !(args.mismatch > -0.9 && args.mismatch < 10.0) {
        return Err(format!(
            "--mismatch {}: must be between -0.9 and 10",
            args.mismatch
        ));
    }
    if !(args.disturbance.is_finite() && args.disturbance >= 0.0) {
        return Err(format!(
            "--disturbance {} N must not be negative",
            args.disturbance
        ));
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
            return Err("--tether-length needs --scene (the tether wraps around it)".into());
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
    let scene_error = |e: String| format!("--scene '{scene}': {e}");
    let source = MapSource::parse(&spec).map_err(scene_error)?;
    let map = obtain_from(&source, &spec, &options, None).map_err(scene_error)?;
    let surface = coverage_surface(&source, &options, Some(&map), 0.1).map_err(scene_error)?;
    let model = CoverageModel::new(&surface, args.camera, !args.no_occlusion)?;
    let tally = CoverageTally::new(&model);
    world.coverage = Some((model, tally));
    if let Some(length) = args.tether_length {
        shared_types::service::require_positive("--tether-length", length)?;
        let anchor = Vector3::from(args.anchor.unwrap_or(args.start));
        let params = TetherParams {
            clearance: 0.2,
            delta: 0.05,
        };
        world.tether = Some(PhysicalTether::new(anchor, length, params));
    }
    world.map = Some(map.grid);
    Ok(world)
}

fn main() -> ExitCode {
    run_main("react-sim", || {
        let args = Args::parse();
        if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 1.0) {
            return Err(format!("--dt {} must be in (0, 1] s", args.dt).into());
        }
        let clock = ClockMode::from_env()?;
        let mut sim = Sim {
            world: world(&args)?,
            tick: 1,
            camera_pitch: 0.0,
        };
        let bus = Bus::from_env("sim")?;
        let checkpoint = Checkpoint::if_supervised(bus.namespace(), bus.node_id());
        sim.resume(checkpoint.as_ref())?;
        let commands = bus.subscriber(&GRAPH_COMMAND)?;
        let wrenches = bus.subscriber(&CONTROL_WRENCH)?;
        let recorder = bus.subscriber(&GRAPH_RECORDER)?;
        let references = bus.subscriber(&PLANNER_REFERENCE)?;
        let states = bus.publisher(&ROV_STATE)?;
        let coverage = bus.publisher(&SIM_COVERAGE)?;
        let truth = bus.publisher(&SIM_TETHER_TRUTH)?;
        // After a step: the state, and what the camera and the physical tether did.
        let publish = |sim: &Sim| -> Result<(), shared_types::BusError> {
            states.send(&sim.message())?;
            if let Some(c) = sim.coverage() {
                coverage.send(&c)?;
            }
            if let Some(tether) = &sim.world.tether {
                truth.send_with(|path| {
                    path.stamp =
                        Stamp::new(sim.tick, sim.message().stamp.mission_time_ns, sim.tick);
                    tether.model.fill(path);
                })?;
            }
            Ok(())
        };
        let mut started = false;
        let mut latest_force = [0.0; 4];
        // The recorder's progress, once one announced itself; without one nobody waits.
        let mut recorded: Option<u64> = None;
        let mut pending_force: Option<[f64; 4]> = None;
        let mut rejected_wrenches = Rejections::on(CONTROL_WRENCH.name);
        let mut rejected_references = Rejections::on(PLANNER_REFERENCE.name);
        let mut event_loop = bus
            .event_loop()
            .wake_on(&commands)
            .wake_on(&wrenches)
            .wake_on(&recorder);
        if clock == ClockMode::Realtime {
            event_loop = event_loop.tick_every(Duration::from_secs_f64(args.dt));
        }
        bus.set_ready()?;
        event_loop.run(|wake| {
            if let Some(command) = commands.latest()? {
                match command.command {
                    GraphCommand::COMMAND_START if !started => {
                        started = true;
                        tracing::info!(clock = clock.as_str(), "mission clock started");
                        states.send(&sim.message())?;
                        wake.set_deadline(Instant::now() + RESEND_AFTER);
                    }
                    GraphCommand::COMMAND_STOP => return Ok(Flow::Stop),
                    _ => {}
                }
            }
            if !started {
                return Ok(Flow::Continue);
            }
            if let Some(progress) = recorder.latest()? {
                recorded = Some(progress.state_seq);
            }
            match clock {
                ClockMode::Lockstep => {
                    while let Some(reference) = references.receive()? {
                        if let Some(why) = reference.problem() {
                            rejected_references.reject(reference.stamp.seq, &why);
                        } else if reference.stamp.cause_seq == sim.tick {
                            sim.camera_pitch = reference.camera_pitch;
                        }
                    }
                    while let Some(wrench) = wrenches.receive()? {
                        if let Some(why) = wrench.problem() {
                            rejected_wrenches.reject(wrench.stamp.seq, &why);
                        } else if wrench.stamp.cause_seq == sim.tick {
                            pending_force = Some(wrench.force);
                        }
                    }
                    let recorder_keeps_up =
                        recorded.is_none_or(|seq| sim.tick < seq + RECORDER_LEAD);
                    let mut stepped = false;
                    if let Some(force) = pending_force.filter(|_| recorder_keeps_up) {
                        pending_force = None;
                        sim.advance(force);
                        sim.save(checkpoint.as_ref())?;
                        stepped = true;
                        publish(&sim)?;
                    }
                    if stepped || pending_force.is_some() {
                        wake.set_deadline(Instant::now() + RESEND_AFTER);
                    } else if wake.reason == WakeReason::Deadline {
                        tracing::warn!(
                            tick = sim.tick,
                            "no wrench for this tick; sending the state again"
                        );
                        states.send(&sim.message())?;
                        wake.set_deadline(Instant::now() + RESEND_AFTER);
                    }
                }
                ClockMode::Realtime => {
                    while let Some(wrench) = wrenches.receive()? {
                        match wrench.problem() {
                            Some(why) => rejected_wrenches.reject(wrench.stamp.seq, &why),
                            None => latest_force = wrench.force,
                        }
                    }
                    while let Some(reference) = references.receive()? {
                        match reference.problem() {
                            Some(why) => rejected_references.reject(reference.stamp.seq, &why),
                            None => sim.camera_pitch = reference.camera_pitch,
                        }
                    }
                    if wake.reason == WakeReason::Tick {
                        sim.advance(latest_force);
                        sim.save(checkpoint.as_ref())?;
                        publish(&sim)?;
                    }
                }
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}
