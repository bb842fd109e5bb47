//! What a recording says of the run it holds: how its replanner was configured, and the
//! run's figures, for any recording of a graph with the sim, the tether and the replanner.

use std::path::Path;

use react_recording::mcap_read::{Loaded, load};
use react_replanner::settings::PlannerArgs;

use crate::Error;
use crate::experiment::metrics::{Metrics, of_run};

#[derive(clap::Parser, Debug)]
struct ReplannerCommandLine {
    #[command(flatten)]
    planner: PlannerArgs,
}

/// The recorded graph's `react-replanner` flags, parsed as the replanner parses them.
pub fn planner_args(loaded: &Loaded) -> Result<PlannerArgs, Error> {
    let text = loaded.run.get("graph").ok_or(Error::NoRecordedGraph)?;
    let args = react_supervisor::graph::node_args(text, "react-replanner")?
        .ok_or(Error::NoReplannerNode)?;
    <ReplannerCommandLine as clap::Parser>::try_parse_from(
        std::iter::once("react-replanner".to_string()).chain(args),
    )
    .map(|c| c.planner)
    .map_err(Error::ReplannerFlags)
}

/// The figures of the run recorded in `file`, judged against the L_max its replanner had.
pub fn metrics(file: &Path) -> Result<Metrics, Error> {
    let in_file = |e: Error| Error::InRecording {
        path: file.to_path_buf(),
        source: Box::new(e),
    };
    let loaded = load(file)?;
    let planner = planner_args(&loaded).map_err(in_file)?;
    let mode = clap::ValueEnum::to_possible_value(&planner.mode).expect("no mode is hidden");
    let (metrics, _) = of_run(&loaded, mode.get_name(), planner.lmax).map_err(in_file)?;
    Ok(metrics)
}
