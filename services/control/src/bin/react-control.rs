//! `react-control`: for every `rov/state`, once the `planner/reference` that answers it has
//! arrived, publishes `control/wrench` with the state's sequence as `cause_seq`.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::{Vector3, Vector4};
use react_control::pd::{self, Gains};
use react_sim::dynamics::{Params, VehicleState};
use shared_types::service::run_main;
use shared_types::topics::{CONTROL_WRENCH, PLANNER_REFERENCE, ROV_STATE};
use shared_types::{Bus, ClockMode, Flow, PlannerReference, RovState, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes body-frame forces on control/wrench")]
struct Args {}

fn main() -> ExitCode {
    run_main("react-control", || {
        Args::parse();
        let clock = ClockMode::from_env()?;
        let bus = Bus::from_env("control")?;
        let states = bus.subscriber(&ROV_STATE)?;
        let references = bus.subscriber(&PLANNER_REFERENCE)?;
        let wrenches = bus.publisher(&CONTROL_WRENCH)?;
        let params = Params::BLUEROV2;
        let gains = Gains::default();
        let mut state: Option<RovState> = None;
        let mut reference: Option<PlannerReference> = None;
        let mut answered = 0;
        let mut seq = 0;
        bus.set_ready()?;
        bus.event_loop()
            .wake_on(&states)
            .wake_on(&references)
            .run(|_| {
                if let Some(s) = states.latest()? {
                    state = Some(s);
                }
                if let Some(r) = references.latest()? {
                    reference = Some(r);
                }
                let (Some(s), Some(r)) = (state, reference) else {
                    return Ok(Flow::Continue);
                };
                // In lockstep the command must answer this very state; in realtime the
                // newest reference is good enough.
                let matched = r.stamp.cause_seq == s.stamp.seq || clock == ClockMode::Realtime;
                if !matched || answered == s.stamp.seq {
                    return Ok(Flow::Continue);
                }
                let started = Instant::now();
                let vehicle = VehicleState {
                    eta: Vector4::new(s.position[0], s.position[1], s.position[2], s.yaw),
                    nu: Vector4::new(s.velocity[0], s.velocity[1], s.velocity[2], s.yaw_rate),
                };
                let force =
                    pd::command(&params, &gains, &vehicle, Vector3::from(r.position), r.yaw);
                seq += 1;
                answered = s.stamp.seq;
                wrenches.send(&shared_types::Wrench {
                    stamp: Stamp::new(seq, s.stamp.mission_time_ns, s.stamp.seq),
                    force,
                    solve_time_ns: started.elapsed().as_nanos() as u64,
                    ..shared_types::Wrench::zeroed()
                })?;
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
