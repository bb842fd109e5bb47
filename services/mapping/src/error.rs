//! The errors of the mapping service: the scene it is to map and the cache it keeps maps in.
//! One variant per kind of failure, each displayed as the one-line message a user sees.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The `--scene` that does not name a map, or whose map cannot be built or read back.
    #[error("--scene '{scene}': {source}")]
    Scene {
        scene: String,
        #[source]
        source: react_sdf::Error,
    },
    /// The `--cache` directory cannot be made.
    #[error("{}: {source}", path.display())]
    CacheDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}
