//! `react clean`: removes what runs that died left in /dev/shm and /tmp/iceoryx2.

use std::process::ExitCode;
use std::time::Duration;

use react_supervisor::cleanup;

#[derive(clap::Args, Debug)]
pub struct CleanArgs {
    /// Files of a run without a marker count as left behind once none of its nodes is
    /// alive and they have been untouched this long (s).
    #[arg(long, default_value_t = cleanup::UNMARKED_QUIET.as_secs_f64())]
    pub quiet: f64,
}

pub fn run(args: CleanArgs) -> anyhow::Result<ExitCode> {
    let quiet = args.quiet;
    if !(quiet.is_finite() && quiet >= 0.0) {
        anyhow::bail!("--quiet {quiet}: must be a number of seconds, at least 0");
    }
    let mut cleaned = cleanup::sweep_dead_runs();
    cleaned.extend(cleanup::sweep_unmarked_runs(Duration::from_secs_f64(quiet)));
    eprintln!("react: cleaned up after {} dead runs", cleaned.len());
    Ok(ExitCode::SUCCESS)
}
