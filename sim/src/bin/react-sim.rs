//! `react-sim`: the simulated vehicle, stepped on `control/wrench` in lockstep or realtime
//! ([`react_sim::node`]): `rov/state`, the camera's coverage of a `--scene` on
//! `sim/coverage`, and a physical tether's true path on `sim/tether_truth`.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use react_sim::node::{Args, RESEND_AFTER, Sim, Turn};
use shared_types::checkpoint::Persistence;
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::{
    CONTROL_WRENCH, GRAPH_COMMAND, GRAPH_RECORDER, PLANNER_REFERENCE, ROV_STATE, SIM_COVERAGE,
    SIM_TETHER_TRUTH,
};
use shared_types::{Bus, BusError, ClockMode, Flow};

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
        // What a step produces: the tick's state, coverage and true tether.
        let send_tick = |sim: &Sim| -> Result<(), BusError> {
            states.send(&sim.message())?;
            sim.coverage().map_or(Ok(()), |c| coverage.send(&c))?;
            if sim.has_physical_tether() {
                truth.send_with(|path| sim.fill_truth(path))?;
            }
            Ok(())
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
                Turn::SendTick => send_tick(&sim)?,
                Turn::Stepped => {
                    sim.check_cable()?;
                    persistence.save(&sim)?;
                    send_tick(&sim)?;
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
