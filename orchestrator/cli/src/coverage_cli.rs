//! `react coverage`: make a coverage plan offline, or evaluate what a sequence of camera
//! poses sees of a scene.

use std::path::{Path, PathBuf};

use react_camera::{Camera, CoverageModel, CoverageTally};
use react_coverage::plan::{read_csv, write_csv};
use react_coverage::sources::{PlanArgs, plan};
use react_coverage::viewpoints::pose_of;
use react_sdf::map::{BuildOptions, MapSource, coverage_surface};

#[derive(clap::Subcommand, Debug)]
pub enum CoverageCommand {
    /// Make a coverage plan and save it as `x,y,z,yaw,pitch` rows.
    Plan {
        #[command(flatten)]
        args: Box<PlanArgs>,
        /// The plan file to write (CSV; the `csv` source reads it back).
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// The share of a scene's triangles a sequence of camera poses sees, by the paper's
    /// metric and with occlusion.
    Eval {
        /// The scene: `scene:NAME`, a mesh, or a scan (its surface extracted from its SDF).
        #[arg(long)]
        mesh: String,
        /// Camera poses: `x,y,z,yaw,pitch` rows (radians; pitch positive looking down).
        #[arg(long)]
        poses: PathBuf,
        #[command(flatten)]
        camera: Camera,
        /// The paper's metric alone: no ray casts, so nothing hides what lies behind it.
        #[arg(long)]
        no_occlusion: bool,
        /// Edge length the surface is refined to (m).
        #[arg(long, default_value_t = 0.1)]
        resolution: f64,
        /// Scale of a scene file's coordinates.
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
        /// Offset added after scaling (m).
        #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3,
              default_value = "0,0,0")]
        offset: [f64; 3],
        #[arg(long)]
        json: bool,
    },
}

pub fn run(command: CoverageCommand) -> anyhow::Result<()> {
    match command {
        CoverageCommand::Plan { args, output, json } => make_plan(&args, &output, json),
        CoverageCommand::Eval {
            mesh,
            poses,
            camera,
            no_occlusion,
            resolution,
            scale,
            offset,
            json,
        } => {
            let model = scene_model(&mesh, camera, !no_occlusion, resolution, scale, offset)?;
            eval(&model, &poses, json)
        }
    }
}

/// `react coverage plan`: makes the plan, writes it to `output` and reports it.
fn make_plan(args: &PlanArgs, output: &Path, json: bool) -> anyhow::Result<()> {
    let made = plan(args)?;
    write_csv(output, &made.waypoints)?;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "output": output,
                "source": clap::ValueEnum::to_possible_value(&args.source)
                    .map(|v| v.get_name().to_string()),
                "count": made.waypoints.len(),
                "tour_length": made.tour_length,
                "predicted_coverage": made.predicted_coverage,
                "planning_ms": made.planning_seconds * 1e3,
                "details": made.details,
            })
        );
    } else {
        println!(
            "{}: {} waypoints, tour {:.2} m{}, planned in {:.0} ms",
            output.display(),
            made.waypoints.len(),
            made.tour_length,
            made.predicted_coverage
                .map(|c| format!(", predicted coverage {:.2} %", c * 100.0))
                .unwrap_or_default(),
            made.planning_seconds * 1e3
        );
    }
    Ok(())
}

/// What `camera` can see of the scene `mesh`: its surface refined to `resolution`, placed
/// by `scale` and `offset`.
fn scene_model(
    mesh: &str,
    camera: Camera,
    occlusion: bool,
    resolution: f64,
    scale: f64,
    offset: [f64; 3],
) -> anyhow::Result<CoverageModel> {
    shared_types::service::require_positive("--resolution", resolution)?;
    let options = BuildOptions {
        margin: react_sdf::map::PLANNING_MARGIN,
        scale,
        offset,
        ..BuildOptions::default()
    };
    let source = MapSource::parse(mesh).map_err(|e| anyhow::anyhow!("--mesh {e}"))?;
    let surface = coverage_surface(&source, &options, None, resolution)?;
    Ok(CoverageModel::new(&surface, camera, occlusion)?)
}

/// `react coverage eval`: reports the share of `model` the poses in `poses` see, by the
/// paper's metric and, when the model casts rays, with occlusion.
fn eval(model: &CoverageModel, poses: &Path, json: bool) -> anyhow::Result<()> {
    let plan = read_csv(poses)?;
    let mut paper = CoverageTally::paper(model);
    let mut occluded = model.occludes().then(|| CoverageTally::new(model));
    for w in &plan {
        let pose = pose_of(w);
        match &mut occluded {
            Some(occluded) => {
                CoverageTally::add_to_both(model, &pose, &mut paper, occluded);
            }
            None => {
                paper.add(model, &pose);
            }
        }
    }
    if json {
        println!(
            "{}",
            serde_json::json!({
                "triangles": model.triangle_count(),
                "poses": plan.len(),
                "seen_paper": paper.count(),
                "fraction_paper": paper.fraction(),
                "area_fraction_paper": paper.area_fraction(model),
                "seen_occluded": occluded.as_ref().map(CoverageTally::count),
                "fraction_occluded": occluded.as_ref().map(CoverageTally::fraction),
                "area_fraction_occluded": occluded.as_ref().map(|t| t.area_fraction(model)),
            })
        );
    } else {
        let line = |name: &str, tally: &CoverageTally| {
            println!(
                "{name}: {} of {} triangles seen ({:.2} %, {:.2} % of the area) from {} poses",
                tally.count(),
                model.triangle_count(),
                tally.fraction() * 100.0,
                tally.area_fraction(model) * 100.0,
                plan.len()
            )
        };
        line("paper's metric", &paper);
        if let Some(occluded) = &occluded {
            line("with occlusion", occluded);
        }
    }
    Ok(())
}
