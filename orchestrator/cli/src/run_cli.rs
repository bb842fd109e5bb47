//! `react run`: launches a graph, supervises it and records it until the mission is done.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use react_supervisor::chaos::ChaosOptions;
use react_supervisor::{Outcome, RunOptions, RunReport};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The graph file (TOML), or a built-in graph: `pipe`, `pipe-baseline`, `pipe-cable`.
    pub graph: PathBuf,
    /// Stop after this many seconds of mission.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Record to this file instead of the graph's [record] path.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Do not record.
    #[arg(long, conflicts_with = "record")]
    pub no_record: bool,
    /// Run id (namespace) to use instead of a fresh one.
    #[arg(long)]
    pub run_id: Option<String>,
    /// In a graph that spans hosts: run only this host's nodes, and a bridge to the others
    /// over Zenoh. Every host is given the same --run-id; the owner host records.
    #[arg(long, requires = "run_id")]
    pub host: Option<String>,
    /// For tests of graphs on several hosts: add this many ns to the clock of every node
    /// started here, as if this host's clock were that far off the other's.
    #[arg(long, hide = true, allow_hyphen_values = true)]
    pub test_clock_offset_ns: Option<i64>,
    /// Print the run's summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Serve the visualisation channels to the Foxglove app while the graph runs
    /// (Foxglove WebSocket protocol, ws://127.0.0.1:PORT), as foxglove_bridge does.
    #[arg(long, num_args = 0..=1, default_missing_value = "8765", conflicts_with = "no_record")]
    pub live: Option<u16>,
    /// Inject faults, seeded: SIGKILL (or SIGSTOP) a random node of the graph at random
    /// times once the mission runs, to exercise restarts and state recovery.
    #[arg(long, value_name = "SEED")]
    pub chaos: Option<u64>,
    /// Mean wall time between injected faults (s).
    #[arg(long, default_value_t = 2.0, requires = "chaos")]
    pub chaos_interval: f64,
    /// Fraction of the faults that stall the node (SIGSTOP) instead of killing it; its
    /// liveness deadline then kills and replaces it.
    #[arg(long, default_value_t = 0.0, requires = "chaos")]
    pub chaos_stall: f64,
    /// Inject at most this many faults.
    #[arg(long, requires = "chaos")]
    pub chaos_faults: Option<u32>,
}

/// Loads the graph and has every node's binary check its command line
/// (`REACT_CHECK_ARGS`), without starting the graph: a node whose arguments went stale is an
/// error naming the graph and the node.
pub fn check(args: &RunArgs) -> anyhow::Result<()> {
    let exe = std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("cannot find the react executable: {e}"))?;
    let sibling_dir = exe.parent().map(PathBuf::from).unwrap_or_default();
    let graph = react_supervisor::graph::load(&args.graph, &sibling_dir)?;
    for node in &graph.nodes {
        react_supervisor::process::check_args(node)
            .map_err(|e| anyhow::anyhow!("{}: node '{}': {e}", args.graph.display(), node.id))?;
    }
    Ok(())
}

pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let RunArgs {
        graph,
        duration,
        record,
        no_record,
        run_id,
        host,
        test_clock_offset_ns,
        json,
        live,
        chaos,
        chaos_interval,
        chaos_stall,
        chaos_faults,
    } = args;

    let exe = std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("cannot find the react executable: {e}"))?;
    let sibling_dir = exe.parent().map(PathBuf::from).unwrap_or_default();
    let graph = react_supervisor::graph::load(&graph, &sibling_dir)?;
    if let Some(d) = duration
        && !(d > 0.0 && d.is_finite())
    {
        anyhow::bail!("--duration {d}: must be a positive number of seconds");
    }
    let options = RunOptions {
        duration: duration.map(Duration::from_secs_f64),
        record_path: record,
        no_record,
        run_id,
        host,
        test_clock_offset_ns,
        live,
        chaos: chaos
            .map(|seed| chaos_options(seed, chaos_interval, chaos_stall, chaos_faults))
            .transpose()?,
    };
    let report = react_supervisor::run(&graph, &options)?;
    let failed = matches!(report.outcome, Outcome::Failed(_));
    if json {
        println!("{}", report_json(&report));
    } else {
        eprintln!(
            "react: run {} ended: {:?}{}",
            report.run_id,
            report.outcome,
            report
                .recording
                .as_ref()
                .map(|p| format!("; recording {}", p.display()))
                .unwrap_or_default()
        );
    }
    if !report.leftovers.is_empty() {
        eprintln!(
            "react: warning: {} files of the run remain: {:?}",
            report.leftovers.len(),
            report.leftovers
        );
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

fn report_json(report: &RunReport) -> String {
    let outcome = match &report.outcome {
        Outcome::Failed(reason) => serde_json::json!({ "failed": reason }),
        other => serde_json::json!(format!("{other:?}")),
    };
    serde_json::json!({
        "run_id": report.run_id,
        "outcome": outcome,
        "recording": report.recording,
        "faults": report.faults,
        "restarts": report.restarts.iter().map(|(id, n)| (id.clone(), *n)).collect::<std::collections::BTreeMap<_, _>>(),
        "leftovers": report.leftovers,
    })
    .to_string()
}

fn chaos_options(
    seed: u64,
    interval: f64,
    stall_fraction: f64,
    max_faults: Option<u32>,
) -> anyhow::Result<ChaosOptions> {
    if !(interval.is_finite() && interval > 0.0) {
        anyhow::bail!("--chaos-interval {interval}: must be a positive number of seconds");
    }
    let options = ChaosOptions {
        seed,
        mean_interval: Duration::from_secs_f64(interval),
        stall_fraction,
        max_faults,
    };
    options.check()?;
    Ok(options)
}
