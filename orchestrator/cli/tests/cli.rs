//! `react`'s own commands on bad input: one line on stderr, non-zero exit.

use std::process::Command;

fn react(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_react"))
        .args(args)
        .output()
        .expect("run react")
}

/// The `--json` report of a command that must have succeeded (its stderr shown if not).
fn json_report(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn one_line_error(out: &std::process::Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("react: error: ") && stderr.contains(expected),
        "{stderr}"
    );
}

#[test]
fn inspecting_a_missing_or_foreign_file_is_a_clear_error() {
    one_line_error(
        &react(&["inspect", "/nonexistent.mcap"]),
        "/nonexistent.mcap: cannot read",
    );
    let path = std::env::temp_dir().join(format!("not-mcap-{}.mcap", std::process::id()));
    std::fs::write(&path, b"hello, this is not a recording").unwrap();
    one_line_error(
        &react(&["inspect", path.to_str().unwrap()]),
        "not an MCAP file",
    );
    one_line_error(
        &react(&["echo", path.to_str().unwrap()]),
        "not an MCAP file",
    );
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_options_are_refused() {
    one_line_error(
        &react(&["replay", "x.mcap", "--namespace", "ok", "--rate=-1"]),
        "--rate -1",
    );
    one_line_error(
        &react(&["record", "--namespace", "Bad Id", "-o", "/tmp/x.mcap"]),
        "invalid run id",
    );
    one_line_error(
        &react(&["metrics", "/nonexistent/run.mcap"]),
        "/nonexistent/run.mcap",
    );
}

#[test]
fn the_built_in_graph_is_known_by_name() {
    // A graph that does not exist under that name is neither a file nor built in.
    one_line_error(
        &react(&["run", "no-such-graph"]),
        "built-in graphs: pipe, pipe-baseline",
    );
}

/// `react tether simulate` on the pipe scene from an anchor beside the pipe, with `extra`.
fn simulate_beside_the_pipe(path: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let path = path.to_str().unwrap();
    let mut args = vec![
        "tether",
        "simulate",
        "--map",
        "scene:pipe",
        "--anchor=-3,-1,0.5",
        "--path",
        path,
    ];
    args.extend_from_slice(extra);
    react(&args)
}

#[test]
fn tether_simulate_reports_the_final_tether_and_names_bad_lines() {
    let dir = std::env::temp_dir().join(format!("react-cli-tether-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Beside the pipe and never behind it: the tether stays straight.
    let path = dir.join("path.csv");
    std::fs::write(&path, "x,y,z\n-3,0,0.5\n-3,1,0.5\n-3,2,0.5\n").unwrap();
    let nodes = dir.join("nodes.csv");
    let out = simulate_beside_the_pipe(&path, &["--out", nodes.to_str().unwrap(), "--json"]);
    let report = json_report(&out);
    assert!(
        (report["length"].as_f64().unwrap() - 3.0).abs() < 1e-9,
        "{report}"
    );
    assert_eq!(report["updates"], 3);
    assert_eq!(report["contacts"].as_array().unwrap().len(), 0);
    let written = std::fs::read_to_string(&nodes).unwrap();
    assert_eq!(
        written.lines().count() - 1,
        report["node_count"].as_u64().unwrap() as usize
    );

    // Settling a tether that is already straight leaves it as it is.
    let trace = dir.join("trace.csv");
    let settled = simulate_beside_the_pipe(
        &path,
        &[
            "--settle",
            "10",
            "--trace",
            trace.to_str().unwrap(),
            "--json",
        ],
    );
    let settled: serde_json::Value = serde_json::from_slice(&settled.stdout).unwrap();
    assert_eq!(settled["length"], report["length"]);
    assert_eq!(settled["contacts"], report["contacts"]);
    // The trace has the tether after each update: 1 m, 2 m, 3 m from the anchor, straight
    // (no bend off the surface).
    let traced = std::fs::read_to_string(&trace).unwrap();
    assert_eq!(
        traced.lines().next(),
        Some("update,length,contacts,slips,slipping,bend_offset,us")
    );
    let rows: Vec<Vec<f64>> = traced
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (i + 1) as f64);
        assert!((row[1] - (i + 1) as f64).abs() < 1e-9, "{row:?}");
        assert_eq!(row[2], 0.0);
        assert_eq!(row[5], 0.0, "{row:?}");
    }

    std::fs::write(&path, "x,y,z\n-3,0,0.5\n-3,oops,0.5\n").unwrap();
    let bad = simulate_beside_the_pipe(&path, &[]);
    one_line_error(
        &bad,
        &format!("{}:3: expected three finite numbers", path.display()),
    );
    let bad = react(&[
        "tether",
        "simulate",
        "--map",
        "scene:nope",
        "--anchor=-3,-1,0.5",
        "--path",
        path.to_str().unwrap(),
    ]);
    one_line_error(&bad, "--map 'scene:nope'");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn path_finds_the_way_over_the_pipe_and_refuses_ends_in_collision() {
    let out = react(&[
        "path",
        "--map",
        "scene:pipe",
        "--start=0,-2,1.5",
        "--goal=0,2,1.5",
        "--clearance",
        "0.3",
        "--json",
    ]);
    let report = json_report(&out);
    assert_eq!(report["reached"], true);
    let length = report["length"].as_f64().unwrap();
    assert!((length - 4.21317).abs() / 4.21317 < 0.02, "{report}");
    assert!(report["points"].as_u64().unwrap() > 2);
    assert!(report["time_ms"].as_f64().unwrap() > 0.0);
    one_line_error(
        &react(&[
            "path",
            "--map",
            "scene:pipe",
            "--start=0,0,1.5",
            "--goal=0,2,1.5",
        ]),
        "start (0.000, 0.000, 1.500) is -0.350 m from a surface",
    );
}

#[test]
fn recover_unwinds_a_tether_wrapped_over_the_pipe() {
    let dir = std::env::temp_dir().join(format!("react-cli-recover-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The vehicle went from the anchor up, over the pipe and down the far side: simulate it,
    // keep the tether, and ask for the way back to the anchor's side within 3 m.
    let path = dir.join("path.csv");
    let mut rows = String::from("x,y,z\n");
    for (a, b) in [
        ([0.0, -2.0, 1.5], [0.0, -2.0, 0.5]),
        ([0.0, -2.0, 0.5], [0.0, 2.0, 0.5]),
        ([0.0, 2.0, 0.5], [0.0, 2.0, 1.5]),
    ] {
        for k in 1..=50 {
            let t = k as f64 / 50.0;
            rows.push_str(&format!(
                "{},{},{}\n",
                a[0] + (b[0] - a[0]) * t,
                a[1] + (b[1] - a[1]) * t,
                a[2] + (b[2] - a[2]) * t
            ));
        }
    }
    std::fs::write(&path, rows).unwrap();
    let tether = dir.join("tether.csv");
    let out = react(&[
        "tether",
        "simulate",
        "--map",
        "scene:pipe",
        "--anchor=0,-2,1.5",
        "--path",
        path.to_str().unwrap(),
        "--out",
        tether.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = react(&[
        "recover",
        "--map",
        "scene:pipe",
        "--tether",
        tether.to_str().unwrap(),
        "--waypoint=0,-1,1.5",
        "--lmax",
        "2",
        "--json",
    ]);
    let report = json_report(&out);
    assert_eq!(report["soft_limit"], false, "{report}");
    assert!(
        report["predicted_length"].as_f64().unwrap() <= 2.0,
        "{report}"
    );
    assert!(report["pivot_index"].as_u64().is_some());
    let soft = react(&[
        "recover",
        "--map",
        "scene:pipe",
        "--tether",
        tether.to_str().unwrap(),
        "--waypoint=0,-1,1.5",
        "--lmax",
        "0.5",
        "--json",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&soft.stdout).unwrap();
    assert_eq!(report["soft_limit"], true, "{report}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `react bench tether --reversal` on a trajectory in FC-Planner's format: twice round the
/// middle of the basin pipe and back. A taut tether flown back the way it came unwinds to
/// the straight line, with no slip and no jump; a missing trajectory is a one-line error.
#[test]
fn bench_tether_reversal_unwinds_a_retraced_loop_round_the_pipe() {
    let dir = std::env::temp_dir().join(format!("reversal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trajectory = dir.join("loop.txt");
    let mut text = String::new();
    for k in 0..=400 {
        let angle = k as f64 / 400.0 * 2.0 * std::f64::consts::TAU;
        let (y, z) = (-1.2 * angle.cos(), 1.5 + 1.2 * angle.sin());
        let x = -0.3 + 0.6 * k as f64 / 400.0;
        text.push_str(&format!(
            "TIMESTAMP: {}, X: {x}, Y: {y}, Z: {z}, PITCH: 0.0, YAW: 0.0\n",
            k as f64 * 0.1
        ));
    }
    std::fs::write(&trajectory, text).unwrap();
    let out = react(&[
        "bench",
        "tether",
        "--reversal",
        "--trajectory",
        trajectory.to_str().unwrap(),
        "--scan",
        "scene:pipe",
        "--scale",
        "1",
        "--clearances",
        "0.1,0.3",
        "--trace",
        dir.join("trace").to_str().unwrap(),
        "--cable",
        "--json",
    ]);
    let report = json_report(&out);
    let runs = report["reversal"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    // The trace: the track flown, and each clearance's tether after every update of it.
    let rows = |name: &str| {
        let text = std::fs::read_to_string(dir.join("trace").join(name)).unwrap();
        text.lines().count() - 1
    };
    let updates = runs[0]["updates"].as_u64().unwrap() as usize;
    assert_eq!(rows("reversal-track.csv"), updates);
    assert_eq!(rows("reversal-0.1.csv"), updates);
    assert_eq!(rows("reversal-0.3.csv"), updates);
    assert_eq!(rows("reversal-cable-0.1.csv"), updates);
    for run in runs {
        let value = |key: &str| run[key].as_f64().unwrap();
        // Two turns at 1.2 m round a 0.35 m pipe: well over 6 m of tether at the turn.
        assert!(value("at_turn_m") > 6.0, "{run}");
        assert!(value("home_m") <= value("straight_home_m") + 0.05, "{run}");
        assert!(value("max_growth_m") < 0.1, "{run}");
        assert_eq!((value("slips"), value("jumps")), (0.0, 0.0), "{run}");
        // The physical cable, flown along the same track, agrees: as long at the turn, and
        // straight at home (its winch keeps at least 0.1 m out).
        let cable = |key: &str| run["cable"][key].as_f64().unwrap();
        assert!(
            (cable("at_turn_m") - value("at_turn_m")).abs() < 0.02 * value("at_turn_m"),
            "{run}"
        );
        assert!(
            cable("home_m") <= value("straight_home_m").max(0.1) + 0.05,
            "{run}"
        );
        assert!(cable("max_growth_m") < 0.1, "{run}");
    }
    one_line_error(
        &react(&[
            "bench",
            "tether",
            "--reversal",
            "--trajectory",
            "/nonexistent/traj.txt",
            "--scan",
            "scene:pipe",
        ]),
        "/nonexistent/traj.txt",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cable_settle_reports_the_equilibrium_and_refuses_what_has_none() {
    // Floating, held 2 N by a winch, from one side of the basin pipe to the other at its
    // axis' depth: over the top, tangent, arc and tangent (6.042 m at the cable's radius).
    let settled = json_report(&react(&[
        "cable",
        "settle",
        "--anchor",
        "0,-3,1.5",
        "--end",
        "0,3,1.5",
        "--length",
        "8",
        "--map",
        "scene:pipe",
        "--weight",
        "-0.05",
        "--winch",
        "20",
        "--json",
    ]));
    for key in [
        "converged",
        "iterations",
        "ms",
        "nodes",
        "tension_anchor_n",
        "tension_end_n",
        "contacts",
        "stretched_length",
    ] {
        assert!(settled.get(key).is_some(), "no {key}: {settled}");
    }
    assert_eq!(settled["converged"], true, "{settled}");
    let length = settled["stretched_length"].as_f64().unwrap();
    assert!((length - 6.042).abs() < 0.02, "{length} m over the pipe");
    assert!(settled["contacts"].as_u64().unwrap() > 0, "{settled}");
    let nodes = settled["nodes"].as_array().unwrap();
    let top = nodes
        .iter()
        .map(|p| p[2].as_f64().unwrap())
        .fold(f64::MAX, f64::min);
    assert!(
        top < 1.5 - 0.35,
        "the cable passes through the pipe: highest at z = {top}"
    );

    one_line_error(
        &react(&[
            "cable", "settle", "--anchor", "0,0,2", "--end", "18,0,2", "--length", "10",
        ]),
        "no equilibrium: the ends are 18.000 m apart",
    );
    one_line_error(
        &react(&[
            "cable",
            "settle",
            "--anchor",
            "0,0,1.5",
            "--end",
            "0,3,1.5",
            "--length",
            "4",
            "--map",
            "scene:pipe",
        ]),
        "the anchor (0.000, 0.000, 1.500) is inside the scene",
    );
    one_line_error(
        &react(&[
            "cable", "settle", "--anchor", "0,0,2", "--end", "1,0,2", "--length", "-1",
        ]),
        "--length",
    );
    one_line_error(
        &react(&[
            "cable", "settle", "--anchor", "0,0,2", "--end", "1,0,2", "--length", "2", "--ea", "0",
        ]),
        "cable EA 0 must be positive",
    );
    one_line_error(
        &react(&[
            "cable",
            "settle",
            "--anchor",
            "0,0,2",
            "--end",
            "5,0,2",
            "--length",
            "6",
            "--segments",
            "1",
        ]),
        "a cable needs 2 to 100000 segments, not 1",
    );
    // A winch that cannot pay out as far as the ends are apart.
    one_line_error(
        &react(&[
            "cable", "settle", "--anchor", "0,0,2", "--end", "5,0,2", "--length", "6", "--winch",
            "3",
        ]),
        "no equilibrium: the ends are 5.000 m apart, more than the 3.000 m cable",
    );
}

/// `react coverage eval` counts by both metrics: from the middle of the pipe network, some
/// pipes stand behind others, which the paper's metric counts as seen and the occluded one
/// does not; without occlusion only the paper's is given, and it is the same.
#[test]
fn coverage_eval_reports_the_papers_metric_and_the_occluded_one() {
    let dir = std::env::temp_dir().join(format!("react-cli-coverage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let poses = dir.join("ring.csv");
    let mut text = String::from("x,y,z,yaw,pitch\n");
    for k in 0..8 {
        text.push_str(&format!(
            "0,0.5,3.5,{},0.3\n",
            k as f64 * std::f64::consts::FRAC_PI_4
        ));
    }
    std::fs::write(&poses, text).unwrap();
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "coverage",
            "eval",
            "--mesh",
            "scene:pipe-network",
            "--poses",
            poses.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        json_report(&react(&args))
    };
    let both = eval(&[]);
    let paper = both["seen_paper"].as_u64().unwrap();
    let occluded = both["seen_occluded"].as_u64().unwrap();
    assert!(occluded > 0 && paper > occluded, "{both}");
    assert!(both["fraction_paper"].as_f64() > both["fraction_occluded"].as_f64());
    let open = eval(&["--no-occlusion"]);
    assert_eq!(open["seen_paper"], both["seen_paper"], "{open}");
    assert_eq!(open["area_fraction_paper"], both["area_fraction_paper"]);
    assert!(open["seen_occluded"].is_null() && open["fraction_occluded"].is_null());
    std::fs::remove_dir_all(&dir).unwrap();
}
