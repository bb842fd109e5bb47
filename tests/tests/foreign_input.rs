//! Messages from a foreign peer that no service may act on (NaN states, wrenches and
//! references, counts beyond the capacity) are refused and counted, and the services that
//! refuse them keep running.

use std::time::Duration;

use react_e2e::*;
use shared_types::topics::{
    CONTROL_WRENCH, MISSION_WAYPOINTS, PLANNER_REFERENCE, ROV_STATE, TETHER_PATH,
};
use shared_types::{Bus, Namespace, RovState, Stamp};

#[test]
fn nan_states_are_rejected_counted_and_survived() {
    let run = TestGraph::pipe("nan-state", "realtime");
    let child = run.spawn(&["--duration", "5"]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(1));
    let before = (
        run.pid_of("tether"),
        run.pid_of("replanner"),
        run.pid_of("control"),
    );

    let namespace = Namespace::new(&run.id).unwrap();
    let bus = Bus::open("foreign", &namespace).unwrap();
    let states = bus.publisher(&ROV_STATE).unwrap();
    for k in 0..3 {
        states
            .send(&RovState {
                stamp: Stamp::new(9_000_000 + k, 0, 0),
                position: [f64::NAN, 0.0, 1.0],
                yaw: f64::NAN,
                ..RovState::default()
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        (
            run.pid_of("tether"),
            run.pid_of("replanner"),
            run.pid_of("control")
        ),
        before,
        "a service died of a NaN"
    );
    drop(states);
    drop(bus);

    let out = wait_with_limit(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for node in ["tether", "replanner", "control"] {
        let counted = stderr
            .lines()
            .filter(|l| l.contains(&format!("id={node}")) && l.contains("rov/state: a non-finite"))
            .count();
        assert_eq!(counted, 3, "{node} did not log three rejections:\n{stderr}");
        assert!(
            stderr
                .lines()
                .any(|l| l.contains(&format!("id={node}")) && l.contains("rejected=3")),
            "{node} did not count to 3"
        );
    }
}

/// How many rejections `node` logged for `topic`.
fn rejections(stderr: &str, node: &str, topic: &str) -> usize {
    stderr
        .lines()
        .filter(|l| l.contains(&format!("id={node}")) && l.contains(&format!("{topic}: ")))
        .filter(|l| l.contains("rejected"))
        .count()
}

#[test]
fn bad_wrenches_references_tether_paths_and_plans_are_rejected_counted_and_survived() {
    let run = TestGraph::pipe("bad-peer", "realtime");
    let child = run.spawn(&["--duration", "5"]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(1));
    let nodes = ["sim", "tether", "replanner", "control"];
    let before: Vec<Option<u32>> = nodes.iter().map(|n| run.pid_of(n)).collect();

    let namespace = Namespace::new(&run.id).unwrap();
    let bus = Bus::open("foreign", &namespace).unwrap();
    let wrenches = bus.publisher(&CONTROL_WRENCH).unwrap();
    let references = bus.publisher(&PLANNER_REFERENCE).unwrap();
    let paths = bus.publisher(&TETHER_PATH).unwrap();
    let plans = bus.publisher(&MISSION_WAYPOINTS).unwrap();
    for k in 0..2 {
        let seq = 9_000_000 + k;
        wrenches
            .send_with(|w| {
                w.stamp = Stamp::new(seq, 0, 0);
                w.force = [f64::NAN, 0.0, 0.0, 0.0];
            })
            .unwrap();
        references
            .send_with(|r| {
                r.stamp = Stamp::new(seq, 0, 0);
                r.position = [0.0, 0.0, 1.0];
                r.camera_pitch = f64::INFINITY;
            })
            .unwrap();
        paths
            .send_with(|p| {
                p.stamp = Stamp::new(seq, 0, 0);
                p.node_count = u32::MAX;
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    plans
        .send_with(|p| {
            p.stamp = Stamp::new(9_000_000, 0, 0);
            p.count = u32::MAX;
        })
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let after: Vec<Option<u32>> = nodes.iter().map(|n| run.pid_of(n)).collect();
    assert_eq!(after, before, "a service died of a foreign message");
    drop((wrenches, references, paths, plans));
    drop(bus);

    let out = wait_with_limit(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for (node, topic, count) in [
        ("sim", "control/wrench", 2),
        ("sim", "planner/reference", 2),
        ("control", "planner/reference", 2),
        ("replanner", "tether/path", 2),
        ("replanner", "mission/waypoints", 1),
    ] {
        assert_eq!(
            rejections(&stderr, node, topic),
            count,
            "{node} on {topic}:\n{stderr}"
        );
        assert!(
            stderr.lines().any(|l| l.contains(&format!("id={node}"))
                && l.contains(&format!("{topic}: "))
                && l.contains(&format!("rejected={count}"))),
            "{node} did not count {count} on {topic}"
        );
    }
    // The mission went on: the vehicle kept getting commands after the bad ones.
    let rec = Recording::read(&run.record);
    assert!(rec.count("control/wrench") > 50);
}
