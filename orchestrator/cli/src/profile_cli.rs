//! `react profile FILE.mcap`: the latency of the replanning path in a recording, hop by hop
//! ([`react_lab::profile`]).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ProfileArgs {
    /// A recording of a graph with the sim, tether, replanner and control.
    file: PathBuf,
    /// The histogram of the end-to-end latency [default: FILE's name with -latency.png].
    #[arg(long)]
    plot: Option<PathBuf>,
    /// How many of the slowest ticks to list.
    #[arg(long, default_value_t = 5)]
    slowest: usize,
    #[arg(long)]
    json: bool,
}

pub fn run(args: &ProfileArgs) -> anyhow::Result<()> {
    react_lab::profile::run(&args.file, args.plot.as_deref(), args.slowest, args.json)?;
    Ok(())
}
