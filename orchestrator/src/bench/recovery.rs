//! `react bench recovery`: the replanner's latency over the recovery events of a long pipe
//! mission (each a full disentanglement search with refinement, timed inside the replanner
//! and carried on `planner/reference`), against its latency on ordinary ticks.

use shared_types::{PlainBytes, PlannerReference};

use super::Percentiles;
use super::sim::LONG_TURNS;

pub fn run(json: bool) -> Result<(), String> {
    let loaded = super::mission::run_long_pipe_mission(LONG_TURNS)?;
    let references: Vec<PlannerReference> = super::mission::on(&loaded, "planner/reference")
        .iter()
        .filter_map(|m| {
            let mut bytes = m.data.clone();
            bytes.resize(std::mem::size_of::<PlannerReference>(), 0);
            PlannerReference::from_bytes(&bytes)
        })
        .collect();
    let mut searches = Vec::new();
    let mut ordinary = Vec::new();
    let mut events = 0;
    for r in &references {
        let ms = r.planning_time_ns as f64 * 1e-6;
        if r.recovery_events > events {
            events = r.recovery_events;
            searches.push(ms);
        } else {
            ordinary.push(ms);
        }
    }
    if searches.is_empty() {
        return Err("the mission had no recovery event to time".into());
    }
    let count = searches.len();
    let search = Percentiles::of(&mut searches);
    let tick = Percentiles::of(&mut ordinary);
    if json {
        println!(
            "{}",
            serde_json::json!({ "recoveries": count, "search_ms": search, "tick_ms": tick })
        );
        return Ok(());
    }
    println!(
        "{count} recovery events over a {LONG_TURNS}-turn pipe mission (search with refinement):"
    );
    println!(
        "  recovery search: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        search.p50, search.p99, search.max
    );
    println!(
        "  ordinary tick:   p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        tick.p50, tick.p99, tick.max
    );
    Ok(())
}
