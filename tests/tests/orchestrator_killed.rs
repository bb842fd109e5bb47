//! `react` killed with SIGKILL: its children follow within a second, the recording is
//! readable, and the next run starts clean. `react clean` removes what a dead process left
//! even without a run marker.

use std::time::{Duration, Instant};

use react_e2e::*;

#[test]
fn children_exit_within_a_second_of_react_being_killed_and_the_next_run_cleans_up() {
    let run = TestGraph::pipe("killed", "realtime");
    let mut child = run.spawn(&[]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(2));
    child.kill().expect("SIGKILL react");
    child.wait().unwrap();
    let killed = Instant::now();
    assert!(
        eventually(Duration::from_secs(1), || processes_of_run(&run.id)
            .is_empty()),
        "still running 1 s after react died: {:?}",
        processes_of_run(&run.id)
    );
    eprintln!("children gone {:?} after react", killed.elapsed());

    // The recorder closed its file on the way out: it reads as a whole recording.
    let rec = Recording::read(&run.record);
    assert!(rec.count("rov/state") > 10);

    // react's own node files outlive it; the next run starts, removes them and runs. (A
    // `react clean` of a test running beside this one may have been there first.)
    let next = TestGraph::pipe("after-killed", "lockstep");
    let out = wait_with_limit(next.spawn(&["--duration", "2"]), Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        leftover_files(&run.id).is_empty(),
        "{:?}",
        leftover_files(&run.id)
    );
    assert!(leftover_files(&next.id).is_empty());
    assert!(Recording::read(&next.record).count("rov/state") > 10);
}

#[test]
fn react_clean_removes_the_files_of_a_dead_process_of_a_run_without_a_marker() {
    // A service started by hand in its own namespace, then killed: no react, no marker.
    let id = run_id("unmarked");
    let mut tether = std::process::Command::new(bin_dir().join("react-tether"))
        .env(shared_types::namespace::NAMESPACE_ENV, &id)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start react-tether");
    assert!(
        eventually(Duration::from_secs(10), || !leftover_files(&id).is_empty()),
        "the tether service made no files"
    );
    // Alive, its files are not touched.
    assert!(run_react(&["clean", "--quiet", "0"]).status.success());
    assert!(
        !leftover_files(&id).is_empty(),
        "a live node's files were removed"
    );
    tether.kill().unwrap();
    tether.wait().unwrap();
    // Dead but recent: left alone too, as a process just starting would be.
    assert!(run_react(&["clean", "--quiet", "3600"]).status.success());
    assert!(!leftover_files(&id).is_empty());
    let out = run_react(&["clean", "--quiet", "0"]);
    assert!(out.status.success());
    assert!(leftover_files(&id).is_empty(), "{:?}", leftover_files(&id));
}

#[test]
fn sigint_and_sigterm_stop_the_graph_cleanly() {
    for (name, signal) in [("sigint", libc::SIGINT), ("sigterm", libc::SIGTERM)] {
        let run = TestGraph::pipe(name, "realtime");
        let child = run.spawn(&[]);
        run.wait_until_up();
        // Stopped in mid-mission: 20 ticks in, a second of realtime.
        run.wait_until_sim_tick(20, Duration::from_secs(60));
        send_signal(child.id(), signal);
        let out = wait_with_limit(child, Duration::from_secs(15));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{name}: {stderr}");
        assert!(stderr.contains("ended: Signal"), "{name}: {stderr}");
        assert!(processes_of_run(&run.id).is_empty());
        assert!(
            leftover_files(&run.id).is_empty(),
            "{name}: {:?}",
            leftover_files(&run.id)
        );
        let rec = Recording::read(&run.record);
        assert!(rec.count("rov/state") > 10, "{name}");
        assert_eq!(rec.count("graph/command"), 2, "{name}: start and stop");
    }
}
