//! The errors of launching and supervising a graph: graph files, the argument check, the
//! chaos options and what has to hold before the first process starts. One variant per kind
//! of failure, each displayed as the one-line message a user sees.

use std::path::PathBuf;
use std::process::ExitStatus;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A graph file that cannot be read (and is no built-in graph either).
    #[error("{}: cannot read: {source} (built-in graphs: {builtins})", .path.display())]
    ReadGraph {
        path: PathBuf,
        /// The names of the built-in graphs, joined with ", ".
        builtins: String,
        #[source]
        source: std::io::Error,
    },
    /// Graph text read back from a recording that is not a graph.
    #[error("graph: {}", .source.message())]
    GraphText {
        // Boxed: a TOML error is large, and every result of the supervisor carries this type.
        #[source]
        source: Box<toml::de::Error>,
    },
    /// A graph file that is not valid TOML or does not have the graph's fields.
    #[error("{}:{line}:{column}: {}", .path.display(), .source.message().trim())]
    Syntax {
        path: PathBuf,
        line: usize,
        column: usize,
        // Boxed: a TOML error is large, and every result of the supervisor carries this type.
        #[source]
        source: Box<toml::de::Error>,
    },
    #[error("{}: the graph has no [[node]]", .path.display())]
    NoNodes { path: PathBuf },
    #[error("{}: {why}", .path.display())]
    Hosts { path: PathBuf, why: String },
    #[error("--host needs --run-id: both hosts of a run must be given the same one")]
    HostWithoutRunId,
    #[error("{}: graph.name '{name}' is empty", .path.display())]
    EmptyName { path: PathBuf, name: String },
    #[error(
        "{}: node id '{id}' must be 1 to {max} letters, digits, '-' or '_'",
        .path.display()
    )]
    BadNodeId {
        path: PathBuf,
        id: String,
        max: usize,
    },
    #[error("{}: node id '{id}' is reserved", .path.display())]
    ReservedNodeId { path: PathBuf, id: String },
    #[error("{}: duplicate node id '{id}'", .path.display())]
    DuplicateNodeId { path: PathBuf, id: String },
    #[error(
        "{}: node '{node}': liveness_ms {liveness_ms} is below the 500 ms a heartbeat needs",
        .path.display()
    )]
    LivenessTooShort {
        path: PathBuf,
        node: String,
        liveness_ms: u64,
    },
    #[error(
        "{}: node '{node}': command '{command}' not found (looked beside react in {} and on PATH)",
        .path.display(),
        .sibling_dir.display()
    )]
    UnknownCommand {
        path: PathBuf,
        node: String,
        command: String,
        sibling_dir: PathBuf,
    },
    /// A node's binary that could not be run, or waited for, to check its arguments.
    #[error("{}: {source}", .program.display())]
    ArgsCheck {
        program: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{} did not exit within {seconds} s: it does not check its arguments alone",
        .program.display()
    )]
    ArgsCheckTimeout { program: PathBuf, seconds: u64 },
    /// The binary's parser refused the node's arguments; `first_line` is its first error line.
    #[error("{} refuses its arguments: {first_line}", .program.display())]
    ArgsRefused {
        program: PathBuf,
        first_line: String,
    },
    #[error("--chaos-interval: must be more than zero seconds")]
    ChaosInterval,
    #[error("--chaos-stall {fraction}: must be a fraction between 0 and 1")]
    ChaosStall { fraction: f64 },
    #[error(transparent)]
    RunId(#[from] shared_types::namespace::InvalidRunId),
    #[error("run marker: {source}")]
    RunMarker {
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Bus(#[from] shared_types::BusError),
    #[error("cannot find the react executable: {source}")]
    CurrentExe {
        #[source]
        source: std::io::Error,
    },
    #[error("recording path {}: cannot create its folder: {source}", .path.display())]
    RecordingFolder {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("recording path {}: cannot write: {source}", .path.display())]
    RecordingFile {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("node '{node}': cannot start {}: {source}", .program.display())]
    Start {
        node: String,
        program: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{node} exited while starting: {}", crate::process::describe(.status))]
    ExitedWhileStarting { node: String, status: ExitStatus },
    #[error("{node} not ready after {timeout_ms} ms")]
    NotReady { node: String, timeout_ms: u64 },
    /// SIGINT or SIGTERM while waiting for a node to be ready.
    #[error("interrupted while starting")]
    Interrupted,
}
