//! `react record`: records the topics of a running namespace to MCAP until SIGINT/SIGTERM.

use std::path::PathBuf;
use std::process::ExitCode;

use react_recording::recorder::{RecordOptions, record};
use react_supervisor::cleanup;
use shared_types::Namespace;

#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    #[arg(long)]
    pub namespace: String,
    #[arg(long, short)]
    pub output: PathBuf,
    /// Topic pattern to record (repeatable; `*` matches anything).
    #[arg(long = "topic", default_value = "*")]
    pub topics: Vec<String>,
    /// Graph file to store in the recording's metadata.
    #[arg(long)]
    pub graph: Option<PathBuf>,
    /// Also serve the visualisation channels over Foxglove's WebSocket protocol here.
    #[arg(long)]
    pub live: Option<u16>,
}

pub fn run(args: RecordArgs) -> anyhow::Result<ExitCode> {
    let namespace = Namespace::new(&args.namespace)?;
    let graph_text = args
        .graph
        .as_deref()
        .and_then(|path| react_supervisor::graph::source_text(path).ok())
        .map(|(_, text)| text);
    let recorded = record(&RecordOptions {
        namespace: &namespace,
        output: &args.output,
        topics: &args.topics,
        graph_file: args.graph.as_deref(),
        graph_text: graph_text.as_deref(),
        live: args.live,
    });
    cleanup::remove_namespace_if_unused(&namespace);
    recorded?;
    Ok(ExitCode::SUCCESS)
}
