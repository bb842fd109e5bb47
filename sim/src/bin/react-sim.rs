//! `react-sim`: the simulated vehicle. Publishes `rov/state` and steps on `control/wrench`.
//!
//! lockstep: state k goes out, and the sim steps when the wrench with `cause_seq` k arrives;
//! if none arrives within the resend interval (a downstream node restarting), state k is sent
//! again. realtime: the sim steps every `dt` of wall time with the newest wrench.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use nalgebra::Vector3;
use react_sim::dynamics::{self, Params, VehicleState};
use shared_types::service::{parse_vec3, run_main};
use shared_types::topics::{CONTROL_WRENCH, GRAPH_COMMAND, GRAPH_RECORDER, ROV_STATE};
use shared_types::{Bus, ClockMode, Flow, GraphCommand, RovState, Stamp, WakeReason};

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
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "-3,0,0.5")]
    start: [f64; 3],
    /// Start heading (rad).
    #[arg(long, default_value_t = 0.0)]
    yaw: f64,
    /// Step (s).
    #[arg(long, default_value_t = 0.05)]
    dt: f64,
}

struct Sim {
    params: Params,
    state: VehicleState,
    tick: u64,
    dt: f64,
}

impl Sim {
    fn message(&self) -> RovState {
        let mission_time_ns = ((self.tick - 1) as f64 * self.dt * 1e9).round() as u64;
        RovState {
            stamp: Stamp::new(self.tick, mission_time_ns, self.tick),
            position: self.state.position().into(),
            yaw: self.state.eta[3],
            velocity: self.state.nu.xyz().into(),
            yaw_rate: self.state.nu[3],
            ..RovState::zeroed()
        }
    }

    fn advance(&mut self, force: [f64; 4]) {
        let tau = self.params.saturate(force);
        self.state = dynamics::step(&self.params, &self.state, &tau, &Vector3::zeros(), self.dt);
        self.tick += 1;
    }
}

fn main() -> ExitCode {
    run_main("react-sim", || {
        let args = Args::parse();
        if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 1.0) {
            return Err(format!("--dt {} must be in (0, 1] s", args.dt).into());
        }
        let clock = ClockMode::from_env()?;
        let bus = Bus::from_env("sim")?;
        let commands = bus.subscriber(&GRAPH_COMMAND)?;
        let wrenches = bus.subscriber(&CONTROL_WRENCH)?;
        let recorder = bus.subscriber(&GRAPH_RECORDER)?;
        let states = bus.publisher(&ROV_STATE)?;
        let mut sim = Sim {
            params: Params::BLUEROV2,
            state: VehicleState::at_rest(args.start, args.yaw),
            tick: 1,
            dt: args.dt,
        };
        let mut started = false;
        let mut latest_force = [0.0; 4];
        // The recorder's progress, once one announced itself; without one nobody waits.
        let mut recorded: Option<u64> = None;
        let mut pending_force: Option<[f64; 4]> = None;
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
                    while let Some(wrench) = wrenches.receive()? {
                        if wrench.stamp.cause_seq == sim.tick {
                            pending_force = Some(wrench.force);
                        }
                    }
                    let recorder_keeps_up =
                        recorded.is_none_or(|seq| sim.tick < seq + RECORDER_LEAD);
                    let mut stepped = false;
                    if let Some(force) = pending_force.filter(|_| recorder_keeps_up) {
                        pending_force = None;
                        sim.advance(force);
                        stepped = true;
                        states.send(&sim.message())?;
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
                    if let Some(wrench) = wrenches.latest()? {
                        latest_force = wrench.force;
                    }
                    if wake.reason == WakeReason::Tick {
                        sim.advance(latest_force);
                        states.send(&sim.message())?;
                    }
                }
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}
