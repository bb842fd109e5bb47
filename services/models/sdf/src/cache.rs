//! Saved maps: a built grid in a file with a versioned header and the hash of what it was
//! built from, so a build whose inputs and parameters hash the same is read back instead.
//!
//! Layout: the magic `REACTSDF`, the format version (u32 LE), the build key (u64 LE), then the
//! [`SavedMap`] encoded with bincode 2 (serde, standard configuration).

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Error;
use crate::sdf::SdfGrid;

const MAGIC: &[u8; 8] = b"REACTSDF";
/// Bumped whenever the layout or the builders' output changes, which voids old caches.
pub const FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 8;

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

/// Writes `map` under `key`, atomically: a reader never sees half a file.
pub fn save(path: &Path, key: u64, map: &SavedMap) -> Result<(), Error> {
    // Every failure names the map, not the partial file beside it.
    let fail = shared_types::Error::io_at(path);
    let body =
        bincode::serde::encode_to_vec(map, bincode::config::standard()).map_err(|source| {
            Error::MapEncode {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let partial = path.with_extension("partial");
    let mut file = std::fs::File::create(&partial).map_err(fail)?;
    file.write_all(MAGIC)
        .and_then(|_| file.write_all(&FORMAT_VERSION.to_le_bytes()))
        .and_then(|_| file.write_all(&key.to_le_bytes()))
        .and_then(|_| file.write_all(&body))
        .and_then(|_| file.sync_all())
        .map_err(fail)?;
    Ok(std::fs::rename(&partial, path).map_err(fail)?)
}

/// The build key a saved map was written under, if `bytes` is a map file of this version.
pub fn key_of(bytes: &[u8]) -> Option<u64> {
    if bytes.len() < HEADER_LEN || &bytes[..8] != MAGIC {
        return None;
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().ok()?);
    (version == FORMAT_VERSION).then(|| u64::from_le_bytes(bytes[12..20].try_into().unwrap()))
}

/// Whether a file starts like a saved map (of any version).
pub fn is_map_file(path: &Path) -> bool {
    let mut magic = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok_and(|_| &magic == MAGIC)
}

/// Reads a saved map, checking its header and that its grid is consistent.
pub fn load(path: &Path) -> Result<(u64, SavedMap), Error> {
    let path_buf = || path.to_path_buf();
    let bytes = std::fs::read(path).map_err(shared_types::Error::io_at(path))?;
    if bytes.len() < HEADER_LEN || &bytes[..8] != MAGIC {
        return Err(Error::NotAMap { path: path_buf() });
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(Error::MapVersion {
            path: path_buf(),
            version,
        });
    }
    let key = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    let (map, used): (SavedMap, usize) =
        bincode::serde::decode_from_slice(&bytes[HEADER_LEN..], bincode::config::standard())
            .map_err(|source| Error::MapDecode {
                path: path_buf(),
                source,
            })?;
    if HEADER_LEN + used != bytes.len() {
        return Err(Error::MapTrailingBytes { path: path_buf() });
    }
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

/// The build key's hash.
pub type KeyHasher = shared_types::digest::Fnv1a;
