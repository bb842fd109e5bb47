//! `react experiment sweep NAME`: one experiment flown for every seed and L_max of a grid,
//! `-j` experiments at a time, each a `react experiment` process of its own whose graphs run
//! in namespaces of their own. The scene's maps, surface and plan are built once first, so
//! every run reads them from the cache. One `sweep.csv` holds every run's figures, and plots
//! show total time, longest tether and coverage against L_max with the spread over seeds. A
//! failed run is a row of the table and does not stop the sweep.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use super::{Overrides, configured, plan_args, prepare};
use crate::Error;

/// The grid of a sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Seeds from the first to the second, both included.
    pub seeds: (u64, u64),
    pub lmax: Vec<f64>,
    /// Experiments flown at once.
    pub jobs: usize,
}

/// One experiment of the grid.
#[derive(Debug, Clone)]
struct Point {
    seed: u64,
    lmax: f64,
    out: PathBuf,
}

/// One row of `sweep.csv`: a planner's run at a point, or a point that failed.
#[derive(Debug, Clone)]
pub struct Row {
    pub seed: u64,
    pub lmax: f64,
    pub planner: String,
    /// `ok`, or why the experiment failed.
    pub status: String,
    /// The run's `metrics.json` entry, when it flew.
    pub metrics: Option<serde_json::Value>,
}

/// The figures `sweep.csv` takes from each run's metrics, in its column order.
pub const COLUMNS: [&str; 10] = [
    "total_s",
    "inspection_s",
    "recovery_s",
    "max_tether_m",
    "time_over_l_max_s",
    "coverage_percent",
    "coverage_paper",
    "coverage_occluded",
    "completed",
    "stuck",
];

/// Flies the sweep of experiment `name`, writing into `overrides.out` (default
/// `recordings/NAME-sweep`).
pub fn run(name: &str, sweep: &Sweep, overrides: &Overrides) -> Result<(), Error> {
    if sweep.lmax.is_empty() || sweep.lmax.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(Error::SweepSetting {
            what: "--lmax: one or more positive lengths".into(),
        });
    }
    if sweep.jobs == 0 {
        return Err(Error::SweepSetting {
            what: "-j: at least 1".into(),
        });
    }
    let experiment = configured(name, overrides)?;
    let out = overrides
        .out
        .clone()
        .unwrap_or_else(|| Path::new("recordings").join(format!("{name}-sweep")));
    std::fs::create_dir_all(&out).map_err(|source| Error::Io {
        path: out.clone(),
        source,
    })?;
    let cache = overrides
        .cache
        .clone()
        .unwrap_or_else(|| prepare::default_cache_dir(&out));
    // The maps, surface and plan depend on neither seed nor L_max: built once, here.
    let note = |text: &str| eprintln!("react experiment sweep {name}: {text}");
    note("preparing the maps, the coverage surface and the plan");
    prepare::prepare(
        &experiment,
        &plan_args(&experiment)?,
        overrides.waypoints,
        &cache,
        &note,
    )?;
    let points: Vec<Point> = (sweep.seeds.0..=sweep.seeds.1)
        .flat_map(|seed| sweep.lmax.iter().map(move |&lmax| (seed, lmax)))
        .map(|(seed, lmax)| Point {
            seed,
            lmax,
            out: out.join(format!("seed-{seed}-lmax-{lmax}")),
        })
        .collect();
    let mut rows = fly_all(name, &points, sweep.jobs, overrides, &cache, &note)?;
    // In the grid's order, whichever finished first.
    rows.sort_by(|a, b| {
        (a.seed, a.lmax, &a.planner)
            .partial_cmp(&(b.seed, b.lmax, &b.planner))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    write_csv(&out.join("sweep.csv"), &rows)?;
    crate::charts::register_font()?;
    for (file, key, label) in [
        ("total-time.png", "total_s", "total time (s)"),
        ("longest-tether.png", "max_tether_m", "longest tether (m)"),
        (
            "coverage.png",
            "coverage_percent",
            "coverage of the area (%)",
        ),
    ] {
        crate::charts::against_parameter(&out.join(file), label, "L_max (m)", &spread(&rows, key))?;
    }
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    println!(
        "{} runs of {} experiments, {failed} failed: {}",
        rows.len(),
        points.len(),
        out.join("sweep.csv").display()
    );
    Ok(())
}

/// Flies every point, `jobs` at a time; each finished point gives its rows.
fn fly_all(
    name: &str,
    points: &[Point],
    jobs: usize,
    overrides: &Overrides,
    cache: &Path,
    note: &dyn Fn(&str),
) -> Result<Vec<Row>, Error> {
    let mut waiting = points.iter();
    let mut flying: Vec<(&Point, Child)> = Vec::new();
    let mut rows = Vec::new();
    loop {
        while flying.len() < jobs
            && let Some(point) = waiting.next()
        {
            flying.push((point, start(name, point, overrides, cache)?));
        }
        if flying.is_empty() {
            return Ok(rows);
        }
        let mut i = 0;
        while i < flying.len() {
            let status = flying[i].1.try_wait().map_err(spawn_error)?;
            match status {
                Some(status) => {
                    let (point, _) = flying.swap_remove(i);
                    let finished = rows_of(point, status.success());
                    note(&format!(
                        "seed {} L_max {}: {}",
                        point.seed, point.lmax, finished[0].status
                    ));
                    rows.extend(finished);
                }
                None => i += 1,
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Starts `react experiment NAME` for one point, with the sweep's other changes.
fn start(name: &str, point: &Point, overrides: &Overrides, cache: &Path) -> Result<Child, Error> {
    let exe = std::env::current_exe().map_err(Error::CurrentExe)?;
    let mut command = Command::new(exe);
    command
        .args(["experiment", name])
        .arg(format!("--seed={}", point.seed))
        .arg(format!("--lmax={}", point.lmax))
        .arg("--out")
        .arg(&point.out)
        .arg("--cache")
        .arg(cache);
    if let Some(scene) = &overrides.scene {
        command.arg(format!("--scene={scene}"));
    }
    if let Some(plan) = &overrides.plan {
        command.arg(format!("--plan={plan}"));
    }
    for (flag, value) in [
        ("scale", overrides.scale),
        ("voxel", overrides.voxel),
        ("waypoints", overrides.waypoints.map(|w| w as f64)),
    ] {
        if let Some(value) = value {
            command.arg(format!("--{flag}={value}"));
        }
    }
    if let Some([x, y, z]) = overrides.home {
        command.arg(format!("--home={x},{y},{z}"));
    }
    for arg in &overrides.replanner_args {
        command.arg(format!("--replanner-arg={arg}"));
    }
    std::fs::create_dir_all(&point.out).map_err(|source| Error::Io {
        path: point.out.clone(),
        source,
    })?;
    let log = point.out.join("experiment.log");
    let log_file = std::fs::File::create(&log).map_err(|source| Error::Io { path: log, source })?;
    command
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log_file)
        .spawn()
        .map_err(spawn_error)
}

fn spawn_error(source: std::io::Error) -> Error {
    Error::Spawn {
        command: "react experiment",
        source,
    }
}

/// The rows of a finished point: one per planner from its `metrics.json`, or one saying
/// why it failed (the last line of its log).
fn rows_of(point: &Point, succeeded: bool) -> Vec<Row> {
    let stderr = std::fs::read_to_string(point.out.join("experiment.log")).unwrap_or_default();
    let failed = |why: String| {
        vec![Row {
            seed: point.seed,
            lmax: point.lmax,
            planner: String::new(),
            status: format!("failed: {why}"),
            metrics: None,
        }]
    };
    if !succeeded {
        let last = stderr.lines().rev().find(|l| !l.trim().is_empty());
        return failed(last.unwrap_or("no message").trim().to_string());
    }
    let path = point.out.join("metrics.json");
    let metrics: serde_json::Value = match std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
    {
        Some(m) => m,
        None => return failed(format!("{}: unreadable", path.display())),
    };
    let Some(runs) = metrics["runs"].as_object() else {
        return failed(format!("{}: no runs", path.display()));
    };
    runs.iter()
        .map(|(planner, m)| Row {
            seed: point.seed,
            lmax: point.lmax,
            planner: planner.clone(),
            status: "ok".into(),
            metrics: Some(m.clone()),
        })
        .collect()
}

/// `sweep.csv`: seed, lmax, planner, status, then [`COLUMNS`]; a failed point's figures
/// are empty.
fn write_csv(path: &Path, rows: &[Row]) -> Result<(), Error> {
    let mut text = format!("seed,lmax,planner,status,{}\n", COLUMNS.join(","));
    for row in rows {
        let cells: Vec<String> = COLUMNS
            .iter()
            .map(|key| match row.metrics.as_ref().map(|m| &m[*key]) {
                Some(serde_json::Value::Null) | None => String::new(),
                Some(value) => value.to_string(),
            })
            .collect();
        text.push_str(&format!(
            "{},{},{},\"{}\",{}\n",
            row.seed,
            row.lmax,
            row.planner,
            row.status.replace('"', "'"),
            cells.join(",")
        ));
    }
    std::fs::write(path, text).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// For each planner, the figure `key` against L_max: its median and its range over seeds.
fn spread(rows: &[Row], key: &str) -> Vec<(String, crate::charts::Spread)> {
    let mut planners: Vec<String> = rows
        .iter()
        .filter(|r| r.metrics.is_some())
        .map(|r| r.planner.clone())
        .collect();
    planners.sort();
    planners.dedup();
    planners
        .into_iter()
        .map(|planner| {
            let mut lmaxes: Vec<f64> = rows.iter().map(|r| r.lmax).collect();
            lmaxes.sort_by(f64::total_cmp);
            lmaxes.dedup();
            let points = lmaxes
                .into_iter()
                .filter_map(|lmax| {
                    let mut values: Vec<f64> = rows
                        .iter()
                        .filter(|r| r.planner == planner && r.lmax == lmax)
                        .filter_map(|r| r.metrics.as_ref()?[key].as_f64())
                        .collect();
                    if values.is_empty() {
                        return None;
                    }
                    values.sort_by(f64::total_cmp);
                    let median = values[values.len() / 2];
                    Some((lmax, values[0], median, values[values.len() - 1]))
                })
                .collect();
            (planner, points)
        })
        .collect()
}
