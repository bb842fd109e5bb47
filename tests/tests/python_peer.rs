//! A service in another language: the graph runs with the Python coverage source of
//! `examples/python-coverage/` in place of `react-coverage`, and the replanner follows exactly
//! the plan the Python process published.

use std::process::Command;

use react_e2e::*;
use shared_types::{MissionStatus, PlainBytes, WaypointList};

/// A `PATH` on which `python3` imports iceoryx2: the system's if it can, else a virtual
/// environment under `target/` with the bindings from PyPI, made once, so the README's test
/// command needs nothing installed by hand.
fn python_path() -> String {
    let path = std::env::var("PATH").unwrap_or_default();
    let imports = |python: &str| {
        Command::new(python)
            .args(["-c", "import iceoryx2"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if imports("python3") {
        return path;
    }
    let venv = bin_dir().join("python-venv");
    let python = venv.join("bin/python3");
    if !imports(python.to_str().unwrap()) {
        let made = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&venv)
            .status()
            .expect("python3 is needed for this test");
        assert!(made.success(), "python3 -m venv {} failed", venv.display());
        let installed = Command::new(&python)
            .args(["-m", "pip", "install", "--quiet", "iceoryx2==0.10.0"])
            .status()
            .unwrap();
        assert!(installed.success(), "pip install iceoryx2==0.10.0 failed");
    }
    format!("{}:{path}", venv.join("bin").display())
}

#[test]
fn the_python_coverage_source_drives_the_mission_with_exactly_its_plan() {
    let path = python_path();
    let dir = TempDir::new("python-peer");
    let id = run_id("python");
    let record = dir.path().join("py.mcap");
    let out = Command::new(react())
        .current_dir(repo_root())
        .env("PATH", &path)
        .args([
            "run",
            "examples/python-coverage/graph.toml",
            "--run-id",
            &id,
            "--json",
        ])
        .arg("--record")
        .arg(&record)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["outcome"], "MissionDone", "{report}");

    let rec = Recording::read(&record);
    let plans: Vec<WaypointList> = rec.decode("mission/waypoints");
    assert_eq!(plans.len(), 1, "one plan, published once");
    let plan = &plans[0];
    // The helix of the pipe mission exactly as the Rust source makes it.
    let helix = react_coverage::helix::Helix {
        axis_start: [-0.9, 0.0, 1.5],
        axis_end: [0.9, 0.0, 1.5],
        radius: 1.0,
        turns: 2.0,
        pitch: None,
        points_per_turn: 8,
        turn: react_coverage::helix::Turn::Clockwise,
    };
    let rust = react_coverage::helix::waypoints(&helix).unwrap();
    assert_eq!(plan.count as usize, rust.len());
    for (python, rust) in plan.waypoints.iter().zip(&rust) {
        for (a, b) in python.position.iter().zip(rust.position) {
            assert!((a - b).abs() < 1e-12, "{python:?} against {rust:?}");
        }
        assert!(
            (python.yaw - rust.yaw).abs() < 1e-12,
            "{python:?} against {rust:?}"
        );
        assert!(
            (python.pitch - rust.pitch).abs() < 1e-12,
            "{python:?} against {rust:?}"
        );
    }
    assert_eq!(plan.home, [0.0, -2.5, 1.5]);
    let statuses: Vec<MissionStatus> = rec.decode("mission/status");
    assert!(!statuses.is_empty());
    for status in &statuses {
        assert_eq!(
            status.plan_digest,
            plan.digest(),
            "the replanner follows a plan other than the one published"
        );
        assert_eq!(status.waypoint_count, plan.count);
    }
    assert_eq!(statuses.last().unwrap().phase, MissionStatus::PHASE_DONE);
    // Every waypoint was approached, in order.
    let references: Vec<shared_types::PlannerReference> = rec.decode("planner/reference");
    let mut indices: Vec<u32> = references.iter().map(|r| r.waypoint_index).collect();
    indices.dedup();
    assert_eq!(indices, (0..=plan.count).collect::<Vec<_>>());
    let _ = WaypointList::from_bytes(&rec.on("mission/waypoints")[0].data).unwrap();
    assert!(leftover_files(&id).is_empty());
}
