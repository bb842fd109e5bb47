//! `react profile`: the per-hop latency of the replanning path from a recording's stamps.

use std::time::Duration;

use react_e2e::*;
use shared_types::{PlainBytes, Stamp};

fn stamp(data: &[u8]) -> Stamp {
    Stamp::from_bytes(&data[..std::mem::size_of::<Stamp>()]).unwrap()
}

#[test]
fn the_hops_of_a_recorded_mission_add_up_to_its_end_to_end_latency() {
    let run = TestGraph::pipe("profile", "lockstep");
    let out = wait_with_limit(run.spawn(&[]), Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plot = run.dir.path().join("latency.png");
    let out = run_react(&[
        "profile",
        run.record.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let profile: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    // The end-to-end figures, worked out here from the recording alone.
    let rec = Recording::read(&run.record);
    let mut wrench_sent = std::collections::HashMap::new();
    for m in rec.on("control/wrench") {
        let s = stamp(&m.data);
        wrench_sent.entry(s.cause_seq).or_insert(s.send_time_ns);
    }
    let mut end_to_end: Vec<f64> = rec
        .on("rov/state")
        .iter()
        .map(|m| stamp(&m.data))
        .filter_map(|s| Some((wrench_sent.get(&s.seq)? - s.send_time_ns) as f64 * 1e-3))
        .collect();
    end_to_end.sort_by(f64::total_cmp);
    let ticks = profile["ticks"].as_u64().unwrap() as usize;
    assert!(ticks > 500, "{ticks} ticks");
    assert_eq!(ticks, end_to_end.len());
    let e2e = &profile["end_to_end"];
    let close = |a: f64, b: f64| (a - b).abs() < 1e-3; // 1 ns, the stamps' resolution
    assert!(close(
        e2e["max"].as_f64().unwrap(),
        *end_to_end.last().unwrap()
    ));
    let p50 = end_to_end[((end_to_end.len() - 1) as f64 * 0.5).round() as usize];
    assert!(close(e2e["p50"].as_f64().unwrap(), p50));

    // Three hops, each non-negative, whose means add up to the end-to-end mean.
    let hops = profile["hops"].as_array().unwrap();
    assert_eq!(hops.len(), 3);
    let sum: f64 = hops.iter().map(|h| h["mean"].as_f64().unwrap()).sum();
    assert!(
        close(sum, e2e["mean"].as_f64().unwrap()),
        "hops {sum} µs against end to end {}",
        e2e["mean"]
    );
    for h in hops {
        assert!(h["p50"].as_f64().unwrap() >= 0.0, "{h}");
    }
    // The slowest ticks, slowest first, each with what the planner was doing.
    let slowest = profile["slowest"].as_array().unwrap();
    assert_eq!(slowest.len(), 5);
    assert!(close(
        slowest[0]["end_to_end_us"].as_f64().unwrap(),
        *end_to_end.last().unwrap()
    ));
    assert!(slowest.iter().all(|t| t["mode"].is_string()));
    let png = std::fs::read(&plot).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 2000);
}
