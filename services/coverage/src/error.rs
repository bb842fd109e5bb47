//! The errors of the coverage sources: their options, the plan and trajectory files they
//! read, and plans that cannot be made. One variant per kind of failure, each displayed as
//! the one-line message a user sees.

use std::path::PathBuf;

use nalgebra::Vector3;
use react_paths::path_error::PathError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A failure of a crate below, passed on as that crate reported it (a flag out of range,
    /// the camera's settings, the scene's coverage surface).
    #[error(transparent)]
    Below(Box<dyn std::error::Error + Send + Sync>),
    /// The `--scene` that does not name a map, or whose map cannot be had.
    #[error("--scene {source}")]
    Scene {
        #[source]
        source: react_sdf::Error,
    },
    #[error("--source {kind} needs --file")]
    NeedsFile { kind: String },
    #[error("the plan has no waypoints")]
    NoWaypoints,
    #[error("{count} waypoints exceed the capacity of {capacity}")]
    TooManyWaypoints { count: usize, capacity: usize },
    /// A line of a plan or trajectory, numbered from 1, that does not parse.
    #[error("line {line}: {message}")]
    Line { line: usize, message: String },
    #[error("the trajectory has no samples")]
    NoSamples,
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A line of the file at `path` that does not parse.
    #[error("{}:{line}: {message}", path.display())]
    FileLine {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A file whose contents are refused as a whole (it holds nothing), named
    /// `path:message` as a refused line is named `path:line: message`.
    #[error("{}:{source}", path.display())]
    File {
        path: PathBuf,
        #[source]
        source: Box<Error>,
    },
    #[error("helix: the axis start and end coincide")]
    HelixAxisCoincides,
    #[error("helix: radius {radius} must be positive")]
    HelixRadius { radius: f64 },
    #[error("helix: turns {turns} must be positive")]
    HelixTurns { turns: f64 },
    #[error("helix: at least 3 points per turn are needed")]
    HelixPointsPerTurn,
    #[error("helix: pitch {pitch} must be positive")]
    HelixPitch { pitch: f64 },
    #[error("--target {target}: must be in (0, 1]")]
    Target { target: f64 },
    #[error("--candidates must be at least 1")]
    NoCandidates,
    #[error(
        "the deployment point {home:?} is {distance:.2} m from a surface, within the clearance {clearance} m"
    )]
    HomeTooClose {
        home: Vector3<f64>,
        distance: f64,
        clearance: f64,
    },
    #[error("no candidate viewpoint keeps the clearance")]
    NoClearCandidate,
    #[error("no clear way from {from:?} to {to:?}: {source}")]
    NoClearWay {
        from: Vector3<f64>,
        to: Vector3<f64>,
        #[source]
        source: PathError,
    },
    #[error("some viewpoints cannot be reached with the clearance")]
    Unreachable,
}

impl Error {
    /// This error of the contents of the file at `path`, named as `path:line: ...`.
    pub(crate) fn in_file(self, path: PathBuf) -> Error {
        match self {
            Error::Line { line, message } => Error::FileLine {
                path,
                line,
                message,
            },
            other => Error::File {
                path,
                source: Box::new(other),
            },
        }
    }
}

shared_types::passed_on!(Error: shared_types::Error, react_camera::Error, react_sdf::Error);
