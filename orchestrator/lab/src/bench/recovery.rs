//! `react bench recovery`: the replanner's latency over the recovery events of a long pipe
//! mission. Two figures, side by side: each full disentanglement search with refinement as
//! timed inside the live replanner (carried on `planner/reference`), and the same searches
//! replayed from the recording in this process, each repeated, their medians taken.

use std::path::Path;

use shared_types::PlannerReference;
use shared_types::topics::PLANNER_REFERENCE;

use super::BenchError;
use super::replay_recovery::replay;
use super::sim::LONG_TURNS;
use crate::Error;
use crate::stats::Percentiles;
use react_recording::recorded::decode;

pub fn run(from: Option<&Path>, repeats: usize, json: bool) -> Result<(), Error> {
    let loaded = match from {
        Some(path) => react_recording::mcap_read::load(path)?,
        None => super::mission::run_long_pipe_mission(LONG_TURNS)?,
    };
    let mut live = Vec::new();
    let mut ordinary = Vec::new();
    let mut events = 0;
    for r in super::mission::on(&loaded, PLANNER_REFERENCE.name)
        .into_iter()
        .filter_map(decode::<PlannerReference>)
    {
        let ms = r.planning_time_ns as f64 * 1e-6;
        if r.recovery_events > events {
            events = r.recovery_events;
            live.push(ms);
        } else {
            ordinary.push(ms);
        }
    }
    if live.is_empty() || ordinary.is_empty() {
        return Err(BenchError::NoRecoveryEvent.into());
    }
    let replayed = replay(&loaded, repeats)?;
    let count = live.len();
    let mut replayed_ms: Vec<f64> = replayed.iter().map(|r| r.ms).collect();
    let mut pivots: Vec<f64> = replayed.iter().map(|r| r.pivots_tried as f64).collect();
    let soft_limits = replayed.iter().filter(|r| r.soft_limit).count();
    let live = Percentiles::of(&mut live);
    let replayed_ms = Percentiles::of(&mut replayed_ms);
    let pivots = Percentiles::of(&mut pivots);
    let tick = Percentiles::of(&mut ordinary);
    let source = from.map_or_else(
        || format!("a {LONG_TURNS}-turn pipe mission"),
        |p| p.display().to_string(),
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "source": source,
                "recoveries": count,
                "search_ms": live,
                "replayed_search_ms": replayed_ms,
                "repeats": repeats,
                "pivots_tried": pivots,
                "soft_limits": soft_limits,
                "tick_ms": tick,
            })
        );
        return Ok(());
    }
    println!("{count} recovery events of {source} (full search with refinement):");
    println!(
        "  live, in the replanner:      p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        live.p50, live.p99, live.max
    );
    println!(
        "  replayed, median of {repeats:>2} runs: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        replayed_ms.p50, replayed_ms.p99, replayed_ms.max
    );
    println!(
        "  pivots tried: p50 {:.0}, max {:.0}; soft limit {soft_limits} times",
        pivots.p50, pivots.max
    );
    println!(
        "  ordinary tick:               p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        tick.p50, tick.p99, tick.max
    );
    Ok(())
}
