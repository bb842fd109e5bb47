//! Supervision: a service killed with SIGKILL is restarted and its topic flows again; a
//! stalled one is killed at its liveness deadline and replaced.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use react_e2e::*;
use shared_types::{GraphEvent, TetherPath, decode_node_id};

fn tether_events(rec: &Recording) -> Vec<GraphEvent> {
    rec.decode::<GraphEvent>("graph/events")
        .into_iter()
        .filter(|e| decode_node_id(&e.node_id) == "tether")
        .collect()
}

#[test]
fn a_killed_service_is_restarted_and_its_topic_flows_again() {
    let run = TestGraph::pipe("restart", "realtime");
    let child = run.spawn(&["--duration", "6"]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(2));
    let first = run.pid_of("tether").unwrap();
    let killed_at = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    send_signal(first, libc::SIGKILL);
    let started = Instant::now();
    assert!(
        eventually(Duration::from_secs(5), || run
            .pid_of("tether")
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
    let rec = Recording::read(&run.record);
    let events = tether_events(&rec);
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
        .map(|m| shared_types::PlainBytes::from_bytes(&m.data).unwrap())
        .collect();
    assert!(
        after.len() > 20,
        "only {} tether paths after the restart",
        after.len()
    );
    // The new process numbers its messages from 1 again.
    assert!(after.iter().any(|p| p.stamp.seq < 50));
    assert!(processes_of_run(&run.id).is_empty());
    assert!(
        leftover_files(&run.id).is_empty(),
        "{:?}",
        leftover_files(&run.id)
    );
}

#[test]
fn a_stalled_service_is_killed_at_its_liveness_deadline_and_replaced() {
    let run = TestGraph::pipe("stall", "realtime");
    let child = run.spawn(&["--duration", "6"]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(1));
    let stalled = run.pid_of("tether").unwrap();
    send_signal(stalled, libc::SIGSTOP);
    let stopped_at = Instant::now();
    assert!(
        eventually(Duration::from_secs(4), || run
            .pid_of("tether")
            .is_some_and(|p| p != stalled)),
        "the stalled tether was not replaced"
    );
    let replaced_after = stopped_at.elapsed();
    // Liveness 1 s, heartbeats every 250 ms, supervision every 50 ms, restart backoff 50 ms.
    // The deadline runs from the last heartbeat, which may have come up to 250 ms before the
    // SIGSTOP: the replacement can come 750 ms after it.
    assert!(
        replaced_after >= Duration::from_millis(700),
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
    let rec = Recording::read(&run.record);
    let hung: Vec<GraphEvent> = tether_events(&rec)
        .into_iter()
        .filter(|e| e.kind == GraphEvent::KIND_HUNG_KILLED)
        .collect();
    assert_eq!(hung.len(), 1);
    assert_eq!(hung[0].pid, stalled);
    assert!(processes_of_run(&run.id).is_empty());
}
