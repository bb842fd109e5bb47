//! `react`: runs, supervises, records, inspects and replays REACT service graphs. One
//! module per verb owns its arguments; the work is done by the orchestrator's libraries.

mod bench_cli;
mod cable_cli;
mod clean_cli;
mod coverage_cli;
mod experiment_cli;
mod inspect_cli;
mod metrics_cli;
mod path_cli;
mod profile_cli;
mod record_cli;
mod replay_cli;
mod run_cli;
mod sdf_cli;
mod tether_cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    Run(run_cli::RunArgs),
    /// Record the topics of a running namespace to MCAP until SIGINT/SIGTERM.
    Record(record_cli::RecordArgs),
    /// Show the topics, counts, rates and time range of a recording.
    Inspect(inspect_cli::InspectArgs),
    /// Print a recording's messages as JSON, one a line, decoded with its own schemas.
    Echo(inspect_cli::EchoArgs),
    /// Publish a recording back onto the bus, byte for byte.
    Replay(replay_cli::ReplayArgs),
    /// The shortest path with clearance between two points of a map.
    Path(path_cli::PathArgs),
    /// One disentanglement search (Algorithm 3) from a given tether.
    Recover(path_cli::RecoverArgs),
    /// Fly one scene and coverage plan with REACT and with the baseline, and report both:
    /// recordings, metrics.json, report.md and plots in recordings/NAME/.
    Experiment(Box<experiment_cli::ExperimentArgs>),
    /// Latency of the replanning path in a recording, hop by hop: rov/state → tether/path →
    /// planner/reference → control/wrench, with a histogram and the slowest ticks.
    Profile(profile_cli::ProfileArgs),
    /// The figures of recorded runs, as `react experiment` reports them: mission time,
    /// coverage, the tether's longest and last length, time over L_max, recoveries, slips.
    Metrics(metrics_cli::MetricsArgs),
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
    /// The physical cable on its own: a cable with weight, drag, contact and friction.
    Cable {
        #[command(subcommand)]
        what: cable_cli::CableCommand,
    },
    /// Remove what runs that died left in /dev/shm and /tmp/iceoryx2.
    Clean(clean_cli::CleanArgs),
    /// Measure the bus: per-hop latency against plain iceoryx2, and idle CPU.
    Bench {
        #[command(subcommand)]
        what: bench_cli::BenchCommand,
    },
}

fn main() -> ExitCode {
    shared_types::service::init_logging();
    let _span = tracing::info_span!("react").entered();
    let command = Cli::parse().command;
    if shared_types::service::only_checking_args() {
        return check_only(&command);
    }
    let outcome = match command {
        Command::Run(args) => run_cli::run(args),
        Command::Record(args) => record_cli::run(args),
        Command::Inspect(args) => inspect_cli::run(args),
        Command::Echo(args) => inspect_cli::echo(args),
        Command::Replay(args) => replay_cli::run(args),
        Command::Path(args) => done(path_cli::run(&args)),
        Command::Recover(args) => done(path_cli::recover(&args)),
        Command::Experiment(args) => done(experiment_cli::run(*args)),
        Command::Profile(args) => done(profile_cli::run(&args)),
        Command::Metrics(args) => done(metrics_cli::run(&args)),
        Command::Coverage { what } => done(coverage_cli::run(what)),
        Command::Sdf { what } => done(sdf_cli::run(what)),
        Command::Tether { what } => done(tether_cli::run(what)),
        Command::Cable { what } => done(cable_cli::run(what)),
        Command::Clean(args) => clean_cli::run(args),
        Command::Bench { what } => bench_cli::run(what),
    };
    // `{e}`, not `{e:#}`: each message already reads in full, and the alternate form would
    // repeat the sources that a library's message includes.
    outcome.unwrap_or_else(|e| {
        eprintln!("react: error: {e}");
        ExitCode::FAILURE
    })
}

/// A verb that only succeeds or fails: success exits 0.
fn done(result: anyhow::Result<()>) -> anyhow::Result<ExitCode> {
    result.map(|()| ExitCode::SUCCESS)
}

/// The command line parsed: a graph to run is also loaded and every node's command line
/// checked by its own binary, the rest exits at once.
fn check_only(command: &Command) -> ExitCode {
    let checked = match command {
        Command::Run(args) => run_cli::check(args),
        _ => Ok(()),
    };
    match checked {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("react: error: {e}");
            ExitCode::FAILURE
        }
    }
}
