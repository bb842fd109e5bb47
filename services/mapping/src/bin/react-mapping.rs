//! `react-mapping`: builds the scene's SDF and publishes it once on `map/sdf` (latched).

use std::process::ExitCode;

use clap::Parser;
use react_mapping::scene::Pipe;
use react_mapping::sdf::SdfGrid;
use shared_types::service::{require_positive, run_main};
use shared_types::{Bus, Flow, Stamp};

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Publishes the scene's signed distance field on map/sdf"
)]
struct Args {
    /// Built-in scene. Only `pipe` for now (analytic; mesh and point-cloud input is to come).
    #[arg(long, default_value = "pipe")]
    scene: String,
    /// Voxel edge (m).
    #[arg(long, default_value_t = 0.05)]
    voxel: f64,
    /// Free space kept around the scene's bounding box (m).
    #[arg(long, default_value_t = 1.0)]
    margin: f64,
}

fn main() -> ExitCode {
    run_main("react-mapping", || {
        let args = Args::parse();
        if args.scene != "pipe" {
            return Err(format!("--scene '{}': the built-in scenes are: pipe", args.scene).into());
        }
        require_positive("--voxel", args.voxel)?;
        if !(args.margin.is_finite() && args.margin >= 0.0) {
            return Err(format!("--margin {} must not be negative", args.margin).into());
        }
        let pipe = Pipe::BASIN;
        let grid = SdfGrid::sample(&pipe.bounds().expanded(args.margin), args.voxel, |p| {
            pipe.distance(p)
        });
        let bus = Bus::from_env("mapping")?;
        let map = bus.map_publisher(grid.values.len())?;
        let header = shared_types::SdfHeader {
            stamp: Stamp::new(1, 0, 0),
            ..grid.header()
        };
        map.send_with(&header, |values| values.copy_from_slice(&grid.values))?;
        tracing::info!(dims = ?grid.dims, voxel = args.voxel, "published the map");
        bus.set_ready()?;
        bus.event_loop().serve(&map).run(|_| Ok(Flow::Continue))?;
        Ok(())
    })
}
