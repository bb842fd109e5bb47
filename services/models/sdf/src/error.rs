//! The errors of getting a map: reading scene files and saved maps, checking meshes and grids,
//! building and caching. One variant per kind of failure, each displayed as the one-line
//! message a user sees.

use std::path::PathBuf;

use crate::load::ParseError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file whose content does not parse.
    #[error("{}: {source}", path.display())]
    Parse {
        path: PathBuf,
        #[source]
        source: ParseError,
    },
    /// A scene file whose extension names no format this crate reads.
    #[error(
        "{}: unknown scene format (expected .pcd, .ply, .obj or .stl)",
        path.display()
    )]
    UnknownFormat { path: PathBuf },
    /// A `scene:NAME` that names no built-in scene.
    #[error(
        "unknown scene '{name}': the built-in scenes are {}",
        crate::scene::BUILTIN.join(", ")
    )]
    UnknownScene { name: String },
    /// A map spec that is neither a built-in scene nor an existing file.
    #[error(
        "{spec}: no such file (a map is scene:NAME, a .pcd/.ply/.obj/.stl scene or a saved \
         .sdf map)"
    )]
    NoSuchMap { spec: String },
    /// A saved map asked to be built again.
    #[error("{}: a saved map is not rebuilt", path.display())]
    SavedNotRebuilt { path: PathBuf },
    /// A saved map asked for the geometry of its scene.
    #[error("{}: a saved map holds a grid, not the scene's geometry", path.display())]
    SavedHasNoGeometry { path: PathBuf },
    /// A file that does not start with the header of the saved kind it should be.
    #[error("{}: not a REACT {what} file (no {magic} header)", path.display())]
    NotSaved {
        path: PathBuf,
        what: &'static str,
        magic: String,
    },
    /// A saved file of another format version.
    #[error(
        "{}: {what} format version {version}, this build reads version {}: build it again",
        path.display(),
        crate::cache::FORMAT_VERSION
    )]
    SavedVersion {
        path: PathBuf,
        what: &'static str,
        version: u32,
    },
    /// A saved file whose body is not what its header's checksum says (cut short or damaged).
    #[error("{}: corrupt {what}: the checksum does not match", path.display())]
    SavedChecksum { path: PathBuf, what: &'static str },
    /// A saved file whose body does not decode.
    #[error("{}: corrupt {what}: {source}", path.display())]
    SavedDecode {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: bincode::error::DecodeError,
    },
    /// A saved file with bytes after its body.
    #[error("{}: corrupt {what}: trailing bytes", path.display())]
    SavedTrailingBytes { path: PathBuf, what: &'static str },
    /// A saved coverage surface with a triangle whose corner is not among its vertices.
    #[error("{}: corrupt coverage surface: triangle {triangle} has no such vertex", path.display())]
    SurfaceIndex { path: PathBuf, triangle: usize },
    /// A saved coverage surface with a vertex that is not finite.
    #[error("{}: corrupt coverage surface: a vertex is not finite", path.display())]
    SurfaceNotFinite { path: PathBuf },
    /// A saved map whose dims do not match its values (or have an axis of fewer than 2).
    #[error("{}: corrupt map: dims {dims:?} do not match {values} values", path.display())]
    MapDims {
        path: PathBuf,
        dims: [u32; 3],
        values: usize,
    },
    /// A saved map whose voxel size is not positive or whose origin is not finite.
    #[error("{}: corrupt map: bad voxel size or origin", path.display())]
    MapPlacement { path: PathBuf },
    /// A saved map with a NaN voxel.
    #[error("{}: corrupt map: voxel {voxel} is NaN", path.display())]
    MapNan { path: PathBuf, voxel: usize },
    /// A build that does not encode for saving.
    #[error("{}: {source}", path.display())]
    SavedEncode {
        path: PathBuf,
        #[source]
        source: bincode::error::EncodeError,
    },
    /// A received grid whose slice does not hold its header's voxels.
    #[error("map/sdf: dims {dims:?} need {need} voxels, the slice has {have}")]
    GridLength {
        dims: [u32; 3],
        need: usize,
        have: usize,
    },
    /// A received grid whose voxel size is not positive.
    #[error("map/sdf: voxel size {voxel_size} is not positive")]
    GridVoxelSize { voxel_size: f64 },
    /// A received grid too thin to interpolate in.
    #[error("map/sdf: dims {dims:?}: every axis needs at least 2 voxels")]
    GridTooThin { dims: [u32; 3] },
    /// A grid that would hold more voxels than [`MAX_VOXELS`](crate::build::MAX_VOXELS).
    #[error(
        "a grid of {voxel} m voxels over {:.1} x {:.1} x {:.1} m would hold {total:.3e} \
         voxels, more than {}: use a coarser --voxel or a smaller --margin",
        extent[0],
        extent[1],
        extent[2],
        crate::build::MAX_VOXELS
    )]
    GridTooLarge {
        voxel: f64,
        extent: [f64; 3],
        total: f64,
    },
    /// A scene with nothing in it to build a grid around.
    #[error("the scene is empty")]
    EmptyScene,
    /// A scene whose parts have no triangles.
    #[error("the scene has no triangles")]
    NoTriangles,
    /// A scene part parry3d refuses as a triangle mesh.
    #[error("part {part}: {source}")]
    MeshPart {
        part: usize,
        #[source]
        source: parry3d::shape::TriMeshBuilderError,
    },
    /// A mesh vertex with a NaN or infinite coordinate.
    #[error("vertex {vertex} has a coordinate that is not finite")]
    NonFiniteVertex { vertex: usize },
    /// A triangle naming a vertex the mesh does not have.
    #[error("triangle {triangle} names vertex {corners:?}, the mesh has {vertices} vertices")]
    BadVertexIndex {
        triangle: usize,
        corners: [u32; 3],
        vertices: usize,
    },
    /// A mesh with an edge not shared by exactly two consistently wound triangles.
    #[error(
        "the mesh is not closed: edge {from}-{to} is not shared by exactly two consistently \
         wound triangles"
    )]
    NotClosed { from: u32, to: u32 },
    /// A closed mesh wound the wrong way round.
    #[error("the mesh's triangles face inwards (enclosed volume {volume:.3e} m³)")]
    FacesInwards { volume: f64 },
    /// A build option out of range.
    #[error("--margin {margin} must not be negative")]
    NegativeMargin { margin: f64 },
    /// A shared helper's error: a build option that is not positive, a recorded map message
    /// that does not decode.
    #[error(transparent)]
    Shared(#[from] shared_types::Error),
}
