//! A tether-like link between two Linux network namespaces, for the tests that split a
//! graph across two network stacks: one-way delay, random loss and a rate cap, and a switch
//! that cuts the link as a severed cable does, with packets vanishing and nothing telling
//! either end.
//!
//! Each namespace holds a TUN device; this process reads the packets each side sends and
//! writes them into the other side after the delay, dropping a seeded fraction. This is a
//! userspace stand-in for `tc netem`, which the test machines' kernels lack; the rate cap is
//! the kernel's own `tbf` on each device. Making namespaces needs root: [`Link::make`]
//! says why it cannot, and the tests skip with that message.

use std::collections::VecDeque;
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// What the link does to each packet.
#[derive(Debug, Clone, Copy)]
pub struct Impairment {
    pub delay: Duration,
    /// Fraction of packets lost, each way.
    pub loss: f64,
    pub rate_mbit: u32,
    pub seed: u64,
}

impl Impairment {
    /// A tether modem: 20 ms one way, 1 % loss, 20 Mbit/s.
    pub const TETHER: Impairment = Impairment {
        delay: Duration::from_millis(20),
        loss: 0.01,
        rate_mbit: 20,
        seed: 1,
    };
}

/// Two namespaces joined by the emulated link; removed on drop.
pub struct Link {
    /// The namespaces' names: the vehicle's and the topside's.
    pub vehicle: String,
    pub topside: String,
    /// Their addresses on the link.
    pub vehicle_address: &'static str,
    pub topside_address: &'static str,
    cut: Arc<AtomicBool>,
    /// What crossed each way: from the vehicle, and from the topside.
    traffic: [Arc<Traffic>; 2],
}

/// Packets that crossed one way, by IP protocol, counted as they are read (before any loss).
#[derive(Debug, Default)]
struct Traffic {
    udp: AtomicU64,
    tcp: AtomicU64,
    /// TCP segments opening a connection (SYN without ACK): one per connection dialled.
    tcp_opens: AtomicU64,
}

/// What crossed one way, read at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    pub udp: u64,
    pub tcp: u64,
    pub tcp_opens: u64,
}

impl Traffic {
    /// The counts so far.
    fn counts(&self) -> Counts {
        Counts {
            udp: self.udp.load(Ordering::Relaxed),
            tcp: self.tcp.load(Ordering::Relaxed),
            tcp_opens: self.tcp_opens.load(Ordering::Relaxed),
        }
    }

    /// Counts one IPv4 packet.
    fn count(&self, packet: &[u8]) {
        const UDP: u8 = 17;
        const TCP: u8 = 6;
        let Some(&protocol) = packet.get(9) else {
            return;
        };
        let header = usize::from(packet[0] & 0x0f) * 4;
        let first_fragment =
            packet.len() > 7 && u16::from_be_bytes([packet[6], packet[7]]) & 0x1fff == 0;
        match protocol {
            UDP => self.udp.fetch_add(1, Ordering::Relaxed),
            TCP => {
                // TCP flags: SYN 0x02, ACK 0x10.
                let flags = packet.get(header + 13).copied().unwrap_or(0);
                if first_fragment && flags & 0x12 == 0x02 {
                    self.tcp_opens.fetch_add(1, Ordering::Relaxed);
                }
                self.tcp.fetch_add(1, Ordering::Relaxed)
            }
            _ => 0,
        };
    }
}

const VEHICLE_ADDRESS: &str = "10.77.0.1";
const TOPSIDE_ADDRESS: &str = "10.77.0.2";

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}`: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Link {
    /// Namespaces `<tag>v` and `<tag>t` (a tag unique to the test), each with a TUN device
    /// `tun0` that reaches the other's address through the emulated link.
    pub fn make(tag: &str, impairment: Impairment) -> Result<Link, String> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("network namespaces need root".into());
        }
        let link = Link {
            vehicle: format!("{tag}v"),
            topside: format!("{tag}t"),
            vehicle_address: VEHICLE_ADDRESS,
            topside_address: TOPSIDE_ADDRESS,
            cut: Arc::new(AtomicBool::new(false)),
            traffic: Default::default(),
        };
        let mut devices = Vec::new();
        for (namespace, me, peer) in [
            (&link.vehicle, VEHICLE_ADDRESS, TOPSIDE_ADDRESS),
            (&link.topside, TOPSIDE_ADDRESS, VEHICLE_ADDRESS),
        ] {
            let _ = ip(&["netns", "del", namespace]);
            ip(&["netns", "add", namespace])?;
            ip(&[
                "-n", namespace, "tuntap", "add", "dev", "tun0", "mode", "tun",
            ])?;
            devices.push(open_tun_in(namespace)?);
            ip(&[
                "-n", namespace, "addr", "add", me, "peer", peer, "dev", "tun0",
            ])?;
            ip(&["-n", namespace, "link", "set", "lo", "up"])?;
            ip(&["-n", namespace, "link", "set", "tun0", "up"])?;
            let rate = format!("{}mbit", impairment.rate_mbit);
            let tc = Command::new("tc")
                .args([
                    "-n", namespace, "qdisc", "add", "dev", "tun0", "root", "tbf",
                ])
                .args(["rate", &rate, "burst", "32kbit", "latency", "400ms"])
                .output()
                .map_err(|e| format!("tc: {e}"))?;
            if !tc.status.success() {
                return Err(format!(
                    "tc tbf: {}",
                    String::from_utf8_lossy(&tc.stderr).trim()
                ));
            }
        }
        let topside = devices.pop().expect("two devices");
        let vehicle = devices.pop().expect("two devices");
        let (v_in, t_in) = (
            vehicle.try_clone().map_err(|e| e.to_string())?,
            topside.try_clone().map_err(|e| e.to_string())?,
        );
        let [from_vehicle, from_topside] = link.traffic.clone();
        pump(v_in, topside, impairment, 1, link.cut.clone(), from_vehicle);
        pump(t_in, vehicle, impairment, 2, link.cut.clone(), from_topside);
        Ok(link)
    }

    /// What has crossed so far: from the vehicle (`[0]`) and from the topside (`[1]`).
    pub fn counts(&self) -> [Counts; 2] {
        self.traffic.each_ref().map(|t| t.counts())
    }

    /// Cuts the link, or joins it again.
    pub fn set_cut(&self, cut: bool) {
        self.cut.store(cut, Ordering::SeqCst);
    }

    /// `command` run inside namespace `namespace`.
    pub fn command_in(namespace: &str, program: &std::path::Path) -> Command {
        let mut command = Command::new("ip");
        command.args(["netns", "exec", namespace]).arg(program);
        command
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        // Deleting a namespace deletes its device; the pumps' reads then fail and they end.
        let _ = ip(&["netns", "del", &self.vehicle]);
        let _ = ip(&["netns", "del", &self.topside]);
    }
}

/// Opens `tun0` of `namespace` from a thread that enters the namespace for it: network
/// namespaces are per thread, and an open device stays usable from any.
fn open_tun_in(namespace: &str) -> Result<File, String> {
    let path = format!("/run/netns/{namespace}");
    std::thread::scope(|scope| {
        scope
            .spawn(|| {
                let ns = File::open(&path).map_err(|e| format!("{path}: {e}"))?;
                // SAFETY: setns on a valid namespace fd changes only this thread's namespace.
                if unsafe { libc::setns(ns.as_raw_fd(), libc::CLONE_NEWNET) } != 0 {
                    return Err(format!("setns {path}: {}", std::io::Error::last_os_error()));
                }
                let tun = std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .open("/dev/net/tun")
                    .map_err(|e| format!("/dev/net/tun: {e}"))?;
                // struct ifreq: the name, then the flags, padded to 40 bytes.
                let mut request = [0u8; 40];
                request[..4].copy_from_slice(b"tun0");
                let flags: i16 = 0x0001 | 0x1000; // IFF_TUN | IFF_NO_PI
                request[16..18].copy_from_slice(&flags.to_ne_bytes());
                const TUNSETIFF: libc::c_ulong = 0x4004_54ca;
                // SAFETY: TUNSETIFF reads and writes an ifreq, which `request` holds.
                if unsafe { libc::ioctl(tun.as_raw_fd(), TUNSETIFF, request.as_mut_ptr()) } != 0 {
                    return Err(format!(
                        "TUNSETIFF in {namespace}: {}",
                        std::io::Error::last_os_error()
                    ));
                }
                Ok(tun)
            })
            .join()
            .expect("the opening thread does not panic")
    })
}

/// Carries packets read from `from` into `to` after the delay, losing some, from two
/// threads: one reads and stamps each packet, the other writes each when it is due.
fn pump(
    mut from: File,
    mut to: File,
    impairment: Impairment,
    stream: u64,
    cut: Arc<AtomicBool>,
    traffic: Arc<Traffic>,
) {
    type Queue = (Mutex<VecDeque<(Instant, Vec<u8>)>>, Condvar);
    let queue: Arc<Queue> = Arc::new((Mutex::new(VecDeque::new()), Condvar::new()));
    let inbox = queue.clone();
    std::thread::spawn(move || {
        as_a_wire();
        let mut random = SplitMix(impairment.seed.wrapping_mul(31).wrapping_add(stream));
        let mut buffer = vec![0u8; 65536];
        while let Ok(n) = from.read(&mut buffer) {
            traffic.count(&buffer[..n]);
            if cut.load(Ordering::SeqCst) || random.unit() < impairment.loss {
                continue;
            }
            let due = Instant::now() + impairment.delay;
            inbox
                .0
                .lock()
                .unwrap()
                .push_back((due, buffer[..n].to_vec()));
            inbox.1.notify_one();
        }
    });
    std::thread::spawn(move || {
        as_a_wire();
        loop {
            let (due, packet) = {
                let mut waiting = queue.0.lock().unwrap();
                loop {
                    if let Some(next) = waiting.pop_front() {
                        break next;
                    }
                    waiting = queue.1.wait(waiting).unwrap();
                }
            };
            // The delay is the same for all, so the queue is in order of due time.
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            // A device already gone ends the link; a full one drops, as a wire would.
            if let Err(e) = to.write(&packet) {
                if e.raw_os_error() == Some(libc::EBADFD) || e.raw_os_error() == Some(libc::EIO) {
                    continue;
                }
                break;
            }
        }
    });
}

/// Runs the calling thread ahead of the graph's processes (real-time FIFO scheduling, which
/// root may ask for): a wire carries packets whatever the hosts' CPUs do, and on a machine
/// that runs both hosts the emulated one would otherwise wait its turn behind them. Where
/// it is refused the thread runs as it is.
fn as_a_wire() {
    let param = libc::sched_param { sched_priority: 10 };
    // SAFETY: sched_setscheduler reads `param`; pid 0 is the calling thread.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
}

/// A small seeded generator (SplitMix64): the same losses on every run.
struct SplitMix(u64);

impl SplitMix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}
