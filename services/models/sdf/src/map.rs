//! Getting a map: from a saved map file, or built from a built-in scene or a scene file with
//! the build options, reusing a saved build whose inputs and parameters hash the same.

use std::path::{Path, PathBuf};

use crate::Error;
use crate::build::{BuildParams, Source, build};
use crate::cache::{self, KeyHasher, SavedMap};
use crate::load::{self, Input};
use crate::mesh::{Transform, TriangleMesh};
use crate::scene::Scene;
use crate::sdf::SdfGrid;
use crate::surface;

/// Free space the planning maps of the coverage planner and the sim keep around a scene
/// (m): room for a deployment point a few metres off the structure. A scan's surface is
/// extracted from a map with this margin wherever coverage is counted, so every count is
/// over the same triangles.
pub const PLANNING_MARGIN: f64 = 3.0;

/// The edge length the coverage surface is refined to by default (m), for the sim's count
/// and the viewpoints planner alike, so that a plan covers what is measured. The camera
/// decides a triangle by its centroid, so what matters is the share of the area seen, and
/// that is settled well before the triangles get small against the camera's 1–2 m
/// footprint: on `pipe-network` (0.22 M triangles here, 1.2 M at 0.1 m) an experiment's
/// flights see the same area within 0.002 pp on either cut, and the waypoints of a plan
/// made on this cut see 98.07 % of it and 97.92 % of the 0.1 m one, for a sim tick several
/// times cheaper and a plan made 4× faster.
pub const COVERAGE_RESOLUTION: f64 = 0.3;

/// How a map is built from a scene.
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct BuildOptions {
    /// Voxel edge (m).
    #[arg(long, default_value_t = 0.05)]
    pub voxel: f64,
    /// Free space kept around the scene's bounding box (m).
    #[arg(long, default_value_t = 1.0)]
    pub margin: f64,
    /// Scale applied to a scene file's coordinates (the study's pipe scan is used at 0.1).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Offset added after scaling (m): `X,Y,Z`.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true,
          value_parser = shared_types::service::parse_vec3)]
    pub offset: [f64; 3],
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            voxel: 0.05,
            margin: 1.0,
            scale: 1.0,
            offset: [0.0; 3],
        }
    }
}

impl BuildOptions {
    pub fn check(&self) -> Result<(), Error> {
        shared_types::service::require_positive("--voxel", self.voxel)?;
        shared_types::service::require_positive("--scale", self.scale)?;
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::NegativeMargin {
                margin: self.margin,
            });
        }
        Ok(())
    }

    fn transform(&self) -> Transform {
        Transform {
            scale: self.scale,
            offset: self.offset,
        }
    }
}

/// What a map spec names: `scene:NAME`, a scene file (read once, here: its bytes are both
/// hashed for the build key and parsed), or a saved map.
#[derive(Debug, Clone)]
pub enum MapSource {
    Scene(String),
    File { path: PathBuf, bytes: Vec<u8> },
    Saved(PathBuf),
}

impl MapSource {
    /// A scene as the services' `--scene` takes it — a built-in by its bare name, or a file —
    /// written as a map spec for [`MapSource::parse`]: built-ins as `scene:NAME`.
    pub fn spec_of_scene(scene: &str) -> String {
        if crate::scene::BUILTIN.contains(&scene) {
            format!("scene:{scene}")
        } else {
            scene.to_string()
        }
    }

    pub fn parse(spec: &str) -> Result<MapSource, Error> {
        if let Some(name) = spec.strip_prefix("scene:") {
            Scene::builtin(name)?;
            return Ok(MapSource::Scene(name.to_string()));
        }
        let path = PathBuf::from(spec);
        if cache::is_map_file(&path) {
            return Ok(MapSource::Saved(path));
        }
        if !path.exists() {
            return Err(Error::NoSuchMap {
                spec: spec.to_string(),
            });
        }
        load::Format::of(&path)?;
        let bytes = std::fs::read(&path).map_err(shared_types::Error::io_at(&path))?;
        Ok(MapSource::File { path, bytes })
    }
}

/// A map ready to use, and how it came about.
#[derive(Debug, Clone)]
pub struct Map {
    pub grid: SdfGrid,
    pub signed: bool,
    pub source: String,
    /// Read back from a saved map instead of built.
    pub cached: bool,
    /// Seconds spent building (0 when read back).
    pub build_seconds: f64,
    pub warnings: Vec<String>,
    /// Points dropped from a scan for NaN or infinite coordinates.
    pub dropped_points: usize,
}

impl Map {
    fn from_saved(saved: SavedMap) -> Map {
        Map {
            signed: saved.signed,
            source: saved.source.clone(),
            grid: saved.grid(),
            cached: true,
            build_seconds: 0.0,
            warnings: Vec::new(),
            dropped_points: 0,
        }
    }

    fn from_built(built: crate::build::Built, source: &str, dropped_points: usize) -> Map {
        Map {
            signed: built.signed,
            source: source.to_string(),
            grid: built.grid,
            cached: false,
            build_seconds: built.build_seconds,
            warnings: built.warnings,
            dropped_points,
        }
    }

    /// The level a scan's surface is extracted at: 0 for a signed map; an unsigned one has
    /// no zero crossing, and half a voxel out gives a thin shell round the points.
    fn surface_level(&self) -> f32 {
        if self.signed {
            0.0
        } else {
            0.5 * self.grid.voxel_size as f32
        }
    }
}

/// The key a build of `source` with `options` is saved under: the scene's content (a file's
/// bytes, a built-in scene's name), the options, the format version and the build of the
/// code that runs ([`shared_types::digest::build_id`]).
pub fn build_key(source: &MapSource, options: &BuildOptions) -> Result<u64, Error> {
    build_key_of(source, options, shared_types::digest::build_id())
}

/// As [`build_key`], for the code whose build id is `build`.
pub fn build_key_of(source: &MapSource, options: &BuildOptions, build: u64) -> Result<u64, Error> {
    let mut h = KeyHasher::default();
    h.bytes(&cache::FORMAT_VERSION.to_le_bytes())
        .bytes(&build.to_le_bytes());
    match source {
        MapSource::Scene(name) => {
            h.bytes(b"scene").bytes(name.as_bytes());
        }
        MapSource::File { bytes, .. } => {
            h.bytes(b"file").bytes(bytes);
        }
        MapSource::Saved(path) => {
            return Err(Error::SavedNotRebuilt { path: path.clone() });
        }
    }
    h.number(options.voxel)
        .number(options.margin)
        .number(options.scale);
    for c in options.offset {
        h.number(c);
    }
    Ok(h.finish())
}

/// The scene's geometry: its meshes, or a scan's points.
pub enum SceneGeometry {
    Meshes(Vec<TriangleMesh>),
    Points(load::Cloud),
}

pub fn scene_geometry(source: &MapSource, options: &BuildOptions) -> Result<SceneGeometry, Error> {
    match source {
        MapSource::Scene(name) => Ok(SceneGeometry::Meshes(Scene::builtin(name)?.parts)),
        MapSource::File { path, bytes } => {
            match load::load_bytes(path, bytes, &options.transform())? {
                Input::Mesh(m) => Ok(SceneGeometry::Meshes(vec![m])),
                Input::Cloud(c) => Ok(SceneGeometry::Points(c)),
            }
        }
        MapSource::Saved(path) => Err(Error::SavedHasNoGeometry { path: path.clone() }),
    }
}

/// The map for `spec`: read from a saved map, read back from `reuse` when that file was
/// saved under the same build key, or built (and then saved to `reuse`, if given).
pub fn obtain(spec: &str, options: &BuildOptions, reuse: Option<&Path>) -> Result<Map, Error> {
    obtain_from(&MapSource::parse(spec)?, spec, options, reuse)
}

/// As [`obtain`], for a source already parsed (its file read once for every use).
pub fn obtain_from(
    source: &MapSource,
    spec: &str,
    options: &BuildOptions,
    reuse: Option<&Path>,
) -> Result<Map, Error> {
    options.check()?;
    if let MapSource::Saved(path) = source {
        return Ok(Map::from_saved(cache::load_map(path)?.1));
    }
    let key = build_key(source, options)?;
    // A reuse file saved from other inputs or by other code is rebuilt; a damaged one is
    // rebuilt with a warning.
    let mut warnings = Vec::new();
    if let Some(path) = reuse.filter(|p| p.exists()) {
        match cache::load_map(path) {
            Ok((saved_key, saved)) if saved_key == key => return Ok(Map::from_saved(saved)),
            Ok(_) => {}
            Err(e) => warnings.push(format!("{e}: built again")),
        }
    }
    let params = BuildParams {
        voxel: options.voxel,
        margin: options.margin,
    };
    let geometry = scene_geometry(source, options)?;
    let (built, dropped_points) = match &geometry {
        SceneGeometry::Meshes(parts) => (build(Source::Meshes(parts), params)?, 0),
        SceneGeometry::Points(cloud) => {
            (build(Source::Points(&cloud.points), params)?, cloud.dropped)
        }
    };
    let mut map = Map::from_built(built, spec, dropped_points);
    map.warnings.extend(warnings);
    if let Some(path) = reuse {
        let saved = SavedMap {
            source: map.source.clone(),
            origin: map.grid.origin,
            voxel_size: map.grid.voxel_size,
            dims: map.grid.dims,
            signed: map.signed,
            values: map.grid.values.clone(),
        };
        cache::save(path, cache::MAP, key, &saved)?;
    }
    Ok(map)
}

/// Where a build is cached in `dir`: one file per build key.
pub fn cache_path(
    dir: &Path,
    source: &MapSource,
    options: &BuildOptions,
) -> Result<PathBuf, Error> {
    Ok(dir.join(format!("{:016x}.sdf", build_key(source, options)?)))
}

/// The scene's surface as triangles: a mesh scene's own, or one extracted from the map of a
/// scanned scene.
pub fn surface_mesh(spec: &str, options: &BuildOptions, map: &Map) -> Result<TriangleMesh, Error> {
    match scene_geometry(&MapSource::parse(spec)?, options)? {
        SceneGeometry::Meshes(parts) => {
            let mut mesh = TriangleMesh::default();
            for part in &parts {
                mesh.append(part);
            }
            Ok(mesh)
        }
        SceneGeometry::Points(_) => Ok(surface::extract(&map.grid, map.surface_level())),
    }
}

/// The scene's surface for coverage, refined to edges of at most `max_edge`: a built-in
/// scene's visible surface, a mesh file's triangles, or a scan's surface extracted from its
/// map (`map`, or one built here with `options`).
pub fn coverage_surface(
    source: &MapSource,
    options: &BuildOptions,
    map: Option<&Map>,
    max_edge: f64,
) -> Result<TriangleMesh, Error> {
    match source {
        MapSource::Scene(name) => Ok(Scene::builtin(name)?.surface(max_edge)),
        _ => match scene_geometry(source, options)? {
            SceneGeometry::Meshes(parts) => {
                let mut mesh = TriangleMesh::default();
                for part in &parts {
                    mesh.append(&part.refined(max_edge));
                }
                Ok(mesh)
            }
            SceneGeometry::Points(cloud) => {
                let built;
                let map = match map {
                    Some(map) => map,
                    None => {
                        let params = BuildParams {
                            voxel: options.voxel,
                            margin: options.margin,
                        };
                        let grid = build(Source::Points(&cloud.points), params)?;
                        built = Map::from_built(grid, "", cloud.dropped);
                        &built
                    }
                };
                Ok(surface::extract(&map.grid, map.surface_level()).refined(max_edge))
            }
        },
    }
}

/// A coverage surface ready to use, and how it came about.
#[derive(Debug, Clone)]
pub struct Surface {
    pub mesh: TriangleMesh,
    /// Read back from a saved surface instead of built.
    pub cached: bool,
    /// Seconds spent building (0 when read back).
    pub build_seconds: f64,
    pub warnings: Vec<String>,
}

/// The key the coverage surface of `source` refined to `max_edge` is saved under: the map's
/// key (content, options, format, build) and the refinement.
pub fn surface_key_of(
    source: &MapSource,
    options: &BuildOptions,
    max_edge: f64,
    build: u64,
) -> Result<u64, Error> {
    let mut h = KeyHasher::default();
    h.bytes(b"surface")
        .bytes(&build_key_of(source, options, build)?.to_le_bytes())
        .number(max_edge);
    Ok(h.finish())
}

/// Where the coverage surface of `source` refined to `max_edge` is cached in `dir`.
pub fn surface_cache_path(
    dir: &Path,
    source: &MapSource,
    options: &BuildOptions,
    max_edge: f64,
) -> Result<PathBuf, Error> {
    let key = surface_key_of(source, options, max_edge, shared_types::digest::build_id())?;
    Ok(dir.join(format!("{key:016x}.surface")))
}

/// The coverage surface of `source` ([`coverage_surface`]): read back from `reuse` when that
/// file was saved under the same key, or built (and then saved to `reuse`, if given). A
/// damaged file is built again, with a warning.
pub fn obtain_surface(
    source: &MapSource,
    options: &BuildOptions,
    map: Option<&Map>,
    max_edge: f64,
    reuse: Option<&Path>,
) -> Result<Surface, Error> {
    let key = surface_key_of(source, options, max_edge, shared_types::digest::build_id())?;
    let mut warnings = Vec::new();
    if let Some(path) = reuse.filter(|p| p.exists()) {
        match cache::load_surface(path) {
            Ok((saved_key, mesh)) if saved_key == key => {
                return Ok(Surface {
                    mesh,
                    cached: true,
                    build_seconds: 0.0,
                    warnings,
                });
            }
            Ok(_) => {}
            Err(e) => warnings.push(format!("{e}: built again")),
        }
    }
    let started = std::time::Instant::now();
    let mesh = coverage_surface(source, options, map, max_edge)?;
    if let Some(path) = reuse {
        cache::save(path, cache::SURFACE, key, &cache::SavedSurface::from(&mesh))?;
    }
    Ok(Surface {
        mesh,
        cached: false,
        build_seconds: started.elapsed().as_secs_f64(),
        warnings,
    })
}
