//! Every `react bench` subcommand runs to the end on a short setting and prints figures that
//! can be true: finite, not negative, and no process over one core. A benchmark whose graph
//! fails, or whose counter wraps, must fail loudly rather than print a number; this is where
//! that is seen. The figures themselves are measured by hand on a quiet machine
//! (`docs/benchmarks.md`), never asserted here.

use std::time::Duration;

use react_e2e::{react, wait_with_limit};

/// Runs `react bench ARGS --json` and returns its JSON, failing on a non-zero exit.
fn bench(args: &[&str], limit: Duration) -> serde_json::Value {
    let child = std::process::Command::new(react())
        .arg("bench")
        .args(args)
        .arg("--json")
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("react bench");
    let out = wait_with_limit(child, limit);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "react bench {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("react bench {args:?}: not one JSON object ({e}): {stdout}"));
    every_number_can_be_true(&json, &format!("bench {}", args[0]));
    json
}

/// No figure of a benchmark is negative or infinite: times, counts, lengths and shares.
fn every_number_can_be_true(value: &serde_json::Value, path: &str) {
    match value {
        serde_json::Value::Number(n) => {
            let v = n.as_f64().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{path} = {v}: impossible");
        }
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                every_number_can_be_true(item, &format!("{path}[{i}]"));
            }
        }
        serde_json::Value::Object(map) => {
            for (key, item) in map {
                every_number_can_be_true(item, &format!("{path}.{key}"));
            }
        }
        _ => {}
    }
}

#[test]
fn the_bus_and_idle_benchmarks_measure_live_graphs() {
    let bus = bench(&["bus", "--samples", "300"], Duration::from_secs(120));
    assert_eq!(bus["results"].as_array().unwrap().len(), 2, "{bus}");
    let idle = bench(&["idle", "--seconds", "2"], Duration::from_secs(120));
    let processes = idle["processes"].as_f64().unwrap();
    assert_eq!(
        processes, 7.0,
        "five services, the recorder and react: {idle}"
    );
    let share = idle["cpu_percent_of_one_core"].as_f64().unwrap();
    assert!(share < 100.0 * processes, "{idle}");
}

#[test]
fn the_bridge_benchmark_measures_two_live_bridges() {
    let bridge = bench(
        &["bridge", "--samples", "50", "--seconds", "1"],
        Duration::from_secs(120),
    );
    assert_eq!(bridge["truth_sent"], 20, "{bridge}");
    assert_eq!(bridge["truth_received"], 20, "{bridge}");
    assert_eq!(bridge["map_bytes"].as_u64().unwrap() % 4, 0, "{bridge}");
    assert!(
        bridge["map_bytes"].as_u64().unwrap() > 15_000_000,
        "{bridge}"
    );
    assert!(
        bridge["state_hop_us"]["p50"].as_f64().unwrap() > 0.0,
        "{bridge}"
    );
}

#[test]
fn the_model_benchmarks_run_on_short_settings() {
    let tether = bench(&["tether"], Duration::from_secs(300));
    assert!(tether.is_object(), "{tether}");
    let cable = bench(&["cable", "--ticks", "20"], Duration::from_secs(300));
    assert_eq!(cable["ticks"].as_f64(), Some(20.0), "{cable}");
    assert!(
        cable["most_nodes_touching"].as_f64().unwrap() >= 1.0,
        "{cable}"
    );
    let camera = bench(
        &["camera", "--edges", "0.6,0.4", "--poses", "20"],
        Duration::from_secs(300),
    );
    let surfaces = camera["surfaces"].as_array().unwrap();
    assert_eq!(surfaces.len(), 2, "{camera}");
    assert!(
        surfaces[1]["triangles"].as_f64() > surfaces[0]["triangles"].as_f64(),
        "{camera}"
    );
    assert!(
        surfaces[0]["seen"]["p50"].as_f64().unwrap() > 0.0,
        "{camera}"
    );
    let path = bench(&["path"], Duration::from_secs(300));
    for case in path["results"].as_array().unwrap() {
        let (length, optimum) = (case["length_m"].as_f64(), case["optimum_m"].as_f64());
        assert!(length.unwrap() >= optimum.unwrap() - 0.05, "{case}");
    }
    // Without the scan the scene builds alone are timed.
    let sdf = bench(
        &["sdf", "--repeats", "1", "--scan", "/nonexistent/pipe.pcd"],
        Duration::from_secs(600),
    );
    assert!(sdf.is_object(), "{sdf}");
    let coverage = bench(&["coverage", "--repeats", "1"], Duration::from_secs(600));
    assert!(coverage.is_object(), "{coverage}");
}

#[test]
fn the_mission_benchmarks_fly_the_long_pipe_mission() {
    let sim = bench(&["sim"], Duration::from_secs(600));
    assert!(sim.is_object(), "{sim}");
    let recovery = bench(&["recovery", "--repeats", "1"], Duration::from_secs(900));
    assert!(recovery.is_object(), "{recovery}");
    let soak = bench(
        &["soak", "--minutes", "0.1", "--every", "1"],
        Duration::from_secs(300),
    );
    assert!(soak.is_object(), "{soak}");
}
