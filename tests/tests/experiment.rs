//! `react experiment pipe-sim` end to end on a shortened plan: both planners fly the same
//! waypoints; REACT keeps the tether within L_max, the baseline does not; both see what the
//! plan sees; the report, metrics and plots are written. Flown again, it reads the maps, the
//! coverage surface and the plan back from its cache and gives the same figures.

use std::time::Duration;

use react_e2e::*;

#[test]
fn pipe_sim_on_a_shortened_plan_keeps_reacts_tether_within_l_max_and_not_the_baselines() {
    let dir = TempDir::new("experiment");
    let out = dir.path().join("pipe-sim");
    // The first 30 waypoints of the viewpoints plan of the built-in pipe network, on 10 cm
    // maps, deployed at a corner of the structure: from its middle (the experiment's home)
    // they keep within L_max even for the baseline. L_max is 6 m: the baseline's taut
    // tether reaches about 6.7 m on these waypoints. The farthest lies 6.05 m from the
    // corner, so within the 5 % tolerance below a planner that minds the tether reaches
    // every one (of the first 40, one lies 9.2 m away: beyond any planner's L_max of 8).
    let l_max = 6.0;
    let cache = dir.path().join("cache");
    let fly = |out: &std::path::Path| {
        let child = spawn_react(&[
            "experiment",
            "pipe-sim",
            "--home=-4.5,0,0.5",
            "--lmax",
            "6",
            "--waypoints",
            "30",
            "--voxel",
            "0.1",
            "--cache",
            cache.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        let result = wait_with_limit(child, Duration::from_secs(1200));
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        let printed: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
        let written: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(printed, written, "--json prints metrics.json");
        written
    };
    let written = fly(&out);
    let phases = |metrics: &serde_json::Value| -> Vec<(String, bool)> {
        metrics["phases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p["name"].as_str().unwrap().to_string(), p["cached"] == true))
            .collect()
    };
    let built = phases(&written);
    assert!(built.iter().all(|(_, cached)| !cached), "{built:?}");

    let react = &written["runs"]["react"];
    let baseline = &written["runs"]["baseline"];
    let value = |run: &serde_json::Value, key: &str| run[key].as_f64().unwrap();
    // Stated tolerance: 5 % over L_max, the target (one tick of travel and the
    // search's detour).
    assert!(
        value(react, "max_tether_m") <= l_max * 1.05,
        "REACT's tether reached {} m",
        react["max_tether_m"]
    );
    assert!(
        value(baseline, "max_tether_m") > l_max,
        "the baseline's tether stayed within L_max: {} m",
        baseline["max_tether_m"]
    );
    assert!(value(react, "recovery_events") >= 1.0);
    // A taut tether's length changes no faster than the vehicle moves but in a slip: no
    // run's model may show a jump, nor leave a bend off the clearance surface.
    for run in [react, baseline] {
        assert_eq!(run["tether_jumps"], 0, "{run}");
        assert!(run["tether_slips"].is_u64(), "{run}");
        assert!(value(run, "max_bend_offset_m") <= 0.05, "{run}");
    }
    // Both see what the plan's waypoints see, to within a percentage point: the flown views
    // come within the reached tolerance of the planned ones.
    let planned = written["plan"]["coverage_percent"].as_f64().unwrap();
    for run in [react, baseline] {
        assert!(run["completed"].as_bool().unwrap(), "{run}");
        assert!(
            value(run, "coverage_percent") >= planned - 1.0,
            "{} % seen against the plan's {planned} %",
            run["coverage_percent"]
        );
    }
    // Both metrics: the paper's counts what lies behind the pipe too, so it sees at least
    // what the occluded one does, and on this scene from these distances something more.
    for run in [react, baseline] {
        let (paper, occluded) = (
            value(run, "coverage_paper"),
            value(run, "coverage_occluded"),
        );
        assert!(
            occluded > 0.0 && paper > occluded && paper <= 100.0,
            "paper {paper} %, occluded {occluded} %"
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| max tether (m) |"), "{report}");
    assert!(
        report.contains("| coverage, of the triangles: paper / occluded (%) |"),
        "{report}"
    );
    for png in ["coverage.png", "tether.png", "top.png", "side.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 5_000,
            "{png}: {} bytes",
            bytes.len()
        );
    }
    for mcap in ["react.mcap", "baseline.mcap"] {
        assert!(std::fs::metadata(out.join(mcap)).unwrap().len() > 10_000);
    }

    // Again: the maps, the surface and the plan are read back, and every figure that does
    // not depend on wall time is the same.
    let again = fly(&dir.path().join("again"));
    let reused = phases(&again);
    for (name, cached) in &reused {
        assert_eq!(*cached, name != "plan coverage", "{reused:?}");
    }
    for planner in ["react", "baseline"] {
        for key in [
            "inspection_s",
            "recovery_s",
            "total_s",
            "coverage_percent",
            "max_tether_m",
            "final_tether_m",
            "time_over_l_max_s",
            "tether_slips",
            "recovery_events",
        ] {
            assert_eq!(
                again["runs"][planner][key], written["runs"][planner][key],
                "{planner} {key}"
            );
        }
    }
}

/// `sweep.csv` as rows of named cells.
fn sweep_rows(path: &std::path::Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|line| {
            // Cells split at commas outside quotes: a failure's message may hold commas.
            let mut cells = vec![String::new()];
            let mut quoted = false;
            for c in line.chars() {
                match c {
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(String::new()),
                    c => cells.last_mut().unwrap().push(c),
                }
            }
            assert_eq!(cells.len(), header.len(), "{line}");
            header.iter().cloned().zip(cells).collect()
        })
        .collect()
}

#[test]
fn a_sweep_flies_every_seed_and_limit_and_its_table_is_the_runs_metrics() {
    let dir = TempDir::new("sweep");
    let out = dir.path().join("sweep");
    let cache = dir.path().join("cache");
    let sweep = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "experiment",
            "sweep",
            "pipe-sim",
            "--scene",
            "scene:pipe",
            "--waypoints",
            "12",
            "--cache",
            cache.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let result = wait_with_limit(spawn_react(&args), Duration::from_secs(1200));
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
    };
    sweep(&out, &["--seeds", "1..4", "--lmax", "4,6", "-j", "2"]);
    let rows = sweep_rows(&out.join("sweep.csv"));
    assert_eq!(
        rows.len(),
        4 * 2 * 2,
        "four seeds, two limits, two planners"
    );
    for row in &rows {
        assert_eq!(row["status"], "ok", "{row:?}");
        let run = out.join(format!("seed-{}-lmax-{}", row["seed"], row["lmax"]));
        let metrics: serde_json::Value =
            serde_json::from_slice(&std::fs::read(run.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(metrics["seed"].to_string(), row["seed"]);
        assert_eq!(metrics["l_max"].as_f64().unwrap().to_string(), row["lmax"]);
        let figures = &metrics["runs"][&row["planner"]];
        for key in ["total_s", "max_tether_m", "coverage_percent", "completed"] {
            assert_eq!(figures[key].to_string(), row[key], "{key} of {row:?}");
        }
    }
    for png in ["total-time.png", "longest-tether.png", "coverage.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{png}");
    }

    // A run that fails is a row of the table, and the sweep goes on to the end.
    let failing = dir.path().join("failing");
    sweep(
        &failing,
        &[
            "--seeds",
            "1..2",
            "--lmax",
            "4",
            "--replanner-arg=--no-such-flag",
        ],
    );
    let rows = sweep_rows(&failing.join("sweep.csv"));
    assert_eq!(rows.len(), 2, "{rows:?}");
    for row in &rows {
        assert!(row["status"].starts_with("failed:"), "{row:?}");
        assert_eq!(row["total_s"], "", "{row:?}");
    }
}

/// `react experiment basin --winch`: the sim flies the physical cable on a winch as the
/// tether, and each run's `metrics.json` and report judge the taut model against it. The
/// figures are checked for what they must be, not for their values: those are measured in
/// docs/experiments.md.
#[test]
fn an_experiment_with_the_cable_on_a_winch_judges_the_model_against_it() {
    let dir = TempDir::new("experiment-cable");
    let out = dir.path().join("basin");
    let cache = dir.path().join("cache");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "experiment",
            "basin",
            "--waypoints",
            "10",
            "--cache",
            cache.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        wait_with_limit(spawn_react(&args), Duration::from_secs(600))
    };
    let result = run(&["--winch", "--friction", "0.1"]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let metrics: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    assert_eq!(metrics["cable"]["winch"], true, "{metrics}");
    assert_eq!(metrics["cable"]["friction"], 0.1, "{metrics}");
    for planner in ["react", "baseline"] {
        let run = &metrics["runs"][planner];
        let judged = &run["model_against_cable"];
        let error = |q: &str| judged["length_error_m"][q].as_f64().unwrap();
        assert!(judged["ticks"].as_u64().unwrap() > 100, "{run}");
        assert!(0.0 <= error("p50") && error("p50") <= error("p95"), "{run}");
        assert!(error("p95") <= error("max"), "{run}");
        // The cable is paid out as the vehicle goes, so it never nears the reel's 9.5 m.
        let cable = run["max_physical_tether_m"].as_f64().unwrap();
        assert!(cable > 1.0 && cable < 9.5, "{run}");
        // The basin pipe's map is signed, so the share is known.
        let apart = judged["wrap_disagreement"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&apart), "{run}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| model − cable length p50 / p95 / max (m) |"),
        "{report}"
    );

    // Without a length to pay out, pipe-sim's cable is refused in one line.
    let refused = wait_with_limit(
        spawn_react(&["experiment", "pipe-sim", "--cable"]),
        Duration::from_secs(60),
    );
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--tether-length"), "{stderr}");
}
