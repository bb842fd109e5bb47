//! The errors of the tether service: its command line, the tether `--resume` names, and a
//! saved tether it cannot go on from. One variant per kind of failure, each displayed as
//! the one-line message a user sees.

use std::path::PathBuf;

use nalgebra::Vector3;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A failure of a crate below, passed on as that crate reported it (a flag out of range,
    /// a `--resume` file that does not read as a tether).
    #[error(transparent)]
    Below(Box<dyn std::error::Error + Send + Sync>),
    #[error("{}: the tether starts at {start:?}, not at the anchor {anchor:?}", path.display())]
    ResumeOffAnchor {
        path: PathBuf,
        start: Vector3<f64>,
        anchor: [f64; 3],
    },
    #[error("{}: a tether needs at least two points", path.display())]
    ResumeTooShort { path: PathBuf },
    #[error("a vertex is not finite")]
    NonFiniteVertex,
    #[error("the saved tether does not start at --anchor")]
    SavedOffAnchor,
    #[error("a tether needs at least two vertices")]
    TooFewVertices,
}

shared_types::passed_on!(Error: shared_types::Error, react_tether_model::Error);
