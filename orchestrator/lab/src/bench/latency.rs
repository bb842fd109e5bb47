//! Ping-pong between two processes, through the typed bus and through iceoryx2 directly.
//!
//! Both sides block on a WaitSet; one-way latency is half the round trip. The two
//! implementations alternate in blocks within one run, so machine noise hits both alike.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shared_types::topics::{Qos, Topic};
use shared_types::{Bus, Flow, Namespace, RovState, Stamp, WakeReason};

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

const PING: Topic<RovState> = Topic::new("bench/ping", Qos::STREAM);
const PONG: Topic<RovState> = Topic::new("bench/pong", Qos::STREAM);
const BLOCKS: usize = 10;
/// The spin budget measured beside the blocking wake-ups.
const SPIN: Duration = Duration::from_micros(50);
/// A ping unanswered this long was lost to a peer that was not yet connected.
const RESEND: Duration = Duration::from_millis(200);

/// Where the two processes of a ping-pong run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// Pinger on CPU 0, peer on CPU 1: every hop wakes the other core, as between most
    /// services of a graph.
    CrossCore,
    /// Both on CPU 0: the woken process runs where the sender just went to sleep.
    SameCore,
}

pub fn run(samples: usize, json: bool) -> Result<(), Error> {
    if samples < BLOCKS * 10 {
        return Err(BenchError::TooFewSamples {
            samples,
            needed: BLOCKS * 10,
        }
        .into());
    }
    // SAFETY: sysconf has no preconditions.
    let cpus = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    let placements: &[Placement] = if cpus >= 2 {
        &[Placement::CrossCore, Placement::SameCore]
    } else {
        &[Placement::SameCore]
    };
    let mut rows = Vec::new();
    for &placement in placements {
        rows.push((placement, measure(samples, placement)?));
    }
    pin_to(None);
    let spin_label = format!("bus, spin {} µs", SPIN.as_micros());
    if json {
        let results: Vec<_> = rows
            .iter()
            .map(|(placement, m)| {
                serde_json::json!({
                    "placement": placement,
                    "one_way_us": { "bus": m.bus, "plain_iceoryx2": m.plain, "bus_spin": m.bus_spin },
                    "spin_us": SPIN.as_micros() as u64,
                    "ratio_p50": m.bus.p50 / m.plain.p50,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "samples": samples, "results": results })
        );
    } else {
        println!(
            "one-way latency between 2 processes, WaitSet wake-ups, {samples} round trips each (µs)"
        );
        println!(
            "{:<12} {:<18} {:>8} {:>8} {:>8}",
            "placement", "", "p50", "p99", "max"
        );
        for (placement, m) in &rows {
            let name = match placement {
                Placement::CrossCore => "cross-core",
                Placement::SameCore => "same-core",
            };
            for (which, p) in [
                ("bus", &m.bus),
                ("plain iceoryx2", &m.plain),
                (spin_label.as_str(), &m.bus_spin),
            ] {
                println!(
                    "{name:<12} {which:<18} {:>8.1} {:>8.1} {:>8.1}",
                    p.p50, p.p99, p.max
                );
            }
            println!(
                "{name:<12} bus / plain at p50: {:.2}x",
                m.bus.p50 / m.plain.p50
            );
        }
    }
    Ok(())
}

/// Pins the calling thread (and what it spawns) to one CPU, or to all with `None`.
fn pin_to(cpu: Option<usize>) {
    // SAFETY: a zeroed cpu_set_t is the empty set; the CPU_* helpers stay within it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        match cpu {
            Some(cpu) => libc::CPU_SET(cpu, &mut set),
            None => {
                for cpu in 0..libc::sysconf(libc::_SC_NPROCESSORS_ONLN) as usize {
                    libc::CPU_SET(cpu, &mut set);
                }
            }
        }
        libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set);
    }
}

fn measure(samples: usize, placement: Placement) -> Result<Measured, Error> {
    let exe = std::env::current_exe().map_err(Error::Os)?;
    let tag = match placement {
        Placement::CrossCore => "x",
        Placement::SameCore => "s",
    };
    let ns = |kind: &str| Namespace::new(&format!("bench-{kind}{tag}{}", std::process::id()));
    let (typed_ns, plain_ns, spin_ns) = (ns("t")?, ns("p")?, ns("s")?);
    // Peers inherit the affinity in force when they are spawned.
    pin_to(Some(if placement == Placement::CrossCore {
        1
    } else {
        0
    }));
    let peers = [
        spawn_peer(&exe, &typed_ns, &[]),
        spawn_peer(&exe, &plain_ns, &["--plain"]),
        spawn_peer(
            &exe,
            &spin_ns,
            &["--spin-us", &SPIN.as_micros().to_string()],
        ),
    ];
    pin_to(Some(0));
    let mut peers: Vec<Child> = peers.into_iter().collect::<Result<_, _>>()?;

    let result = (|| {
        let typed = TypedPinger::new(&typed_ns, None)?;
        let plain = PlainPinger::new(&plain_ns)?;
        let spinning = TypedPinger::new(&spin_ns, Some(SPIN))?;
        // Warm up every path (connections, page faults) before measuring.
        typed.round_trips(200)?;
        plain.round_trips(200)?;
        spinning.round_trips(200)?;
        let per_block = samples / BLOCKS;
        let (mut typed_us, mut plain_us, mut spin_us) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..BLOCKS {
            typed_us.extend(typed.round_trips(per_block)?);
            plain_us.extend(plain.round_trips(per_block)?);
            spin_us.extend(spinning.round_trips(per_block)?);
        }
        Ok::<_, Error>((typed_us, plain_us, spin_us))
    })();
    for peer in &mut peers {
        let _ = peer.kill();
        let _ = peer.wait();
    }
    for ns in [&typed_ns, &plain_ns, &spin_ns] {
        react_supervisor::cleanup::remove_namespace(ns);
    }
    let (mut typed_us, mut plain_us, mut spin_us) = result?;
    Ok(Measured {
        bus: Percentiles::of(&mut typed_us),
        plain: Percentiles::of(&mut plain_us),
        bus_spin: Percentiles::of(&mut spin_us),
    })
}

struct Measured {
    bus: Percentiles,
    plain: Percentiles,
    bus_spin: Percentiles,
}

fn spawn_peer(exe: &std::path::Path, ns: &Namespace, extra: &[&str]) -> Result<Child, Error> {
    Command::new(exe)
        .args(["bench", "peer", "--namespace", ns.run_id()])
        .args(extra)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| Error::from(BenchError::StartPeer(e)))
}

/// An iceoryx2 port error, as iceoryx2 prints it (`Debug`).
fn ipc_debug(e: impl std::fmt::Debug) -> Error {
    BenchError::Ipc(format!("{e:?}")).into()
}

/// An error of the plain iceoryx2 ports, whose boxes are not `Send`.
fn ipc_text(e: impl std::fmt::Display) -> Error {
    BenchError::Ipc(e.to_string()).into()
}

/// Answers every ping with a pong carrying the same stamp.
pub fn peer(namespace: &str, plain: bool, spin_us: u64) -> Result<(), Error> {
    let ns = Namespace::new(namespace)?;
    if plain {
        return plain_peer(&ns).map_err(ipc_text);
    }
    let bus = Bus::open("bench-peer", &ns)?;
    let pings = bus.subscriber(&PING)?;
    let pongs = bus.publisher(&PONG)?;
    bus.event_loop()
        .wake_on(&pings)
        .spin(Duration::from_micros(spin_us))
        .run(|_| {
            while let Some(ping) = pings.receive()? {
                pongs.send(ping.payload())?;
            }
            Ok(Flow::Continue)
        })
        .map_err(|e| Error::Below(e.into()))?;
    Ok(())
}

struct TypedPinger {
    bus: Bus,
    spin: Option<Duration>,
    pings: shared_types::bus::Publisher<RovState>,
    pongs: shared_types::bus::Subscriber<RovState>,
}

impl TypedPinger {
    fn new(ns: &Namespace, spin: Option<Duration>) -> Result<Self, Error> {
        let bus = Bus::open("bench", ns)?;
        let pings = bus.publisher(&PING)?;
        let pongs = bus.subscriber(&PONG)?;
        Ok(TypedPinger {
            bus,
            spin,
            pings,
            pongs,
        })
    }

    /// `count` round trips; returns the one-way latencies (µs).
    fn round_trips(&self, count: usize) -> Result<Vec<f64>, Error> {
        let mut out = Vec::with_capacity(count);
        let mut sent_at = Instant::now();
        let mut seq = 0u64;
        let deadline = Instant::now() + Duration::from_secs(60);
        let ping = |seq: u64| {
            self.pings.send(&RovState {
                stamp: Stamp::new(seq, 0, 0),
                ..RovState::zeroed()
            })
        };
        self.bus
            .event_loop()
            .wake_on(&self.pongs)
            .spin(self.spin.unwrap_or_default())
            .run(|wake| {
                while let Some(pong) = self.pongs.receive()? {
                    if pong.stamp.seq == seq {
                        out.push(sent_at.elapsed().as_secs_f64() * 1e6 / 2.0);
                    }
                }
                if out.len() == count || Instant::now() > deadline {
                    return Ok(Flow::Stop);
                }
                if out.len() as u64 == seq {
                    // Answered: the next ping goes out.
                    seq += 1;
                    sent_at = Instant::now();
                    ping(seq)?;
                    wake.set_deadline(Instant::now() + RESEND);
                } else if wake.reason == WakeReason::Deadline {
                    // Sent before the peer was listening: send it again (not measured).
                    ping(seq)?;
                    sent_at = Instant::now();
                    wake.set_deadline(Instant::now() + RESEND);
                }
                Ok(Flow::Continue)
            })
            .map_err(|e| Error::Below(e.into()))?;
        if out.len() < count {
            return Err(BenchError::PeerStopped.into());
        }
        Ok(out)
    }
}

type PlainPub = iceoryx2::port::publisher::Publisher<ipc::Service, RovState, ()>;
type PlainSub = iceoryx2::port::subscriber::Subscriber<ipc::Service, RovState, ()>;
type PlainNotifier = iceoryx2::port::notifier::Notifier<ipc::Service>;
type PlainListener = iceoryx2::port::listener::Listener<ipc::Service>;

/// The ping and pong ports written directly against iceoryx2, with the same QoS.
fn plain_ports(
    node: &Node<ipc::Service>,
    ns: &Namespace,
    send: &str,
    receive: &str,
) -> Result<(PlainPub, PlainNotifier, PlainSub, PlainListener), Box<dyn std::error::Error>> {
    let service = |topic: &str| -> Result<ServiceName, Box<dyn std::error::Error>> {
        Ok(ServiceName::new(&format!("plain/{}/{topic}", ns.run_id()))?)
    };
    let pubsub = |topic: &str| {
        node.service_builder(&service(topic)?)
            .publish_subscribe::<RovState>()
            .history_size(1)
            .subscriber_max_buffer_size(256)
            .open_or_create()
            .map_err(|e| -> Box<dyn std::error::Error> { format!("{e:?}").into() })
    };
    let event = |topic: &str| {
        node.service_builder(&service(topic)?)
            .event()
            .open_or_create()
            .map_err(|e| -> Box<dyn std::error::Error> { format!("{e:?}").into() })
    };
    let publisher = pubsub(send)?.publisher_builder().create()?;
    let notifier = event(send)?.notifier_builder().create()?;
    let subscriber = pubsub(receive)?.subscriber_builder().create()?;
    let listener = event(receive)?.listener_builder().create()?;
    Ok((publisher, notifier, subscriber, listener))
}

fn plain_node(ns: &Namespace) -> Result<Node<ipc::Service>, Box<dyn std::error::Error>> {
    Ok(NodeBuilder::new()
        .config(&ns.iceoryx_config())
        .create::<ipc::Service>()?)
}

fn plain_peer(ns: &Namespace) -> Result<(), Box<dyn std::error::Error>> {
    let node = plain_node(ns)?;
    let (pongs, notifier, pings, listener) = plain_ports(&node, ns, "pong", "ping")?;
    let waitset = WaitSetBuilder::new().create::<ipc::Service>()?;
    let _guard = waitset.attach_notification(&listener)?;
    loop {
        let result = waitset.wait_and_process_once_with_timeout(
            |_| {
                let _ = listener.try_wait(|_| {});
                while let Ok(Some(ping)) = pings.receive() {
                    let _ = pongs.send_copy(*ping.payload());
                    let _ = notifier.notify();
                }
                CallbackProgression::Continue
            },
            Duration::from_millis(250),
        )?;
        if result != iceoryx2::waitset::WaitSetRunResult::AllEventsHandled {
            return Ok(());
        }
    }
}

struct PlainPinger {
    _node: Node<ipc::Service>,
    pings: PlainPub,
    notifier: PlainNotifier,
    pongs: PlainSub,
    listener: PlainListener,
}

impl PlainPinger {
    fn new(ns: &Namespace) -> Result<Self, Error> {
        let node = plain_node(ns).map_err(ipc_text)?;
        let (pings, notifier, pongs, listener) =
            plain_ports(&node, ns, "ping", "pong").map_err(ipc_text)?;
        Ok(PlainPinger {
            _node: node,
            pings,
            notifier,
            pongs,
            listener,
        })
    }

    fn round_trips(&self, count: usize) -> Result<Vec<f64>, Error> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(ipc_debug)?;
        let _guard = waitset
            .attach_notification(&self.listener)
            .map_err(ipc_debug)?;
        let mut out = Vec::with_capacity(count);
        let ping = |seq: u64| -> Result<(), Error> {
            self.pings
                .send_copy(RovState {
                    stamp: Stamp::new(seq, 0, 0),
                    ..RovState::zeroed()
                })
                .map_err(ipc_debug)?;
            self.notifier.notify().map_err(ipc_debug)?;
            Ok(())
        };
        let give_up = Instant::now() + Duration::from_secs(60);
        for seq in 1..=count as u64 {
            let mut sent_at = Instant::now();
            ping(seq)?;
            let mut answered = false;
            while !answered {
                waitset
                    .wait_and_process_once_with_timeout(
                        |_| {
                            let _ = self.listener.try_wait(|_| {});
                            while let Ok(Some(pong)) = self.pongs.receive() {
                                answered |= pong.stamp.seq == seq;
                            }
                            CallbackProgression::Continue
                        },
                        RESEND,
                    )
                    .map_err(ipc_debug)?;
                if !answered && sent_at.elapsed() >= RESEND {
                    if Instant::now() > give_up {
                        return Err(BenchError::PlainPeerStopped.into());
                    }
                    sent_at = Instant::now();
                    ping(seq)?;
                }
            }
            out.push(sent_at.elapsed().as_secs_f64() * 1e6 / 2.0);
        }
        Ok(out)
    }
}
