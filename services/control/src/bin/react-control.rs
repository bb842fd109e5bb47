//! `react-control`: for every `rov/state`, once the `planner/reference` that answers it has
//! arrived, publishes `control/wrench` with the state's sequence as `cause_seq`.
//!
//! Supervised, it saves the MPC's warm start and its last wrench to the run's checkpoint
//! before each wrench goes out; a restarted controller linearises where its predecessor
//! would have, and answers a state its predecessor answered with the same wrench.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use nalgebra::{Vector3, Vector4};
use react_control::mpc::{Mpc, MpcConfig, approach};
use react_control::pd::{self, Gains};
use react_vehicle::{Params, VehicleState};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Checkpoint;
use shared_types::service::{LastAnswer, Rejections, run_main};
use shared_types::topics::{CONTROL_WRENCH, PLANNER_REFERENCE, ROV_STATE};
use shared_types::{
    Bus, ClockMode, Flow, PlainBytes, PlannerReference, RovState, Stamp, Valid, Wrench,
};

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

/// What the checkpoint holds.
#[derive(Serialize, Deserialize)]
struct Saved {
    seq: u64,
    /// The state answered last, and the wrench's bytes as they went out.
    answered: u64,
    wrench: Vec<u8>,
    warm_start: Vec<[f64; 4]>,
    failures: u64,
}

/// Goes on from the checkpoint, if a controller of this run saved one.
fn resume(
    checkpoint: &Checkpoint,
    mpc: &mut Mpc,
    last: &mut LastAnswer<Wrench>,
) -> Result<u64, String> {
    let Some(saved) = checkpoint.load::<Saved>()? else {
        return Ok(0);
    };
    let fail = |what: &str| format!("{}: {what}", checkpoint.path().display());
    let wrench = Wrench::from_bytes(&saved.wrench).ok_or_else(|| fail("not a wrench"))?;
    let finite = saved.warm_start.iter().flatten().all(|v| v.is_finite());
    if !finite || saved.warm_start.len() > mpc.config().horizon {
        return Err(fail(
            "the warm start is not finite or longer than the horizon",
        ));
    }
    mpc.set_warm_start(saved.warm_start);
    mpc.failures = saved.failures;
    last.record(saved.answered, wrench);
    tracing::info!(
        answered = saved.answered,
        "resumed from the last controller's state"
    );
    Ok(saved.seq)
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
        let mut last = LastAnswer::<Wrench>::default();
        let mut rejected_states = Rejections::on(ROV_STATE.name);
        let mut rejected_references = Rejections::on(PLANNER_REFERENCE.name);
        let checkpoint = Checkpoint::if_supervised(bus.namespace(), bus.node_id());
        let mut seq = match &checkpoint {
            Some(checkpoint) => resume(checkpoint, &mut mpc, &mut last)?,
            None => 0,
        };
        bus.set_ready()?;
        bus.event_loop()
            .wake_on(&states)
            .wake_on(&references)
            .run(|_| {
                let mut fresh_state = None;
                while let Some(s) = states.receive()? {
                    match s.problem() {
                        Some(why) => rejected_states.reject(s.stamp.seq, &why),
                        None => fresh_state = Some(*s.payload()),
                    }
                }
                if fresh_state.is_some() {
                    state = fresh_state;
                }
                while let Some(r) = references.receive()? {
                    match r.problem() {
                        Some(why) => rejected_references.reject(r.stamp.seq, &why),
                        None => reference = Some(*r.payload()),
                    }
                }
                let Some(s) = state else {
                    return Ok(Flow::Continue);
                };
                if let Some(wrench) = last.to(s.stamp.seq) {
                    // Answered already; the same state again means the sim missed it.
                    if fresh_state.is_some() {
                        wrenches.send(&wrench)?;
                    }
                    return Ok(Flow::Continue);
                }
                let Some(r) = reference else {
                    return Ok(Flow::Continue);
                };
                // In lockstep the command must answer this very state; in realtime the
                // newest reference is good enough.
                let matched = r.stamp.cause_seq == s.stamp.seq || clock == ClockMode::Realtime;
                if !matched {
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
                let wrench = Wrench {
                    stamp: Stamp::new(seq, s.stamp.mission_time_ns, s.stamp.seq),
                    force,
                    solve_time_ns: started.elapsed().as_nanos() as u64,
                    status,
                    ..Wrench::zeroed()
                };
                // Saved before it goes out: a controller killed after sending it comes back
                // knowing it did.
                if let Some(checkpoint) = &checkpoint {
                    checkpoint.save(&Saved {
                        seq,
                        answered: s.stamp.seq,
                        wrench: wrench.as_bytes().to_vec(),
                        warm_start: mpc.warm_start().to_vec(),
                        failures: mpc.failures,
                    })?;
                }
                last.record(s.stamp.seq, wrench);
                wrenches.send(&wrench)?;
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
