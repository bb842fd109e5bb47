//! One graph across two hosts: `examples/two-hosts/graph.toml` run as two `react`
//! processes (`--host vehicle`, `--host topside`) with separate iceoryx2 namespaces, joined
//! only by their bridges over Zenoh on loopback TCP. The split mission flies exactly the
//! single-host mission, and the topside's recording holds the vehicle's topics.

use std::time::Duration;

use react_e2e::*;

/// The example graph with its Zenoh port replaced by a free one, so that tests run at once.
fn example_graph(dir: &TempDir) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo_root().join("examples/two-hosts/graph.toml")).unwrap();
    assert!(text.contains("17447"), "the example's port moved");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    dir.write("graph.toml", &text.replace("17447", &port.to_string()))
}

fn succeeded(out: &std::process::Output, who: &str) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{who}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{who}: {e}"))
}

#[test]
fn the_pipe_mission_split_across_two_hosts_flies_as_on_one() {
    let dir = TempDir::new("two-hosts");
    let graph = example_graph(&dir);
    let graph = graph.to_str().unwrap();
    let limit = Duration::from_secs(300);

    // All of it on one host: the graph's hosts are ignored without --host.
    let single = dir.path().join("single.mcap");
    let one = wait_with_limit(
        spawn_react(&[
            "run",
            graph,
            "--run-id",
            &run_id("two-one"),
            "--record",
            single.to_str().unwrap(),
            "--json",
        ]),
        limit,
    );
    assert_eq!(succeeded(&one, "single host")["outcome"], "MissionDone");

    let id = run_id("two-split");
    let topside_recording = dir.path().join("topside.mcap");
    let vehicle = spawn_react(&["run", graph, "--host", "vehicle", "--run-id", &id, "--json"]);
    let topside = spawn_react(&[
        "run",
        graph,
        "--host",
        "topside",
        "--run-id",
        &id,
        "--record",
        topside_recording.to_str().unwrap(),
        "--json",
    ]);
    let topside = succeeded(&wait_with_limit(topside, limit), "topside");
    let vehicle = succeeded(&wait_with_limit(vehicle, limit), "vehicle");
    assert_eq!(topside["outcome"], "MissionDone");
    assert_eq!(vehicle["outcome"], "MissionDone");
    // Each host had a namespace of its own: the two shared no shared memory.
    assert_eq!(topside["run_id"], format!("{id}-topside"));
    assert_eq!(vehicle["run_id"], format!("{id}-vehicle"));

    let (a, b) = (
        Recording::read(&single),
        Recording::read(&topside_recording),
    );
    let done = a.done_tick();
    assert_eq!(
        b.done_tick(),
        done,
        "the split mission ended on another tick"
    );
    let (sa, sb) = (a.states_until(done), b.states_until(done));
    assert!(sa.len() > 1000, "{} states", sa.len());
    assert_eq!(sa.len(), sb.len());
    for (k, (x, y)) in sa.iter().zip(&sb).enumerate() {
        assert!(
            x == y,
            "rov/state {} differs between one host and two",
            k + 1
        );
    }
    // The vehicle's topics are in the topside's recording, with nothing lost on the way.
    for topic in [
        "rov/state",
        "control/wrench",
        "sim/coverage",
        "graph/heartbeat",
    ] {
        assert!(
            b.count(topic) > 0,
            "{topic} missing from the topside's recording"
        );
    }
    let inspect = run_react(&["inspect", topside_recording.to_str().unwrap(), "--json"]);
    let inspected = succeeded(&inspect, "inspect");
    let topics = inspected["topics"].as_array().expect("topics");
    for topic in topics {
        assert_eq!(topic["dropped"], 0, "{topic}");
    }
}
