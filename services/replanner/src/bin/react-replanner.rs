//! `react-replanner`: turns the coverage plan, the vehicle state and the tether into the
//! controller's reference, one `planner/reference` per `tether/path`.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::Vector3;
use react_replanner::follower::Follower;
use shared_types::service::{require_positive, run_main};
use shared_types::topics::{
    MISSION_STATUS, MISSION_WAYPOINTS, PLANNER_REFERENCE, ROV_STATE, TETHER_PATH,
};
use shared_types::{Bus, Flow, MissionStatus, RovState, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes the reference on planner/reference")]
struct Args {
    /// Distance at which a waypoint counts as reached (m).
    #[arg(long, default_value_t = 0.15)]
    tolerance: f64,
}

fn main() -> ExitCode {
    run_main("react-replanner", || {
        let args = Args::parse();
        require_positive("--tolerance", args.tolerance)?;
        let bus = Bus::from_env("replanner")?;
        let plans = bus.subscriber(&MISSION_WAYPOINTS)?;
        let states = bus.subscriber(&ROV_STATE)?;
        let tethers = bus.subscriber(&TETHER_PATH)?;
        let references = bus.publisher(&PLANNER_REFERENCE)?;
        let status = bus.publisher(&MISSION_STATUS)?;

        let mut follower: Option<Follower> = None;
        let mut latest_state: Option<RovState> = None;
        let mut latest_tether = None;
        let mut answered = None;
        let mut seq = 0;
        let mut status_seq = 0;
        let mut last_phase = MissionStatus::PHASE_WAITING;
        bus.event_loop()
            .wake_on(&plans)
            .wake_on(&states)
            .wake_on(&tethers)
            .serve(&status)
            .run(|_| {
                if let Some(plan) = plans.receive()? {
                    let count = plan.count as usize;
                    if count > plan.waypoints.len() {
                        return Err(
                            format!("mission/waypoints: count {count} exceeds capacity").into()
                        );
                    }
                    follower = Some(Follower::new(
                        plan.waypoints[..count].to_vec(),
                        plan.home,
                        args.tolerance,
                    ));
                    tracing::info!(count, "received the coverage plan");
                    bus.set_ready()?;
                }
                while let Some(state) = states.receive()? {
                    latest_state = Some(*state.payload());
                }
                while let Some(tether) = tethers.receive()? {
                    latest_tether = Some(tether);
                }
                let Some(follower) = follower.as_mut() else {
                    return Ok(Flow::Continue);
                };
                // The reference answers the state the tether was computed from. The two
                // arrive from different processes in either order.
                let (Some(state), Some(tether)) = (latest_state, latest_tether.as_ref()) else {
                    return Ok(Flow::Continue);
                };
                if tether.stamp.cause_seq != state.stamp.seq || answered == Some(state.stamp.seq) {
                    return Ok(Flow::Continue);
                }
                answered = Some(state.stamp.seq);
                let started = Instant::now();
                let target = follower.step(Vector3::from(state.position), state.yaw);
                seq += 1;
                references.send_with(|r| {
                    r.stamp = Stamp::new(seq, state.stamp.mission_time_ns, state.stamp.seq);
                    r.position = target.position.into();
                    r.yaw = target.yaw;
                    r.mode = target.mode;
                    r.waypoint_index = target.waypoint_index as u32;
                    r.tether_length = tether.length;
                    r.planning_time_ns = started.elapsed().as_nanos() as u64;
                })?;
                let phase = follower.status_phase();
                if phase != last_phase {
                    last_phase = phase;
                    status_seq += 1;
                    status.send(&MissionStatus {
                        stamp: Stamp::new(status_seq, state.stamp.mission_time_ns, state.stamp.seq),
                        phase,
                        waypoint_index: target.waypoint_index as u32,
                        waypoint_count: follower.waypoint_count() as u32,
                        recovery_events: 0,
                    })?;
                    tracing::info!(phase, "mission phase changed");
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
