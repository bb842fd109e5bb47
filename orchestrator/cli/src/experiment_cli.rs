//! `react experiment NAME`: one scene and coverage plan flown by REACT and by the baseline;
//! `react experiment sweep NAME`: that for every seed and L_max of a grid
//! ([`react_lab::experiment`]).

use std::path::PathBuf;

use react_lab::experiment::Overrides;
use react_lab::experiment::sweep::Sweep;

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    command: Option<ExperimentCommand>,
    /// `pipe-sim` (the paper's simulation study) or `basin` (its real-world test).
    #[arg(required = true)]
    name: Option<String>,
    #[command(flatten)]
    flags: Flags,
    /// Another tether length limit L_max (m).
    #[arg(long)]
    lmax: Option<f64>,
    /// Another seed for both runs.
    #[arg(long)]
    seed: Option<u64>,
    /// Also print `metrics.json` on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Subcommand, Debug)]
enum ExperimentCommand {
    /// Fly the experiment for every seed and L_max given, `-j` runs at a time, and write
    /// `sweep.csv` and plots of total time, longest tether and coverage against L_max.
    Sweep {
        /// `pipe-sim` or `basin`.
        name: String,
        /// The seeds, `A..B` (both included).
        #[arg(long, value_parser = parse_seeds, default_value = "7..7")]
        seeds: (u64, u64),
        /// The tether length limits L_max (m), comma-separated.
        #[arg(long, value_delimiter = ',', required = true)]
        lmax: Vec<f64>,
        /// Experiments flown at once (each flies its two runs at once).
        #[arg(short = 'j', long, default_value_t = 1)]
        jobs: usize,
        #[command(flatten)]
        flags: Flags,
    },
}

/// What a command line changes of a built-in experiment, flown once or swept.
#[derive(clap::Args, Debug)]
struct Flags {
    /// Where to write the results [default: recordings/NAME, or recordings/NAME-sweep].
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
    /// A flag for both graphs' replanner, e.g. `--replanner-arg=--look-ahead` (repeatable).
    #[arg(long = "replanner-arg", allow_hyphen_values = true)]
    replanner_args: Vec<String>,
    /// Where the maps, coverage surfaces and plans built for experiments are kept and
    /// reused [default: $XDG_CACHE_HOME/react, else ~/.cache/react].
    #[arg(long)]
    cache: Option<PathBuf>,
    /// The sim's tether is the physical cable (weight, drag, contact, friction), judged
    /// against the taut model in `metrics.json`, instead of the model with a spring.
    #[arg(long)]
    cable: bool,
    /// Pay the cable out from a winch holding 2 N, up to the physical tether length (60 m
    /// unless given); implies --cable.
    #[arg(long)]
    winch: bool,
    /// The cable's static friction at contacts [default: 0.3]; implies --cable.
    #[arg(long)]
    friction: Option<f64>,
    /// Where the cable is attached on the vehicle, `X,Y,Z` from its centre in the body
    /// frame (m; forward, right, down) [default: the centre]; implies --cable. Off the
    /// centre its pull turns the vehicle too.
    #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3)]
    cable_attach: Option<[f64; 3]>,
    /// The physical tether length L_phys (m).
    #[arg(long)]
    tether_length: Option<f64>,
}

impl Flags {
    fn overrides(self, lmax: Option<f64>, seed: Option<u64>) -> Overrides {
        Overrides {
            out: self.out,
            scene: self.scene,
            plan: self.plan,
            scale: self.scale,
            home: self.home,
            voxel: self.voxel,
            waypoints: self.waypoints,
            lmax,
            seed,
            replanner_args: self.replanner_args,
            cache: self.cache,
            cable: self.cable,
            winch: self.winch,
            friction: self.friction,
            cable_attach: self.cable_attach,
            tether_length: self.tether_length,
        }
    }
}

/// `A..B`, both included, A ≤ B.
fn parse_seeds(text: &str) -> Result<(u64, u64), String> {
    let bad = || format!("'{text}': seeds are A..B, two whole numbers with A ≤ B");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b): (u64, u64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > b {
        return Err(bad());
    }
    Ok((a, b))
}

pub fn run(args: ExperimentArgs) -> anyhow::Result<()> {
    match args.command {
        Some(ExperimentCommand::Sweep {
            name,
            seeds,
            lmax,
            jobs,
            flags,
        }) => {
            let sweep = Sweep { seeds, lmax, jobs };
            react_lab::experiment::sweep::run(&name, &sweep, &flags.overrides(None, None))?;
        }
        None => {
            let name = args.name.expect("clap requires NAME without a subcommand");
            let overrides = args.flags.overrides(args.lmax, args.seed);
            react_lab::experiment::run(&name, &overrides, args.json)?;
        }
    }
    Ok(())
}
