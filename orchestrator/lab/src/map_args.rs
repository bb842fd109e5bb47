//! Which map a command or a benchmark works on, and loading it.

use react_sdf::map::BuildOptions;
use react_sdf::sdf::SdfGrid;

use crate::Error;

/// Which map a command works on.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    /// The map: `scene:NAME`, a scene file (.pcd/.ply/.obj/.stl) or a saved map (.sdf).
    #[arg(long)]
    pub map: String,
    /// Voxel size of the map (m), when it is built here.
    #[arg(long, default_value_t = 0.05)]
    pub voxel: f64,
    /// Free space kept around the scene (m), when the map is built here.
    #[arg(long, default_value_t = 3.0)]
    pub margin: f64,
    /// Scale of a scene file's coordinates.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

impl MapArgs {
    pub fn load(&self) -> Result<SdfGrid, Error> {
        let options = BuildOptions {
            voxel: self.voxel,
            margin: self.margin,
            scale: self.scale,
            ..BuildOptions::default()
        };
        Ok(react_sdf::map::obtain(&self.map, &options, None)
            .map_err(|source| Error::Map {
                spec: self.map.clone(),
                source,
            })?
            .grid)
    }
}

/// A built-in scene's map with the command line's defaults (benchmarks).
pub fn load_map(spec: &str, voxel: f64) -> Result<SdfGrid, Error> {
    MapArgs {
        map: spec.to_string(),
        voxel,
        margin: 3.0,
        scale: 1.0,
    }
    .load()
}
