//! `react bench bridge`: the link between two hosts, measured on one machine. Two
//! `react-bridge` processes in namespaces of their own, joined by Zenoh over loopback TCP,
//! as a vehicle's and a topside's are:
//!
//! - one `rov/state` hop from a publisher on one bus to a subscriber on the other, through
//!   both bridges (one clock, so the hop is the receive time less the stamped send time);
//! - `sim/tether_truth` (50 kB) at 20 Hz, counted at the far end;
//! - a 16 MB map published before a third bridge joins: the time from that bridge's start to
//!   the map, whole and exact, on its bus.
//!
//! A bridge that exits, a message that never arrives or a figure that cannot be true is an
//! error, never a number.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use shared_types::bus::WakeSource;
use shared_types::namespace::{NAMESPACE_ENV, NODE_ID_ENV, SPIN_ENV};
use shared_types::stamp::monotonic_ns;
use shared_types::topics::{ROV_STATE, SIM_TETHER_TRUTH};
use shared_types::{Bus, Namespace, RovState, Stamp};

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

/// How long the link may take to come up, and a message to cross it.
const CONNECT: Duration = Duration::from_secs(20);
const ARRIVE: Duration = Duration::from_secs(5);
/// The graphs' default `spin_us`.
const GRAPH_SPIN_US: &str = "50";
/// The map: `scene:pipe` at 2 cm voxels is 4.1 M voxels, a 16 MB grid.
const MAP_VOXEL: f64 = 0.02;

fn failed(what: impl Into<String>) -> Error {
    BenchError::BridgeFailed { what: what.into() }.into()
}

/// One `react-bridge` process, stopped when dropped.
struct BridgeProcess {
    child: Child,
    namespace: Namespace,
}

impl BridgeProcess {
    fn start(namespace: &Namespace, run_id: &str, args: &[String]) -> Result<Self, Error> {
        let exe =
            std::env::current_exe().map_err(|e| failed(format!("no react executable: {e}")))?;
        let program: PathBuf = exe.with_file_name("react-bridge");
        let child = Command::new(&program)
            .args(["--run-id", run_id])
            .args(args)
            .env(NAMESPACE_ENV, namespace.run_id())
            .env(NODE_ID_ENV, "bridge")
            // As in a graph: each wake-up polls briefly before blocking again.
            .env(SPIN_ENV, GRAPH_SPIN_US)
            .env("RUST_LOG", "error")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| failed(format!("{}: {e}", program.display())))?;
        Ok(BridgeProcess {
            child,
            namespace: namespace.clone(),
        })
    }

    /// An error if the process has exited: no figure can come from a dead bridge.
    fn alive(&mut self) -> Result<(), Error> {
        match self.child.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => Err(failed(format!(
                "the bridge of {} exited ({status})",
                self.namespace.run_id()
            ))),
            Err(e) => Err(failed(e.to_string())),
        }
    }
}

impl Drop for BridgeProcess {
    fn drop(&mut self) {
        // SAFETY: kill has no memory-safety preconditions; the pid is our unreaped child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let _ = self.child.wait();
    }
}

/// Blocks until `listener` is notified or `timeout` passes.
fn wait(listener: Option<&Listener<ipc::Service>>, timeout: Duration) -> Result<(), Error> {
    let listener = listener.ok_or_else(|| failed("a subscriber without wake-ups"))?;
    listener
        .timed_wait(|_| {}, timeout)
        .map_err(|e| failed(format!("waiting: {e}")))?;
    Ok(())
}

/// What the run measured.
#[derive(Debug, serde::Serialize)]
pub struct BridgeFigures {
    pub state_hop_us: Percentiles,
    pub truth_sent: u64,
    pub truth_received: u64,
    pub truth_hop_us: Percentiles,
    pub map_bytes: usize,
    pub map_late_join_ms: f64,
}

pub fn run(samples: usize, seconds: f64, json: bool) -> Result<(), Error> {
    // `seconds` may be NaN: only a number of at least 1 passes.
    if samples < 10 || seconds.partial_cmp(&1.0).is_none_or(|o| o.is_lt()) {
        return Err(failed("--samples at least 10 and --seconds at least 1"));
    }
    let run_id = Namespace::unique()
        .run_id()
        .chars()
        .rev()
        .take(8)
        .collect::<String>();
    let run_id = format!("bb-{}", run_id.trim_matches('-'));
    let space =
        |side: &str| Namespace::new(&format!("{run_id}-{side}")).map_err(|e| failed(e.to_string()));
    let spaces = [space("v")?, space("t")?, space("l")?];
    let figures = measure(&run_id, &spaces, samples, seconds);
    // Once every process and bus of the run is gone, what iceoryx2 kept of it goes too.
    for space in &spaces {
        let _ = space.sweep_files();
    }
    let figures = figures?;
    if json {
        println!(
            "{}",
            serde_json::to_string(&figures).expect("figures serialise")
        );
    } else {
        let f = &figures;
        println!("bridge between two namespaces over Zenoh on loopback TCP");
        println!(
            "rov/state hop (µs): p50 {:.1}  p99 {:.1}  max {:.1}  ({samples} samples)",
            f.state_hop_us.p50, f.state_hop_us.p99, f.state_hop_us.max
        );
        println!(
            "sim/tether_truth at 20 Hz: {} of {} arrived; hop p50 {:.1} µs, p99 {:.1} µs",
            f.truth_received, f.truth_sent, f.truth_hop_us.p50, f.truth_hop_us.p99
        );
        println!(
            "map of {:.1} MB to a bridge that joins late: {:.0} ms from its start",
            f.map_bytes as f64 / 1e6,
            f.map_late_join_ms
        );
    }
    Ok(())
}

fn measure(
    run_id: &str,
    [vehicle, topside, late]: &[Namespace; 3],
    samples: usize,
    seconds: f64,
) -> Result<BridgeFigures, Error> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| failed(e.to_string()))?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut exporter = BridgeProcess::start(
        vehicle,
        run_id,
        &[
            "--export".into(),
            "rov/state,sim/tether_truth,map/sdf".into(),
            "--listen".into(),
            endpoint.clone(),
        ],
    )?;
    let mut importer = BridgeProcess::start(
        topside,
        run_id,
        &[
            "--import".into(),
            "rov/state,sim/tether_truth".into(),
            "--connect".into(),
            endpoint.clone(),
        ],
    )?;
    let here = Bus::open("bench-vehicle", vehicle)?;
    let there = Bus::open("bench-topside", topside)?;
    let truths = here.publisher(&SIM_TETHER_TRUTH)?;
    let truths_in = there.subscriber(&SIM_TETHER_TRUTH)?;

    let mut states = StateLink {
        out: here.publisher(&ROV_STATE)?,
        into: there.subscriber(&ROV_STATE)?,
        seq: 0,
    };
    states.wait_until_up(&mut exporter, &mut importer)?;
    let mut hops = Vec::with_capacity(samples);
    for _ in 0..samples {
        hops.push(states.hop(&mut exporter, &mut importer)?);
        // A stream, not a flood: the next state a little later, as a sim's would be.
        std::thread::sleep(Duration::from_millis(1));
    }

    let (truth_sent, truth_received, mut truth_hops) = stream_truth(&truths, &truths_in, seconds)?;
    exporter.alive()?;
    importer.alive()?;
    if truth_hops.is_empty() {
        return Err(failed("no sim/tether_truth arrived"));
    }
    let (map_bytes, map_late_join_ms) = late_map(&here, late, run_id, &endpoint)?;
    exporter.alive()?;
    drop(importer);
    drop(exporter);
    Ok(BridgeFigures {
        state_hop_us: Percentiles::of(&mut hops),
        truth_sent,
        truth_received,
        truth_hop_us: Percentiles::of(&mut truth_hops),
        map_bytes,
        map_late_join_ms,
    })
}

/// `rov/state` from one bus to the other.
struct StateLink {
    out: shared_types::bus::Publisher<RovState>,
    into: shared_types::bus::Subscriber<RovState>,
    seq: u64,
}

impl StateLink {
    fn send(&mut self) -> Result<(), Error> {
        self.seq += 1;
        self.out.send(&RovState {
            stamp: Stamp::new(self.seq, 0, 0),
            ..RovState::zeroed()
        })?;
        Ok(())
    }

    /// Sends states until one crosses: the bridges have found each other.
    fn wait_until_up(&mut self, a: &mut BridgeProcess, b: &mut BridgeProcess) -> Result<(), Error> {
        let up_by = Instant::now() + CONNECT;
        loop {
            a.alive()?;
            b.alive()?;
            self.send()?;
            wait(self.into.wake_listener(), Duration::from_millis(50))?;
            if self.into.receive()?.is_some() {
                while self.into.receive()?.is_some() {}
                return Ok(());
            }
            if Instant::now() > up_by {
                return Err(failed(format!(
                    "the bridges did not connect within {CONNECT:?}"
                )));
            }
        }
    }

    /// One state sent and received: its hop (µs).
    fn hop(&mut self, a: &mut BridgeProcess, b: &mut BridgeProcess) -> Result<f64, Error> {
        self.send()?;
        let by = Instant::now() + ARRIVE;
        loop {
            wait(self.into.wake_listener(), ARRIVE)?;
            if let Some(s) = self.into.receive()? {
                if s.payload().stamp.seq == self.seq {
                    return hop_us(s.payload().stamp.send_time_ns);
                }
                continue;
            }
            a.alive()?;
            b.alive()?;
            if Instant::now() > by {
                return Err(failed(format!("rov/state {} did not arrive", self.seq)));
            }
        }
    }
}

/// The time since `send_time_ns` (µs); one clock, so never negative.
fn hop_us(send_time_ns: u64) -> Result<f64, Error> {
    let now = monotonic_ns();
    if send_time_ns == 0 || send_time_ns > now {
        return Err(failed(format!(
            "an impossible send time {send_time_ns} ns (now {now} ns)"
        )));
    }
    Ok((now - send_time_ns) as f64 / 1e3)
}

/// Full tether paths at 20 Hz for `seconds`: how many went and came, and their hops.
fn stream_truth(
    out: &shared_types::bus::Publisher<shared_types::TetherPath>,
    into: &shared_types::bus::Subscriber<shared_types::TetherPath>,
    seconds: f64,
) -> Result<(u64, u64, Vec<f64>), Error> {
    let period = Duration::from_millis(50);
    let count = (seconds / period.as_secs_f64()).round() as u64;
    let (mut received, mut hops) = (0u64, Vec::new());
    let drain = |hops: &mut Vec<f64>| -> Result<u64, Error> {
        let mut n = 0;
        while let Some(sample) = into.receive()? {
            hops.push(hop_us(sample.payload().stamp.send_time_ns)?);
            n += 1;
        }
        Ok(n)
    };
    let start = Instant::now();
    for k in 0..count {
        out.send_with(|path| {
            path.stamp = Stamp::new(k + 1, 0, 0);
            path.node_count = shared_types::MAX_TETHER_NODES as u32;
        })?;
        let next = start + period * (k as u32 + 1);
        while let Some(left) = next.checked_duration_since(Instant::now()) {
            wait(into.wake_listener(), left)?;
            received += drain(&mut hops)?;
        }
    }
    let by = Instant::now() + ARRIVE;
    while received < count && Instant::now() < by {
        wait(into.wake_listener(), Duration::from_millis(100))?;
        received += drain(&mut hops)?;
    }
    Ok((count, received, hops))
}

/// Publishes a 16 MB map, then starts a bridge in `late` that imports it, and times its
/// arrival there from that bridge's start; the grid must arrive exactly.
fn late_map(
    here: &Bus,
    late: &Namespace,
    run_id: &str,
    endpoint: &str,
) -> Result<(usize, f64), Error> {
    let options = react_sdf::map::BuildOptions {
        voxel: MAP_VOXEL,
        ..Default::default()
    };
    let grid = react_sdf::map::obtain("scene:pipe", &options, None)?.grid;
    let maps = here.map_publisher(grid.values.len())?;
    maps.send_with(&grid.header(), |values| {
        values.copy_from_slice(&grid.values)
    })?;
    let bus = Bus::open("bench-late", late)?;
    let maps_in = bus.map_subscriber()?;
    let started = Instant::now();
    let mut joiner = BridgeProcess::start(
        late,
        run_id,
        &[
            "--import".into(),
            "map/sdf".into(),
            "--connect".into(),
            endpoint.to_string(),
        ],
    )?;
    let by = started + CONNECT;
    loop {
        // The exporter serves the map to late subscribers on its own bus from its loop.
        maps.serve()?;
        wait(maps_in.wake_listener(), Duration::from_millis(20))?;
        if let Some(map) = maps_in.receive()? {
            let elapsed = started.elapsed().as_secs_f64() * 1e3;
            if map.values() != grid.values.as_slice() {
                return Err(failed("the map arrived changed"));
            }
            return Ok((grid.values.len() * 4, elapsed));
        }
        joiner.alive()?;
        if Instant::now() > by {
            return Err(failed(format!(
                "the map did not reach the late bridge within {CONNECT:?}"
            )));
        }
    }
}
