//! The ways a benchmark gives no figure: a graph that did not run undisturbed, a figure that
//! cannot be right, a recording without what is timed. Each is displayed as the one-line
//! message a user sees, and reaches the caller as [`crate::Error::Bench`].

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `react run --json` printed no report to check.
    #[error("the benchmark's graph gave no report ({source}): {report}")]
    NoReport {
        report: String,
        #[source]
        source: serde_json::Error,
    },
    /// Nodes that exited and were restarted during the run, each as `ID (N times)`.
    #[error(
        "nodes of the benchmark's graph exited and were restarted: {}; no figure",
        nodes.join(", ")
    )]
    Restarted { nodes: Vec<String> },
    /// The long pipe mission's `react run` failed, with what it printed on stderr.
    #[error("react run: {stderr}")]
    MissionFailed { stderr: String },
    /// The built-in pipe graph has no `--turns 2` helix for the long mission.
    #[error("the built-in pipe graph no longer has a two-turn helix to lengthen")]
    NoHelixToLengthen,
    /// The long mission's recording has no vehicle state to time the loop by.
    #[error("the mission recorded no rov/state")]
    NoRovState,

    /// `--seconds` of `bench idle` below one second.
    #[error("--seconds {seconds}: at least 1 s")]
    WindowTooShort { seconds: f64 },
    /// Fewer than six processes of the idle graph came up.
    #[error("the idle graph did not come up: {pids:?}")]
    IdleGraphDown { pids: Vec<u32> },
    /// A process of the idle graph that is gone (or a zombie) when its CPU time is read.
    #[error("process {pid} of the idle graph exited: a node crashed, no figure")]
    NodeExited { pid: u32 },
    /// A process of the idle graph whose CPU time went down: restarted under the same pid.
    #[error("process {pid} of the idle graph restarted during the window, no figure")]
    NodeRestarted { pid: u32 },
    /// A CPU share that is not finite or more than every measured process at 100 %.
    #[error("an impossible CPU share: {percent} % of one core")]
    ImpossibleCpuShare { percent: f64 },

    /// A cable figure that cannot be right, or a static solve that did not come to rest.
    #[error("bench cable: {what}; no figure")]
    CableImpossible { what: String },
    /// `--ticks` of `bench cable` below one.
    #[error("--ticks must be at least 1")]
    NoTicks,
    /// `bench camera` with no edge, a bad edge, or no pose clear of the structure.
    #[error("bench camera: {what}")]
    CameraSetting { what: String },

    /// A bridge of `bench bridge` that exited, a message that did not cross, or a figure
    /// that cannot be true.
    #[error("bench bridge: {what}; no figure")]
    BridgeFailed { what: String },
    /// `--samples` of `bench bus` too few to fill its blocks.
    #[error("--samples {samples}: at least {needed} are needed")]
    TooFewSamples { samples: usize, needed: usize },
    /// The far side of `bench bus` cannot be started.
    #[error("cannot start the bench peer: {0}")]
    StartPeer(#[source] std::io::Error),
    /// The typed bench peer stopped answering pings.
    #[error("the bench peer stopped answering")]
    PeerStopped,
    /// The plain iceoryx2 bench peer stopped answering pings.
    #[error("the plain bench peer stopped answering")]
    PlainPeerStopped,
    /// A plain iceoryx2 port failed. iceoryx2's port errors print through `Debug`, and the
    /// plain ports' boxed errors are not `Send`, so their text is what is kept.
    #[error("{0}")]
    Ipc(String),

    /// A `react sdf build` that failed, with what it printed on stderr.
    #[error("react sdf build {input}: {stderr}")]
    SdfBuildFailed { input: String, stderr: String },
    /// A `react sdf build --json` whose output is not its JSON report.
    #[error("react sdf build output: {0}")]
    SdfBuildOutput(#[source] serde_json::Error),

    /// `--minutes` or `--every` of `bench soak` not above zero.
    #[error("--minutes and --every must be positive")]
    SoakNotPositive,
    /// The built-in pipe graph lacks the helix or the clock line the soak graph changes.
    #[error("the built-in pipe graph changed shape: cannot make the soak graph")]
    SoakGraphUnmade,
    /// The soak's `react run` failed, with its report.
    #[error("react run failed: {report}")]
    SoakFailed { report: String },

    /// A mission without a recovery event, or without an ordinary tick, to time.
    #[error("the mission had no recovery event to time")]
    NoRecoveryEvent,
    /// A recorded replanner without refinement, which the replay times.
    #[error("the recorded replanner ran with --no-refine")]
    NoRefine,
    /// A recording without the plan the recovery events head for.
    #[error("the recording has no mission/waypoints")]
    NoMissionWaypoints,
    /// A recovery event towards a waypoint the recorded plan does not have.
    #[error("recovery event {event}: no waypoint {index}")]
    NoEventWaypoint { event: u32, index: u32 },
    /// A recovery event whose tether was not recorded.
    #[error("recovery event {event}: no tether/path answers rov/state seq {cause_seq}")]
    NoEventTether { event: u32, cause_seq: u64 },
    /// A recovery event whose recorded tether has no nodes.
    #[error("recovery event {event}: an empty tether")]
    EmptyEventTether { event: u32 },
    /// A recovery event's search that fails when replayed.
    #[error("recovery event {event}: {source}")]
    EventSearch {
        event: u32,
        #[source]
        source: react_paths::path_error::PathError,
    },

    /// The benchmark's tether never wrapped to 10 m.
    #[error("the benchmark tether reached only {length:.2} m")]
    TetherTooShort { length: f64 },
    /// A trajectory to fly out and back with fewer than two samples.
    #[error("{}: fewer than two samples", path.display())]
    ShortTrajectory { path: PathBuf },
}
