//! A whole graph through `react run`: every process, the recording, and a clean exit.

use react_e2e::*;
use shared_types::layout::{TypeLayout, decode};
use shared_types::{
    GraphEvent, PlainBytes, PlannerReference, RovState, TetherPath, decode_node_id,
};

#[test]
fn the_pipe_graph_runs_to_mission_done_records_every_stream_and_leaves_nothing_behind() {
    let dir = TempDir::new("graph-run");
    let graph = dir.write("graph.toml", &pipe_graph("lockstep", "0,-2.5,1.5"));
    let record = dir.path().join("run.mcap");
    let id = run_id("graph-run");
    let out = run_react(&[
        "run",
        graph.to_str().unwrap(),
        "--run-id",
        &id,
        "--record",
        record.to_str().unwrap(),
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "react failed:\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("--json prints one object");
    assert_eq!(summary["outcome"], "MissionDone", "{summary}");
    assert_eq!(summary["run_id"], id.as_str());

    let rec = Recording::read(&record);
    // Every topic of the table has a channel with its layout as schema (but the recorder's
    // own flow-control topic).
    for topic in shared_types::bus::raw::all_topics()
        .into_iter()
        .filter(|t| t.name != "graph/recorder")
    {
        assert!(
            rec.schemas.contains_key(topic.name),
            "no channel for {}",
            topic.name
        );
    }
    // The lockstep loop: one tether, reference and wrench per state, none lost. The stop
    // after "mission done" may cut the last tick short, after its state went out.
    let states = rec.count("rov/state");
    assert!(states > 500, "only {states} states");
    let mut previous = states;
    for topic in ["tether/path", "planner/reference", "control/wrench"] {
        let count = rec.count(topic);
        assert!(
            count <= previous && previous - count <= 1,
            "{topic}: {count} after {previous}"
        );
        previous = count;
    }
    assert!(states - rec.count("control/wrench") <= 1);
    assert_eq!(rec.count("mission/waypoints"), 1);
    assert_eq!(rec.count("map/sdf"), 1);
    assert_eq!(
        rec.count("mission/status"),
        3,
        "inspecting, returning, done"
    );
    assert_eq!(rec.count("graph/command"), 2, "start and stop");
    let seqs: Vec<u64> = rec
        .decode::<RovState>("rov/state")
        .iter()
        .map(|s| s.stamp.seq)
        .collect();
    assert_eq!(
        seqs,
        (1..=states as u64).collect::<Vec<_>>(),
        "states in order, none missing"
    );

    // Seven processes (six nodes and the recorder) started and reported ready.
    let events: Vec<GraphEvent> = rec
        .on("graph/events")
        .iter()
        .map(|m| GraphEvent::from_bytes(&m.data).unwrap())
        .collect();
    let started = events
        .iter()
        .filter(|e| e.kind == GraphEvent::KIND_STARTED)
        .count();
    let ready = events
        .iter()
        .filter(|e| e.kind == GraphEvent::KIND_READY)
        .count();
    assert_eq!((started, ready), (7, 7));
    assert!(
        events
            .iter()
            .any(|e| e.kind == GraphEvent::KIND_MISSION_DONE
                && decode_node_id(&e.node_id) == "react")
    );

    // The schema alone decodes a message back to the same values.
    let layout: TypeLayout = serde_json::from_slice(&rec.schemas["rov/state"]).unwrap();
    let last = rec.on("rov/state").last().unwrap().data.clone();
    let state = RovState::from_bytes(&last).unwrap();
    let decoded = decode(&layout, &last).unwrap();
    assert_eq!(decoded["stamp"]["seq"], state.stamp.seq);
    assert_eq!(
        decoded["stamp"]["mission_time_ns"],
        state.stamp.mission_time_ns
    );
    for axis in 0..3 {
        assert_eq!(
            decoded["position"][axis].as_f64().unwrap(),
            state.position[axis]
        );
        assert_eq!(
            decoded["velocity"][axis].as_f64().unwrap(),
            state.velocity[axis]
        );
    }
    assert_eq!(decoded["yaw"].as_f64().unwrap(), state.yaw);
    // The mission returned home: the last state is near the deployment point.
    let home = [0.0, -2.5, 1.5];
    let distance = (0..3)
        .map(|i| (state.position[i] - home[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(distance < 0.2, "ended {distance} m from home");

    // REACT: the helix winds the tether past L_max = 6 m and recovery holds it there. (The
    // way home does not yet unwind it reliably under the PD stand-in's tracking: the
    // kinematic planner test covers unwinding; see the replanner issue.)
    let lengths: Vec<f64> = rec
        .decode::<PlannerReference>("planner/reference")
        .iter()
        .map(|r| r.tether_length)
        .collect();
    let max_tether = lengths.iter().cloned().fold(0.0, f64::max);
    assert!(
        max_tether > 6.0,
        "the helix never reached L_max: {max_tether}"
    );
    assert!(
        max_tether < 6.0 * 1.1,
        "REACT let the tether reach {max_tether} m"
    );
    assert!(rec.count("planner/recovery_path") >= 1, "no recovery");
    let tether = TetherPath::from_bytes(&rec.on("tether/path").last().unwrap().data).unwrap();
    assert_clear_of_pipe(&tether);

    // Metadata: the graph file, the seed, versions; the recorder's own counts.
    let run = &rec.metadata["react.run"];
    assert!(run["graph"].contains("react-replanner"));
    assert_eq!(run["seed"], "7");
    assert_eq!(run["clock"], "lockstep");
    assert!(run.contains_key("react_version"));
    let recorder = &rec.metadata["react.recorder"];
    let state_stats: serde_json::Value = serde_json::from_str(&recorder["rov/state"]).unwrap();
    assert_eq!(state_stats["messages"], states as u64);
    assert_eq!(state_stats["dropped"], 0);

    // Nothing of the run is left running or on disk.
    assert!(processes_of_run(&id).is_empty());
    assert_eq!(leftover_files(&id), Vec::<std::path::PathBuf>::new());

    // inspect agrees.
    let out = run_react(&["inspect", record.to_str().unwrap(), "--json"]);
    assert!(out.status.success());
    let inspection: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let topic = inspection["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["topic"] == "rov/state")
        .unwrap();
    assert_eq!(topic["messages"], states as u64);
    assert_eq!(topic["type_name"], "react::RovState");
}

/// No node of the tether touches the pipe. The model keeps the tether's clearance (0.2 m) on
/// the grid to within half a voxel, but the tether ends at the vehicle and keeps the bends it
/// was paid out over, and the PD stand-in controller brings the vehicle to about 0.16 m of the
/// pipe on tight corners: the tether can be no clearer than the vehicle's own path.
fn assert_clear_of_pipe(tether: &TetherPath) {
    let pipe = react_sdf::scene::Pipe::BASIN;
    for n in &tether.nodes[..tether.node_count as usize] {
        let d = pipe.distance([n[0] as f64, n[1] as f64, n[2] as f64]);
        assert!(
            d > 0.2 - 0.075,
            "tether node {n:?} only {d} m from the pipe"
        );
    }
}

#[test]
fn the_baseline_planner_winds_the_tether_round_the_pipe_and_unwinds_it_only_on_the_way_home() {
    let run = TestGraph::pipe_with_planner("baseline", "lockstep", "baseline");
    let out = wait_with_limit(run.spawn(&[]), std::time::Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = Recording::read(&run.record);
    assert_eq!(rec.count("planner/recovery_path"), 0);
    let references = rec.decode::<PlannerReference>("planner/reference");
    assert!(references.iter().all(|r| r.recovery_events == 0));
    // When the coverage ends the tether is wound: far past L_max (6 m), bent round the pipe.
    let homing = references
        .iter()
        .find(|r| r.mode == PlannerReference::MODE_RETURN_HOME)
        .expect("the baseline goes home");
    assert!(
        homing.tether_length > 6.0 + 2.0,
        "tether {} m when the coverage ended",
        homing.tether_length
    );
    // Back the way it came, the way home unwinds it.
    let tether = TetherPath::from_bytes(&rec.on("tether/path").last().unwrap().data).unwrap();
    assert!(
        tether.length < 0.5,
        "home with {} m of tether out",
        tether.length
    );
    assert_clear_of_pipe(&tether);
    assert!(leftover_files(&run.id).is_empty());

    // `react metrics` reads the same run off the recording, and knows the planner and its
    // L_max from the recorded graph.
    let out = run_react(&["metrics", run.record.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metrics: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one object");
    assert_eq!(metrics["planner"], "baseline");
    assert_eq!(metrics["l_max_m"], 6.0);
    assert_eq!(metrics["recovery_events"], 0);
    // The tether when the mission ended, not after: the graph runs on for a few ticks while
    // it is stopped.
    let at_done = references
        .iter()
        .find(|r| r.mode == PlannerReference::MODE_DONE)
        .expect("the mission ends")
        .tether_length;
    assert_eq!(metrics["final_tether_m"].as_f64(), Some(at_done));
    let longest = references
        .iter()
        .map(|r| r.tether_length)
        .fold(0.0, f64::max);
    assert_eq!(metrics["max_tether_m"].as_f64(), Some(longest));
    assert!(
        metrics["time_over_l_max_s"].as_f64().unwrap() > 0.0,
        "{metrics}"
    );
    assert_eq!(metrics["completed"], true);
}

/// The built-in `pipe-cable` graph: the same mission with the physical cable as the sim's
/// tether. It completes, the cable's nodes go out on `sim/tether_truth` every tick from the
/// anchor to the vehicle, clear of the pipe, and `react metrics` reports the cable's longest.
#[test]
fn the_cable_graph_flies_the_mission_with_the_physical_cable_as_the_tether() {
    let text = include_str!("../../orchestrator/supervisor/graphs/pipe-cable.toml");
    let run = TestGraph::from_text("pipe-cable", text);
    let out = wait_with_limit(run.spawn(&[]), std::time::Duration::from_secs(120));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = Recording::read(&run.record);
    let truths: Vec<TetherPath> = rec
        .on("sim/tether_truth")
        .iter()
        .map(|m| TetherPath::from_bytes(&m.data).unwrap())
        .collect();
    assert!(
        truths.len() + 2 >= rec.count("rov/state"),
        "{} cable states",
        truths.len()
    );
    let states = rec.decode::<RovState>("rov/state");
    let last = truths.last().unwrap();
    let nodes = &last.nodes[..last.node_count as usize];
    assert_eq!(nodes[0], [0.0, -2.5, 1.5], "the cable starts at the anchor");
    let end = states.last().unwrap().position;
    let gap = (0..3)
        .map(|i| (f64::from(nodes[nodes.len() - 1][i]) - end[i]).powi(2))
        .sum::<f64>();
    assert!(
        gap.sqrt() < 0.05,
        "the cable ends {} m from the vehicle",
        gap.sqrt()
    );
    let pipe = react_sdf::scene::Pipe::BASIN;
    for t in &truths {
        for p in &t.nodes[..t.node_count as usize] {
            let d = pipe.distance(p.map(f64::from));
            assert!(d > 0.0, "a cable node {d} m inside the pipe");
        }
    }
    let longest = truths.iter().map(|t| t.length).fold(0.0, f64::max);
    let out = run_react(&["metrics", run.record.to_str().unwrap(), "--json"]);
    let metrics: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one object");
    assert_eq!(metrics["completed"], true, "{metrics}");
    assert_eq!(metrics["max_physical_tether_m"].as_f64(), Some(longest));
    assert!(
        longest > 2.0 && longest < 30.0,
        "the cable's longest {longest} m"
    );
    assert!(leftover_files(&run.id).is_empty());
}
