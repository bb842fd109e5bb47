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
    // The first 40 waypoints of the viewpoints plan of the built-in pipe network, on 10 cm
    // maps, deployed at a corner of the structure: from its middle (the experiment's home)
    // the first 50 waypoints keep within L_max even for the baseline. L_max is 8 m: the
    // baseline's taut tether reaches about 9.7 m on these waypoints, within the
    // experiment's 10 m.
    let l_max = 8.0;
    let cache = dir.path().join("cache");
    let fly = |out: &std::path::Path| {
        let child = spawn_react(&[
            "experiment",
            "pipe-sim",
            "--home=-4.5,0,0.5",
            "--lmax",
            "8",
            "--waypoints",
            "40",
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
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| max tether (m) |"), "{report}");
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
