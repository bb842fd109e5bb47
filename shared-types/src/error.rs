//! The errors of the shared service helpers: checkpoints and point logs, command-line values,
//! the clock mode from the environment and recorded map messages. One variant per kind of
//! failure, each displayed as the one-line message a user sees.
//!
//! The bus keeps its own [`BusError`](crate::BusError), the event loop its
//! [`LoopError`](crate::bus::LoopError) and the namespace its
//! [`InvalidRunId`](crate::namespace::InvalidRunId).

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file that cannot be read, written, renamed or removed: a checkpoint, a point log, a
    /// scene or a saved map.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint that does not parse as the node's state, or a state that does not
    /// serialise.
    #[error("{}: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A saved state the node refused to go on from
    /// ([`Durable::restore`](crate::checkpoint::Durable::restore)).
    #[error("{}: {source}", path.display())]
    Restore {
        path: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A line of a point log, other than a torn last one, that is not three finite numbers.
    #[error("{}: line {line}: expected x,y,z, found '{text}'", path.display())]
    PointLogLine {
        path: PathBuf,
        line: usize,
        text: String,
    },
    /// A command-line vector that is not three comma-separated values.
    #[error("'{text}': expected x,y,z")]
    NotVec3 { text: String },
    /// A component of a command-line vector that is not a number.
    #[error("'{text}': '{part}' is not a number")]
    NotANumber { text: String, part: String },
    /// A component of a command-line vector that is infinite or NaN.
    #[error("'{text}': '{part}' is not finite")]
    NotFinite { text: String, part: String },
    /// A command-line number that must be finite and above zero.
    #[error("{flag} {value} must be positive")]
    NotPositive { flag: String, value: f64 },
    /// A clock mode in the environment that is neither `lockstep` nor `realtime`.
    #[error(
        "{}='{value}': expected 'lockstep' or 'realtime'",
        crate::namespace::CLOCK_ENV
    )]
    ClockMode { value: String },
    /// A recorded `map/sdf` message shorter than its header.
    #[error("map/sdf: shorter than its header")]
    MapTooShort,
    /// A recorded `map/sdf` message whose voxels do not fill its header's dims.
    #[error("map/sdf: {bytes} voxel bytes for dims {dims:?}")]
    MapSize { bytes: usize, dims: [u32; 3] },
}

impl Error {
    /// Names the file at `path` in an I/O error on it, for `map_err`.
    pub fn io_at(path: &std::path::Path) -> impl Fn(std::io::Error) -> Error + Copy + '_ {
        move |source| Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Makes `?` pass errors of the crates below on unchanged, as the `Below` variant of a
/// crate's error enum: `passed_on!(Error: react_sdf::Error, shared_types::Error)`. For
/// crates whose own error adds nothing to those of the crates they call; the original error
/// stays reachable by downcasting.
#[macro_export]
macro_rules! passed_on {
    ($error:ident: $($below:ty),* $(,)?) => {
        $(impl From<$below> for $error {
            fn from(error: $below) -> Self {
                $error::Below(Box::new(error))
            }
        })*
    };
}
