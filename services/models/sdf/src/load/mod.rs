//! Scene files: PCD point clouds, PLY clouds or meshes, OBJ and STL meshes.
//!
//! Each parser takes the file's bytes, so it can be tested and fuzzed without files; [`load`]
//! reads the file, picks the parser by extension and names the file in every error.

mod lzf;
mod obj;
mod pcd;
mod ply;
mod stl;

use std::fmt;
use std::path::Path;

use crate::Error;
pub use crate::mesh::Cloud;
use crate::mesh::{Transform, TriangleMesh};

/// What a scene file holds.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    Cloud(Cloud),
    Mesh(TriangleMesh),
}

impl Input {
    pub fn transform(&mut self, transform: &Transform) {
        match self {
            Input::Cloud(c) => c.transform(transform),
            Input::Mesh(m) => m.transform(transform),
        }
    }
}

/// A problem in a file's content, with the line it is on when the format has lines. The
/// parsers know no file name: [`load`] wraps this in an [`Error::Parse`] naming the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    pub line: Option<usize>,
    pub message: String,
}

impl ParseError {
    pub fn new(message: impl Into<String>) -> Self {
        ParseError {
            line: None,
            message: message.into(),
        }
    }

    pub fn at(line: usize, message: impl Into<String>) -> Self {
        ParseError {
            line: Some(line),
            message: message.into(),
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ParseError {}

/// The header line starting at byte `at` (line `number`), trimmed, and where the next line
/// starts; `None` at the end of the bytes. PCD and PLY headers are text lines before data
/// that may be binary.
fn header_line(
    bytes: &[u8],
    at: usize,
    number: usize,
) -> Result<Option<(usize, &str)>, ParseError> {
    if at >= bytes.len() {
        return Ok(None);
    }
    let end = bytes[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |n| at + n);
    let line = std::str::from_utf8(&bytes[at..end])
        .map_err(|_| ParseError::at(number, "the header is not text"))?
        .trim();
    Ok(Some(((end + 1).min(bytes.len()), line)))
}

/// The scene file formats, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Pcd,
    Ply,
    Obj,
    Stl,
}

impl Format {
    pub fn of(path: &Path) -> Result<Format, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("pcd") => Ok(Format::Pcd),
            Some("ply") => Ok(Format::Ply),
            Some("obj") => Ok(Format::Obj),
            Some("stl") => Ok(Format::Stl),
            _ => Err(Error::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Parses a file's bytes in `format`, rejecting files with nothing in them.
pub fn parse(format: Format, bytes: &[u8]) -> Result<Input, ParseError> {
    let input = match format {
        Format::Pcd => Input::Cloud(pcd::parse(bytes)?),
        Format::Ply => ply::parse(bytes)?,
        Format::Obj => obj::parse(bytes)?,
        Format::Stl => Input::Mesh(stl::parse(bytes)?),
    };
    let empty = match &input {
        Input::Cloud(c) if c.points.is_empty() && c.dropped > 0 => {
            return Err(ParseError::new(format!(
                "all {} points have NaN or infinite coordinates",
                c.dropped
            )));
        }
        Input::Cloud(c) => c.points.is_empty(),
        Input::Mesh(m) => m.triangles.is_empty(),
    };
    if empty {
        return Err(ParseError::new("the file holds no points or triangles"));
    }
    Ok(input)
}

/// Reads a scene file and places it in the world.
pub fn load(path: &Path, transform: &Transform) -> Result<Input, Error> {
    let bytes = std::fs::read(path).map_err(shared_types::Error::io_at(path))?;
    load_bytes(path, &bytes, transform)
}

/// As [`load`], for a file already read (`bytes` are `path`'s, named in errors).
pub fn load_bytes(path: &Path, bytes: &[u8], transform: &Transform) -> Result<Input, Error> {
    let format = Format::of(path)?;
    let mut input = parse(format, bytes).map_err(|source| Error::Parse {
        path: path.to_path_buf(),
        source,
    })?;
    input.transform(transform);
    Ok(input)
}
