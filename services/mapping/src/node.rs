//! The map a mapping node publishes: built once at start, then grown online by obstacle
//! points, each growth a new sample of `map/sdf`.

use std::path::PathBuf;

use react_sdf::build::add_points;
use react_sdf::map::{BuildOptions, MapSource, cache_path, obtain_from};
use react_sdf::sdf::SdfGrid;
use shared_types::{ObstaclePoints, SdfHeader, Stamp};

use crate::Error;

#[derive(clap::Parser, Debug)]
#[command(
    version,
    about = "Publishes the scene's signed distance field on map/sdf"
)]
pub struct Args {
    /// The scene: a built-in name (`pipe`, `pipe-rack`, `pipe-network`, also as
    /// `scene:NAME`), a .pcd/.ply/.obj/.stl file, or a map saved by `react sdf build`.
    #[arg(long, default_value = "pipe")]
    pub scene: String,
    #[command(flatten)]
    pub options: BuildOptions,
    /// Reuse builds saved in this directory (one file per hash of inputs and options).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

pub struct MappingNode {
    grid: SdfGrid,
    /// Sequence of the map sample last published, and the points message that caused it.
    seq: u64,
    cause: u64,
    /// Points received since the map last grew, and the newest message they came in.
    pending: Vec<[f64; 3]>,
    pending_cause: Option<u64>,
}

impl MappingNode {
    /// Builds the scene the arguments name, or reads it back from `--cache`.
    pub fn build(args: &Args) -> Result<MappingNode, Error> {
        let spec = MapSource::spec_of_scene(&args.scene);
        let scene_error = |source: react_sdf::Error| Error::Scene {
            scene: args.scene.clone(),
            source,
        };
        let source = MapSource::parse(&spec).map_err(scene_error)?;
        let reuse = match &args.cache {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|source| Error::CacheDir {
                    path: dir.clone(),
                    source,
                })?;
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
        Ok(MappingNode {
            grid: map.grid,
            seq: 1,
            cause: 0,
            pending: Vec::new(),
            pending_cause: None,
        })
    }

    pub fn grid(&self) -> &SdfGrid {
        &self.grid
    }

    /// The header of the map as it stands.
    pub fn header(&self) -> SdfHeader {
        SdfHeader {
            stamp: Stamp::new(self.seq, 0, self.cause),
            ..self.grid.header()
        }
    }

    /// Queues an obstacle-points message; [`MappingNode::grow`] adds them all in one pass.
    pub fn on_points(&mut self, update: &ObstaclePoints) {
        let count = update.count as usize;
        let points = update.points[..count].iter().map(|p| p.map(f64::from));
        self.pending.extend(points);
        self.pending_cause = Some(update.stamp.seq);
    }

    /// Adds the queued points to the map; whether it grew, and so must go out again.
    pub fn grow(&mut self) -> bool {
        let Some(cause) = self.pending_cause.take() else {
            return false;
        };
        let added = add_points(&mut self.grid, &std::mem::take(&mut self.pending));
        if added == 0 {
            return false;
        }
        self.seq += 1;
        self.cause = cause;
        tracing::info!(
            added,
            seq = self.seq,
            "added obstacle points and republished"
        );
        true
    }
}
