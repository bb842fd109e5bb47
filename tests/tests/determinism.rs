//! Lockstep is deterministic: two runs of the built-in pipe mission with the same graph and
//! seed produce bit-identical `rov/state` streams (apart from the wall-clock send time each
//! message is stamped with), and the same camera coverage.

use react_e2e::*;
use shared_types::{Coverage, PlainBytes, RovState};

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

/// The states' bytes with the send time (wall clock) cleared.
fn states(rec: &Recording) -> Vec<Vec<u8>> {
    rec.decode::<RovState>("rov/state")
        .into_iter()
        .map(|mut s| {
            s.stamp.send_time_ns = 0;
            s.as_bytes().to_vec()
        })
        .collect()
}

#[test]
fn two_lockstep_runs_of_the_same_graph_and_seed_are_bit_identical() {
    let dir = TempDir::new("determinism");
    let (a, b) = (mission("det-a", &dir), mission("det-b", &dir));
    let (sa, sb) = (states(&a), states(&b));
    assert!(sa.len() > 1000, "{} states", sa.len());
    assert_eq!(sa.len(), sb.len());
    for (k, (x, y)) in sa.iter().zip(&sb).enumerate() {
        assert!(x == y, "rov/state {} differs", k + 1);
    }
    let coverage = |rec: &Recording| -> Vec<(u32, u32)> {
        rec.decode::<Coverage>("sim/coverage")
            .iter()
            .map(|c| (c.seen_triangles, c.total_triangles))
            .collect()
    };
    let (ca, cb) = (coverage(&a), coverage(&b));
    assert!(!ca.is_empty());
    assert_eq!(ca, cb);
}
