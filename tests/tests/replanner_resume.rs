//! State recovery: a replanner killed mid-mission is restarted and goes on from the state the
//! last one saved. Every waypoint is still visited once, in order, and the mission ends.

use std::time::Duration;

use nalgebra::Vector3;
use react_e2e::*;
use shared_types::checkpoint::Checkpoint;
use shared_types::{
    GraphEvent, MissionStatus, PlainBytes, PlannerReference, RovState, TetherPath, WaypointList,
    decode_node_id,
};

/// The pipe graph in lockstep with a twelve-turn helix and
/// a replanner the supervisor restarts.
fn long_graph() -> String {
    let graph = pipe_graph_with_planner("lockstep", "0,-2.5,1.5", "react");
    let long = graph.replace(r#""--turns", "2""#, r#""--turns", "12""#);
    assert!(long != graph, "the test graph changed shape");
    restarting_replanner(&long, "react")
}

/// `graph` with its replanner (in `mode`) restarted by the supervisor when it dies.
fn restarting_replanner(graph: &str, mode: &str) -> String {
    let args = format!(r#"args = ["--mode", "{mode}", "--lmax", "6"]"#);
    let restarting = graph.replace(
        &args,
        &format!("{args}\nrestart = {{ policy = \"on-failure\", max = 5, backoff_ms = 50 }}"),
    );
    assert!(restarting != graph, "the test graph changed shape");
    restarting
}

/// Whether the replanner's saved state is past waypoint `past`.
fn saved_past(checkpoint: &Checkpoint, past: u64) -> bool {
    checkpoint
        .load::<serde_json::Value>()
        .ok()
        .flatten()
        .and_then(|state| state["waypoint_index"].as_u64())
        .is_some_and(|index| index >= past)
}

#[test]
fn a_killed_replanner_resumes_where_it_stopped_and_no_waypoint_is_skipped_or_repeated() {
    let run = TestGraph::from_text("resume", &long_graph());
    let child = run.spawn(&[]);
    run.wait_until_up();
    // Kill the replanner once it has passed waypoints 10 and 40, as its saved state says.
    let namespace = shared_types::Namespace::new(&run.id).unwrap();
    let checkpoint = Checkpoint::of(&namespace, "replanner");
    let mut killed = Vec::new();
    for past in [10, 40] {
        assert!(
            eventually(Duration::from_secs(60), || saved_past(&checkpoint, past)),
            "the replanner never got past waypoint {past}"
        );
        let pid = run.pid_of("replanner").expect("a replanner runs");
        send_signal(pid, libc::SIGKILL);
        killed.push(pid);
        assert!(
            eventually(Duration::from_secs(5), || run
                .pid_of("replanner")
                .is_some_and(|p| p != pid)),
            "no new replanner after killing {pid}"
        );
    }
    let out = wait_with_limit(child, Duration::from_secs(120));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let rec = Recording::read(&run.record);
    let exits: Vec<u32> = rec
        .decode::<GraphEvent>("graph/events")
        .into_iter()
        .filter(|e| decode_node_id(&e.node_id) == "replanner" && e.kind == GraphEvent::KIND_EXITED)
        .map(|e| e.pid)
        .collect();
    assert_eq!(exits, killed, "every kill is recorded as an exit");

    let plan = rec.decode::<WaypointList>("mission/waypoints")[0];
    let count = plan.count;
    let references = rec.decode::<PlannerReference>("planner/reference");
    // A new replanner numbers its references from 1 again: that is where it took over.
    let resumed_at: Vec<u32> = references
        .windows(2)
        .filter(|w| w[1].stamp.seq < w[0].stamp.seq)
        .map(|w| w[1].waypoint_index)
        .collect();
    assert_eq!(resumed_at.len(), 2, "two restarts in the references");
    for &index in &resumed_at {
        assert!(
            index > 0 && index < count,
            "a restart at waypoint {index} of {count} is not mid-mission"
        );
    }
    // Waypoint after waypoint, each once, then home.
    let mut order: Vec<u32> = references.iter().map(|r| r.waypoint_index).collect();
    order.dedup();
    assert_eq!(order, (0..=count).collect::<Vec<_>>());
    // The vehicle did go to every one of them.
    let positions: Vec<Vector3<f64>> = rec
        .decode::<RovState>("rov/state")
        .iter()
        .map(|s| Vector3::from(s.position))
        .collect();
    for (k, w) in plan.waypoints[..count as usize].iter().enumerate() {
        let closest = positions
            .iter()
            .map(|p| (p - Vector3::from(w.position)).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest < 0.25,
            "waypoint {k}: came no closer than {closest:.3} m"
        );
    }
    let status = rec.decode::<MissionStatus>("mission/status");
    assert_eq!(status.last().unwrap().phase, MissionStatus::PHASE_DONE);
    assert!(processes_of_run(&run.id).is_empty());
    assert!(
        leftover_files(&run.id).is_empty(),
        "{:?}",
        leftover_files(&run.id)
    );
}

#[test]
fn a_killed_baseline_goes_home_the_whole_way_it_came_and_unwinds_the_tether() {
    let graph = pipe_graph_with_planner("lockstep", "0,-2.5,1.5", "baseline");
    let run = TestGraph::from_text("resume-baseline", &restarting_replanner(&graph, "baseline"));
    let child = run.spawn(&[]);
    run.wait_until_up();
    // Kill the baseline's replanner halfway through its coverage (8 of 16 waypoints), when
    // its track holds the first turn round the pipe.
    let namespace = shared_types::Namespace::new(&run.id).unwrap();
    let checkpoint = Checkpoint::of(&namespace, "replanner");
    let track = checkpoint.point_log("track");
    assert!(
        eventually(Duration::from_secs(60), || saved_past(&checkpoint, 8)),
        "the replanner never got past waypoint 8"
    );
    let logged = track.load().unwrap().len();
    assert!(logged > 10, "{logged} points of track logged");
    let pid = run.pid_of("replanner").expect("a replanner runs");
    send_signal(pid, libc::SIGKILL);
    let out = wait_with_limit(child, Duration::from_secs(120));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = Recording::read(&run.record);
    let references = rec.decode::<PlannerReference>("planner/reference");
    let restarts = references
        .windows(2)
        .filter(|w| w[1].stamp.seq < w[0].stamp.seq)
        .count();
    assert_eq!(restarts, 1, "one restart in the references");
    let homing = references
        .iter()
        .find(|r| r.mode == PlannerReference::MODE_RETURN_HOME)
        .expect("the baseline goes home");
    assert!(
        homing.tether_length > 8.0,
        "tether {} m when the coverage ended",
        homing.tether_length
    );
    // Home by the whole track, from before the restart as well: the tether is unwound.
    let tether = TetherPath::from_bytes(&rec.on("tether/path").last().unwrap().data).unwrap();
    assert!(
        tether.length < 0.5,
        "home with {} m of tether out",
        tether.length
    );
    assert!(
        leftover_files(&run.id).is_empty(),
        "{:?}",
        leftover_files(&run.id)
    );
}
