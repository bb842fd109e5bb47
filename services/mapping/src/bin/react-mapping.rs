//! `react-mapping`: builds the scene's SDF (or reads a saved one) and publishes it on
//! `map/sdf` (latched); obstacle points arriving on `map/points` are added to the map, which
//! is then republished, so the map grows online ([`react_mapping::node`]).

use std::process::ExitCode;

use clap::Parser;
use react_mapping::node::{Args, MappingNode};
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::MAP_POINTS;
use shared_types::{Bus, Flow};

fn main() -> ExitCode {
    run_main("react-mapping", || {
        let mut node = MappingNode::build(&unless_only_checking(Args::parse()))?;
        let bus = Bus::from_env("mapping")?;
        let publisher = bus.map_publisher(node.grid().values.len())?;
        let updates = bus.subscriber(&MAP_POINTS)?;
        let publish = |node: &MappingNode| {
            publisher.send_with(&node.header(), |values| {
                values.copy_from_slice(&node.grid().values)
            })
        };
        publish(&node)?;
        bus.set_ready()?;
        bus.event_loop()
            .serve(&publisher)
            .wake_on(&updates)
            .run(|_| {
                // Everything that arrived since the last wake-up, added in one pass.
                while let Some(update) = updates.receive_valid()? {
                    node.on_points(&update);
                }
                if node.grow() {
                    publish(&node)?;
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
