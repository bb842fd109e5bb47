//! Two graphs at once, each in its own namespace, never see each other's messages.

use react_e2e::*;
use shared_types::{PlainBytes, RovState};

#[test]
fn two_concurrent_graphs_do_not_see_each_others_messages() {
    let dir = TempDir::new("isolation");
    let runs: Vec<(String, std::path::PathBuf, [f64; 3])> =
        [("a", [-3.0, 0.0, 0.5]), ("b", [3.0, 4.0, 2.5])]
            .into_iter()
            .map(|(name, start)| {
                let text = pipe_graph(
                    "realtime",
                    &format!("{},{},{}", start[0], start[1], start[2]),
                );
                let graph = dir.write(&format!("{name}.toml"), &text);
                (run_id(&format!("iso-{name}")), graph, start)
            })
            .collect();
    let children: Vec<_> = runs
        .iter()
        .map(|(id, graph, _)| {
            let record = dir.path().join(format!("{id}.mcap"));
            (
                spawn_react(&[
                    "run",
                    graph.to_str().unwrap(),
                    "--run-id",
                    id,
                    "--record",
                    record.to_str().unwrap(),
                    "--duration",
                    "3",
                ]),
                record,
            )
        })
        .collect();
    for ((child, record), (id, _, start)) in children.into_iter().zip(&runs) {
        let react_pid = child.id();
        let out = wait_with_limit(child, std::time::Duration::from_secs(60));
        assert!(
            out.status.success(),
            "{id}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rec = Recording::read(&record);
        assert_eq!(rec.metadata["react.run"]["run_id"], *id);
        let states: Vec<RovState> = rec
            .on("rov/state")
            .iter()
            .map(|m| RovState::from_bytes(&m.data).unwrap())
            .collect();
        assert!(states.len() > 20, "{id}: {} states", states.len());
        // One sim only: sequence numbers strictly increase, and every state starts from
        // this run's start position.
        for pair in states.windows(2) {
            assert!(
                pair[1].stamp.seq > pair[0].stamp.seq,
                "{id}: seq {} after {}",
                pair[1].stamp.seq,
                pair[0].stamp.seq
            );
        }
        let first = states[0].position;
        assert!(
            (0..3).all(|i| (first[i] - start[i]).abs() < 1e-9),
            "{id}: first state at {first:?}"
        );
        for s in &states {
            let d = (0..3)
                .map(|i| (s.position[i] - start[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                d < 3.0,
                "{id}: a state {d} m from its own start: cross-talk"
            );
        }
        let heartbeats: Vec<u32> = rec
            .on("graph/heartbeat")
            .iter()
            .map(|m| {
                shared_types::NodeHeartbeat::from_bytes(&m.data)
                    .unwrap()
                    .pid
            })
            .collect();
        let mut own: Vec<u32> = rec
            .on("graph/events")
            .iter()
            .map(|m| shared_types::GraphEvent::from_bytes(&m.data).unwrap().pid)
            .collect();
        own.push(react_pid);
        assert!(
            heartbeats.iter().all(|pid| own.contains(pid)),
            "{id}: a heartbeat from another run's process"
        );
        assert!(leftover_files(id).is_empty());
    }
}
