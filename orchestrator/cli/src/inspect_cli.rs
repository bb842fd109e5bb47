//! `react inspect` and `react echo`: what a recording holds, and its messages as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use react_recording::inspect;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    pub file: PathBuf,
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct EchoArgs {
    pub file: PathBuf,
    /// Topic pattern (`*` matches anything).
    #[arg(long, default_value = "*")]
    pub topic: String,
    /// Print at most this many messages.
    #[arg(long)]
    pub limit: Option<usize>,
}

pub fn run(args: InspectArgs) -> anyhow::Result<ExitCode> {
    let inspection = inspect::inspect(&args.file)?;
    if args.json {
        println!("{}", serde_json::to_string(&inspection)?);
    } else {
        inspect::print(&inspection);
    }
    Ok(ExitCode::SUCCESS)
}

pub fn echo(args: EchoArgs) -> anyhow::Result<ExitCode> {
    inspect::echo(&args.file, &args.topic, args.limit)?;
    Ok(ExitCode::SUCCESS)
}
