//! What both runs of an experiment share, built once: the map `react-mapping` publishes,
//! the map the sim and the viewpoints planner keep their clearance on, the coverage surface
//! and the coverage plan. Each is read back from the cache directory when its inputs, its
//! options and the build of this code hash the same, so later experiments on the same scene
//! skip them too; the graphs are handed the saved files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use react_camera::{Camera, CoverageModel, CoverageTally};
use react_coverage::sources::{
    PlanArgs, Prepared as PlanScene, SourceKind, plan_on, planning_options,
};
use react_sdf::cache::{self, KeyHasher};
use react_sdf::map::{
    self, BuildOptions, COVERAGE_RESOLUTION, Map, MapSource, obtain_from, obtain_surface,
    surface_cache_path,
};
use react_sdf::mesh::TriangleMesh;
use serde::Serialize;
use shared_types::Waypoint;

use super::builtin::Experiment;
use crate::Error;

/// One step of the preparation: how long it took and whether it was read back.
#[derive(Debug, Clone, Serialize)]
pub struct Phase {
    pub name: &'static str,
    pub seconds: f64,
    pub cached: bool,
}

/// The shared builds, as files the graphs take, and the plan.
pub struct Prepared {
    /// The saved map `react-mapping` publishes.
    pub mapping_map: PathBuf,
    /// The saved map the sim uses.
    pub sim_map: PathBuf,
    /// The saved coverage surface the sim counts coverage on.
    pub surface: PathBuf,
    pub waypoints: Vec<Waypoint>,
    pub home: [f64; 3],
    /// The share of the surface's area the plan's waypoints see, by the sim's camera model.
    pub plan_coverage: f64,
    pub phases: Vec<Phase>,
}

/// Where builds are kept unless `--cache` says otherwise: `$XDG_CACHE_HOME/react`, else
/// `~/.cache/react`, else `out/cache`.
pub fn default_cache_dir(out: &Path) -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|d| d.join("react"))
        .unwrap_or_else(|| out.join("cache"))
}

/// Builds (or reads back from `cache`) what the runs share, and makes the plan from `args`.
pub fn prepare(
    experiment: &Experiment,
    args: &PlanArgs,
    limit: Option<usize>,
    cache: &Path,
    note: &dyn Fn(&str),
) -> Result<Prepared, Error> {
    std::fs::create_dir_all(cache).map_err(|source| Error::Io {
        path: cache.to_path_buf(),
        source,
    })?;
    let mut phases = Vec::new();
    let spec = MapSource::spec_of_scene(&experiment.scene);
    let source = MapSource::parse(&spec)?;
    // A saved map is a grid alone: there is no scene to cut a coverage surface from.
    if let MapSource::Saved(path) = &source {
        return Err(react_sdf::Error::SavedHasNoGeometry { path: path.clone() }.into());
    }
    let sim_options = BuildOptions {
        voxel: experiment.voxel,
        margin: map::PLANNING_MARGIN,
        scale: experiment.scale,
        offset: [0.0; 3],
    };
    let mapping_options = BuildOptions {
        margin: experiment.margin,
        ..sim_options.clone()
    };
    let (mapping_map, _) = cached_map(&source, &spec, &mapping_options, cache, &mut phases)?;
    let (sim_map, map) = cached_map(&source, &spec, &sim_options, cache, &mut phases)?;
    let (surface_file, surface) = cached_surface(
        &source,
        &sim_options,
        &map,
        COVERAGE_RESOLUTION,
        cache,
        &mut phases,
    )?;
    for w in &map.warnings {
        note(w);
    }
    let scene = Scene {
        source: &source,
        options: &sim_options,
        map: &map,
        surface: &surface,
    };
    let (mut waypoints, plan_phase) = cached_plan(args, &scene, cache)?;
    phases.push(plan_phase);
    if let Some(limit) = limit {
        if limit == 0 {
            return Err(Error::NoWaypoints);
        }
        waypoints.truncate(limit);
    }
    let home = experiment.home.unwrap_or(waypoints[0].position);
    let plan_coverage = timed(&mut phases, "plan coverage", || {
        plan_coverage(&surface, &waypoints)
    })?;
    Ok(Prepared {
        mapping_map,
        sim_map,
        surface: surface_file,
        waypoints,
        home,
        plan_coverage,
        phases,
    })
}

/// The scene as the sim sees it, for the planner.
struct Scene<'a> {
    source: &'a MapSource,
    options: &'a BuildOptions,
    map: &'a Map,
    surface: &'a TriangleMesh,
}

fn timed<T>(
    phases: &mut Vec<Phase>,
    name: &'static str,
    f: impl FnOnce() -> Result<T, Error>,
) -> Result<T, Error> {
    let started = Instant::now();
    let value = f()?;
    phases.push(Phase {
        name,
        seconds: started.elapsed().as_secs_f64(),
        cached: false,
    });
    Ok(value)
}

/// The map of `source` with `options`, read back from or saved to `cache`.
fn cached_map(
    source: &MapSource,
    spec: &str,
    options: &BuildOptions,
    cache: &Path,
    phases: &mut Vec<Phase>,
) -> Result<(PathBuf, Map), Error> {
    let started = Instant::now();
    let file = map::cache_path(cache, source, options)?;
    let map = obtain_from(source, spec, options, Some(&file))?;
    phases.push(Phase {
        name: "map",
        seconds: started.elapsed().as_secs_f64(),
        cached: map.cached,
    });
    Ok((file, map))
}

/// The coverage surface of `source` refined to `resolution`, read back from or saved to
/// `cache`.
fn cached_surface(
    source: &MapSource,
    options: &BuildOptions,
    map: &Map,
    resolution: f64,
    cache: &Path,
    phases: &mut Vec<Phase>,
) -> Result<(PathBuf, TriangleMesh), Error> {
    let file = surface_cache_path(cache, source, options, resolution)?;
    let started = Instant::now();
    let surface = obtain_surface(source, options, Some(map), resolution, Some(&file))?;
    phases.push(Phase {
        name: "coverage surface",
        seconds: started.elapsed().as_secs_f64(),
        cached: surface.cached,
    });
    Ok((file, surface.mesh))
}

/// The plan `args` make on `scene`: a viewpoints plan read back from or saved to `cache`
/// (the other sources are quick to make and read files of their own).
fn cached_plan(
    args: &PlanArgs,
    scene: &Scene,
    cache: &Path,
) -> Result<(Vec<Waypoint>, Phase), Error> {
    let started = Instant::now();
    let phase = |cached| Phase {
        name: "coverage plan",
        seconds: started.elapsed().as_secs_f64(),
        cached,
    };
    if args.source != SourceKind::Viewpoints {
        let made = plan_on(args, None)?;
        return Ok((made.waypoints, phase(false)));
    }
    let file = cache.join(format!("{:016x}.plan", plan_key(args, scene)?));
    if file.exists() {
        match cache::load::<SavedPlan>(&file, cache::PLAN) {
            Ok((_, saved)) => return Ok((saved.waypoints(), phase(true))),
            Err(e) => eprintln!("react experiment: {e}: planned again"),
        }
    }
    let own_surface;
    let surface = if args.resolution == COVERAGE_RESOLUTION {
        scene.surface
    } else {
        own_surface = map::coverage_surface(
            scene.source,
            scene.options,
            Some(scene.map),
            args.resolution,
        )?;
        &own_surface
    };
    let prepared = (planning_options(args) == *scene.options).then_some(PlanScene {
        map: scene.map,
        surface,
    });
    let made = plan_on(args, prepared)?;
    cache::save(&file, cache::PLAN, 0, &SavedPlan::of(&made.waypoints))?;
    Ok((made.waypoints, phase(false)))
}

/// What a viewpoints plan depends on: its options, the scene's content and the build.
fn plan_key(args: &PlanArgs, scene: &Scene) -> Result<u64, Error> {
    let mut h = KeyHasher::default();
    h.bytes(b"plan")
        .bytes(&map::build_key(scene.source, &planning_options(args))?.to_le_bytes())
        .bytes(format!("{args:?}").as_bytes());
    Ok(h.finish())
}

/// A plan as saved: `x, y, z, yaw, pitch` per waypoint.
#[derive(Serialize, serde::Deserialize)]
struct SavedPlan(Vec<[f64; 5]>);

impl SavedPlan {
    fn of(waypoints: &[Waypoint]) -> SavedPlan {
        SavedPlan(
            waypoints
                .iter()
                .map(|w| {
                    let [x, y, z] = w.position;
                    [x, y, z, w.yaw, w.pitch]
                })
                .collect(),
        )
    }

    fn waypoints(&self) -> Vec<Waypoint> {
        self.0
            .iter()
            .map(|&[x, y, z, yaw, pitch]| Waypoint {
                position: [x, y, z],
                yaw,
                pitch,
            })
            .collect()
    }
}

/// The share of `surface`'s area the sim's camera sees from `waypoints` alone: what both
/// planners' flights must reach.
fn plan_coverage(surface: &TriangleMesh, waypoints: &[Waypoint]) -> Result<f64, Error> {
    let model = CoverageModel::new(surface, Camera::default(), true)?;
    let mut tally = CoverageTally::new(&model);
    for w in waypoints {
        tally.add(&model, &react_coverage::viewpoints::pose_of(w));
    }
    Ok(tally.area_fraction(&model))
}
