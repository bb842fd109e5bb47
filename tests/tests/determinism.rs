//! Lockstep is deterministic: two runs of the built-in pipe mission with the same graph and
//! seed produce bit-identical `rov/state` streams (apart from the wall-clock send time each
//! message is stamped with) up to the tick the mission ends, which is the same tick, and the
//! same camera coverage. (After that tick the sim steps on until the graph's STOP reaches
//! it, which is wall-clock timing; and a state the sim sent again because a wrench was late
//! is the same state twice.)

use react_e2e::*;
use shared_types::Coverage;

fn mission(name: &str, dir: &TempDir) -> Recording {
    let id = run_id(name);
    let record = dir.path().join(format!("{name}.mcap"));
    let out = run_react(&[
        "run",
        "pipe",
        "--run-id",
        &id,
        "--record",
        record.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Recording::read(&record)
}

#[test]
fn two_lockstep_runs_of_the_same_graph_and_seed_are_bit_identical() {
    let dir = TempDir::new("determinism");
    let (a, b) = (mission("det-a", &dir), mission("det-b", &dir));
    let done = a.done_tick();
    assert_eq!(done, b.done_tick(), "the missions ended on different ticks");
    let (sa, sb) = (a.states_until(done), b.states_until(done));
    assert!(sa.len() > 1000, "{} states", sa.len());
    assert_eq!(sa.len() as u64, done, "a tick is missing");
    assert_eq!(sa.len(), sb.len());
    for (k, (x, y)) in sa.iter().zip(&sb).enumerate() {
        assert!(x == y, "rov/state {} differs", k + 1);
    }
    let coverage = |rec: &Recording| -> Vec<(u64, u32, u32)> {
        let mut c: Vec<(u64, u32, u32)> = rec
            .decode::<Coverage>("sim/coverage")
            .iter()
            .filter(|c| c.stamp.seq <= done)
            .map(|c| (c.stamp.seq, c.seen_triangles, c.total_triangles))
            .collect();
        c.dedup();
        c
    };
    let (ca, cb) = (coverage(&a), coverage(&b));
    assert!(!ca.is_empty());
    assert_eq!(ca, cb);
}
