//! `react-replanner`: turns the coverage plan, the vehicle state, the tether and the map into
//! the controller's reference, one `planner/reference` per `tether/path`; publishes recovery
//! paths and the mission's progress. Its state (mode, waypoint index, path followed) is saved
//! to the run's checkpoint whenever it changes, and a restarted replanner goes on from it.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::Vector3;
use react_replanner::planner::{Planner, PlannerState};
use react_replanner::settings::PlannerArgs;
use react_replanner::stuck::StuckWatch;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::TautTether;
use shared_types::checkpoint::Checkpoint;
use shared_types::service::{LastAnswer, Rejections, run_main};
use shared_types::topics::{
    MISSION_STATUS, MISSION_WAYPOINTS, PLANNER_RECOVERY_PATH, PLANNER_REFERENCE, ROV_STATE,
    TETHER_PATH,
};
use shared_types::{
    Bus, Flow, MAX_RECOVERY_POINTS, MissionStatus, PlannerReference, RovState, Stamp, Valid,
};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes the reference on planner/reference")]
struct Args {
    #[command(flatten)]
    planner: PlannerArgs,
}

fn main() -> ExitCode {
    run_main("react-replanner", || {
        let args = Args::parse().planner;
        let config = args.config(shared_types::namespace::seed_from_env())?;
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
        let mut last = LastAnswer::<PlannerReference>::default();
        let (mut seq, mut status_seq, mut recovery_seq) = (0, 0, 0);
        let mut last_phase = MissionStatus::PHASE_WAITING;
        let mut rejected_states = Rejections::on(ROV_STATE.name);
        let mut rejected_tethers = Rejections::on(TETHER_PATH.name);
        let mut rejected_plans = Rejections::on(MISSION_WAYPOINTS.name);
        let mut plan_digest = 0;
        let mut ready = false;
        let checkpoint = Checkpoint::if_supervised(bus.namespace(), bus.node_id());
        // The baseline's track grows while its progress may not, and a restarted baseline
        // must go home the whole way it came: appended to a log of its own.
        let track_log = checkpoint.as_ref().map(|c| c.point_log("track"));
        let mut saved_progress = None;
        let mut logged_track = 0;
        let mut stuck_watch = StuckWatch::new(args.stuck_after);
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
                let plan = plans.receive()?;
                if let Some(plan) = &plan
                    && let Some(why) = plan.problem()
                {
                    rejected_plans.reject(plan.stamp.seq, &why);
                } else if let Some(plan) = plan
                    && (planner.is_none() || plan.digest() != plan_digest)
                {
                    let count = plan.count as usize;
                    let mut fresh =
                        Planner::new(config, plan.waypoints[..count].to_vec(), plan.home);
                    plan_digest = plan.digest();
                    tracing::info!(count, digest = plan_digest, mode = ?args.mode, "received the coverage plan");
                    let saved = match &checkpoint {
                        Some(checkpoint) => checkpoint.load::<PlannerState>()?,
                        None => None,
                    };
                    match saved {
                        Some(mut saved) if saved.plan_digest == plan_digest => {
                            if let Some(log) = &track_log {
                                saved.track = log.load()?.into_iter().map(Vector3::from).collect();
                            }
                            fresh.resume(saved).map_err(|e| format!("the saved state: {e}"))?;
                            tracing::info!(
                                waypoint = fresh.waypoint_index(),
                                mode = fresh.mode().name(),
                                "resumed from the last replanner's state"
                            );
                        }
                        Some(_) => {
                            tracing::warn!("the saved state is of another plan: starting afresh");
                            track_log.as_ref().map_or(Ok(()), |log| log.clear())?;
                        }
                        None => track_log.as_ref().map_or(Ok(()), |log| log.clear())?,
                    }
                    saved_progress = Some(fresh.progress());
                    logged_track = fresh.track().len();
                    planner = Some(fresh);
                }
                if !ready && map.is_some() && planner.is_some() {
                    ready = true;
                    bus.set_ready()?;
                }
                let mut sent_again = false;
                while let Some(state) = states.receive()? {
                    if let Some(why) = state.problem() {
                        rejected_states.reject(state.stamp.seq, &why);
                    } else {
                        sent_again = last.to(state.stamp.seq).is_some();
                        latest_state = Some(*state.payload());
                    }
                }
                // Answered already; the same state again means the controller missed it.
                if sent_again
                    && let Some(reference) = latest_state.and_then(|s| last.to(s.stamp.seq))
                {
                    references.send(&reference)?;
                }
                while let Some(tether) = tethers.receive()? {
                    match tether.problem() {
                        Some(why) => rejected_tethers.reject(tether.stamp.seq, &why),
                        None => latest_tether = Some(tether),
                    }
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
                let params = args.tether_params(view.header().voxel_size);
                let Some(tether) = TautTether::from_message(message, params) else {
                    return Ok(Flow::Continue);
                };
                let field = SdfRef::new(view.header(), view.values())?;
                let started = Instant::now();
                let step = planner.step(&field, &tether, Vector3::from(state.position), state.yaw);
                let planning_time_ns = started.elapsed().as_nanos() as u64;
                // Saved before the reference goes out: a replanner killed after sending it
                // comes back past what it sent.
                if let Some(log) = &track_log
                    && planner.track().len() > logged_track
                {
                    let new: Vec<[f64; 3]> =
                        planner.track()[logged_track..].iter().map(|p| (*p).into()).collect();
                    log.append(&new)?;
                    logged_track = planner.track().len();
                }
                if let Some(checkpoint) = &checkpoint
                    && saved_progress != Some(planner.progress())
                {
                    checkpoint.save(&planner.state_without_track(plan_digest))?;
                    saved_progress = Some(planner.progress());
                }
                seq += 1;
                let reference = PlannerReference {
                    stamp: Stamp::new(seq, state.stamp.mission_time_ns, state.stamp.seq),
                    position: step.position.into(),
                    yaw: step.yaw,
                    camera_pitch: step.camera_pitch,
                    mode: step.mode,
                    waypoint_index: step.waypoint_index as u32,
                    tether_length: message.length,
                    planning_time_ns,
                    recovery_events: planner.recovery_events(),
                    ..PlannerReference::zeroed()
                };
                last.record(state.stamp.seq, reference);
                references.send(&reference)?;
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
                let time = state.stamp.mission_time_ns as f64 * 1e-9;
                let distance = (step.position - Vector3::from(state.position)).norm();
                // Once given up, the mission stays failed.
                let stuck = last_phase == MissionStatus::PHASE_FAILED
                    || (args.stuck_after > 0.0
                        && stuck_watch.observe(time, planner.progress(), distance));
                let phase = if stuck {
                    if last_phase != MissionStatus::PHASE_FAILED {
                        tracing::error!(
                            waypoint = step.waypoint_index,
                            seconds = args.stuck_after,
                            "stuck: no progress towards the target: the mission failed"
                        );
                    }
                    MissionStatus::PHASE_FAILED
                } else {
                    planner.status_phase()
                };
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
