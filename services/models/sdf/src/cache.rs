//! Saved builds: a map's grid, a coverage surface or a coverage plan in a file with a
//! versioned header, the hash of what it was built from and a checksum of its body, so that
//! a build whose inputs, parameters and code hash the same is read back instead, and a
//! damaged file is never used.
//!
//! Layout: an 8-byte magic naming the kind (`REACTSDF`, `REACTSRF`, `REACTPLN`), the format
//! version (u32 LE), the build key (u64 LE), the FNV-1a checksum of the body (u64 LE), then
//! the body encoded with bincode 2 (serde, standard configuration).

use std::io::Write;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::Error;
use crate::mesh::TriangleMesh;
use crate::sdf::SdfGrid;

/// Bumped whenever the layout or the builders' output changes, which voids old files; a
/// change of the code alone is caught by the build key, which hashes the executable.
pub const FORMAT_VERSION: u32 = 2;
const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// One kind of saved file: its magic and the word its errors use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kind {
    pub magic: &'static [u8; 8],
    pub what: &'static str,
}

pub const MAP: Kind = Kind {
    magic: b"REACTSDF",
    what: "map",
};
pub const SURFACE: Kind = Kind {
    magic: b"REACTSRF",
    what: "coverage surface",
};
pub const PLAN: Kind = Kind {
    magic: b"REACTPLN",
    what: "coverage plan",
};

/// A grid and what it was built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedMap {
    /// What the map was built from (`scene:pipe`, a file path), for people reading it.
    pub source: String,
    pub origin: [f64; 3],
    pub voxel_size: f64,
    pub dims: [u32; 3],
    pub signed: bool,
    pub values: Vec<f32>,
}

impl SavedMap {
    pub fn grid(self) -> SdfGrid {
        SdfGrid {
            origin: self.origin,
            voxel_size: self.voxel_size,
            dims: self.dims,
            values: self.values,
        }
    }
}

/// A coverage surface's triangles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedSurface {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl From<&TriangleMesh> for SavedSurface {
    fn from(mesh: &TriangleMesh) -> Self {
        SavedSurface {
            vertices: mesh.vertices.clone(),
            triangles: mesh.triangles.clone(),
        }
    }
}

/// Writes `value` as a file of `kind` under `key`, atomically: a reader never sees half a
/// file.
pub fn save<T: Serialize>(path: &Path, kind: Kind, key: u64, value: &T) -> Result<(), Error> {
    // Every failure names the file, not the partial file beside it.
    let fail = shared_types::Error::io_at(path);
    let body =
        bincode::serde::encode_to_vec(value, bincode::config::standard()).map_err(|source| {
            Error::SavedEncode {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let mut checksum = shared_types::digest::Fnv1a::default();
    checksum.bytes(&body);
    let partial = path.with_extension("partial");
    let mut file = std::fs::File::create(&partial).map_err(fail)?;
    file.write_all(kind.magic)
        .and_then(|_| file.write_all(&FORMAT_VERSION.to_le_bytes()))
        .and_then(|_| file.write_all(&key.to_le_bytes()))
        .and_then(|_| file.write_all(&checksum.finish().to_le_bytes()))
        .and_then(|_| file.write_all(&body))
        .and_then(|_| file.sync_all())
        .map_err(fail)?;
    Ok(std::fs::rename(&partial, path).map_err(fail)?)
}

/// Whether a file starts like a saved file of `kind` (of any version).
pub fn is_file_of(path: &Path, kind: Kind) -> bool {
    let mut magic = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok_and(|_| &magic == kind.magic)
}

/// Whether a file starts like a saved map (of any version).
pub fn is_map_file(path: &Path) -> bool {
    is_file_of(path, MAP)
}

/// Reads a saved file of `kind`: its build key and its value, after checking the header,
/// the checksum and that the body decodes exactly.
pub fn load<T: DeserializeOwned>(path: &Path, kind: Kind) -> Result<(u64, T), Error> {
    let path_buf = || path.to_path_buf();
    let what = kind.what;
    let bytes = std::fs::read(path).map_err(shared_types::Error::io_at(path))?;
    if bytes.len() < HEADER_LEN || &bytes[..8] != kind.magic {
        return Err(Error::NotSaved {
            path: path_buf(),
            what,
            magic: String::from_utf8_lossy(kind.magic).into_owned(),
        });
    }
    let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(Error::SavedVersion {
            path: path_buf(),
            what,
            version,
        });
    }
    let (key, checksum) = (word(12), word(20));
    let body = &bytes[HEADER_LEN..];
    let mut actual = shared_types::digest::Fnv1a::default();
    actual.bytes(body);
    if actual.finish() != checksum {
        return Err(Error::SavedChecksum {
            path: path_buf(),
            what,
        });
    }
    let (value, used): (T, usize) =
        bincode::serde::decode_from_slice(body, bincode::config::standard()).map_err(|source| {
            Error::SavedDecode {
                path: path_buf(),
                what,
                source,
            }
        })?;
    if used != body.len() {
        return Err(Error::SavedTrailingBytes {
            path: path_buf(),
            what,
        });
    }
    Ok((key, value))
}

/// Reads a saved map, checking its header and that its grid is consistent.
pub fn load_map(path: &Path) -> Result<(u64, SavedMap), Error> {
    let path_buf = || path.to_path_buf();
    let (key, map): (u64, SavedMap) = load(path, MAP)?;
    let voxels = map
        .dims
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d as usize));
    if voxels != Some(map.values.len()) || map.dims.iter().any(|&d| d < 2) {
        return Err(Error::MapDims {
            path: path_buf(),
            dims: map.dims,
            values: map.values.len(),
        });
    }
    if !(map.voxel_size > 0.0 && map.voxel_size.is_finite())
        || map.origin.iter().any(|c| !c.is_finite())
    {
        return Err(Error::MapPlacement { path: path_buf() });
    }
    if let Some(voxel) = map.values.iter().position(|v| v.is_nan()) {
        return Err(Error::MapNan {
            path: path_buf(),
            voxel,
        });
    }
    Ok((key, map))
}

/// Reads a saved coverage surface, checking that every triangle's corners exist and every
/// vertex is finite.
pub fn load_surface(path: &Path) -> Result<(u64, TriangleMesh), Error> {
    let (key, saved): (u64, SavedSurface) = load(path, SURFACE)?;
    let n = saved.vertices.len();
    if let Some(triangle) = saved
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::SurfaceIndex {
            path: path.to_path_buf(),
            triangle,
        });
    }
    if saved.vertices.iter().flatten().any(|c| !c.is_finite()) {
        return Err(Error::SurfaceNotFinite {
            path: path.to_path_buf(),
        });
    }
    Ok((
        key,
        TriangleMesh {
            vertices: saved.vertices,
            triangles: saved.triangles,
        },
    ))
}

/// The build key's hash.
pub type KeyHasher = shared_types::digest::Fnv1a;
