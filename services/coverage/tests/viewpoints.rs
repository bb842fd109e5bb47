//! The viewpoints planner on the built-in pipe scene: the camera model sees at least 99.5 %
//! of the surface along the plan, and the same share of the area on a finer cut, and every
//! waypoint and every leg keeps the clearance.

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel, CoverageTally};
use react_coverage::sources::{PlanArgs, SourceKind, plan};
use react_coverage::viewpoints::pose_of;
use react_sdf::map::{BuildOptions, obtain};
use react_sdf::scene::Scene;

fn args(scene: &str) -> PlanArgs {
    use clap::Parser;
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        plan: PlanArgs,
    }
    Cli::parse_from(["plan", "--source", "viewpoints", "--scene", scene]).plan
}

#[test]
fn the_pipe_plan_covers_the_surface_and_keeps_its_clearance() {
    let args = args("scene:pipe");
    assert_eq!(args.source, SourceKind::Viewpoints);
    let made = plan(&args).unwrap();
    // Evaluated independently of the planner's own prediction: the sim's camera model,
    // with occlusion, at every waypoint of the plan, on the surface the planner covered.
    let tally_on = |resolution: f64| {
        let surface = Scene::builtin("pipe").unwrap().surface(resolution);
        let model = CoverageModel::new(&surface, Camera::default(), true).unwrap();
        let mut tally = CoverageTally::new(&model);
        for w in &made.waypoints {
            tally.add(&model, &pose_of(w));
        }
        (tally.fraction(), tally.area_fraction(&model))
    };
    let (seen, area) = tally_on(args.resolution);
    // On a cut three times finer, what the plan sees is the same share of the area.
    let (fine_seen, fine_area) = tally_on(args.resolution / 3.0);
    eprintln!(
        "pipe: {} waypoints, coverage {:.3} % ({:.3} % of the area; on the finer cut {:.3} %, \
         {:.3} %), tour {:.2} m",
        made.waypoints.len(),
        seen * 100.0,
        area * 100.0,
        fine_seen * 100.0,
        fine_area * 100.0,
        made.tour_length
    );
    assert!(seen >= 0.995, "coverage {seen}");
    assert!((seen - made.predicted_coverage.unwrap()).abs() < 1e-9);
    assert!(
        (fine_area - area).abs() < 0.002,
        "{fine_area} against {area}"
    );

    let map = obtain(
        "scene:pipe",
        &BuildOptions {
            margin: 3.0,
            ..BuildOptions::default()
        },
        None,
    )
    .unwrap();
    let field = map.grid.view();
    let clearance = args.viewpoints.clearance;
    let mut at = Vector3::from(args.home);
    let mut length = 0.0;
    let mut worst = f64::INFINITY;
    for w in &made.waypoints {
        let p = Vector3::from(w.position);
        assert!(field.distance(p) >= clearance - 1e-6, "{p:?} is too close");
        // Sampled every centimetre: the closest the leg comes to a surface.
        let steps = ((p - at).norm() / 0.01).ceil().max(1.0) as usize;
        let closest = (0..=steps)
            .map(|k| field.distance(at + (p - at) * (k as f64 / steps as f64)))
            .fold(f64::INFINITY, f64::min);
        worst = worst.min(closest);
        assert!(
            closest >= clearance - 1e-6,
            "the leg {at:?} -> {p:?} comes within {closest} m"
        );
        length += (p - at).norm();
        at = p;
    }
    assert!((length - made.tour_length).abs() < 1e-6);
    eprintln!("closest approach along the plan: {worst:.4} m (clearance {clearance} m)");
    // Yaw and pitch look at the surface: a viewpoint's camera axis points towards the pipe.
    let viewpoint = made
        .waypoints
        .iter()
        .find(|w| w.pitch.abs() > 1e-9 || w.yaw != 0.0)
        .unwrap();
    let forward = pose_of(viewpoint).axes()[0];
    let p = Vector3::from(viewpoint.position);
    assert!(field.distance(p + forward * 0.5) < field.distance(p));
}
