//! Supervision: a service killed with SIGKILL is restarted and its topic flows again.

use std::time::{Duration, Instant};

use react_e2e::*;
use shared_types::{GraphEvent, PlainBytes, TetherPath, decode_node_id};

#[test]
fn a_killed_service_is_restarted_and_its_topic_flows_again() {
    let dir = TempDir::new("restart");
    let graph = dir.write("graph.toml", &pipe_graph("realtime", "-3,0,0.5"));
    let record = dir.path().join("run.mcap");
    let id = run_id("restart");
    let child = spawn_react(&[
        "run",
        graph.to_str().unwrap(),
        "--run-id",
        &id,
        "--record",
        record.to_str().unwrap(),
        "--duration",
        "6",
    ]);

    let tether_pid = || {
        processes_of_run(&id)
            .into_iter()
            .find(|(_, node)| node == "tether")
            .map(|(pid, _)| pid)
    };
    assert!(
        eventually(Duration::from_secs(20), || tether_pid().is_some()),
        "tether never started"
    );
    std::thread::sleep(Duration::from_secs(2));
    let first = tether_pid().unwrap();
    let killed_at = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    // SAFETY: plain kill(2) on a pid we just read.
    assert_eq!(unsafe { libc::kill(first as i32, libc::SIGKILL) }, 0);
    let started = Instant::now();
    assert!(
        eventually(Duration::from_secs(5), || tether_pid()
            .is_some_and(|p| p != first)),
        "no new tether process"
    );
    let restart_took = started.elapsed();

    let out = wait_with_limit(child, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = Recording::read(&record);

    let events: Vec<GraphEvent> = rec
        .on("graph/events")
        .iter()
        .map(|m| GraphEvent::from_bytes(&m.data).unwrap())
        .filter(|e| decode_node_id(&e.node_id) == "tether")
        .collect();
    let kinds: Vec<u32> = events.iter().map(|e| e.kind).collect();
    assert!(
        kinds.windows(3).any(|w| w
            == [
                GraphEvent::KIND_EXITED,
                GraphEvent::KIND_RESTARTING,
                GraphEvent::KIND_STARTED
            ]),
        "{kinds:?}"
    );
    let exit = events
        .iter()
        .find(|e| e.kind == GraphEvent::KIND_EXITED)
        .unwrap();
    assert_eq!(exit.exit_status, -libc::SIGKILL);
    assert_eq!(exit.pid, first);

    // tether/path flows again after the restart, from the new process.
    let after: Vec<TetherPath> = rec
        .on("tether/path")
        .iter()
        .filter(|m| m.log_time > killed_at + restart_took.as_nanos() as u64)
        .map(|m| TetherPath::from_bytes(&m.data).unwrap())
        .collect();
    assert!(
        after.len() > 20,
        "only {} tether paths after the restart",
        after.len()
    );
    // The new process numbers its messages from 1 again.
    assert!(after.iter().any(|p| p.stamp.seq < 50));
    assert!(processes_of_run(&id).is_empty());
    assert!(leftover_files(&id).is_empty(), "{:?}", leftover_files(&id));
}

#[test]
fn a_stalled_service_is_killed_at_its_liveness_deadline_and_replaced() {
    let dir = TempDir::new("stall");
    let graph = dir.write("graph.toml", &pipe_graph("realtime", "-3,0,0.5"));
    let record = dir.path().join("run.mcap");
    let id = run_id("stall");
    let child = spawn_react(&[
        "run",
        graph.to_str().unwrap(),
        "--run-id",
        &id,
        "--record",
        record.to_str().unwrap(),
        "--duration",
        "6",
    ]);
    let tether_pid = || {
        processes_of_run(&id)
            .into_iter()
            .find(|(_, node)| node == "tether")
            .map(|(pid, _)| pid)
    };
    assert!(eventually(Duration::from_secs(20), || processes_of_run(
        &id
    )
    .len()
        == 7));
    std::thread::sleep(Duration::from_secs(1));
    let stalled = tether_pid().unwrap();
    // SAFETY: plain kill(2).
    assert_eq!(unsafe { libc::kill(stalled as i32, libc::SIGSTOP) }, 0);
    let stopped_at = Instant::now();
    assert!(
        eventually(Duration::from_secs(4), || tether_pid()
            .is_some_and(|p| p != stalled)),
        "the stalled tether was not replaced"
    );
    let replaced_after = stopped_at.elapsed();
    // Liveness 1 s, heartbeats every 250 ms, supervision every 50 ms, restart backoff 50 ms.
    assert!(
        replaced_after >= Duration::from_millis(900),
        "replaced too early: {replaced_after:?}"
    );
    assert!(
        replaced_after < Duration::from_millis(2500),
        "replaced too late: {replaced_after:?}"
    );
    let out = wait_with_limit(child, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = Recording::read(&record);
    let hung: Vec<GraphEvent> = rec
        .on("graph/events")
        .iter()
        .map(|m| GraphEvent::from_bytes(&m.data).unwrap())
        .filter(|e| e.kind == GraphEvent::KIND_HUNG_KILLED)
        .collect();
    assert_eq!(hung.len(), 1);
    assert_eq!(hung[0].pid, stalled);
    assert_eq!(decode_node_id(&hung[0].node_id), "tether");
    assert!(processes_of_run(&id).is_empty());
}
