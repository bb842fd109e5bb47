//! `react-coverage`: publishes a coverage plan on `mission/waypoints` (latched) and serves it
//! to late joiners until the graph stops.

use std::process::ExitCode;

use clap::Parser;
use react_coverage::helix::{self, Helix};
use shared_types::service::{parse_vec3, run_main};
use shared_types::topics::MISSION_WAYPOINTS;
use shared_types::{Bus, MAX_WAYPOINTS, Stamp};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes a coverage plan on mission/waypoints")]
struct Args {
    /// Where the tether is deployed; the mission starts and ends here.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "-3,0,0.5")]
    home: [f64; 3],
    #[command(subcommand)]
    source: Source,
}

#[derive(clap::Subcommand, Debug)]
enum Source {
    /// A helix around a straight pipe axis (the paper's basin test).
    Helix(Helix),
}

fn main() -> ExitCode {
    run_main("react-coverage", || {
        let args = Args::parse();
        let plan = match &args.source {
            Source::Helix(helix) => helix::waypoints(helix)?,
        };
        if plan.len() > MAX_WAYPOINTS {
            return Err(format!(
                "{} waypoints exceed the capacity of {MAX_WAYPOINTS}",
                plan.len()
            )
            .into());
        }
        let bus = Bus::from_env("coverage")?;
        let waypoints = bus.publisher(&MISSION_WAYPOINTS)?;
        waypoints.send_with(|msg| {
            msg.stamp = Stamp::new(1, 0, 0);
            msg.count = plan.len() as u32;
            msg.home = args.home;
            msg.waypoints[..plan.len()].copy_from_slice(&plan);
        })?;
        tracing::info!(count = plan.len(), "published the coverage plan");
        bus.set_ready()?;
        bus.event_loop()
            .serve(&waypoints)
            .run(|_| Ok(shared_types::Flow::Continue))?;
        Ok(())
    })
}
