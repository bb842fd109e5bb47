//! `react-coverage`: publishes a coverage plan on `mission/waypoints` (latched) and serves it
//! to late joiners until the graph stops.

use std::process::ExitCode;

use clap::Parser;
use react_coverage::sources::{PlanArgs, plan};
use shared_types::service::{run_main, unless_only_checking};
use shared_types::topics::MISSION_WAYPOINTS;
use shared_types::{Bus, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes a coverage plan on mission/waypoints")]
struct Args {
    #[command(flatten)]
    plan: PlanArgs,
}

fn main() -> ExitCode {
    run_main("react-coverage", || {
        let args = unless_only_checking(Args::parse());
        let made = plan(&args.plan)?;
        let waypoints = &made.waypoints;
        let bus = Bus::from_env("coverage")?;
        let publisher = bus.publisher(&MISSION_WAYPOINTS)?;
        publisher.send_with(|msg| {
            msg.stamp = Stamp::new(1, 0, 0);
            msg.count = waypoints.len() as u32;
            msg.home = args.plan.home;
            msg.waypoints[..waypoints.len()].copy_from_slice(waypoints);
        })?;
        tracing::info!(
            count = waypoints.len(),
            tour_length = made.tour_length,
            planning_ms = made.planning_seconds * 1e3,
            "published the coverage plan"
        );
        bus.set_ready()?;
        bus.event_loop()
            .serve(&publisher)
            .run(|_| Ok(shared_types::Flow::Continue))?;
        Ok(())
    })
}
