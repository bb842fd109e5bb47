//! Chaos: the built-in pipe mission in lockstep, with a dozen services killed or stalled at
//! random times by `react run --chaos`, ends as the undisturbed mission does.
//!
//! Every service saves what it must not forget (the sim its world, the tether its wraps,
//! the replanner its progress, the controller its warm start) and answers a state it already
//! answered with the same message, so a restart costs wall time and nothing else.

use std::collections::BTreeSet;
use std::time::Duration;

use react_e2e::*;
use shared_types::{Coverage, GraphEvent, PlannerReference, WaypointList, decode_node_id};

const PIPE: &str = include_str!("../../orchestrator/supervisor/graphs/pipe.toml");
const SERVICES: [&str; 6] = [
    "mapping",
    "coverage",
    "sim",
    "tether",
    "replanner",
    "control",
];

struct Mission {
    coverage: f64,
    waypoints: Vec<u32>,
    plan_count: u32,
    events: Vec<GraphEvent>,
}

fn fly(name: &str, extra: &[&str]) -> Mission {
    let run = TestGraph::from_text(name, PIPE);
    let out = wait_with_limit(run.spawn(extra), Duration::from_secs(240));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{name}: {stderr}");
    assert!(stderr.contains("ended: MissionDone"), "{name}: {stderr}");
    assert!(processes_of_run(&run.id).is_empty(), "{name}: orphans");
    assert!(
        leftover_files(&run.id).is_empty(),
        "{name}: {:?}",
        leftover_files(&run.id)
    );
    // Reads with the plain mcap crate: a whole, valid file.
    let rec = Recording::read(&run.record);
    let coverage = rec.decode::<Coverage>("sim/coverage");
    let mut waypoints: Vec<u32> = rec
        .decode::<PlannerReference>("planner/reference")
        .iter()
        .map(|r| r.waypoint_index)
        .collect();
    waypoints.dedup();
    Mission {
        coverage: coverage.last().expect("coverage was published").fraction,
        waypoints,
        plan_count: rec.decode::<WaypointList>("mission/waypoints")[0].count,
        events: rec.decode::<GraphEvent>("graph/events"),
    }
}

#[test]
fn a_pipe_mission_with_a_dozen_services_killed_or_stalled_ends_as_the_undisturbed_one() {
    let calm = fly("calm", &[]);
    let chaos = fly(
        "chaos",
        &[
            // Seed 2 draws 11 kills and 2 stalls.
            "--chaos",
            "2",
            "--chaos-interval",
            "0.2",
            "--chaos-faults",
            "13",
            "--chaos-stall",
            "0.2",
        ],
    );

    let faults: Vec<&GraphEvent> = chaos
        .events
        .iter()
        .filter(|e| e.kind == GraphEvent::KIND_FAULT_INJECTED)
        .collect();
    let kills = faults
        .iter()
        .filter(|e| e.exit_status == libc::SIGKILL)
        .count();
    let stalls = faults
        .iter()
        .filter(|e| e.exit_status == libc::SIGSTOP)
        .count();
    assert!(kills >= 10, "{kills} kills injected");
    assert!(stalls >= 1, "{stalls} stalls injected");
    assert_eq!(kills + stalls, faults.len());
    let victims: BTreeSet<String> = faults.iter().map(|e| decode_node_id(&e.node_id)).collect();
    assert_eq!(
        victims,
        SERVICES.iter().map(|s| s.to_string()).collect(),
        "every service was killed"
    );
    // Every fault is in the recording as the exit of that very process and a restart; a
    // stalled one is first killed at its liveness deadline.
    for fault in &faults {
        let node = decode_node_id(&fault.node_id);
        let after: Vec<&GraphEvent> = chaos
            .events
            .iter()
            .skip_while(|e| e.stamp.seq <= fault.stamp.seq)
            .filter(|e| decode_node_id(&e.node_id) == node)
            .collect();
        let mut expected = vec![
            GraphEvent::KIND_EXITED,
            GraphEvent::KIND_RESTARTING,
            GraphEvent::KIND_STARTED,
        ];
        if fault.exit_status == libc::SIGSTOP {
            expected.insert(0, GraphEvent::KIND_HUNG_KILLED);
        }
        let kinds: Vec<u32> = after.iter().take(expected.len()).map(|e| e.kind).collect();
        // A fault in the mission's last moments: the graph stops before the restart is due.
        let ended_first = chaos.events.iter().any(|e| {
            e.kind == GraphEvent::KIND_MISSION_DONE
                && e.stamp.seq > fault.stamp.seq
                && after
                    .get(kinds.len().saturating_sub(1))
                    .is_none_or(|last| e.stamp.seq > last.stamp.seq)
        });
        if ended_first && kinds.len() < expected.len() {
            assert_eq!(kinds, expected[..kinds.len()], "{node}: after its fault");
        } else {
            assert_eq!(kinds, expected, "{node}: after its fault");
        }
        let Some(exit) = after.iter().find(|e| e.kind == GraphEvent::KIND_EXITED) else {
            // Faulted as the mission ended: the graph stopped before the exit was recorded.
            assert!(ended_first, "{node}: no exit after its fault");
            continue;
        };
        assert_eq!(exit.pid, fault.pid, "{node}: the faulted process exited");
        assert_eq!(exit.exit_status, -libc::SIGKILL, "{node}");
    }

    // The same waypoints, in the same order, each once, then home.
    let every: Vec<u32> = (0..=calm.plan_count).collect();
    assert_eq!(calm.waypoints, every, "undisturbed");
    assert_eq!(chaos.waypoints, every, "under chaos");
    assert_eq!(chaos.plan_count, calm.plan_count);
    eprintln!(
        "{} faults; coverage {:.4} under chaos, {:.4} undisturbed",
        faults.len(),
        chaos.coverage,
        calm.coverage
    );
    assert!(
        (chaos.coverage - calm.coverage).abs() <= 0.005,
        "coverage {:.4} under chaos, {:.4} undisturbed",
        chaos.coverage,
        calm.coverage
    );
    eprintln!(
        "{kills} kills, {stalls} stalls; coverage {:.4} under chaos, {:.4} undisturbed",
        chaos.coverage, calm.coverage
    );
}
