//! The controller as a node: the newest state and reference in, one wrench out for each
//! state, the same wrench again for a state it already answered.
//!
//! Supervised, it saves the MPC's warm start and its last wrench before each wrench goes
//! out; a restarted controller linearises where its predecessor would have, and answers a
//! state its predecessor answered with the same wrench.

use std::time::Instant;

use nalgebra::{Vector3, Vector4};
use react_sdf::sdf::DistanceField;
use react_vehicle::{Params, VehicleState};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Durable;
use shared_types::service::{LastAnswer, require_positive};
use shared_types::{
    ClockMode, GraphEvent, PlainBytes, PlannerReference, RovState, Stamp, TetherPath, Wrench,
    encode_node_id,
};

use crate::Error;
use crate::failsafe::{Failsafe, FailsafeConfig, FailsafeState, Step};
use crate::mpc::{Mpc, MpcConfig, Status, approach};
use crate::pd::{self, Gains};

#[derive(clap::Parser, Debug)]
#[command(version, about = "Publishes body-frame forces on control/wrench")]
pub struct Args {
    /// The controller: the MPC, or the simpler PD controller.
    #[arg(long, value_enum, default_value_t = Controller::Mpc)]
    pub controller: Controller,
    /// Cruise speed towards the planner's reference (m/s).
    #[arg(long, default_value_t = 0.5)]
    pub speed: f64,
    /// Hold station once `planner/reference` is older than this (ms of mission time), as
    /// when the link to the topside is down.
    #[arg(long, default_value_t = 500)]
    pub hold_after_ms: u64,
    /// Go home along the last tether once `planner/reference` is older than this (s).
    #[arg(long, default_value_t = 30.0)]
    pub home_after_s: f64,
    /// How far outside the tether's bends the way home passes (m): at least the vehicle's
    /// clearance less the tether's.
    #[arg(long, default_value_t = 0.2)]
    pub home_offset: f64,
    /// With the map: the clearance the way home keeps from every surface (m).
    #[arg(long, default_value_t = 0.35)]
    pub home_clearance: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Controller {
    Mpc,
    Pd,
}

/// What the node has to say after its inputs changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// Nothing: no state yet, or no reference for it.
    Wait,
    /// The wrench it already sent for this state: the sim sent the state again.
    Again(Wrench),
    /// A new wrench, for a state not answered yet. Save the node before it goes out.
    New(Wrench),
}

pub struct ControlNode {
    controller: Controller,
    speed: f64,
    clock: ClockMode,
    params: Params,
    gains: Gains,
    mpc: Mpc,
    state: Option<RovState>,
    fresh_state: bool,
    reference: Option<PlannerReference>,
    last: LastAnswer<Wrench>,
    seq: u64,
    failsafe: Failsafe,
    home_clearance: f64,
    /// Steps not yet published, with the state (sequence, mission time) they came at.
    failsafe_steps: Vec<(Step, u64, u64)>,
    /// Events published: their sequence numbers, which the recorder checks for gaps.
    events_sent: u64,
}

/// What the checkpoint holds.
#[derive(Serialize, Deserialize)]
pub struct Saved {
    seq: u64,
    /// The state answered last, and the wrench's bytes as they went out.
    answered: u64,
    wrench: Vec<u8>,
    warm_start: Vec<[f64; 4]>,
    failures: u64,
    failsafe: FailsafeState,
}

impl ControlNode {
    pub fn new(args: &Args, clock: ClockMode) -> Result<ControlNode, Error> {
        require_positive("--speed", args.speed)?;
        require_positive("--hold-after-ms", args.hold_after_ms as f64)?;
        require_positive("--home-after-s", args.home_after_s)?;
        require_positive("--home-clearance", args.home_clearance)?;
        if !(args.home_offset >= 0.0 && args.home_offset.is_finite()) {
            return Err(Error::NegativeOffset {
                value: args.home_offset,
            });
        }
        let hold_after_ns = args.hold_after_ms.saturating_mul(1_000_000);
        let home_after_ns = (args.home_after_s * 1e9) as u64;
        if home_after_ns <= hold_after_ns {
            return Err(Error::HomeBeforeHold);
        }
        let failsafe = Failsafe::new(FailsafeConfig {
            hold_after_ns,
            home_after_ns,
            home_offset: args.home_offset,
            ..FailsafeConfig::default()
        });
        let params = Params::BLUEROV2;
        Ok(ControlNode {
            controller: args.controller,
            speed: args.speed,
            clock,
            params,
            gains: Gains::default(),
            mpc: Mpc::new(params, MpcConfig::default())?,
            state: None,
            fresh_state: false,
            reference: None,
            last: LastAnswer::default(),
            seq: 0,
            failsafe,
            home_clearance: args.home_clearance,
            failsafe_steps: Vec::new(),
            events_sent: 0,
        })
    }

    /// A new vehicle state: the failsafe escalates if the reference has gone stale.
    pub fn on_state(&mut self, state: &RovState) {
        self.state = Some(*state);
        self.fresh_state = true;
        let step = self
            .failsafe
            .on_state(state.stamp.mission_time_ns, state.position, state.yaw);
        self.note(step);
    }

    /// A reference from the planner: the vehicle follows it again if it was on its own.
    pub fn on_reference(&mut self, reference: &PlannerReference) {
        self.reference = Some(*reference);
        let step = self.failsafe.on_reference(reference.stamp.mission_time_ns);
        self.note(step);
    }

    /// The map, where the vehicle has one: a way home is kept clear of its surfaces.
    pub fn on_map(&mut self, field: &impl DistanceField) {
        self.failsafe.clear_way_home(field, self.home_clearance);
    }

    fn note(&mut self, step: Option<Step>) {
        let Some(step) = step else { return };
        let (seq, mission_time_ns) = self
            .state
            .map_or((0, 0), |s| (s.stamp.seq, s.stamp.mission_time_ns));
        match step {
            Step::Hold => tracing::warn!(seq, "planner/reference is stale: holding station"),
            Step::Home => tracing::warn!(
                seq,
                "planner/reference is stale for long: going home along the last tether"
            ),
            Step::Resume => tracing::info!(seq, "planner/reference is back: following the planner"),
        }
        self.failsafe_steps.push((step, seq, mission_time_ns));
    }

    /// The failsafe's steps since the last call, as `graph/events` from node `node_id`.
    pub fn failsafe_events(&mut self, node_id: &str) -> Vec<GraphEvent> {
        self.failsafe_steps
            .drain(..)
            .map(|(step, seq, mission_time_ns)| GraphEvent {
                stamp: Stamp::new(
                    {
                        self.events_sent += 1;
                        self.events_sent
                    },
                    mission_time_ns,
                    seq,
                ),
                node_id: encode_node_id(node_id),
                kind: match step {
                    Step::Hold => GraphEvent::KIND_FAILSAFE_HOLD,
                    Step::Home => GraphEvent::KIND_FAILSAFE_HOME,
                    Step::Resume => GraphEvent::KIND_FAILSAFE_RESUMED,
                },
                pid: std::process::id(),
                ..GraphEvent::zeroed()
            })
            .collect()
    }

    /// The topside's tether: the vehicle's way home if the link is lost for long. Only its
    /// bends around obstacles are kept, with its two ends: the nodes between them lie on
    /// straight spans, some of them closer to an obstacle than the vehicle may go.
    pub fn on_tether(&mut self, tether: &TetherPath) {
        let count = (tether.node_count as usize).min(tether.nodes.len());
        let contacts = (tether.contact_count as usize).min(tether.contacts.len());
        let Some(last) = count.checked_sub(1) else {
            return;
        };
        let bends = tether.contacts[..contacts]
            .iter()
            .map(|&k| k as usize)
            .filter(|&k| k > 0 && k < last);
        let kept = std::iter::once(0).chain(bends).chain(std::iter::once(last));
        let node = |k: usize| tether.nodes[k].map(f64::from);
        self.failsafe.on_tether(kept.map(node));
    }

    /// The wrench for the newest state, once the reference that answers it has come.
    pub fn answer(&mut self) -> Answer {
        let fresh_state = std::mem::take(&mut self.fresh_state);
        let Some(s) = self.state else {
            return Answer::Wait;
        };
        if let Some(wrench) = self.last.to(s.stamp.seq) {
            // Answered already; the same state again means the sim missed it.
            return if fresh_state {
                Answer::Again(wrench)
            } else {
                Answer::Wait
            };
        }
        // On its own the vehicle needs no reference: a controller restarted while the link
        // is down has none.
        let engaged = self.failsafe.engaged();
        if self.reference.is_none() && !engaged {
            return Answer::Wait;
        }
        // In lockstep the command must answer this very state; in realtime the newest
        // reference is good enough.
        if let Some(r) = self.reference
            && !engaged
            && r.stamp.cause_seq != s.stamp.seq
            && self.clock != ClockMode::Realtime
        {
            return Answer::Wait;
        }
        let started = Instant::now();
        let reference = self.reference;
        let (force, status) = self.command(&s, reference.as_ref());
        self.seq += 1;
        let wrench = Wrench {
            stamp: Stamp::new(self.seq, s.stamp.mission_time_ns, s.stamp.seq),
            force,
            solve_time_ns: started.elapsed().as_nanos() as u64,
            status,
            ..Wrench::zeroed()
        };
        self.last.record(s.stamp.seq, wrench);
        Answer::New(wrench)
    }

    /// The force towards reference `r` from state `s`, and the solver's status code.
    fn command(&mut self, s: &RovState, r: Option<&PlannerReference>) -> ([f64; 4], u32) {
        let vehicle = VehicleState {
            eta: Vector4::new(s.position[0], s.position[1], s.position[2], s.yaw),
            nu: Vector4::new(s.velocity[0], s.velocity[1], s.velocity[2], s.yaw_rate),
        };
        let (target, yaw) = self
            .failsafe
            .target(s.position)
            .or(r.map(|r| (r.position, r.yaw)))
            .unwrap_or((s.position, s.yaw));
        let target = Vector3::from(target);
        match self.controller {
            Controller::Pd => (
                pd::command(&self.params, &self.gains, &vehicle, target, yaw),
                0,
            ),
            Controller::Mpc => {
                let reference = approach(
                    vehicle.position(),
                    target,
                    yaw,
                    self.speed,
                    self.mpc.config(),
                );
                let command = self.mpc.solve(&vehicle, &reference);
                if command.status != Status::Solved {
                    tracing::warn!(
                        seq = s.stamp.seq,
                        failures = self.mpc.failures,
                        "MPC failed: holding position"
                    );
                }
                (command.force, command.status.code())
            }
        }
    }
}

impl Durable for ControlNode {
    type Saved = Saved;
    type Error = Error;

    fn saved(&self) -> Saved {
        let (answered, wrench) = self.last.last().unwrap_or((0, Wrench::zeroed()));
        Saved {
            seq: self.seq,
            answered,
            wrench: wrench.as_bytes().to_vec(),
            warm_start: self.mpc.warm_start().to_vec(),
            failures: self.mpc.failures,
            failsafe: self.failsafe.state(),
        }
    }

    fn restore(&mut self, saved: Saved) -> Result<(), Error> {
        let wrench = Wrench::from_bytes(&saved.wrench).ok_or(Error::NotAWrench)?;
        let finite = saved.warm_start.iter().flatten().all(|v| v.is_finite());
        if !finite || saved.warm_start.len() > self.mpc.config().horizon {
            return Err(Error::BadWarmStart);
        }
        if !saved.failsafe.is_valid() {
            return Err(Error::BadFailsafe);
        }
        self.failsafe.restore(saved.failsafe);
        self.mpc.set_warm_start(saved.warm_start);
        self.mpc.failures = saved.failures;
        self.last.record(saved.answered, wrench);
        self.seq = saved.seq;
        tracing::info!(
            answered = saved.answered,
            "resumed from the last controller's state"
        );
        Ok(())
    }
}
