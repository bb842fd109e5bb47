//! `react-replanner`: turns the coverage plan, the vehicle state, the tether and the map into
//! the controller's reference, one `planner/reference` per `tether/path`; publishes recovery
//! paths and the mission's progress.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::Vector3;
use react_mapping::sdf::SdfRef;
use react_replanner::planner::{Planner, PlannerConfig, PlannerKind};
use react_replanner::refine::RefineParams;
use react_tether::taut::{TautTether, TetherParams};
use shared_types::service::{require_positive, run_main};
use shared_types::topics::{
    MISSION_STATUS, MISSION_WAYPOINTS, PLANNER_RECOVERY_PATH, PLANNER_REFERENCE, ROV_STATE,
    TETHER_PATH,
};
use shared_types::{Bus, Flow, MAX_RECOVERY_POINTS, MissionStatus, RovState, Stamp, TetherPath};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes the reference on planner/reference")]
struct Args {
    /// `react` (entanglement-aware) or `baseline` (the conventional CPP, ignoring the tether).
    #[arg(long, value_enum, default_value_t = PlannerKind::React)]
    mode: PlannerKind,
    /// Tether length limit L_max (m).
    #[arg(long, default_value_t = 10.0)]
    lmax: f64,
    /// Clearance of the vehicle's paths (m). Keep it above the tether's: a vehicle that
    /// retraces its tether on the tether's own clearance surface cannot unwind it.
    #[arg(long, default_value_t = 0.3)]
    clearance: f64,
    /// Clearance the tether model keeps (as `react-tether --clearance`) (m).
    #[arg(long, default_value_t = 0.2)]
    tether_clearance: f64,
    /// Distance at which a waypoint counts as reached (m).
    #[arg(long, default_value_t = 0.15)]
    tolerance: f64,
    /// Follow Algorithm 3's raw recovery paths, without the refinement (offset,
    /// perturbation, smoothing).
    #[arg(long)]
    no_refine: bool,
}

/// The tether of a `tether/path` message as the model's vertices: anchor, bends, vehicle.
fn tether_of(message: &TetherPath, params: TetherParams) -> Option<TautTether> {
    let count = (message.node_count as usize).min(message.nodes.len());
    if count < 2 {
        return None;
    }
    let node = |i: usize| {
        let [x, y, z] = message.nodes[i];
        Vector3::new(x as f64, y as f64, z as f64)
    };
    let mut vertices = vec![node(0)];
    let contacts = (message.contact_count as usize).min(message.contacts.len());
    vertices.extend(
        message.contacts[..contacts]
            .iter()
            .map(|&c| c as usize)
            .filter(|&c| c > 0 && c < count - 1)
            .map(node),
    );
    vertices.push(node(count - 1));
    TautTether::from_vertices(vertices, params)
}

fn main() -> ExitCode {
    run_main("react-replanner", || {
        let args = Args::parse();
        require_positive("--lmax", args.lmax)?;
        require_positive("--clearance", args.clearance)?;
        require_positive("--tether-clearance", args.tether_clearance)?;
        require_positive("--tolerance", args.tolerance)?;
        let config = PlannerConfig {
            kind: args.mode,
            l_max: args.lmax,
            clearance: args.clearance,
            tolerance: args.tolerance,
            refine: (!args.no_refine).then(|| RefineParams {
                seed: shared_types::namespace::seed_from_env(),
                ..RefineParams::default()
            }),
        };
        let bus = Bus::from_env("replanner")?;
        let maps = bus.map_subscriber()?;
        let plans = bus.subscriber(&MISSION_WAYPOINTS)?;
        let states = bus.subscriber(&ROV_STATE)?;
        let tethers = bus.subscriber(&TETHER_PATH)?;
        let references = bus.publisher(&PLANNER_REFERENCE)?;
        let recovery_paths = bus.publisher(&PLANNER_RECOVERY_PATH)?;
        let status = bus.publisher(&MISSION_STATUS)?;

        let mut map = None;
        let mut planner: Option<Planner> = None;
        let mut latest_state: Option<RovState> = None;
        let mut latest_tether = None;
        let mut answered = None;
        let (mut seq, mut status_seq, mut recovery_seq) = (0, 0, 0);
        let mut last_phase = MissionStatus::PHASE_WAITING;
        let mut rejected_states = 0u64;
        let mut plan_digest = 0;
        let mut ready = false;
        bus.event_loop()
            .wake_on(&maps)
            .wake_on(&plans)
            .wake_on(&states)
            .wake_on(&tethers)
            .serve(&status)
            .serve(&recovery_paths)
            .run(|_| {
                if let Some(view) = maps.receive()? {
                    SdfRef::new(view.header(), view.values())?;
                    map = Some(view);
                }
                if let Some(plan) = plans.receive()? {
                    let count = plan.count as usize;
                    if count > plan.waypoints.len() {
                        return Err(format!(
                            "mission/waypoints: count {count} exceeds the capacity"
                        )
                        .into());
                    }
                    planner = Some(Planner::new(
                        config,
                        plan.waypoints[..count].to_vec(),
                        plan.home,
                    ));
                    plan_digest = plan.digest();
                    tracing::info!(count, digest = plan_digest, mode = ?args.mode, "received the coverage plan");
                }
                if !ready && map.is_some() && planner.is_some() {
                    ready = true;
                    bus.set_ready()?;
                }
                while let Some(state) = states.receive()? {
                    let finite = state
                        .position
                        .iter()
                        .chain([&state.yaw])
                        .all(|v| v.is_finite());
                    if finite {
                        latest_state = Some(*state.payload());
                    } else {
                        rejected_states += 1;
                        tracing::warn!(
                            seq = state.stamp.seq,
                            rejected = rejected_states,
                            "rov/state with a non-finite value: rejected"
                        );
                    }
                }
                while let Some(tether) = tethers.receive()? {
                    latest_tether = Some(tether);
                }
                let (Some(view), Some(planner)) = (map.as_ref(), planner.as_mut()) else {
                    return Ok(Flow::Continue);
                };
                // The reference answers the state the tether was computed from. The two
                // arrive from different processes in either order.
                let (Some(state), Some(message)) = (latest_state, latest_tether.as_ref()) else {
                    return Ok(Flow::Continue);
                };
                if message.stamp.cause_seq != state.stamp.seq || answered == Some(state.stamp.seq) {
                    return Ok(Flow::Continue);
                }
                answered = Some(state.stamp.seq);
                let params = TetherParams {
                    clearance: args.tether_clearance,
                    delta: view.header().voxel_size,
                };
                let Some(tether) = tether_of(message, params) else {
                    return Ok(Flow::Continue);
                };
                let field = SdfRef::new(view.header(), view.values())?;
                let started = Instant::now();
                let step = planner.step(&field, &tether, Vector3::from(state.position), state.yaw);
                let planning_time_ns = started.elapsed().as_nanos() as u64;
                seq += 1;
                references.send_with(|r| {
                    r.stamp = Stamp::new(seq, state.stamp.mission_time_ns, state.stamp.seq);
                    r.position = step.position.into();
                    r.yaw = step.yaw;
                    r.camera_pitch = step.camera_pitch;
                    r.mode = step.mode;
                    r.waypoint_index = step.waypoint_index as u32;
                    r.tether_length = message.length;
                    r.planning_time_ns = planning_time_ns;
                    r.recovery_events = planner.recovery_events();
                })?;
                if let Some(recovery) = &step.recovery {
                    recovery_seq += 1;
                    tracing::info!(
                        pivot = ?recovery.pivot,
                        soft_limit = recovery.soft_limit,
                        pivots_tried = recovery.evaluated,
                        vertices = tether.vertices().len(),
                        predicted = recovery.predicted_length,
                        tether = message.length,
                        ms = planning_time_ns as f64 * 1e-6,
                        "recovery"
                    );
                    recovery_paths.send_with(|p| {
                        p.stamp =
                            Stamp::new(recovery_seq, state.stamp.mission_time_ns, state.stamp.seq);
                        let count = recovery.path.len().min(MAX_RECOVERY_POINTS);
                        for (slot, q) in p.points.iter_mut().zip(&recovery.path[..count]) {
                            *slot = [q.x as f32, q.y as f32, q.z as f32];
                        }
                        p.count = count as u32;
                        p.pivot_index = recovery.pivot.map_or(u32::MAX, |i| i as u32);
                        p.predicted_length = recovery.predicted_length;
                    })?;
                }
                let phase = planner.status_phase();
                if phase != last_phase {
                    last_phase = phase;
                    status_seq += 1;
                    status.send(&MissionStatus {
                        stamp: Stamp::new(status_seq, state.stamp.mission_time_ns, state.stamp.seq),
                        phase,
                        waypoint_index: step.waypoint_index as u32,
                        waypoint_count: planner.waypoint_count() as u32,
                        recovery_events: planner.recovery_events(),
                        plan_digest,
                    })?;
                    tracing::info!(phase, "mission phase changed");
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
