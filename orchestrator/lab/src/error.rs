//! The errors of the lab: experiments, latency profiles, charts and the `react bench`
//! measurements. One variant per kind of failure, each displayed as the one-line message a
//! user sees; the benchmarks' own failures are [`BenchError`].

use std::path::PathBuf;

use crate::bench::BenchError;

/// What plotters fails with while drawing into a PNG.
pub(crate) type ChartFault = plotters::drawing::DrawingAreaErrorKind<
    <plotters::prelude::BitMapBackend<'static> as plotters::prelude::DrawingBackend>::ErrorType,
>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A recording that does not carry the graph it ran.
    #[error("the recording does not carry its graph")]
    NoRecordedGraph,
    /// A recorded graph without a replanner to configure from.
    #[error("the recorded graph has no react-replanner node")]
    NoReplannerNode,
    /// Recorded replanner flags that the replanner's parser rejects.
    #[error("the recorded replanner's flags: {}", .0.to_string().trim())]
    ReplannerFlags(#[source] clap::Error),
    /// A file or folder that cannot be created, written or resolved.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An operating-system call whose own message says it all (the benchmarks' scratch
    /// files and child processes).
    #[error("{0}")]
    Os(#[source] std::io::Error),
    /// The running `react` executable cannot be found to start its subcommands.
    #[error("cannot find react: {0}")]
    CurrentExe(#[source] std::io::Error),
    /// A `react` subcommand (`react run`, `react sdf build`) that cannot be started or
    /// waited for.
    #[error("{command}: {source}")]
    Spawn {
        command: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// Figures that do not serialise as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),

    /// A `--map` that cannot be loaded or built.
    #[error("--map '{spec}': {source}")]
    Map {
        spec: String,
        #[source]
        source: react_sdf::Error,
    },
    /// The font built in for the charts' text.
    #[error("the plots' font (DejaVu Sans) does not load")]
    Font,
    /// A chart that cannot be drawn or written.
    #[error("{}: {source}", path.display())]
    Chart {
        path: PathBuf,
        #[source]
        source: ChartFault,
    },

    /// What a recording lacks for a profile or an experiment's figures, named by its file.
    #[error("{}: {source}", path.display())]
    InRecording {
        path: PathBuf,
        #[source]
        source: Box<Error>,
    },
    /// A recording in which no `rov/state` is followed all the way to `control/wrench`.
    #[error(
        "no tick goes all the way through {chain}: record a graph with the sim, tether, \
         replanner and control"
    )]
    NoTickThroughChain { chain: String },
    /// A recording without a single `planner/reference`.
    #[error("the recording has no planner/reference: the mission never started")]
    MissionNeverStarted,

    /// An experiment name that is not built in.
    #[error("no experiment '{name}' (built-in: {})", known.join(", "))]
    UnknownExperiment {
        name: String,
        known: &'static [&'static str],
    },
    /// A `--plan` of no known kind.
    #[error("--plan '{spec}': expected viewpoints, helix, fc-planner:FILE or csv:FILE")]
    UnknownPlan { spec: String },
    #[error("--friction {friction} must be a number not below 0")]
    CableFriction { friction: f64 },
    #[error(
        "--cable: experiment '{experiment}' has no physical tether length; give \
         --tether-length, or --winch to pay out up to 60 m"
    )]
    CableNeedsLength { experiment: String },
    /// An experiment's coverage flags that `react coverage plan` would not take.
    #[error("the plan's flags {flags:?}: {}", source.to_string().trim())]
    PlanFlags {
        flags: Vec<String>,
        #[source]
        source: clap::Error,
    },
    /// A sweep's grid that cannot be flown.
    #[error("react experiment sweep: {what}")]
    SweepSetting { what: String },
    /// `--waypoints 0`.
    #[error("--waypoints 0: the mission needs at least one")]
    NoWaypoints,
    /// A planner's run that failed other than by the vehicle getting stuck.
    #[error("the {planner} run failed: {reason} (log: {})", log.display())]
    RunFailed {
        planner: &'static str,
        reason: String,
        log: PathBuf,
    },

    /// A benchmark that gives no figure.
    #[error(transparent)]
    Bench(#[from] BenchError),

    /// A failure of a crate below the lab (the bus, a map, a plan, a recording, the
    /// supervisor, the planner), passed on as that crate reported it. One variant for them
    /// all: the lab adds nothing to these, and callers that care can downcast.
    #[error(transparent)]
    Below(Box<dyn std::error::Error + Send + Sync>),
}

shared_types::passed_on!(
    Error:
    shared_types::Error,
    shared_types::BusError,
    shared_types::namespace::InvalidRunId,
    react_sdf::Error,
    react_camera::Error,
    react_coverage::Error,
    react_recording::Error,
    react_supervisor::Error,
    react_replanner::Error,
    react_paths::path_error::PathError,
    react_cable::Error,
);
