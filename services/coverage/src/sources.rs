//! Every coverage source behind one set of options, shared by the `react-coverage` service
//! and `react coverage plan`, so that a plan made offline and one made in the graph are the
//! same plan.

use std::path::PathBuf;
use std::time::Instant;

use react_sdf::map::{BuildOptions, Map, MapSource, coverage_surface, obtain_from};
use react_sdf::mesh::TriangleMesh;
use shared_types::Waypoint;
use shared_types::service::parse_vec3;

use crate::Error;
use crate::fc_planner::{self, Decimation};
use crate::helix::{self, Helix};
use crate::plan;
use crate::viewpoints::{self, ViewpointOptions};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceKind {
    /// A coverage planner for any scene mesh: viewpoints, set cover, tour.
    Viewpoints,
    /// A helix around a straight pipe axis (the paper's basin test).
    Helix,
    /// FC-Planner's trajectory file, decimated into waypoints.
    FcPlanner,
    /// A saved plan: `x,y,z,yaw[,pitch]` rows.
    Csv,
}

/// Which source, and its options.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    #[arg(long, value_enum)]
    pub source: SourceKind,
    /// Where the tether is deployed; the mission starts and ends here (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,-2.5,1.5")]
    pub home: [f64; 3],
    /// The scene to cover (viewpoints): `scene:NAME`, a mesh, or a scan (its surface is
    /// extracted from its SDF).
    #[arg(long, default_value = "scene:pipe")]
    pub scene: String,
    /// The input file of the fc-planner and csv sources.
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Scale of the scene file's or trajectory file's coordinates.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Offset added after scaling (m).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,0,0")]
    pub offset: [f64; 3],
    /// Voxel of the map the viewpoints planner keeps its clearance on (m).
    #[arg(long, default_value_t = 0.05)]
    pub voxel: f64,
    /// Edge length the scene's surface is refined to for coverage (m). By default the
    /// surface the sim counts coverage on, so that the plan covers what is measured.
    #[arg(long, default_value_t = react_sdf::map::COVERAGE_RESOLUTION)]
    pub resolution: f64,
    #[command(flatten)]
    pub helix: Helix,
    #[command(flatten)]
    pub viewpoints: ViewpointOptions,
    #[command(flatten)]
    pub decimation: Decimation,
}

/// A plan and what is known of it.
#[derive(Debug, Clone)]
pub struct SourcePlan {
    pub waypoints: Vec<Waypoint>,
    /// From the deployment point through every waypoint (m).
    pub tour_length: f64,
    /// Share of the scene's triangles seen along the plan (viewpoints only).
    pub predicted_coverage: Option<f64>,
    pub planning_seconds: f64,
    /// Source-specific figures for `--json`.
    pub details: serde_json::Value,
}

/// The scene the viewpoints planner works on, when the caller has it already: the map at
/// [`react_sdf::map::PLANNING_MARGIN`] and the coverage surface refined to `--resolution`.
#[derive(Clone, Copy)]
pub struct Prepared<'a> {
    pub map: &'a Map,
    pub surface: &'a TriangleMesh,
}

pub fn plan(args: &PlanArgs) -> Result<SourcePlan, Error> {
    plan_on(args, None)
}

/// As [`plan`], the viewpoints source planning on `prepared` instead of building its scene.
pub fn plan_on(args: &PlanArgs, prepared: Option<Prepared>) -> Result<SourcePlan, Error> {
    let started = Instant::now();
    let file = || {
        args.file.clone().ok_or_else(|| Error::NeedsFile {
            kind: clap::ValueEnum::to_possible_value(&args.source)
                .map(|v| v.get_name().to_string())
                .unwrap_or_default(),
        })
    };
    let (waypoints, predicted_coverage, details, tour_length) = match args.source {
        SourceKind::Helix => (
            helix::waypoints(&args.helix)?,
            None,
            serde_json::json!({}),
            None,
        ),
        SourceKind::Csv => (plan::read_csv(&file()?)?, None, serde_json::json!({}), None),
        SourceKind::FcPlanner => {
            shared_types::service::require_positive("--scale", args.scale)?;
            shared_types::service::require_positive("--spacing", args.decimation.spacing)?;
            let samples = fc_planner::read(&file()?, args.scale, args.offset)?;
            let waypoints = fc_planner::decimate(&samples, &args.decimation);
            let details = serde_json::json!({
                "samples": samples.len(),
                "duration_s": samples.last().unwrap().time - samples[0].time,
                "trajectory_length": fc_planner::length(&samples),
            });
            (waypoints, None, details, None)
        }
        SourceKind::Viewpoints => {
            shared_types::service::require_positive("--resolution", args.resolution)?;
            let built;
            let Prepared { map, surface } = match prepared {
                Some(prepared) => prepared,
                None => {
                    built = build_scene(args)?;
                    Prepared {
                        map: &built.0,
                        surface: &built.1,
                    }
                }
            };
            let field = map.grid.view();
            let plan = viewpoints::plan(surface, &field, args.home, &args.viewpoints)?;
            let details = serde_json::json!({
                "viewpoints": plan.viewpoints,
                "candidates": plan.candidates,
                "surface_triangles": surface.triangles.len(),
                "return_length": plan.return_length,
            });
            (
                plan.waypoints,
                Some(plan.predicted_coverage),
                details,
                Some(plan.tour_length),
            )
        }
    };
    if waypoints.is_empty() {
        return Err(Error::NoWaypoints);
    }
    if waypoints.len() > shared_types::MAX_WAYPOINTS {
        return Err(Error::TooManyWaypoints {
            count: waypoints.len(),
            capacity: shared_types::MAX_WAYPOINTS,
        });
    }
    Ok(SourcePlan {
        tour_length: tour_length.unwrap_or_else(|| plan::path_length(args.home, &waypoints)),
        waypoints,
        predicted_coverage,
        planning_seconds: started.elapsed().as_secs_f64(),
        details,
    })
}

/// The options of the map the viewpoints planner keeps its clearance on.
pub fn planning_options(args: &PlanArgs) -> BuildOptions {
    BuildOptions {
        voxel: args.voxel,
        margin: react_sdf::map::PLANNING_MARGIN,
        scale: args.scale,
        offset: args.offset,
    }
}

/// The viewpoints planner's map and coverage surface, built from `--scene`.
fn build_scene(args: &PlanArgs) -> Result<(Map, TriangleMesh), Error> {
    let options = planning_options(args);
    let scene_error = |source: react_sdf::Error| Error::Scene { source };
    let source = MapSource::parse(&args.scene).map_err(scene_error)?;
    let map = obtain_from(&source, &args.scene, &options, None).map_err(scene_error)?;
    let surface = coverage_surface(&source, &options, Some(&map), args.resolution)?;
    Ok((map, surface))
}
