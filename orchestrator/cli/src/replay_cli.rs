//! `react replay`: publishes a recording back onto the bus, byte for byte.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use react_recording::replay::{ReplayOptions, replay};
use react_supervisor::cleanup;
use shared_types::Namespace;

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    pub file: PathBuf,
    /// Namespace (run id) to publish into.
    #[arg(long)]
    pub namespace: String,
    /// Topic pattern to replay (repeatable).
    #[arg(long = "topic", default_value = "*")]
    pub topics: Vec<String>,
    /// Playback speed; 0 is as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Milliseconds to wait for subscribers before and after playing.
    #[arg(long, default_value_t = 500)]
    pub linger_ms: u64,
}

pub fn run(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let rate = args.rate;
    if !(rate >= 0.0 && rate.is_finite()) {
        anyhow::bail!("--rate {rate}: must be 0 or positive");
    }
    let namespace = Namespace::new(&args.namespace)?;
    let replayed = replay(&ReplayOptions {
        file: &args.file,
        namespace: &namespace,
        topics: &args.topics,
        rate,
        linger: Duration::from_millis(args.linger_ms),
    });
    cleanup::remove_namespace_if_unused(&namespace);
    let sent = replayed?;
    eprintln!(
        "react: replayed {sent} messages into {}",
        namespace.run_id()
    );
    Ok(ExitCode::SUCCESS)
}
