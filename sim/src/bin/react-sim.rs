//! `react-sim`: the simulated vehicle. Publishes `rov/state` and steps on `control/wrench`,
//! in lockstep or in realtime ([`react_sim::node`]).
//!
//! With `--scene`, the vehicle touches the scene (reported in `rov/state` flags, pushed back
//! by contact forces) and its camera's coverage goes out on `sim/coverage`; with
//! `--tether-length` too, the physical tether holds it back once taut at that length, and
//! its true path goes out on `sim/tether_truth`.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use react_sim::node::{Args, RESEND_AFTER, Sim, Turn};
use shared_types::bus::Publisher;
use shared_types::checkpoint::Persistence;
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::{
    CONTROL_WRENCH, GRAPH_COMMAND, GRAPH_RECORDER, PLANNER_REFERENCE, ROV_STATE, SIM_COVERAGE,
    SIM_TETHER_TRUTH,
};
use shared_types::{Bus, BusError, ClockMode, Coverage, Flow, RovState, TetherPath};

fn main() -> ExitCode {
    run_main("react-sim", || {
        let mut sim = Sim::from_args(&unless_only_checking(Args::parse()), ClockMode::from_env()?)?;
        let bus = Bus::from_env("sim")?;
        let persistence = Persistence::if_supervised(bus.namespace(), bus.node_id());
        persistence.resume(&mut sim)?;
        let commands = bus.subscriber(&GRAPH_COMMAND)?;
        let wrenches = bus.subscriber(&CONTROL_WRENCH)?;
        let recorder = bus.subscriber(&GRAPH_RECORDER)?;
        let references = bus.subscriber(&PLANNER_REFERENCE)?;
        let states = bus.publisher(&ROV_STATE)?;
        let coverage = bus.publisher(&SIM_COVERAGE)?;
        let truth = bus.publisher(&SIM_TETHER_TRUTH)?;
        let outputs = Outputs {
            states: &states,
            coverage: &coverage,
            truth: &truth,
        };
        let mut event_loop = bus.event_loop().wake_on(&commands);
        event_loop = event_loop.wake_on(&wrenches).wake_on(&recorder);
        if let Some(dt) = sim.realtime_step() {
            event_loop = event_loop.tick_every(dt);
        }
        bus.set_ready()?;
        event_loop.run(|wake| {
            if let Some(command) = commands.latest()?
                && sim.on_command(&command)
            {
                return Ok(Flow::Stop);
            }
            if let Some(progress) = recorder.latest()? {
                sim.on_recorder(&progress);
            }
            while let Some(reference) = references.receive_valid()? {
                sim.on_reference(&reference);
            }
            while let Some(wrench) = wrenches.receive_valid()? {
                sim.on_wrench(&wrench);
            }
            match sim.turn(wake.reason) {
                Turn::Idle => return Ok(Flow::Continue),
                Turn::Wait => {}
                Turn::SendState => states.send(&sim.message())?,
                Turn::SendTick => outputs.send_tick(&sim)?,
                Turn::Stepped => {
                    sim.check_cable()?;
                    persistence.save(&sim)?;
                    outputs.send_tick(&sim)?;
                }
            }
            if sim.clock() == ClockMode::Lockstep {
                wake.set_deadline(Instant::now() + RESEND_AFTER);
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}

/// What a step produces goes out on these.
struct Outputs<'a> {
    states: &'a Publisher<RovState>,
    coverage: &'a Publisher<Coverage>,
    truth: &'a Publisher<TetherPath>,
}

impl Outputs<'_> {
    /// The tick's state, coverage and true tether.
    fn send_tick(&self, sim: &Sim) -> Result<(), BusError> {
        self.states.send(&sim.message())?;
        if let Some(c) = sim.coverage() {
            self.coverage.send(&c)?;
        }
        if sim.world.tether.is_some() || sim.world.cable.is_some() {
            self.truth.send_with(|path| sim.fill_truth(path))?;
        }
        Ok(())
    }
}
