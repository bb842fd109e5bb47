//! `react bench sdf`: map build time and memory for the pipe scene from its mesh and from
//! the 26 k-point scan, at 5 and 2.5 cm; and the time of one trilinear query.
//!
//! Each build runs in its own `react sdf build` process, so its peak memory is its own.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use nalgebra::Vector3;
use shared_types::rng::SplitMix64;

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

struct Case {
    name: &'static str,
    input: String,
    voxel: f64,
    scale: f64,
}

#[derive(serde::Serialize)]
struct BuildResult {
    name: &'static str,
    voxel: f64,
    voxels: u64,
    grid_mb: f64,
    build_ms: Percentiles,
    peak_rss_mb: f64,
}

pub fn run(scan: &Path, repeats: usize, json: bool) -> Result<(), Error> {
    let exe = std::env::current_exe().map_err(Error::CurrentExe)?;
    let mut cases = Vec::new();
    for voxel in [0.05, 0.025] {
        cases.push(Case {
            name: "pipe mesh",
            input: "scene:pipe".into(),
            voxel,
            scale: 1.0,
        });
    }
    if scan.exists() {
        for voxel in [0.05, 0.025] {
            cases.push(Case {
                name: "pipe scan (26 k points, 0.1 scale)",
                input: scan.display().to_string(),
                voxel,
                scale: 0.1,
            });
        }
    } else {
        eprintln!(
            "react: {}: not found, the scan builds are skipped",
            scan.display()
        );
    }
    let dir = std::env::temp_dir().join(format!("react-bench-sdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|source| Error::Io {
        path: dir.clone(),
        source,
    })?;
    let mut results = Vec::new();
    for case in &cases {
        let mut times = Vec::new();
        let mut last = serde_json::Value::Null;
        for _ in 0..repeats {
            last = build_once(&exe, case, &dir.join("bench.sdf"))?;
            times.push(last["build_ms"].as_f64().unwrap_or(f64::NAN));
        }
        results.push(BuildResult {
            name: case.name,
            voxel: case.voxel,
            voxels: last["voxels"].as_u64().unwrap_or(0),
            grid_mb: last["bytes"].as_f64().unwrap_or(0.0) / 1e6,
            build_ms: Percentiles::of(&mut times),
            peak_rss_mb: last["peak_rss_mb"].as_f64().unwrap_or(f64::NAN),
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    let query = query_times()?;
    if json {
        println!(
            "{}",
            serde_json::json!({ "builds": results, "query_ns": query, "threads": threads() })
        );
        return Ok(());
    }
    println!(
        "SDF builds ({} threads, {repeats} runs each, median):",
        threads()
    );
    println!(
        "{:<36} {:>7} {:>10} {:>9} {:>10} {:>10}",
        "input", "voxel", "voxels", "grid MB", "build ms", "peak MB"
    );
    for r in &results {
        println!(
            "{:<36} {:>7.3} {:>10} {:>9.1} {:>10.0} {:>10.0}",
            r.name, r.voxel, r.voxels, r.grid_mb, r.build_ms.p50, r.peak_rss_mb
        );
    }
    println!(
        "trilinear distance: p50 {:.1} ns, p99 {:.1} ns per query; gradient p50 {:.1} ns",
        query.distance.p50, query.distance.p99, query.gradient.p50
    );
    Ok(())
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn build_once(exe: &Path, case: &Case, output: &PathBuf) -> Result<serde_json::Value, Error> {
    let out = Command::new(exe)
        .args([
            "sdf",
            "build",
            &case.input,
            "--force",
            "--json",
            "--margin",
            "1",
        ])
        .args([
            "--voxel",
            &case.voxel.to_string(),
            "--scale",
            &case.scale.to_string(),
        ])
        .arg("-o")
        .arg(output)
        .output()
        .map_err(|source| Error::Spawn {
            command: "react sdf build",
            source,
        })?;
    if !out.status.success() {
        return Err(BenchError::SdfBuildFailed {
            input: case.input.clone(),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        }
        .into());
    }
    serde_json::from_slice(&out.stdout).map_err(|e| Error::from(BenchError::SdfBuildOutput(e)))
}

#[derive(serde::Serialize)]
struct QueryTimes {
    distance: Percentiles,
    gradient: Percentiles,
}

/// Per-query time over batches of random points in the pipe scene's 5 cm grid: each batch
/// is timed as a whole, so the clock's own cost does not count.
fn query_times() -> Result<QueryTimes, Error> {
    let grid =
        react_sdf::map::obtain("scene:pipe", &react_sdf::map::BuildOptions::default(), None)?.grid;
    let view = grid.view();
    let bounds = view.bounds();
    let mut rng = SplitMix64::new(1);
    let points: Vec<Vector3<f64>> = (0..10_000)
        .map(|_| Vector3::from([0, 1, 2].map(|a| rng.range(bounds.min[a], bounds.max[a]))))
        .collect();
    let time = |f: &dyn Fn(Vector3<f64>) -> f64| {
        let mut per_query = Vec::new();
        let mut sink = 0.0;
        for _ in 0..101 {
            let started = Instant::now();
            for p in &points {
                sink += f(*p);
            }
            per_query.push(started.elapsed().as_secs_f64() * 1e9 / points.len() as f64);
        }
        std::hint::black_box(sink);
        Percentiles::of(&mut per_query)
    };
    let distance = time(&|p| view.distance(std::hint::black_box(p)));
    let gradient = time(&|p| view.gradient(std::hint::black_box(p)).x);
    Ok(QueryTimes { distance, gradient })
}
