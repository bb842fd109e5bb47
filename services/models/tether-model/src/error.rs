//! The errors of the tether model's point files: one variant per kind of failure, each
//! displayed as the one-line message a user sees.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A point file that cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A point file that cannot be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A row that is not three finite numbers.
    #[error(
        "{}:{line}: expected three finite numbers x,y,z, got '{text}'",
        path.display()
    )]
    BadRow {
        path: PathBuf,
        line: usize,
        text: String,
    },
    /// A point file with no points in it.
    #[error("{}: no points", path.display())]
    NoPoints { path: PathBuf },
}
