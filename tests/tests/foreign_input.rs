//! Messages from a foreign peer that no service may act on: NaN states are refused and
//! counted, and the services that refuse them keep running.

use std::time::Duration;

use react_e2e::*;
use shared_types::topics::ROV_STATE;
use shared_types::{Bus, Namespace, RovState, Stamp};

#[test]
fn nan_states_are_rejected_counted_and_survived() {
    let run = TestGraph::pipe("nan-state", "realtime");
    let child = run.spawn(&["--duration", "5"]);
    run.wait_until_up();
    std::thread::sleep(Duration::from_secs(1));
    let before = (run.pid_of("tether"), run.pid_of("replanner"));

    let namespace = Namespace::new(&run.id).unwrap();
    let bus = Bus::open("foreign", &namespace).unwrap();
    let states = bus.publisher(&ROV_STATE).unwrap();
    for k in 0..3 {
        states
            .send(&RovState {
                stamp: Stamp::new(9_000_000 + k, 0, 0),
                position: [f64::NAN, 0.0, 1.0],
                yaw: f64::NAN,
                ..RovState::default()
            })
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        (run.pid_of("tether"), run.pid_of("replanner")),
        before,
        "a service died of a NaN"
    );
    drop(states);
    drop(bus);

    let out = wait_with_limit(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for node in ["tether", "replanner"] {
        let counted = stderr
            .lines()
            .filter(|l| l.contains(&format!("id={node}")) && l.contains("rov/state: a non-finite"))
            .count();
        assert_eq!(counted, 3, "{node} did not log three rejections:\n{stderr}");
        assert!(
            stderr
                .lines()
                .any(|l| l.contains(&format!("id={node}")) && l.contains("rejected=3")),
            "{node} did not count to 3"
        );
    }
}
