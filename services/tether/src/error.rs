//! The errors of the tether service: its command line, the tether `--resume` names, and a
//! saved tether it cannot go on from. One variant per kind of failure, each displayed as
//! the one-line message a user sees.

use std::path::PathBuf;

use nalgebra::Vector3;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A flag out of range.
    #[error(transparent)]
    Shared(#[from] shared_types::Error),
    /// The `--resume` file does not read as a tether.
    #[error(transparent)]
    TetherModel(#[from] react_tether_model::Error),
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
