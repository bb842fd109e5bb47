//! `react bench coverage`: the viewpoints planner on the built-in pipe and pipe-rack scenes:
//! planning time (median of runs), waypoints, predicted coverage and tour length.

use clap::Parser;
use react_coverage::sources::{PlanArgs, plan};

use crate::Error;
use crate::stats::Percentiles;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    plan: PlanArgs,
}

#[derive(serde::Serialize)]
struct SceneResult {
    scene: &'static str,
    planning_ms: Percentiles,
    waypoints: usize,
    viewpoints: u64,
    predicted_coverage: f64,
    tour_length: f64,
}

pub fn run(repeats: usize, json: bool) -> Result<(), Error> {
    let mut results = Vec::new();
    for scene in ["scene:pipe", "scene:pipe-rack"] {
        let args = Cli::parse_from(["plan", "--source", "viewpoints", "--scene", scene]).plan;
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..repeats {
            let made = plan(&args)?;
            times.push(made.planning_seconds * 1e3);
            last = Some(made);
        }
        let made = last.expect("at least one run");
        results.push(SceneResult {
            scene,
            planning_ms: Percentiles::of(&mut times),
            waypoints: made.waypoints.len(),
            viewpoints: made.details["viewpoints"].as_u64().unwrap_or(0),
            predicted_coverage: made.predicted_coverage.unwrap_or(f64::NAN),
            tour_length: made.tour_length,
        });
    }
    if json {
        println!("{}", serde_json::json!({ "scenes": results }));
        return Ok(());
    }
    println!("viewpoints planner ({repeats} runs each, median):");
    println!(
        "{:<18} {:>12} {:>10} {:>11} {:>10} {:>10}",
        "scene", "planning ms", "waypoints", "viewpoints", "coverage", "tour m"
    );
    for r in &results {
        println!(
            "{:<18} {:>12.0} {:>10} {:>11} {:>9.2}% {:>10.2}",
            r.scene,
            r.planning_ms.p50,
            r.waypoints,
            r.viewpoints,
            r.predicted_coverage * 100.0,
            r.tour_length
        );
    }
    Ok(())
}
