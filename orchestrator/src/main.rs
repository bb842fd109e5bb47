//! `react`: runs, supervises, records, inspects and replays REACT service graphs.

mod bench;
mod charts;
mod cleanup;
mod coverage_cli;
mod experiment;
#[cfg(test)]
mod fuzz_tests;
mod graph;
mod inspect;
mod mcap_check;
mod mcap_read;
mod path_cli;
mod profile;
mod recorded;
mod recorder;
mod replay;
mod sdf_cli;
mod stats;
mod supervisor;
mod tether_cli;
mod viz;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use shared_types::Namespace;

#[derive(Parser, Debug)]
#[command(
    name = "react",
    version,
    about = "Entanglement-aware coverage planning for tethered ROVs: run, record and replay the service graph"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Launch a graph, supervise it and record it until the mission is done.
    Run {
        /// The graph file (TOML).
        graph: PathBuf,
        /// Stop after this many seconds of mission.
        #[arg(long)]
        duration: Option<f64>,
        /// Record to this file instead of the graph's [record] path.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Do not record.
        #[arg(long, conflicts_with = "record")]
        no_record: bool,
        /// Run id (namespace) to use instead of a fresh one.
        #[arg(long)]
        run_id: Option<String>,
        /// Print the run's summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// Serve the visualisation channels to the Foxglove app while the graph runs
        /// (Foxglove WebSocket protocol, ws://127.0.0.1:PORT), as foxglove_bridge does.
        #[arg(long, num_args = 0..=1, default_missing_value = "8765", conflicts_with = "no_record")]
        live: Option<u16>,
        /// Inject faults, seeded: SIGKILL (or SIGSTOP) a random node of the graph at random
        /// times once the mission runs, to exercise restarts and state recovery.
        #[arg(long, value_name = "SEED")]
        chaos: Option<u64>,
        /// Mean wall time between injected faults (s).
        #[arg(long, default_value_t = 2.0, requires = "chaos")]
        chaos_interval: f64,
        /// Fraction of the faults that stall the node (SIGSTOP) instead of killing it; its
        /// liveness deadline then kills and replaces it.
        #[arg(long, default_value_t = 0.0, requires = "chaos")]
        chaos_stall: f64,
        /// Inject at most this many faults.
        #[arg(long, requires = "chaos")]
        chaos_faults: Option<u32>,
    },
    /// Record the topics of a running namespace to MCAP until SIGINT/SIGTERM.
    Record {
        #[arg(long)]
        namespace: String,
        #[arg(long, short)]
        output: PathBuf,
        /// Topic pattern to record (repeatable; `*` matches anything).
        #[arg(long = "topic", default_value = "*")]
        topics: Vec<String>,
        /// Graph file to store in the recording's metadata.
        #[arg(long)]
        graph: Option<PathBuf>,
        /// Also serve the visualisation channels over Foxglove's WebSocket protocol here.
        #[arg(long)]
        live: Option<u16>,
    },
    /// Show the topics, counts, rates and time range of a recording.
    Inspect {
        file: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Print a recording's messages as JSON, one a line, decoded with its own schemas.
    Echo {
        file: PathBuf,
        /// Topic pattern (`*` matches anything).
        #[arg(long, default_value = "*")]
        topic: String,
        /// Print at most this many messages.
        #[arg(long)]
        limit: Option<usize>,
    },
    /// Publish a recording back onto the bus, byte for byte.
    Replay {
        file: PathBuf,
        /// Namespace (run id) to publish into.
        #[arg(long)]
        namespace: String,
        /// Topic pattern to replay (repeatable).
        #[arg(long = "topic", default_value = "*")]
        topics: Vec<String>,
        /// Playback speed; 0 is as fast as possible.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Milliseconds to wait for subscribers before and after playing.
        #[arg(long, default_value_t = 500)]
        linger_ms: u64,
    },
    /// The shortest path with clearance between two points of a map.
    Path(path_cli::PathArgs),
    /// One disentanglement search (Algorithm 3) from a given tether.
    Recover(path_cli::RecoverArgs),
    /// Fly one scene and coverage plan with REACT and with the baseline, and report both:
    /// recordings, metrics.json, report.md and plots in recordings/NAME/.
    Experiment(experiment::ExperimentArgs),
    /// Latency of the replanning path in a recording, hop by hop: rov/state → tether/path →
    /// planner/reference → control/wrench, with a histogram and the slowest ticks.
    Profile(profile::ProfileArgs),
    /// Coverage plans: make one offline, or evaluate what camera poses see.
    Coverage {
        #[command(subcommand)]
        what: coverage_cli::CoverageCommand,
    },
    /// Signed distance maps: build one from a scene, or query one.
    Sdf {
        #[command(subcommand)]
        what: sdf_cli::SdfCommand,
    },
    /// The taut-tether model on its own.
    Tether {
        #[command(subcommand)]
        what: tether_cli::TetherCommand,
    },
    /// Remove what runs that died left in /dev/shm and /tmp/iceoryx2.
    Clean {
        /// Files of a run without a marker count as left behind once none of its nodes is
        /// alive and they have been untouched this long (s).
        #[arg(long, default_value_t = cleanup::UNMARKED_QUIET.as_secs_f64())]
        quiet: f64,
    },
    /// Measure the bus: per-hop latency against plain iceoryx2, and idle CPU.
    Bench {
        #[command(subcommand)]
        what: bench::BenchCommand,
    },
}

fn main() -> ExitCode {
    shared_types::service::init_logging();
    let _span = tracing::info_span!("react").entered();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("react: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    match cli.command {
        Command::Run {
            graph,
            duration,
            record,
            no_record,
            run_id,
            json,
            live,
            chaos,
            chaos_interval,
            chaos_stall,
            chaos_faults,
        } => {
            let exe = std::env::current_exe()
                .map_err(|e| format!("cannot find the react executable: {e}"))?;
            let sibling_dir = exe.parent().map(PathBuf::from).unwrap_or_default();
            let graph = graph::load(&graph, &sibling_dir)?;
            if let Some(d) = duration
                && !(d > 0.0 && d.is_finite())
            {
                return Err(format!(
                    "--duration {d}: must be a positive number of seconds"
                ));
            }
            let options = supervisor::RunOptions {
                duration: duration.map(Duration::from_secs_f64),
                record_path: record,
                no_record,
                run_id,
                live,
                chaos: chaos
                    .map(|seed| chaos_options(seed, chaos_interval, chaos_stall, chaos_faults))
                    .transpose()?,
            };
            let report = supervisor::run(&graph, &options)?;
            let failed = matches!(report.outcome, supervisor::Outcome::Failed(_));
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
        Command::Record {
            namespace,
            output,
            topics,
            graph,
            live,
        } => {
            let namespace = Namespace::new(&namespace).map_err(|e| e.to_string())?;
            let recorded = recorder::record(&recorder::RecordOptions {
                namespace: &namespace,
                output: &output,
                topics: &topics,
                graph_file: graph.as_deref(),
                live,
            });
            cleanup::remove_namespace_if_unused(&namespace);
            recorded?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Inspect { file, json } => {
            let inspection = inspect::inspect(&file)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&inspection).map_err(|e| e.to_string())?
                );
            } else {
                inspect::print(&inspection);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Echo { file, topic, limit } => {
            inspect::echo(&file, &topic, limit)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay {
            file,
            namespace,
            topics,
            rate,
            linger_ms,
        } => {
            if !(rate >= 0.0 && rate.is_finite()) {
                return Err(format!("--rate {rate}: must be 0 or positive"));
            }
            let namespace = Namespace::new(&namespace).map_err(|e| e.to_string())?;
            let replayed = replay::replay(&replay::ReplayOptions {
                file: &file,
                namespace: &namespace,
                topics: &topics,
                rate,
                linger: Duration::from_millis(linger_ms),
            });
            cleanup::remove_namespace_if_unused(&namespace);
            let sent = replayed?;
            eprintln!(
                "react: replayed {sent} messages into {}",
                namespace.run_id()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Path(args) => {
            path_cli::run(&args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Recover(args) => {
            path_cli::recover(&args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Experiment(args) => {
            experiment::run(&args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Profile(args) => {
            profile::run(&args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Coverage { what } => {
            coverage_cli::run(what)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Sdf { what } => {
            sdf_cli::run(what)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Tether { what } => {
            tether_cli::run(what)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Clean { quiet } => {
            if !(quiet.is_finite() && quiet >= 0.0) {
                return Err(format!(
                    "--quiet {quiet}: must be a number of seconds, at least 0"
                ));
            }
            let mut cleaned = cleanup::sweep_dead_runs();
            cleaned.extend(cleanup::sweep_unmarked_runs(Duration::from_secs_f64(quiet)));
            eprintln!("react: cleaned up after {} dead runs", cleaned.len());
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench { what } => bench::run(what),
    }
}

fn report_json(report: &supervisor::RunReport) -> String {
    let outcome = match &report.outcome {
        supervisor::Outcome::Failed(reason) => serde_json::json!({ "failed": reason }),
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
) -> Result<supervisor::chaos::ChaosOptions, String> {
    if !(interval.is_finite() && interval > 0.0) {
        return Err(format!(
            "--chaos-interval {interval}: must be a positive number of seconds"
        ));
    }
    let options = supervisor::chaos::ChaosOptions {
        seed,
        mean_interval: Duration::from_secs_f64(interval),
        stall_fraction,
        max_faults,
    };
    options.check()?;
    Ok(options)
}
