//! Recordings: replay reproduces the messages bit for bit, and a recorder killed mid-run
//! leaves a file readable up to its last complete chunk.

use std::time::Duration;

use react_e2e::*;

#[test]
fn replay_republishes_a_recording_bit_for_bit() {
    let source = TestGraph::pipe("replay-src", "lockstep");
    let out = wait_with_limit(source.spawn(&[]), Duration::from_secs(60));
    let (dir, original) = (&source.dir, &source.record);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Record a fresh namespace while the recording is replayed into it.
    let target = run_id("replay-dst");
    let copy = dir.path().join("copy.mcap");
    let recorder = spawn_react(&[
        "record",
        "--namespace",
        &target,
        "-o",
        copy.to_str().unwrap(),
    ]);
    std::thread::sleep(Duration::from_millis(500));
    let replay = run_react(&[
        "replay",
        original.to_str().unwrap(),
        "--namespace",
        &target,
        "--topic",
        "rov/state",
        "--topic",
        "mission/waypoints",
        "--topic",
        "map/sdf",
        // A quarter of the recorded pace: the lockstep original ran at ~8 k states/s, and
        // the recorder on the other side must not fall a queue behind on a loaded machine.
        "--rate",
        "0.25",
        "--linger-ms",
        "500",
    ]);
    assert!(
        replay.status.success(),
        "{}",
        String::from_utf8_lossy(&replay.stderr)
    );
    // SAFETY: plain kill(2) of our own child.
    unsafe { libc::kill(recorder.id() as i32, libc::SIGTERM) };
    let out = wait_with_limit(recorder, Duration::from_secs(10));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let (a, b) = (Recording::read(original), Recording::read(&copy));
    for topic in ["rov/state", "mission/waypoints", "map/sdf"] {
        let left: Vec<&Vec<u8>> = a.on(topic).iter().map(|m| &m.data).collect();
        let right: Vec<&Vec<u8>> = b.on(topic).iter().map(|m| &m.data).collect();
        assert!(!left.is_empty());
        assert_eq!(left.len(), right.len(), "{topic}: message count");
        assert!(left == right, "{topic}: bytes differ after replay");
    }
    assert_eq!(
        b.count("tether/path"),
        0,
        "only the chosen topics are replayed"
    );
    assert!(leftover_files(&target).is_empty());
}

#[test]
fn a_recorder_killed_mid_run_leaves_a_file_readable_up_to_its_last_chunk() {
    let run = TestGraph::pipe("rec-killed", "realtime");
    let react = run.spawn(&[]);
    run.wait_until_up();
    // 30 states sent, however long the start-up took on a loaded machine, and then long
    // enough for a chunk to close after the first 15 of them (a chunk closes every second).
    run.wait_until_sim_tick(30, Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(1500));
    send_signal(run.pid_of("recorder").unwrap(), libc::SIGKILL);
    // The recorder is required: losing it stops the graph with an error.
    let out = wait_with_limit(react, Duration::from_secs(30));
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("required node 'recorder' failed"));

    let inspect = run_react(&["inspect", run.record.to_str().unwrap(), "--json"]);
    assert!(
        inspect.status.success(),
        "{}",
        String::from_utf8_lossy(&inspect.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&inspect.stdout).unwrap();
    assert_eq!(summary["truncated"], true);
    let states = summary["topics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["topic"] == "rov/state")
        .unwrap()["messages"]
        .as_u64()
        .unwrap();
    // At 20 Hz, at least the first second's chunk is complete.
    assert!(states >= 15, "only {states} states recovered");
    assert!(processes_of_run(&run.id).is_empty());
}
