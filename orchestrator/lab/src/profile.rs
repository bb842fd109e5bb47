//! `react profile FILE.mcap`: the latency of the replanning path, hop by hop, from the stamps
//! a recording carries. Each message names the `rov/state` that caused it (`cause_seq`) and
//! its send time on the system-wide monotonic clock, so a tick is followed across processes:
//!
//! `rov/state` → `tether/path` → `planner/reference` → `control/wrench`
//!
//! A hop is the time from one send to the next: the receiving service's wake-up and its work.
//! Per tick the hops add up to the end-to-end latency exactly; so do their means.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;
use shared_types::topics::{
    CONTROL_WRENCH, GRAPH_CLOCK, PLANNER_REFERENCE, ROV_STATE, TETHER_PATH,
};
use shared_types::{ClockOffset, PlannerReference, Stamp};

use crate::Error;
use crate::stats::Percentiles;
use react_recording::mcap_read::Loaded;
use react_recording::recorded::decode;
use react_recording::recorder::format::WALL_MINUS_MONOTONIC;

/// The chain, in order.
pub const CHAIN: [&str; 4] = [
    ROV_STATE.name,
    TETHER_PATH.name,
    PLANNER_REFERENCE.name,
    CONTROL_WRENCH.name,
];
/// What each hop measures.
pub const HOPS: [&str; 3] = [
    "rov/state → tether/path (tether update)",
    "tether/path → planner/reference (replanning)",
    "planner/reference → control/wrench (MPC)",
];

/// Latency of one hop or of the whole chain (µs).
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    pub name: String,
    #[serde(flatten)]
    pub percentiles: Percentiles,
    pub mean: f64,
}

/// One tick through the whole chain.
#[derive(Debug, Clone, Serialize)]
pub struct Tick {
    pub state_seq: u64,
    pub mission_time_s: f64,
    /// Each hop (µs), in chain order.
    pub hops_us: [f64; 3],
    pub end_to_end_us: f64,
    /// What the planner was doing: its `planner/reference` mode and waypoint.
    pub mode: &'static str,
    pub waypoint_index: u32,
    pub planning_ms: f64,
}

/// The other host's clock, for a recording of a graph that spans hosts: the send times of
/// the topics that came from it are moved onto this host's clock before hops are taken.
#[derive(Debug, Clone, Serialize)]
pub struct ClockCorrection {
    pub peer: String,
    /// The peer's clock minus the recording host's (ns), as its bridge last measured it.
    pub offset_ns: i64,
    pub rtt_ns: u64,
    pub topics: Vec<String>,
}

impl ClockCorrection {
    /// The last estimate in the recording, if it has one.
    fn of(loaded: &Loaded) -> Option<ClockCorrection> {
        let last = loaded
            .messages
            .iter()
            .rev()
            .filter(|m| m.topic == GRAPH_CLOCK.name)
            .find_map(decode::<ClockOffset>)?;
        Some(ClockCorrection {
            peer: shared_types::decode_node_id(&last.peer),
            offset_ns: last.offset_ns,
            rtt_ns: last.rtt_ns,
            topics: last.imported_topics(),
        })
    }

    /// What to take from a send time of `topic` to put it on this host's clock (ns).
    fn of_topic(correction: &Option<ClockCorrection>, topic: &str) -> f64 {
        correction
            .as_ref()
            .filter(|c| c.topics.iter().any(|t| t == topic))
            .map_or(0.0, |c| c.offset_ns as f64)
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Profile {
    /// Ticks found all the way through the chain.
    pub ticks: usize,
    /// The other host's clock, when the recording's graph spanned hosts.
    pub clock: Option<ClockCorrection>,
    pub hops: Vec<Figures>,
    pub end_to_end: Figures,
    /// For a graph that spans hosts: each topic from the other host, from its send there to
    /// its receipt by this host's recorder (the bridges and the link between them).
    pub crossings: Vec<Figures>,
    pub slowest: Vec<Tick>,
    /// Every tick's end-to-end latency (µs), for the histogram.
    #[serde(skip)]
    pub end_to_end_us: Vec<f64>,
}

fn mode_name(mode: u32) -> &'static str {
    match mode {
        PlannerReference::MODE_NORMAL => "normal",
        PlannerReference::MODE_RECOVERY => "recovery",
        PlannerReference::MODE_SOFT_LIMIT => "soft limit",
        PlannerReference::MODE_RETURN_HOME => "return home",
        PlannerReference::MODE_DONE => "done",
        _ => "unknown",
    }
}

fn figures(name: &str, values: &[f64]) -> Figures {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    Figures {
        name: name.to_string(),
        percentiles: Percentiles::of(&mut values.to_vec()),
        mean,
    }
}

/// How long each message of the other host's topics took to reach this host's recorder
/// (µs): its receipt (wall clock, moved onto the monotonic one) less its send time there
/// (moved onto this host's clock). The graph's own topics (heartbeats, events) are left
/// out: events wait for a link that is down, and are late on purpose.
fn crossings(loaded: &Loaded, clock: Option<&ClockCorrection>) -> Vec<Figures> {
    let wall_minus_monotonic = loaded
        .run
        .get(WALL_MINUS_MONOTONIC)
        .and_then(|v| v.parse::<i64>().ok());
    let (Some(clock), Some(wall_minus_monotonic)) = (clock, wall_minus_monotonic) else {
        return Vec::new();
    };
    let mut crossings = Vec::new();
    for topic in clock.topics.iter().filter(|t| !t.starts_with("graph/")) {
        let latencies: Vec<f64> = loaded
            .messages
            .iter()
            .filter(|m| &m.topic == topic)
            .filter_map(|m| {
                let stamp = decode::<Stamp>(m)?;
                let received = m.log_time as i64 - wall_minus_monotonic;
                let sent = stamp.send_time_ns as i64 - clock.offset_ns;
                Some((received - sent) as f64 * 1e-3)
            })
            .collect();
        if !latencies.is_empty() {
            let name = format!("{topic}: sent on {}, recorded here", clock.peer);
            crossings.push(figures(&name, &latencies));
        }
    }
    crossings
}

/// Each wrench's send time (µs, on this host's clock) and the state it answered, in order
/// of time.
fn wrenches_in_time(sent: &HashMap<u64, Stamp>, shift: f64) -> Vec<(f64, u64)> {
    let mut wrenches: Vec<(f64, u64)> = sent
        .iter()
        .map(|(&cause, s)| ((s.send_time_ns as f64 - shift) * 1e-3, cause))
        .collect();
    wrenches.sort_by(|a, b| a.0.total_cmp(&b.0));
    wrenches
}

/// When the wrench that first used the reference sent at `reference_at` went out: the first
/// wrench after it that answers state `seq` or a later one. In lockstep that is the wrench
/// of state `seq` itself; on the wall clock the controller answers each state with the
/// newest reference it has, so the reference of state `seq` is first used for a later one.
fn first_wrench_after(wrenches: &[(f64, u64)], reference_at: f64, seq: u64) -> Option<f64> {
    let from = wrenches.partition_point(|w| w.0 < reference_at);
    wrenches[from..].iter().find(|w| w.1 >= seq).map(|w| w.0)
}

/// Every tick's way through the chain, and its figures; `slowest` of the slowest ticks.
pub fn profile(loaded: &Loaded, slowest: usize) -> Result<Profile, Error> {
    // Each topic's first message per cause (a restarted publisher may answer a state again).
    let mut sent: [HashMap<u64, Stamp>; 4] = Default::default();
    let mut references: HashMap<u64, PlannerReference> = HashMap::new();
    let clock = ClockCorrection::of(loaded);
    let shift: Vec<f64> = CHAIN
        .iter()
        .map(|t| ClockCorrection::of_topic(&clock, t))
        .collect();
    for m in &loaded.messages {
        let Some(k) = CHAIN.iter().position(|t| *t == m.topic) else {
            continue;
        };
        let Some(stamp) = decode::<Stamp>(m) else {
            continue;
        };
        // A state is its own cause.
        let cause = if k == 0 { stamp.seq } else { stamp.cause_seq };
        sent[k].entry(cause).or_insert(stamp);
        if k == 2
            && let Some(r) = decode::<PlannerReference>(m)
        {
            references.entry(cause).or_insert(r);
        }
    }
    let wrenches = wrenches_in_time(&sent[3], shift[3]);
    let mut ticks: Vec<Tick> = Vec::new();
    for (&seq, state) in &sent[0] {
        let chain = [Some(state), sent[1].get(&seq), sent[2].get(&seq)];
        let Some(stamps) = chain.into_iter().collect::<Option<Vec<&Stamp>>>() else {
            continue;
        };
        let at = |k: usize| (stamps[k].send_time_ns as f64 - shift[k]) * 1e-3;
        let Some(wrench_at) = first_wrench_after(&wrenches, at(2), seq) else {
            continue;
        };
        let hops_us = [at(1) - at(0), at(2) - at(1), wrench_at - at(2)];
        let reference = &references[&seq];
        ticks.push(Tick {
            state_seq: seq,
            mission_time_s: state.mission_time_ns as f64 * 1e-9,
            hops_us,
            end_to_end_us: wrench_at - at(0),
            mode: mode_name(reference.mode),
            waypoint_index: reference.waypoint_index,
            planning_ms: reference.planning_time_ns as f64 * 1e-6,
        });
    }
    if ticks.is_empty() {
        return Err(Error::NoTickThroughChain {
            chain: CHAIN.join(" → "),
        });
    }
    ticks.sort_by_key(|t| t.state_seq);
    let hops = (0..3)
        .map(|h| {
            figures(
                HOPS[h],
                &ticks.iter().map(|t| t.hops_us[h]).collect::<Vec<_>>(),
            )
        })
        .collect();
    let end_to_end_us: Vec<f64> = ticks.iter().map(|t| t.end_to_end_us).collect();
    let end_to_end = figures("rov/state → control/wrench", &end_to_end_us);
    let mut by_latency = ticks.clone();
    by_latency.sort_by(|a, b| b.end_to_end_us.total_cmp(&a.end_to_end_us));
    by_latency.truncate(slowest);
    Ok(Profile {
        ticks: ticks.len(),
        crossings: crossings(loaded, clock.as_ref()),
        clock,
        hops,
        end_to_end,
        slowest: by_latency,
        end_to_end_us,
    })
}

pub fn run(file: &Path, plot: Option<&Path>, slowest: usize, json: bool) -> Result<(), Error> {
    let loaded = react_recording::mcap_read::load(file)?;
    let profile = profile(&loaded, slowest).map_err(|e| Error::InRecording {
        path: file.to_path_buf(),
        source: Box::new(e),
    })?;
    let plot = plot.map_or_else(|| default_plot(file), Path::to_path_buf);
    crate::charts::register_font()?;
    crate::charts::histogram(
        &plot,
        "rov/state → control/wrench latency",
        &profile.end_to_end_us,
        60,
    )?;
    if json {
        let mut json = serde_json::to_value(&profile)?;
        json["plot"] = serde_json::json!(plot);
        println!("{json}");
        return Ok(());
    }
    println!(
        "{}: {} ticks through {}",
        file.display(),
        profile.ticks,
        CHAIN.join(" → ")
    );
    if let Some(c) = &profile.clock {
        println!(
            "send times of {} moved onto this host's clock: {} is {:+.3} ms ahead (± {:.3} ms)",
            c.topics.join(", "),
            c.peer,
            c.offset_ns as f64 * 1e-6,
            c.rtt_ns as f64 * 0.5e-6
        );
    }
    println!(
        "{:<48} {:>10} {:>10} {:>10} {:>10}",
        "hop (µs)", "p50", "p99", "max", "mean"
    );
    for f in profile.hops.iter().chain([&profile.end_to_end]) {
        println!(
            "{:<48} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
            f.name, f.percentiles.p50, f.percentiles.p99, f.percentiles.max, f.mean
        );
    }
    for f in &profile.crossings {
        println!(
            "{:<48} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
            f.name, f.percentiles.p50, f.percentiles.p99, f.percentiles.max, f.mean
        );
    }
    println!("slowest ticks:");
    for t in &profile.slowest {
        println!(
            "  state {} at {:.2} s: {:.1} µs ({:.1} + {:.1} + {:.1}), planner {} at waypoint {}, planning {:.3} ms",
            t.state_seq,
            t.mission_time_s,
            t.end_to_end_us,
            t.hops_us[0],
            t.hops_us[1],
            t.hops_us[2],
            t.mode,
            t.waypoint_index,
            t.planning_ms
        );
    }
    println!("histogram: {}", plot.display());
    Ok(())
}

/// `run.mcap` → `run-latency.png`, beside it.
fn default_plot(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or("profile".into(), |s| s.to_string_lossy().into_owned());
    file.with_file_name(format!("{stem}-latency.png"))
}
