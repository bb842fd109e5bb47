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

/// The vehicle's `react` of run `id`, with `extra` arguments.
fn start_vehicle(graph: &str, id: &str, extra: &[&str]) -> std::process::Child {
    let mut args = vec!["run", graph, "--host", "vehicle", "--run-id", id, "--json"];
    args.extend_from_slice(extra);
    spawn_react(&args)
}

/// The topside's `react` of run `id`, recording to `recording`.
fn start_topside(graph: &str, id: &str, recording: &std::path::Path) -> std::process::Child {
    spawn_react(&[
        "run",
        graph,
        "--host",
        "topside",
        "--run-id",
        id,
        "--record",
        recording.to_str().unwrap(),
        "--json",
    ])
}

/// Waits for a host's `react` and returns its report; it must have succeeded.
fn finished(child: std::process::Child, who: &str) -> serde_json::Value {
    succeeded_json(&wait_with_limit(child, Duration::from_secs(300)), who)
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
            &run_id("2h-one"),
            "--record",
            single.to_str().unwrap(),
            "--json",
        ]),
        limit,
    );
    assert_eq!(
        succeeded_json(&one, "single host")["outcome"],
        "MissionDone"
    );

    let id = run_id("2h-split");
    let topside_recording = dir.path().join("topside.mcap");
    let vehicle = start_vehicle(graph, &id, &[]);
    let topside = finished(start_topside(graph, &id, &topside_recording), "topside");
    let vehicle = finished(vehicle, "vehicle");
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
    let inspected = succeeded_json(&inspect, "inspect");
    let topics = inspected["topics"].as_array().expect("topics");
    for topic in topics {
        assert_eq!(topic["dropped"], 0, "{topic}");
    }
}

/// A client in another language, with no project code: `examples/two-hosts/watch_state.py`
/// (eclipse-zenoh from PyPI, which `.ci/run` installs) asks the vehicle's bridge for the
/// layout of `rov/state`, decodes the states with it alone, and reads what the topside
/// records.
#[test]
fn a_python_zenoh_client_decodes_the_vehicles_state_from_its_layout_alone() {
    use std::io::BufRead;
    use std::process::{Command, Stdio};

    let dir = TempDir::new("two-hosts-python");
    let graph = example_graph(&dir);
    let port = std::fs::read_to_string(&graph)
        .unwrap()
        .split("tcp/127.0.0.1:")
        .nth(1)
        .and_then(|rest| rest.split('"').next())
        .unwrap()
        .to_string();
    let graph = graph.to_str().unwrap();
    let id = run_id("2h-py");
    let vehicle = start_vehicle(graph, &id, &[]);

    let mut client = Command::new("python3")
        .arg(repo_root().join("examples/two-hosts/watch_state.py"))
        .args(["--connect", &format!("tcp/127.0.0.1:{port}"), "--run", &id])
        .args(["--count", "100"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 is needed for this test");
    let stderr = std::io::BufReader::new(client.stderr.take().unwrap());
    let (mut said, mut subscribed) = (Vec::new(), false);
    for line in stderr.lines() {
        let line = line.unwrap();
        if line == "subscribed" {
            subscribed = true;
            break;
        }
        said.push(line);
    }
    assert!(
        subscribed,
        "the client ended before subscribing: {said:?} (eclipse-zenoh is installed by .ci/run)"
    );

    let recording = dir.path().join("topside.mcap");
    finished(start_topside(graph, &id, &recording), "topside");
    finished(vehicle, "vehicle");
    let out = wait_with_limit(client, Duration::from_secs(60));
    assert!(out.status.success(), "the client failed: {:?}", out.status);

    // Every copy of each state: a state the sim sent again (a late wrench) is a second copy
    // with its own send time, and the client may have seen either.
    let mut recorded: std::collections::BTreeMap<u64, Vec<shared_types::RovState>> =
        Default::default();
    for state in Recording::read(&recording).decode::<shared_types::RovState>("rov/state") {
        recorded.entry(state.stamp.seq).or_default().push(state);
    }
    let decoded: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(decoded.len(), 100);
    for state in &decoded {
        let seq = state["stamp"]["seq"].as_u64().unwrap();
        let copies = recorded
            .get(&seq)
            .unwrap_or_else(|| panic!("the client saw tick {seq}, the recording did not"));
        let position: Vec<f64> = state["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let send_time = state["stamp"]["send_time_ns"].as_u64().unwrap();
        let truth = copies
            .iter()
            .find(|c| c.stamp.send_time_ns == send_time)
            .unwrap_or_else(|| panic!("tick {seq}: no recorded copy sent at {send_time} ns"));
        assert_eq!(position, truth.position, "tick {seq}");
        assert_eq!(state["yaw"].as_f64().unwrap(), truth.yaw, "tick {seq}");
    }
}

/// Two hosts on one machine share a clock, so the vehicle's is set 1 s ahead (a test-only
/// option): the topside's bridge measures the offset from its pings within 0.5 ms, and
/// `react profile` takes it out of the hops that cross, so they stay what they are.
#[test]
fn a_clock_offset_between_the_hosts_is_measured_and_taken_out_of_the_profile() {
    let dir = TempDir::new("two-hosts-clock");
    let graph = example_graph(&dir);
    let graph = graph.to_str().unwrap();
    let id = run_id("2h-clock");
    let offset_ns: i64 = 1_000_000_000;
    let recording = dir.path().join("topside.mcap");
    let offset = offset_ns.to_string();
    let vehicle = start_vehicle(graph, &id, &["--test-clock-offset-ns", &offset]);
    finished(start_topside(graph, &id, &recording), "topside");
    finished(vehicle, "vehicle");

    let clocks = Recording::read(&recording).decode::<shared_types::ClockOffset>("graph/clock");
    let last = clocks
        .last()
        .expect("the topside's bridge measured the vehicle's clock");
    let error_ns = (last.offset_ns - offset_ns).abs();
    assert!(
        error_ns <= 500_000,
        "offset {} ns, set {offset_ns} ns (round trip {} ns)",
        last.offset_ns,
        last.rtt_ns
    );
    assert_eq!(shared_types::decode_node_id(&last.peer), "vehicle");
    assert!(last.imported_topics().contains(&"rov/state".to_string()));

    let profile = succeeded_json(
        &run_react(&["profile", recording.to_str().unwrap(), "--json"]),
        "profile",
    );
    assert_eq!(profile["clock"]["peer"], "vehicle", "{profile}");
    for hop in profile["hops"].as_array().unwrap() {
        let p50 = hop["p50"].as_f64().unwrap();
        // Without the correction the hops that cross would be about ±1 s; with it they are
        // right within the offset's error (0.5 ms).
        assert!(p50 > -500.0 && p50 < 100_000.0, "{hop}");
    }
}

/// A host whose build lays a message out differently is refused: a peer (Python, with
/// Zenoh alone) sends `planner/reference` under another layout's digest to a bridge that
/// imports it, and the bridge stops with one line naming the topic.
#[test]
fn a_message_of_another_layout_is_refused_with_one_line_naming_the_topic() {
    use std::process::{Command, Stdio};

    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let id = run_id("2h-layout");
    let bridge = Command::new(bin_dir().join("react-bridge"))
        .args([
            "--run-id",
            &id,
            "--import",
            "planner/reference",
            "--listen",
            &endpoint,
        ])
        .env(shared_types::namespace::NAMESPACE_ENV, &id)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // An envelope like the bridge's own, but for a layout digest no build has.
    let sender = format!(
        r#"
import json, struct, time, zenoh
config = zenoh.Config()
config.insert_json5("mode", '"peer"')
config.insert_json5("connect/endpoints", json.dumps(["{endpoint}"]))
config.insert_json5("listen/endpoints", "[]")
config.insert_json5("scouting/multicast/enabled", "false")
with zenoh.open(config) as session:
    envelope = b"RXB1" + struct.pack("<IQQQI4x", 0, 1, 1, 1, 64) + bytes(16)
    for seq in range(100):
        session.put("react/{id}/planner/reference", bytes(64), attachment=envelope)
        time.sleep(0.1)
"#
    );
    let mut peer = Command::new("python3")
        .args(["-c", &sender])
        .stdout(Stdio::null())
        .spawn()
        .expect("python3 is needed for this test");
    let out = wait_with_limit(bridge, Duration::from_secs(30));
    let _ = peer.kill();
    let _ = peer.wait();
    let _ = shared_types::Namespace::new(&id).unwrap().sweep_files();
    assert!(!out.status.success(), "the bridge took a foreign layout");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr
        .lines()
        .find(|l| l.contains("react-bridge: error"))
        .unwrap_or_else(|| panic!("no error line: {stderr}"));
    assert!(
        line.contains("topic 'planner/reference'") && line.contains("layout differs"),
        "{line}"
    );
}

/// The example graph on the wall clock, as a vehicle flies: in lockstep the world stops
/// while the link is down, so there is nothing for the failsafe to do.
fn realtime_graph(dir: &TempDir) -> std::path::PathBuf {
    let graph = example_graph(dir);
    let text = std::fs::read_to_string(&graph).unwrap();
    assert!(text.contains(r#"clock = "lockstep""#));
    dir.write(
        "graph.toml",
        &text.replace(r#"clock = "lockstep""#, r#"clock = "realtime""#),
    )
}

/// The events of `node` of kind `kind`, in the order recorded.
fn events_of(recording: &Recording, node: &str, kind: u32) -> Vec<shared_types::GraphEvent> {
    recording
        .decode::<shared_types::GraphEvent>("graph/events")
        .into_iter()
        .filter(|e| shared_types::decode_node_id(&e.node_id) == node && e.kind == kind)
        .collect()
}

/// The vehicle's bridge killed mid-mission: the link is gone, so the controller holds
/// station once the reference is 500 ms old; the vehicle's `react` restarts the bridge,
/// references come again, and the mission completes. The topside's recording holds every
/// step, including those from while the link was down.
#[test]
fn the_vehicle_holds_station_while_its_killed_bridge_is_restarted() {
    use shared_types::GraphEvent;

    let dir = TempDir::new("two-hosts-bridge-killed");
    let graph = realtime_graph(&dir);
    let graph = graph.to_str().unwrap();
    let id = run_id("2h-kill");
    let recording = dir.path().join("topside.mcap");
    let vehicle = start_vehicle(graph, &id, &[]);
    let topside = start_topside(graph, &id, &recording);
    let namespace = format!("{id}-vehicle");
    let bridge = || {
        processes_of_run(&namespace)
            .into_iter()
            .find(|(_, node)| node == "bridge")
            .map(|(pid, _)| pid)
    };
    // Well into the mission (about 70 s long), after its start-up.
    std::thread::sleep(Duration::from_secs(25));
    send_signal(bridge().expect("the vehicle's bridge runs"), libc::SIGKILL);
    let topside = finished(topside, "topside");
    let vehicle = finished(vehicle, "vehicle");
    assert_eq!(topside["outcome"], "MissionDone");
    assert_eq!(vehicle["outcome"], "MissionDone");
    assert_eq!(vehicle["restarts"]["bridge"], 1, "{vehicle}");

    let recorded = Recording::read(&recording);
    let exited = events_of(&recorded, "bridge", GraphEvent::KIND_EXITED);
    let [exited] = exited.as_slice() else {
        panic!("{} exits of a bridge recorded", exited.len());
    };
    assert_eq!(exited.exit_status, -libc::SIGKILL);
    let holds = events_of(&recorded, "control", GraphEvent::KIND_FAILSAFE_HOLD);
    let resumed = events_of(&recorded, "control", GraphEvent::KIND_FAILSAFE_RESUMED);
    assert_eq!((holds.len(), resumed.len()), (1, 1), "hold and resume once");
    let secs = |e: &GraphEvent| e.stamp.mission_time_ns as f64 * 1e-9;
    let (killed, held, back) = (secs(exited), secs(&holds[0]), secs(&resumed[0]));
    // The deadline is 500 ms after the last reference, which came before the kill; the
    // state that sees it comes within a tick (50 ms).
    assert!(
        held > killed && held <= killed + 0.55,
        "killed at {killed} s, held at {held} s"
    );
    assert!(back > held, "resumed at {back} s, held at {held} s");
    assert!(
        events_of(&recorded, "control", GraphEvent::KIND_FAILSAFE_HOME).is_empty(),
        "a restart is shorter than the second deadline"
    );
    // Each event once: the restarted bridge's history is not recorded twice.
    let started = events_of(&recorded, "sim", GraphEvent::KIND_STARTED);
    assert_eq!(
        started.len(),
        1,
        "the sim's start recorded {} times",
        started.len()
    );
}
