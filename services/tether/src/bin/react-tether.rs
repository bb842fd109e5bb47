//! `react-tether`: the taut-tether model as a service. Reads the map in place from `map/sdf`
//! and, for every `rov/state`, publishes the tether on `tether/path` with the state's
//! sequence as `cause_seq`. The tether is saved before each path goes out
//! ([`react_tether::node`]).

use std::process::ExitCode;

use clap::Parser;
use react_sdf::sdf::SdfRef;
use react_tether::node::{Args, TetherNode};
use shared_types::checkpoint::Persistence;
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::{ROV_STATE, TETHER_PATH};
use shared_types::{Bus, Flow};

fn main() -> ExitCode {
    run_main("react-tether", || {
        // Everything given on the command line is checked before the bus is touched.
        let mut node = TetherNode::from_args(&unless_only_checking(Args::parse()))?;
        let bus = Bus::from_env("tether")?;
        let persistence = Persistence::if_supervised(bus.namespace(), bus.node_id());
        persistence.resume(&mut node)?;
        let maps = bus.map_subscriber()?;
        let states = bus.subscriber(&ROV_STATE)?;
        let paths = bus.publisher(&TETHER_PATH)?;
        // The map stays borrowed in shared memory; the model queries it where it lies.
        let mut map = None;
        bus.event_loop().wake_on(&maps).wake_on(&states).run(|_| {
            if let Some(view) = maps.receive()? {
                SdfRef::new(view.header(), view.values())?;
                if map.is_none() {
                    tracing::info!(dims = ?view.header().dims, "received the map");
                    bus.set_ready()?;
                }
                map = Some(view);
            }
            let Some(view) = map.as_ref() else {
                return Ok(Flow::Continue);
            };
            let field = SdfRef::new(view.header(), view.values())?;
            while let Some(state) = states.receive_valid()? {
                node.update(&field, &state);
                persistence.save(&node)?;
                paths.send_with(|path| node.fill(&field, &state, path))?;
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}
