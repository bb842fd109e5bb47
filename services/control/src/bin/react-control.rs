//! `react-control`: for every `rov/state`, once the `planner/reference` that answers it has
//! arrived, publishes `control/wrench` with the state's sequence as `cause_seq`. The MPC's
//! warm start and the last wrench are saved before each wrench goes out
//! ([`react_control::node`]). It keeps the newest `tether/path` as the way home, clear of
//! the surfaces of `map/sdf` where the graph has a map, and publishes each step of its
//! failsafe on `graph/events` ([`react_control::failsafe`]).

use std::process::ExitCode;

use clap::Parser;
use react_control::node::{Answer, Args, ControlNode};
use react_sdf::sdf::SdfRef;
use shared_types::checkpoint::Persistence;
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::{
    CONTROL_WRENCH, GRAPH_EVENTS, PLANNER_REFERENCE, ROV_STATE, TETHER_PATH,
};
use shared_types::{Bus, ClockMode, Flow};

fn main() -> ExitCode {
    run_main("react-control", || {
        let mut node =
            ControlNode::new(&unless_only_checking(Args::parse()), ClockMode::from_env()?)?;
        let bus = Bus::from_env("control")?;
        let states = bus.subscriber(&ROV_STATE)?;
        let references = bus.subscriber(&PLANNER_REFERENCE)?;
        let tethers = bus.subscriber(&TETHER_PATH)?;
        // The map, if the graph has one, stays borrowed in shared memory.
        let maps = bus.map_subscriber()?;
        let mut map = None;
        let wrenches = bus.publisher(&CONTROL_WRENCH)?;
        let events = bus.publisher(&GRAPH_EVENTS)?;
        let persistence = Persistence::if_supervised(bus.namespace(), bus.node_id());
        persistence.resume(&mut node)?;
        bus.set_ready()?;
        bus.event_loop()
            .wake_on(&states)
            .wake_on(&references)
            .run(|_| {
                while let Some(t) = tethers.receive_valid()? {
                    node.on_tether(&t);
                }
                while let Some(s) = states.receive_valid()? {
                    node.on_state(&s);
                }
                while let Some(r) = references.receive_valid()? {
                    node.on_reference(&r);
                }
                if let Some(view) = maps.receive()? {
                    SdfRef::new(view.header(), view.values())?;
                    map = Some(view);
                }
                if let Some(view) = &map {
                    node.on_map(&SdfRef::new(view.header(), view.values())?);
                }
                for event in node.failsafe_events(bus.node_id()) {
                    events.send(&event)?;
                }
                match node.answer() {
                    Answer::Wait => {}
                    Answer::Again(wrench) => wrenches.send(&wrench)?,
                    Answer::New(wrench) => {
                        // Saved before it goes out: a controller killed after sending it
                        // comes back knowing it did.
                        persistence.save(&node)?;
                        wrenches.send(&wrench)?;
                    }
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
