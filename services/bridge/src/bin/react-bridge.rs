//! `react-bridge`: one host's end of the link between the hosts of a graph. It forwards the
//! topics `--export` names from this host's bus to Zenoh, and those `--import` names from
//! Zenoh to this host's bus ([`react_bridge`]).

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use react_bridge::{Args, Bridge, Pass};
use shared_types::service::{run_main, unless_only_checking};
use shared_types::{Bus, Flow};

/// Polled topics (heartbeats) have no wake-ups: they are forwarded on this tick.
const POLL: Duration = Duration::from_millis(100);

fn main() -> ExitCode {
    run_main("react-bridge", || {
        let args = unless_only_checking(Args::parse());
        let bus = Bus::from_env("bridge")?;
        let bridge = Bridge::open(&args, &bus)?;
        let mut event_loop = bus.event_loop().tick_every(POLL);
        for export in &bridge.exports {
            event_loop = event_loop.wake_on(export.subscriber());
        }
        bus.set_ready()?;
        let forwarded = event_loop.run(|_| {
            bridge.forward(Pass::Running)?;
            Ok(Flow::Continue)
        });
        // What arrived with the signal still goes out: the owner's STOP among it.
        let flushed = bridge.forward(Pass::Last);
        // The receiving thread's own error says more than the loop's "it stopped".
        bridge.close()?;
        flushed?;
        forwarded?;
        Ok(())
    })
}
