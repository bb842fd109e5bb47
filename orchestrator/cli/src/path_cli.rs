//! `react path`: one shortest path with clearance, from the command line.

use std::path::PathBuf;
use std::time::Instant;

use nalgebra::Vector3;
use react_paths::shortest::{PathError, path_length, shortest_path};
use shared_types::service::{parse_vec3, require_positive};

#[derive(clap::Args, Debug)]
pub struct PathArgs {
    #[command(flatten)]
    map: react_lab::map_args::MapArgs,
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    start: [f64; 3],
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    goal: [f64; 3],
    /// Distance the path keeps from every surface (m).
    #[arg(long, default_value_t = 0.3)]
    clearance: f64,
    /// Write the path here as `x,y,z` rows.
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

pub fn run(args: &PathArgs) -> anyhow::Result<()> {
    require_positive("--clearance", args.clearance)?;
    let grid = args.map.load()?;
    let field = grid.view();
    let started = Instant::now();
    let result = shortest_path(
        &field,
        Vector3::from(args.start),
        Vector3::from(args.goal),
        args.clearance,
    );
    let time_ms = started.elapsed().as_secs_f64() * 1e3;
    let path = match result {
        Ok(path) => Some(path),
        Err(PathError::Unreachable) => None,
        // An end in collision or off the map is bad input, not an answer.
        Err(e) => return Err(e.into()),
    };
    if let (Some(out), Some(path)) = (&args.out, &path) {
        react_tether_model::points::write_csv(out, path.iter().map(|p| [p.x, p.y, p.z]))?;
    }
    let length = path.as_deref().map(path_length);
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "reached": path.is_some(),
                "length": length,
                "time_ms": time_ms,
                "points": path.as_ref().map_or(0, Vec::len),
            })
        );
    } else if let Some(length) = length {
        println!(
            "path of {length:.4} m through {} points in {time_ms:.2} ms",
            path.map_or(0, |p| p.len())
        );
    } else {
        println!(
            "no path keeps {} m clearance from start to goal ({time_ms:.2} ms)",
            args.clearance
        );
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct RecoverArgs {
    #[command(flatten)]
    map: react_lab::map_args::MapArgs,
    /// The current tether: `x,y,z` rows from the anchor to the vehicle.
    #[arg(long)]
    tether: PathBuf,
    /// The waypoint to reach.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    waypoint: [f64; 3],
    /// Tether length limit L_max (m).
    #[arg(long)]
    lmax: f64,
    /// Clearance of the tether and of the path (m).
    #[arg(long, default_value_t = 0.2)]
    clearance: f64,
    /// Where to go when no pivot keeps the tether within L_max.
    #[arg(long, value_enum, default_value_t = react_replanner::recovery::SoftLimit::Direct)]
    soft_limit: react_replanner::recovery::SoftLimit,
    /// Write the recovery path here as `x,y,z` rows.
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

/// `react recover`: one disentanglement search from a given tether.
pub fn recover(args: &RecoverArgs) -> anyhow::Result<()> {
    require_positive("--lmax", args.lmax)?;
    require_positive("--clearance", args.clearance)?;
    let grid = args.map.load()?;
    let field = grid.view();
    let nodes = react_tether_model::points::read_csv(&args.tether)?;
    let params = react_tether_model::taut::TetherParams {
        clearance: args.clearance,
        delta: args.map.voxel,
    };
    let tether =
        react_tether_model::taut::TautTether::from_vertices(nodes, params).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: a tether needs at least two points",
                args.tether.display()
            )
        })?;
    let started = Instant::now();
    let limits = react_replanner::recovery::Limits {
        l_max: args.lmax,
        clearance: args.clearance,
        soft_limit: args.soft_limit,
    };
    let recovery =
        react_replanner::recovery::search(&field, &tether, Vector3::from(args.waypoint), &limits)?;
    let time_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(out) = &args.out {
        react_tether_model::points::write_csv(out, recovery.path.iter().map(|p| [p.x, p.y, p.z]))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "pivot_index": recovery.pivot,
                "predicted_length": recovery.predicted_length,
                "soft_limit": recovery.soft_limit,
                "pivots_tried": recovery.evaluated,
                "points": recovery.path.len(),
                "time_ms": time_ms,
            })
        );
    } else {
        match recovery.pivot {
            Some(pivot) => println!(
                "retrace to tether vertex {pivot}, then on: predicted tether {:.3} m ({} pivots tried, {time_ms:.2} ms)",
                recovery.predicted_length, recovery.evaluated
            ),
            None => println!(
                "soft limit: no pivot keeps the tether within {} m; straight on, predicted {:.3} m ({time_ms:.2} ms)",
                args.lmax, recovery.predicted_length
            ),
        }
    }
    Ok(())
}
