//! `react bench`: the benchmarks of `docs/benchmarks.md`, one subcommand each; the
//! measuring is done by [`react_lab::bench`].

use std::process::ExitCode;

use react_lab::bench::{
    bridge, cable, camera, coverage, idle, latency, path, recovery, sdf, sim, soak, tether,
};

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// One-way latency of one hop between two processes: the typed bus against plain
    /// iceoryx2, side by side in one run, both with blocking (WaitSet) wake-ups.
    Bus {
        /// Round trips per implementation.
        #[arg(long, default_value_t = 20_000)]
        samples: usize,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// The link between two hosts on one machine: two bridges over Zenoh on loopback TCP,
    /// a `rov/state` hop through both, `sim/tether_truth` at 20 Hz, and a 16 MB map to a
    /// bridge that joins late.
    Bridge {
        /// `rov/state` hops timed.
        #[arg(long, default_value_t = 2000)]
        samples: usize,
        /// How long `sim/tether_truth` streams (s).
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        #[arg(long)]
        json: bool,
    },
    /// CPU use of a whole graph that has nothing to do (heartbeats only).
    Idle {
        /// Measurement window (s).
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        #[arg(long)]
        json: bool,
    },
    /// The taut-tether model: update time while wrapping to 10 m, and a 10 m path simulation;
    /// with `--reversal`, a trajectory flown out and back.
    Tether {
        /// Fly a trajectory out and back instead (FC-Planner's by default).
        #[arg(long)]
        reversal: bool,
        #[command(flatten)]
        track: tether::ReversalArgs,
        #[arg(long)]
        json: bool,
    },
    /// The physical cable: a sim tick of a 300-segment cable rubbing on the basin pipe with
    /// contact and friction, and a 300-segment static solve.
    Cable {
        /// Ticks of 50 ms.
        #[arg(long, default_value_t = 200)]
        ticks: usize,
        #[arg(long)]
        json: bool,
    },
    /// Shortest paths with clearance around the pipe: time and length against the optima.
    Path {
        #[arg(long)]
        json: bool,
    },
    /// The viewpoints coverage planner on the pipe and pipe-rack scenes.
    Coverage {
        /// Plans per scene.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
    /// One camera pose's visibility test against the triangles near its view, on
    /// pipe-network's surface at several refinements (about 0.1 M, 1 M and 4 M triangles).
    Camera {
        /// Edge lengths the surface is refined to (m).
        #[arg(long, value_delimiter = ',', default_value = "0.5,0.11,0.047")]
        edges: Vec<f64>,
        /// Poses measured on every surface.
        #[arg(long, default_value_t = 300)]
        poses: usize,
        #[arg(long)]
        json: bool,
    },
    /// The replanner's latency over the recovery events of a long pipe mission.
    Recovery {
        /// Replay the recovery events of this recording instead of flying a new mission.
        #[arg(long)]
        from: Option<std::path::PathBuf>,
        /// Times each recorded search is repeated in-process (its median is reported).
        #[arg(long, default_value_t = 15)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
    /// MPC solve time, sim step time (with coverage and physical tether), mission speed.
    Sim {
        #[arg(long)]
        json: bool,
    },
    /// SDF map builds (pipe mesh and scan, 5 and 2.5 cm) and the trilinear query time.
    Sdf {
        /// The scan to build from (FC-Planner's pipe, used at 0.1 scale).
        #[arg(long, default_value = "../shared/data/fc-planner-pipe/pipe.pcd")]
        scan: std::path::PathBuf,
        /// Builds per case.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
    /// Long real-time operation of the pipe graph: memory, file descriptors and /dev/shm
    /// entries of every process, sampled, quarter by quarter.
    Soak {
        /// Length of the run (min).
        #[arg(long, default_value_t = 30.0)]
        minutes: f64,
        /// Sampling period (s).
        #[arg(long, default_value_t = 30.0)]
        every: f64,
        #[arg(long)]
        json: bool,
    },
    /// The far side of `bench bus` (started by it).
    #[command(hide = true)]
    Peer {
        #[arg(long)]
        namespace: String,
        #[arg(long)]
        plain: bool,
        #[arg(long, default_value_t = 0)]
        spin_us: u64,
    },
}

pub fn run(what: BenchCommand) -> anyhow::Result<ExitCode> {
    match what {
        BenchCommand::Bus { samples, json } => latency::run(samples, json),
        BenchCommand::Idle { seconds, json } => idle::run(seconds, json),
        BenchCommand::Bridge {
            samples,
            seconds,
            json,
        } => bridge::run(samples, seconds, json),
        BenchCommand::Tether {
            reversal: true,
            track,
            json,
        } => tether::reversal(&track, json),
        BenchCommand::Tether { json, .. } => tether::run(json),
        BenchCommand::Path { json } => path::run(json),
        BenchCommand::Cable { ticks, json } => cable::run(ticks, json),
        BenchCommand::Sim { json } => sim::run(json),
        BenchCommand::Recovery {
            from,
            repeats,
            json,
        } => recovery::run(from.as_deref(), repeats, json),
        BenchCommand::Coverage { repeats, json } => coverage::run(repeats.max(1), json),
        BenchCommand::Camera { edges, poses, json } => camera::run(&edges, poses, json),
        BenchCommand::Sdf {
            scan,
            repeats,
            json,
        } => sdf::run(&scan, repeats.max(1), json),
        BenchCommand::Soak {
            minutes,
            every,
            json,
        } => soak::run(minutes, every, json),
        BenchCommand::Peer {
            namespace,
            plain,
            spin_us,
        } => latency::peer(&namespace, plain, spin_us),
    }?;
    Ok(ExitCode::SUCCESS)
}
