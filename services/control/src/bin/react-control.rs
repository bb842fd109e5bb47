//! `react-control`: for every `rov/state`, once the `planner/reference` that answers it has
//! arrived, publishes `control/wrench` with the state's sequence as `cause_seq`.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::{Vector3, Vector4};
use react_control::mpc::{Mpc, MpcConfig, approach};
use react_control::pd::{self, Gains};
use react_sim::dynamics::{Params, VehicleState};
use shared_types::service::run_main;
use shared_types::topics::{CONTROL_WRENCH, PLANNER_REFERENCE, ROV_STATE};
use shared_types::{Bus, ClockMode, Flow, PlannerReference, RovState, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes body-frame forces on control/wrench")]
struct Args {
    /// The controller: the MPC, or the simpler PD controller.
    #[arg(long, value_enum, default_value_t = Controller::Mpc)]
    controller: Controller,
    /// Cruise speed towards the planner's reference (m/s).
    #[arg(long, default_value_t = 0.5)]
    speed: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Controller {
    Mpc,
    Pd,
}

fn main() -> ExitCode {
    run_main("react-control", || {
        let args = Args::parse();
        shared_types::service::require_positive("--speed", args.speed)?;
        let clock = ClockMode::from_env()?;
        let bus = Bus::from_env("control")?;
        let states = bus.subscriber(&ROV_STATE)?;
        let references = bus.subscriber(&PLANNER_REFERENCE)?;
        let wrenches = bus.publisher(&CONTROL_WRENCH)?;
        let params = Params::BLUEROV2;
        let gains = Gains::default();
        let mut mpc = Mpc::new(params, MpcConfig::default())?;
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
                let target = Vector3::from(r.position);
                let (force, status) = match args.controller {
                    Controller::Pd => (pd::command(&params, &gains, &vehicle, target, r.yaw), 0),
                    Controller::Mpc => {
                        let reference =
                            approach(vehicle.position(), target, r.yaw, args.speed, mpc.config());
                        let command = mpc.solve(&vehicle, &reference);
                        if command.status != react_control::mpc::Status::Solved {
                            tracing::warn!(
                                seq = s.stamp.seq,
                                failures = mpc.failures,
                                "MPC failed: holding position"
                            );
                        }
                        (command.force, command.status.code())
                    }
                };
                seq += 1;
                answered = s.stamp.seq;
                wrenches.send(&shared_types::Wrench {
                    stamp: Stamp::new(seq, s.stamp.mission_time_ns, s.stamp.seq),
                    force,
                    solve_time_ns: started.elapsed().as_nanos() as u64,
                    status,
                    ..shared_types::Wrench::zeroed()
                })?;
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
