//! `react-mapping`: builds the scene's SDF (or reads a saved one) and publishes it on
//! `map/sdf` (latched); obstacle points arriving on `map/points` are added to the map, which
//! is then republished, so the map grows online.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use react_sdf::build::add_points;
use react_sdf::map::{BuildOptions, MapSource, cache_path, obtain_from};
use shared_types::service::run_main;
use shared_types::topics::MAP_POINTS;
use shared_types::{Bus, Flow, SdfHeader, Stamp, Valid};

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Publishes the scene's signed distance field on map/sdf"
)]
struct Args {
    /// The scene: a built-in name (`pipe`, `pipe-rack`, `pipe-network`, also as
    /// `scene:NAME`), a .pcd/.ply/.obj/.stl file, or a map saved by `react sdf build`.
    #[arg(long, default_value = "pipe")]
    scene: String,
    #[command(flatten)]
    options: BuildOptions,
    /// Reuse builds saved in this directory (one file per hash of inputs and options).
    #[arg(long)]
    cache: Option<PathBuf>,
}

fn main() -> ExitCode {
    run_main("react-mapping", || {
        let args = Args::parse();
        let spec = MapSource::spec_of_scene(&args.scene);
        let scene_error = |e: String| format!("--scene '{}': {e}", args.scene);
        let source = MapSource::parse(&spec).map_err(scene_error)?;
        let reuse = match &args.cache {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                Some(cache_path(dir, &source, &args.options).map_err(scene_error)?)
            }
            None => None,
        };
        let map =
            obtain_from(&source, &spec, &args.options, reuse.as_deref()).map_err(scene_error)?;
        for warning in &map.warnings {
            tracing::warn!("{spec}: {warning}");
        }
        tracing::info!(
            dims = ?map.grid.dims,
            voxel = map.grid.voxel_size,
            cached = map.cached,
            build_ms = map.build_seconds * 1e3,
            "map ready"
        );
        let mut grid = map.grid;
        let bus = Bus::from_env("mapping")?;
        let publisher = bus.map_publisher(grid.values.len())?;
        let updates = bus.subscriber(&MAP_POINTS)?;
        let mut seq = 1;
        let publish = |grid: &react_sdf::sdf::SdfGrid, seq: u64, cause: u64| {
            let header = SdfHeader {
                stamp: Stamp::new(seq, 0, cause),
                ..grid.header()
            };
            publisher.send_with(&header, |values| values.copy_from_slice(&grid.values))
        };
        publish(&grid, seq, 0)?;
        bus.set_ready()?;
        let mut rejected = shared_types::service::Rejections::on(MAP_POINTS.name);
        bus.event_loop()
            .serve(&publisher)
            .wake_on(&updates)
            .run(|_| {
                // Everything that arrived since the last wake-up, added in one pass.
                let (mut points, mut last_seq) = (Vec::new(), None);
                while let Some(update) = updates.receive()? {
                    if let Some(why) = update.problem() {
                        rejected.reject(update.stamp.seq, &why);
                        continue;
                    }
                    let count = update.count as usize;
                    points.extend(update.points[..count].iter().map(|p| p.map(f64::from)));
                    last_seq = Some(update.stamp.seq);
                }
                if let Some(cause) = last_seq {
                    let added = add_points(&mut grid, &points);
                    if added > 0 {
                        seq += 1;
                        publish(&grid, seq, cause)?;
                        tracing::info!(added, seq, "added obstacle points and republished");
                    }
                }
                Ok(Flow::Continue)
            })?;
        Ok(())
    })
}
