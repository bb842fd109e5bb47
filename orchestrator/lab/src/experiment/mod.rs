//! `react experiment NAME`: one scene and one coverage plan flown by REACT and by the
//! conventional baseline — two graphs that differ in the planner's `--mode` alone, lockstep,
//! the same seed — and the answer written to `recordings/NAME/`: both recordings,
//! `metrics.json`, `report.md` and the plots.

pub mod against_cable;
mod builtin;
pub mod metrics;
mod prepare;
mod report;
pub mod sweep;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clap::Parser;
use nalgebra::Vector3;
use react_coverage::sources::PlanArgs;
use react_sdf::map::MapSource;

use builtin::{Experiment, Planner};

use crate::Error;

/// What a command line changes of a built-in experiment; `None` keeps the experiment's own.
#[derive(Debug, Default)]
pub struct Overrides {
    /// Where to write the results [default: recordings/NAME].
    pub out: Option<PathBuf>,
    /// A built-in scene name or a .pcd/.ply/.obj/.stl file.
    pub scene: Option<String>,
    /// `viewpoints`, `helix`, `fc-planner:FILE` or `csv:FILE`.
    pub plan: Option<String>,
    /// Scale of the scene file's and the trajectory file's coordinates.
    pub scale: Option<f64>,
    /// The deployment point (m).
    pub home: Option<[f64; 3]>,
    /// The voxel edge of the maps (m).
    pub voxel: Option<f64>,
    /// Fly only the plan's first N waypoints.
    pub waypoints: Option<usize>,
    /// The tether length limit L_max (m).
    pub lmax: Option<f64>,
    /// The seed of both runs.
    pub seed: Option<u64>,
    /// Flags for both graphs' replanner.
    pub replanner_args: Vec<String>,
    /// Fly the sim's physical cable as the tether (implied by `winch` and `friction`).
    pub cable: bool,
    /// Pay the cable out from a winch, up to L_phys ([`builtin::WINCH_LENGTH`] unless
    /// given).
    pub winch: bool,
    /// The cable's static friction at contacts [default: 0.3].
    pub friction: Option<f64>,
    /// Where the cable is attached on the vehicle, from its centre in the body frame
    /// [default: the centre].
    pub cable_attach: Option<[f64; 3]>,
    /// The physical tether length L_phys (m).
    pub tether_length: Option<f64>,
    /// Where the maps, surfaces and plans built for experiments are kept
    /// [default: `$XDG_CACHE_HOME/react`, else `~/.cache/react`].
    pub cache: Option<PathBuf>,
}

#[derive(Parser, Debug)]
struct PlanCommandLine {
    #[command(flatten)]
    args: PlanArgs,
}

/// `experiment` with the command line's changes.
fn configured(name: &str, args: &Overrides) -> Result<Experiment, Error> {
    let mut e = builtin::named(name)?;
    if let Some(scale) = args.scale {
        shared_types::service::require_positive("--scale", scale)?;
        e.scale = scale;
    }
    if let Some(voxel) = args.voxel {
        shared_types::service::require_positive("--voxel", voxel)?;
        e.voxel = voxel;
    }
    if let Some(lmax) = args.lmax {
        shared_types::service::require_positive("--lmax", lmax)?;
        e.l_max = lmax;
    }
    if let Some(seed) = args.seed {
        e.seed = seed;
    }
    physical_tether(&mut e, args)?;
    e.replanner_args = args.replanner_args.clone();
    let default_is_viewpoints = e.plan.iter().any(|a| a == "viewpoints");
    if let Some(scene) = &args.scene {
        e.scene = scene.clone();
    }
    let scene_spec = MapSource::spec_of_scene(&e.scene);
    let scale = e.scale.to_string();
    e.plan = match args.plan.as_deref() {
        None if default_is_viewpoints => owned(&["--source", "viewpoints", "--scene", &scene_spec]),
        None => e.plan,
        Some("viewpoints") => owned(&["--source", "viewpoints", "--scene", &scene_spec]),
        Some("helix") => owned(&["--source", "helix"]),
        Some(spec) => match spec.split_once(':') {
            Some(("fc-planner", file)) => {
                // FC-Planner's trajectory starts where the vehicle is deployed.
                e.home = None;
                owned(&["--source", "fc-planner", "--file", file])
            }
            Some(("csv", file)) => owned(&["--source", "csv", "--file", file]),
            _ => {
                return Err(Error::UnknownPlan {
                    spec: spec.to_string(),
                });
            }
        },
    };
    e.plan
        .extend(owned(&["--scale", &scale, "--voxel", &e.voxel.to_string()]));
    if let Some(home) = args.home {
        e.home = Some(home);
    }
    Ok(e)
}

/// The command line's physical tether: its length, and the cable that may fly as it.
fn physical_tether(e: &mut Experiment, args: &Overrides) -> Result<(), Error> {
    if let Some(length) = args.tether_length {
        shared_types::service::require_positive("--tether-length", length)?;
        e.l_phys = Some(length);
    }
    if !(args.cable || args.winch || args.friction.is_some() || args.cable_attach.is_some()) {
        return Ok(());
    }
    let friction = args.friction.unwrap_or(0.3);
    if !(friction.is_finite() && friction >= 0.0) {
        return Err(Error::CableFriction { friction });
    }
    if e.l_phys.is_none() {
        if !args.winch {
            return Err(Error::CableNeedsLength {
                experiment: e.name.clone(),
            });
        }
        e.l_phys = Some(builtin::WINCH_LENGTH);
    }
    e.cable = Some(builtin::CableSetup {
        winch: args.winch,
        friction,
        attach: args.cable_attach.unwrap_or([0.0; 3]),
    });
    Ok(())
}

fn owned(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// Flies the experiment `name` with `overrides`; `json` also prints `metrics.json`.
pub fn run(name: &str, overrides: &Overrides, json: bool) -> Result<(), Error> {
    let experiment = configured(name, overrides)?;
    let out = overrides
        .out
        .clone()
        .unwrap_or_else(|| Path::new("recordings").join(&experiment.name));
    std::fs::create_dir_all(&out).map_err(|source| Error::Io {
        path: out.clone(),
        source,
    })?;
    let out = out.canonicalize().map_err(|source| Error::Io {
        path: out.clone(),
        source,
    })?;

    // One map, surface and plan for both planners.
    let note = |text: &str| eprintln!("react experiment {}: {text}", experiment.name);
    note("preparing the maps, the coverage surface and the plan");
    let cache = overrides
        .cache
        .clone()
        .unwrap_or_else(|| prepare::default_cache_dir(&out));
    let args = plan_args(&experiment)?;
    let prepared = prepare::prepare(&experiment, &args, overrides.waypoints, &cache, &note)?;
    for phase in &prepared.phases {
        note(&format!(
            "{} {} in {:.1} s",
            phase.name,
            if phase.cached { "read back" } else { "built" },
            phase.seconds
        ));
    }
    let plan_file = out.join("plan.csv");
    react_coverage::plan::write_csv(&plan_file, &prepared.waypoints)?;
    note(&format!(
        "{} waypoints, {:.2} % of the scene's area seen from them",
        prepared.waypoints.len(),
        prepared.plan_coverage * 100.0
    ));
    let flown = fly_both(&experiment, &plan_file, &prepared, &out)?;
    draw_plots(&experiment, &out, &flown)?;

    let runs = &flown.runs;
    let (waypoints, plan_coverage) = (prepared.waypoints.len(), prepared.plan_coverage);
    let report = report::markdown(&experiment, waypoints, plan_coverage * 100.0, runs);
    write(&out.join("report.md"), report.as_bytes())?;
    let mut metrics = metrics_json(&experiment, prepared.home, waypoints, plan_coverage, runs)?;
    metrics["phases"] = serde_json::to_value(&prepared.phases)?;
    metrics["flight_seconds"] = serde_json::json!(flown.seconds);
    let text = serde_json::to_string_pretty(&metrics)?;
    write(&out.join("metrics.json"), text.as_bytes())?;
    if json {
        println!("{}", serde_json::to_string(&metrics)?);
    } else {
        print!("{report}");
        println!("\nwritten to {}", out.display());
    }
    Ok(())
}

/// Both planners' runs, read back from their recordings, and the obstacles the plots draw.
struct Flown {
    runs: Vec<metrics::Metrics>,
    series: Vec<metrics::Series>,
    obstacles: Vec<Vector3<f64>>,
    /// Wall time of the two flights, flown at once (s).
    seconds: f64,
}

/// Flies the plan with both planners at once, each recorded to `out/PLANNER.mcap` (the two
/// graphs run lockstep in namespaces of their own, so neither changes the other's result),
/// and reads the figures back from each recording; the obstacles from the first.
fn fly_both(
    experiment: &Experiment,
    plan_file: &Path,
    prepared: &prepare::Prepared,
    out: &Path,
) -> Result<Flown, Error> {
    let started = Instant::now();
    let flights = Planner::BOTH
        .iter()
        .map(|&planner| start_flight(experiment, planner, plan_file, prepared, out))
        .collect::<Result<Vec<_>, Error>>()?;
    wait_for(experiment, flights)?;
    let seconds = started.elapsed().as_secs_f64();
    let mut runs = Vec::new();
    let mut series = Vec::new();
    let mut obstacles = Vec::new();
    for planner in Planner::BOTH {
        let record = out.join(format!("{}.mcap", planner.name()));
        let loaded = react_recording::mcap_read::load(&record)?;
        let (m, s) = metrics::of_run(&loaded, planner.name(), experiment.l_max).map_err(|e| {
            Error::InRecording {
                path: record.clone(),
                source: Box::new(e),
            }
        })?;
        if obstacles.is_empty() {
            obstacles =
                crate::charts::obstacle_points(&react_recording::recorded::map(&loaded)?, 30_000);
        }
        runs.push(m);
        series.push(s);
    }
    Ok(Flown {
        runs,
        series,
        obstacles,
        seconds,
    })
}

/// Draws coverage and tether length against time, and the top and side views, into `out`.
fn draw_plots(experiment: &Experiment, out: &Path, flown: &Flown) -> Result<(), Error> {
    crate::charts::register_font()?;
    let named = |pick: fn(&metrics::Series) -> &[(f64, f64)]| -> Vec<(&str, &[(f64, f64)])> {
        flown
            .runs
            .iter()
            .zip(&flown.series)
            .map(|(m, s)| (m.planner.as_str(), pick(s)))
            .collect()
    };
    crate::charts::against_time(
        &out.join("coverage.png"),
        "coverage",
        "seen (%)",
        &named(|s| &s.coverage),
        None,
    )?;
    // Beside the model's, the physical cable's length where the sim flew one.
    let runs = || flown.runs.iter().zip(&flown.series);
    let mut lengths: Vec<(String, &[(f64, f64)])> = runs()
        .map(|(m, s)| (m.planner.clone(), s.tether.as_slice()))
        .collect();
    for (m, s) in runs().filter(|(m, _)| m.model_against_cable.is_some()) {
        lengths.push((format!("{}, cable", m.planner), &s.physical_tether));
    }
    let lengths: Vec<(&str, &[(f64, f64)])> = lengths
        .iter()
        .map(|(name, s)| (name.as_str(), *s))
        .collect();
    crate::charts::against_time(
        &out.join("tether.png"),
        "tether length",
        "length (m)",
        &lengths,
        Some(("L_max", experiment.l_max)),
    )?;
    let panels: Vec<(&str, &metrics::Series)> = flown
        .runs
        .iter()
        .zip(&flown.series)
        .map(|(m, s)| (m.planner.as_str(), s))
        .collect();
    crate::charts::views(
        &out.join("top.png"),
        crate::charts::View::Top,
        &flown.obstacles,
        &panels,
    )?;
    crate::charts::views(
        &out.join("side.png"),
        crate::charts::View::Side,
        &flown.obstacles,
        &panels,
    )
}

/// `metrics.json`: the experiment's settings, its plan and each planner's figures.
fn metrics_json(
    experiment: &Experiment,
    home: [f64; 3],
    waypoints: usize,
    plan_coverage: f64,
    runs: &[metrics::Metrics],
) -> Result<serde_json::Value, Error> {
    Ok(serde_json::json!({
        "experiment": experiment.name,
        "scene": experiment.scene,
        "scale": experiment.scale,
        "l_max": experiment.l_max,
        "l_phys": experiment.l_phys,
        "cable": experiment.cable.map(|c| serde_json::json!({
            "winch": c.winch,
            "friction": c.friction,
            "attach": c.attach,
        })),
        "seed": experiment.seed,
        "home": home,
        "plan": {
            "flags": experiment.plan,
            "waypoints": waypoints,
            "coverage_percent": plan_coverage * 100.0,
        },
        "runs": runs
            .iter()
            .map(|m| Ok((m.planner.clone(), serde_json::to_value(m)?)))
            .collect::<Result<serde_json::Map<_, _>, serde_json::Error>>()?,
        "paper": experiment.paper,
    }))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    std::fs::write(path, bytes).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The coverage source's options of the experiment's plan.
fn plan_args(experiment: &Experiment) -> Result<PlanArgs, Error> {
    let mut flags = vec!["plan".to_string()];
    flags.extend(experiment.plan.iter().cloned());
    if let Some(home) = experiment.home {
        flags.push(format!("--home={},{},{}", home[0], home[1], home[2]));
    }
    Ok(PlanCommandLine::try_parse_from(&flags)
        .map_err(|source| Error::PlanFlags {
            flags: flags.clone(),
            source,
        })?
        .args)
}

/// One planner's graph, started.
struct Flight {
    planner: Planner,
    child: std::process::Child,
    log: PathBuf,
    started: Instant,
    ended: Option<(std::process::ExitStatus, f64)>,
}

/// Starts one planner's graph, recorded to `out/PLANNER.mcap`, its log in `out/PLANNER.log`.
fn start_flight(
    experiment: &Experiment,
    planner: Planner,
    plan: &Path,
    prepared: &prepare::Prepared,
    out: &Path,
) -> Result<Flight, Error> {
    let graph = out.join(format!("graph-{}.toml", planner.name()));
    let saved = builtin::Saved {
        mapping_map: Some(&prepared.mapping_map),
        sim_map: Some(&prepared.sim_map),
        surface: Some(&prepared.surface),
    };
    write(
        &graph,
        builtin::graph(experiment, planner, plan, prepared.home, &saved).as_bytes(),
    )?;
    let log = out.join(format!("{}.log", planner.name()));
    let log_file = std::fs::File::create(&log).map_err(|source| Error::Io {
        path: log.clone(),
        source,
    })?;
    let exe = std::env::current_exe().map_err(Error::CurrentExe)?;
    let child = Command::new(exe)
        .arg("run")
        .arg(&graph)
        .arg("--record")
        .arg(out.join(format!("{}.mcap", planner.name())))
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(log_file)
        .spawn()
        .map_err(react_run)?;
    Ok(Flight {
        planner,
        child,
        log,
        started: Instant::now(),
        ended: None,
    })
}

/// Waits for every flight to end, with a spinner on a terminal; a run that fails other
/// than by its vehicle getting stuck is an error.
fn wait_for(experiment: &Experiment, mut flights: Vec<Flight>) -> Result<(), Error> {
    let spinner = indicatif::ProgressBar::new_spinner();
    while flights.iter().any(|f| f.ended.is_none()) {
        for f in flights.iter_mut().filter(|f| f.ended.is_none()) {
            if let Some(status) = f.child.try_wait().map_err(react_run)? {
                f.ended = Some((status, f.started.elapsed().as_secs_f64()));
            }
        }
        let flying: Vec<&str> = flights
            .iter()
            .filter(|f| f.ended.is_none())
            .map(|f| f.planner.name())
            .collect();
        spinner.set_message(format!(
            "{} flying {}",
            experiment.name,
            flying.join(" and ")
        ));
        spinner.tick();
        std::thread::sleep(Duration::from_millis(100));
    }
    spinner.finish_and_clear();
    for mut f in flights {
        let (status, seconds) = f.ended.expect("every flight ended");
        let mut stdout = String::new();
        if let Some(mut pipe) = f.child.stdout.take() {
            use std::io::Read;
            let _ = pipe.read_to_string(&mut stdout);
        }
        let outcome: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap_or_default();
        // A stuck vehicle is a result; anything else that fails is an error.
        let stuck = outcome["outcome"]["failed"]
            .as_str()
            .is_some_and(|r| r.contains("reported the mission failed"));
        if !status.success() && !stuck {
            return Err(Error::RunFailed {
                planner: f.planner.name(),
                reason: outcome["outcome"]["failed"]
                    .as_str()
                    .unwrap_or("no outcome")
                    .to_string(),
                log: f.log,
            });
        }
        eprintln!(
            "react experiment {}: {} flown in {seconds:.1} s{}",
            experiment.name,
            f.planner.name(),
            if stuck { " (stuck)" } else { "" }
        );
    }
    Ok(())
}

/// A `react run` that cannot be started or waited for.
fn react_run(source: std::io::Error) -> Error {
    Error::Spawn {
        command: "react run",
        source,
    }
}
