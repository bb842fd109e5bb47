//! The split pipe mission over a tether-like link: the vehicle's and the topside's `react`
//! in two Linux network namespaces, joined by a link with 20 ms of one-way delay, 1 % loss
//! and a 20 Mbit/s cap (`react_e2e::link`). On the wall clock, as a vehicle flies: in
//! lockstep every tick would wait a round trip. These tests need root, as CI has; without
//! it they say so and pass.

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::Duration;

use react_e2e::link::{Counts, Impairment, Link};
use react_e2e::*;
use shared_types::{GraphEvent, PlainBytes};

const PORT: &str = "17447";

/// The link for test `tag`, or `None` (and why) where namespaces cannot be made.
fn link(tag: &str) -> Option<Link> {
    // Unique to this run of this test, and within the 15 bytes of a namespace's name.
    let tag = format!("rx{}{tag}", std::process::id() % 10_000);
    match Link::make(&tag, Impairment::TETHER) {
        Ok(link) => Some(link),
        Err(why) => {
            eprintln!("skipped: cannot make two network namespaces here: {why}");
            None
        }
    }
}

/// The two-host example on the wall clock, its vehicle listening on the link.
fn graph(dir: &TempDir, link: &Link) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo_root().join("examples/two-hosts/graph.toml")).unwrap();
    // TCP for what must arrive, UDP beside it for the streams.
    let address = link.vehicle_address;
    let endpoints = format!(r#""tcp/{address}:{PORT}", "udp/{address}:{PORT}""#);
    let text = text
        .replace(r#""tcp/127.0.0.1:17447""#, &endpoints)
        .replace(r#"clock = "lockstep""#, r#"clock = "realtime""#);
    assert!(text.matches(&endpoints).count() == 2 && text.contains("realtime"));
    dir.write("graph.toml", &text)
}

/// `react run GRAPH --host HOST --run-id ID` inside `namespace`, with `extra` arguments.
fn start(namespace: &str, graph: &Path, host: &str, id: &str, extra: &[&str]) -> Child {
    Link::command_in(namespace, &react())
        .args([
            "run",
            graph.to_str().unwrap(),
            "--host",
            host,
            "--run-id",
            id,
            "--json",
        ])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start react in a namespace")
}

/// One mission over a link at a time: the link's figures are the link's, not the load of
/// three missions sharing two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// What one flight over the link leaves: the topside's recording, its profile, and the
/// link's counts of what crossed each way.
type Flown = (Recording, serde_json::Value, [Counts; 2]);

/// The split mission over the link, with `during` run while it flies.
fn fly(tag: &str, during: impl FnOnce(&Link, &str)) -> Option<Flown> {
    let _alone = one_at_a_time();
    let link = link(tag)?;
    let dir = TempDir::new(&format!("tether-link-{tag}"));
    let graph = graph(&dir, &link);
    let id = run_id(&format!("tl-{tag}"));
    let recording = dir.path().join("topside.mcap");
    let vehicle = start(&link.vehicle, &graph, "vehicle", &id, &[]);
    let record = ["--record", recording.to_str().unwrap()];
    let topside = start(&link.topside, &graph, "topside", &id, &record);
    during(&link, &id);
    let limit = Duration::from_secs(300);
    let topside = succeeded_json(&wait_with_limit(topside, limit), "topside");
    let vehicle = succeeded_json(&wait_with_limit(vehicle, limit), "vehicle");
    assert_eq!(topside["outcome"], "MissionDone", "{topside}");
    assert_eq!(vehicle["outcome"], "MissionDone", "{vehicle}");
    let profile = succeeded_json(
        &run_react(&["profile", recording.to_str().unwrap(), "--json"]),
        "profile",
    );
    Some((Recording::read(&recording), profile, link.counts()))
}

/// The events of `node` of kind `kind`, in the order recorded.
fn events_of(recording: &Recording, node: &str, kind: u32) -> Vec<GraphEvent> {
    recording
        .decode::<GraphEvent>("graph/events")
        .into_iter()
        .filter(|e| shared_types::decode_node_id(&e.node_id) == node && e.kind == kind)
        .collect()
}

fn seconds(event: &GraphEvent) -> f64 {
    event.stamp.mission_time_ns as f64 * 1e-9
}

/// Well into the mission (about 70 s long), after its start-up.
const INTO_THE_MISSION: Duration = Duration::from_secs(25);

/// An obstacle point for the topside's map, well away from the mission: the map grows and
/// is sent again to the vehicle, whose controller keeps it for its way home.
fn grow_the_map(id: &str) {
    let namespace = shared_types::Namespace::new(&format!("{id}-topside")).unwrap();
    let bus = shared_types::Bus::open("test-points", &namespace).unwrap();
    let points = bus.publisher(&shared_types::topics::MAP_POINTS).unwrap();
    points
        .send_with(|m: &mut shared_types::ObstaclePoints| {
            m.stamp.seq = 1;
            m.count = 1;
            m.points[0] = [2.0, 0.0, 1.5];
        })
        .unwrap();
    // A sample lives in its publisher's memory: kept until the mapping has read it.
    std::thread::sleep(Duration::from_secs(2));
}

#[test]
fn the_split_mission_completes_over_a_tether_like_link() {
    let during = |_: &Link, id: &str| {
        std::thread::sleep(INTO_THE_MISSION);
        grow_the_map(id);
    };
    let Some((recording, profile, traffic)) = fly("ok", during) else {
        return;
    };
    // One TCP link, made once and kept, for what must arrive; the streams beside it on UDP.
    // (A transport that refuses a second link has the topside dial TCP again every 4 s,
    // each refusal stalling the streams for a round trip, and sends everything over UDP.)
    let [from_vehicle, from_topside] = traffic;
    println!("packets from the vehicle: {from_vehicle:?}; from the topside: {from_topside:?}");
    assert!(
        from_topside.tcp_opens <= 3,
        "the topside dialled TCP {} times",
        from_topside.tcp_opens
    );
    assert_eq!(from_vehicle.tcp_opens, 0, "the vehicle dialled TCP");
    assert!(
        from_vehicle.udp > recording.count("rov/state") as u64,
        "the vehicle's streams did not cross over UDP: {from_vehicle:?}"
    );
    let maps = recording.on("map/sdf");
    assert_eq!(maps.len(), 2, "the map was not sent again");
    // The network hop: each state from its send on the vehicle to the topside's recorder.
    let crossings = profile["crossings"].as_array().expect("crossings");
    let state = crossings
        .iter()
        .find(|c| c["name"] == "rov/state: sent on vehicle, recorded here")
        .unwrap_or_else(|| panic!("no crossing of rov/state: {crossings:?}"));
    let (p50, p99) = (
        state["p50"].as_f64().unwrap(),
        state["p99"].as_f64().unwrap(),
    );
    println!("rov/state across the link: p50 {p50:.0} µs, p99 {p99:.0} µs");
    assert!(p50 > 20_000.0 && p50 < 25_000.0, "{state}");
    // A state lost on UDP is not sent again, so none waits for a retransmission, as one over
    // TCP would (200 ms or more). Measured alone on two cores the p99 is 21.9-22.9 ms, within
    // the 25 ms target; a run under CI's load measured 30.6 ms, so the bound leaves room.
    assert!(p99 < 45_000.0, "{state}");
    // Every hop of the chain is a real duration, the ones that cross about 20 ms or more.
    for hop in profile["hops"].as_array().unwrap() {
        assert!(hop["p50"].as_f64().unwrap() > 0.0, "{hop}");
    }
    assert!(recording.count("rov/state") > 1000);
    let (p50, p99) = state_latency_while_the_map_crosses(&recording, maps[1].log_time);
    println!("rov/state while the map crosses: p50 {p50:.0} µs, p99 {p99:.0} µs");
    // The map crosses the other way: the states' p50 stays at the link's delay.
    assert!(
        p50 > 20_000.0 && p50 < 23_000.0,
        "p50 {p50:.0} µs while the map crosses"
    );
    // Measured 21.5-22.9 ms alone; the bound leaves room for a loaded machine, as above.
    assert!(p99 < 80_000.0, "p99 {p99:.0} µs while the map crosses");
}

/// From the send of each `rov/state` on the vehicle to its record on the topside, for the
/// states recorded in the 2 s after the topside published the grown map (its crossing
/// takes a fraction of that at 20 Mbit/s): p50 and p99 in µs. Both namespaces share this
/// machine's monotonic clock, which the recorder's wall-clock log times are converted to.
fn state_latency_while_the_map_crosses(recording: &Recording, map_sent: u64) -> (f64, f64) {
    let wall_minus_monotonic: i64 = recording
        .metadata
        .values()
        .find_map(|fields| fields.get("wall_minus_monotonic_ns"))
        .expect("the run's metadata has the wall clock's offset")
        .parse()
        .unwrap();
    let mut latencies: Vec<f64> = recording
        .on("rov/state")
        .iter()
        .filter(|m| m.log_time >= map_sent && m.log_time < map_sent + 2_000_000_000)
        .map(|m| {
            let stamp = shared_types::Stamp::from_bytes(&m.data[..32]).unwrap();
            let recorded = m.log_time as i64 - wall_minus_monotonic;
            (recorded - stamp.send_time_ns as i64) as f64 * 1e-3
        })
        .collect();
    assert!(latencies.len() >= 30, "{} states", latencies.len());
    latencies.sort_by(f64::total_cmp);
    let at = |q: f64| latencies[((latencies.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99))
}

/// The link cut for 5 s, as a severed cable is, packets vanishing: the vehicle holds station
/// half a second in, follows the planner again once the link is back, and the mission
/// completes.
#[test]
fn a_link_cut_for_five_seconds_holds_station_until_it_returns() {
    let cut = |link: &Link, _: &str| {
        std::thread::sleep(INTO_THE_MISSION);
        link.set_cut(true);
        std::thread::sleep(Duration::from_secs(5));
        link.set_cut(false);
    };
    let Some((recording, _, _)) = fly("cut", cut) else {
        return;
    };
    let holds = events_of(&recording, "control", GraphEvent::KIND_FAILSAFE_HOLD);
    let resumed = events_of(&recording, "control", GraphEvent::KIND_FAILSAFE_RESUMED);
    let times = |events: &[GraphEvent]| events.iter().map(seconds).collect::<Vec<_>>();
    let (held, back) = (times(&holds), times(&resumed));
    // Every hold ends: once the link is back, a loaded machine may see another gap of half a
    // second while the link catches up.
    assert!(
        !held.is_empty() && held.len() == back.len(),
        "held at {held:?} s, resumed at {back:?} s"
    );
    // Held from half a second into the cut to its end; the way back is a reconnection.
    let on_own = back[0] - held[0];
    assert!(
        on_own > 4.0 && on_own < 15.0,
        "held at {held:?} s, resumed at {back:?} s"
    );
    assert!(events_of(&recording, "control", GraphEvent::KIND_FAILSAFE_HOME).is_empty());
}

/// The link cut for good: the vehicle holds station, goes home along the last tether the
/// topside sent once the second deadline (30 s) passes, and unwinds it, though its
/// controller was killed and restarted in between. Nothing reaches the topside, so the
/// vehicle's own bus is recorded.
#[test]
fn a_link_cut_for_good_sends_the_vehicle_home_along_its_tether() {
    let _alone = one_at_a_time();
    let Some(link) = link("home") else {
        return;
    };
    let dir = TempDir::new("tether-link-home");
    let graph = graph(&dir, &link);
    let id = run_id("tl-home");
    let vehicle = start(&link.vehicle, &graph, "vehicle", &id, &[]);
    let topside = start(&link.topside, &graph, "topside", &id, &["--no-record"]);
    let onboard = dir.path().join("vehicle.mcap");
    let recorder = std::process::Command::new(react())
        .args(["record", "--namespace", &format!("{id}-vehicle"), "-o"])
        .arg(&onboard)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(INTO_THE_MISSION);
    link.set_cut(true);
    // The controller crashes while it holds station: restarted by the vehicle's react, it
    // must carry on from its checkpoint, with no topside to send it a tether again.
    std::thread::sleep(Duration::from_secs(5));
    let control = processes_of_run(&format!("{id}-vehicle"))
        .into_iter()
        .find(|(_, node)| node == "control")
        .expect("the vehicle runs control")
        .0;
    send_signal(control, libc::SIGKILL);
    // 30 s to the second deadline, then the way home at cruise speed.
    std::thread::sleep(Duration::from_secs(50));
    for child in [&recorder, &vehicle, &topside] {
        send_signal(child.id(), libc::SIGINT);
    }
    let limit = Duration::from_secs(60);
    let recorded = wait_with_limit(recorder, limit);
    assert!(
        recorded.status.success(),
        "{}",
        String::from_utf8_lossy(&recorded.stderr)
    );
    let _ = wait_with_limit(vehicle, limit);
    let _ = wait_with_limit(topside, limit);

    let recording = Recording::read(&onboard);
    let hold = events_of(&recording, "control", GraphEvent::KIND_FAILSAFE_HOLD);
    let home = events_of(&recording, "control", GraphEvent::KIND_FAILSAFE_HOME);
    assert_eq!((hold.len(), home.len()), (1, 1), "hold, then home");
    assert!(
        events_of(&recording, "control", GraphEvent::KIND_RESTARTING).len() == 1,
        "the controller was not restarted"
    );
    let waited = seconds(&home[0]) - seconds(&hold[0]);
    assert!(
        (waited - 29.5).abs() < 0.2,
        "home {waited} s after the hold"
    );
    let states = recording.decode::<shared_types::RovState>("rov/state");
    let last = states.last().expect("states recorded");
    let anchor = [0.0, -2.5, 1.5];
    let off: f64 = (0..3)
        .map(|i| (last.position[i] - anchor[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        off < 0.3,
        "the vehicle ended {off} m from the anchor: {:?}",
        last.position
    );
    // The way home unwound the tether: the tether when the link was cut, closed by the
    // vehicle's track home, winds no way round the pipe (its axis is x at y = 0, z = 1.5).
    let angle = |p: [f64; 3]| (p[2] - 1.5).atan2(p[1]);
    let swept = |points: &[[f64; 3]]| -> f64 {
        points
            .windows(2)
            .map(|w| {
                let d = angle(w[1]) - angle(w[0]);
                (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            })
            .sum()
    };
    let tether = recording
        .decode::<shared_types::TetherPath>("tether/path")
        .pop()
        .expect("the topside's tether reached the vehicle");
    let tether: Vec<[f64; 3]> = tether.nodes[..tether.node_count as usize]
        .iter()
        .map(|p| p.map(f64::from))
        .collect();
    let home_from = home[0].stamp.mission_time_ns;
    let track: Vec<[f64; 3]> = states
        .iter()
        .filter(|s| s.stamp.mission_time_ns >= home_from)
        .map(|s| s.position)
        .collect();
    let collided = states
        .iter()
        .filter(|s| s.stamp.mission_time_ns >= home_from)
        .any(|s| s.flags & shared_types::RovState::FLAG_COLLISION != 0);
    assert!(!collided, "the vehicle hit the structure on its way home");
    let wrapped = swept(&tether);
    let mut closed = tether.clone();
    closed.extend(&track);
    let left = swept(&closed);
    assert!(
        wrapped.abs() > 1.0,
        "the tether was hardly wrapped: {wrapped} rad"
    );
    assert!(
        left.abs() < 0.3,
        "wrapped {wrapped} rad, {left} rad left after the way home"
    );
}
