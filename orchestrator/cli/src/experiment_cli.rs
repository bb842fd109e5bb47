//! `react experiment NAME`: one scene and coverage plan flown by REACT and by the baseline
//! ([`react_lab::experiment`]).

use std::path::PathBuf;

use react_lab::experiment::Overrides;

#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// `pipe-sim` (the paper's simulation study) or `basin` (its real-world test).
    name: String,
    /// Where to write the results [default: recordings/NAME].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Another scene: a built-in name or a .pcd/.ply/.obj/.stl file.
    #[arg(long)]
    scene: Option<String>,
    /// Another coverage plan: `viewpoints`, `helix`, `fc-planner:FILE` or `csv:FILE`.
    #[arg(long)]
    plan: Option<String>,
    /// Scale of the scene file's and the trajectory file's coordinates.
    #[arg(long)]
    scale: Option<f64>,
    /// Another deployment point `X,Y,Z` (m).
    #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3)]
    home: Option<[f64; 3]>,
    /// Another voxel edge for the maps (m): coarser builds faster.
    #[arg(long)]
    voxel: Option<f64>,
    /// Fly only the plan's first N waypoints: a shortened mission.
    #[arg(long)]
    waypoints: Option<usize>,
    /// Another tether length limit L_max (m).
    #[arg(long)]
    lmax: Option<f64>,
    /// Another seed for both runs.
    #[arg(long)]
    seed: Option<u64>,
    /// A flag for both graphs' replanner, e.g. `--replanner-arg=--look-ahead` (repeatable).
    #[arg(long = "replanner-arg", allow_hyphen_values = true)]
    replanner_args: Vec<String>,
    /// Where the maps, coverage surfaces and plans built for experiments are kept and
    /// reused [default: $XDG_CACHE_HOME/react, else ~/.cache/react].
    #[arg(long)]
    cache: Option<std::path::PathBuf>,
    /// Also print `metrics.json` on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ExperimentArgs) -> anyhow::Result<()> {
    let overrides = Overrides {
        out: args.out,
        scene: args.scene,
        plan: args.plan,
        scale: args.scale,
        home: args.home,
        voxel: args.voxel,
        waypoints: args.waypoints,
        lmax: args.lmax,
        seed: args.seed,
        replanner_args: args.replanner_args,
        cache: args.cache,
    };
    react_lab::experiment::run(&args.name, &overrides, args.json)?;
    Ok(())
}
