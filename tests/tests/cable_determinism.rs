//! The physical cable in lockstep: two runs of the built-in `pipe-cable` mission with the
//! same seed send bit-identical vehicle states and cables up to the tick the mission ends,
//! and so does a run whose sim is killed mid-mission, as the restarted sim resumes the
//! cable (its nodes, velocities, tensions and winch) from its checkpoint.

use std::time::Duration;

use react_e2e::*;
use shared_types::{
    GraphEvent, MissionStatus, PlainBytes, RovState, Stamped, TetherPath, decode_node_id,
};

/// The tick past which the sim is killed; the mission ends near tick 1,600.
const KILLED_AT: u64 = 450;
const PIPE_CABLE: &str = include_str!("../../orchestrator/supervisor/graphs/pipe-cable.toml");

/// What must be the same: every state up to the mission's end, and the cable of each tick,
/// with the wall-clock send times cleared.
#[derive(Debug, PartialEq)]
struct Flown {
    done: u64,
    states: Vec<Vec<u8>>,
    cables: Vec<Vec<u8>>,
}

fn fly(name: &str, kill_the_sim: bool) -> Flown {
    let run = TestGraph::from_text(name, PIPE_CABLE);
    let child = run.spawn(&[]);
    if kill_the_sim {
        run.wait_until_up();
        // Killed once its saved state is a third of the way through the mission, the cable
        // under way round the pipe.
        run.wait_until_sim_tick(KILLED_AT, Duration::from_secs(120));
        let sim = run.pid_of("sim").expect("the sim runs");
        send_signal(sim, libc::SIGKILL);
    }
    let out = wait_with_limit(child, Duration::from_secs(180));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{name}: {stderr}");
    let rec = Recording::read(&run.record);
    if kill_the_sim {
        let events = rec.decode::<GraphEvent>("graph/events");
        let restarts: Vec<&GraphEvent> = events
            .iter()
            .filter(|e| {
                e.kind == GraphEvent::KIND_RESTARTING && decode_node_id(&e.node_id) == "sim"
            })
            .collect();
        assert_eq!(restarts.len(), 1, "{name}: the sim restarted {restarts:?}");
        // Killed while the mission ran, not after it.
        let mission_done = events
            .iter()
            .find(|e| e.kind == GraphEvent::KIND_MISSION_DONE)
            .expect("the mission ended");
        assert!(restarts[0].stamp.seq < mission_done.stamp.seq, "{name}");
        // Resumed with the cable under way: a cable still at rest would restore alike even
        // from a checkpoint missing its velocities or pulls.
        let resumed: u64 = stderr
            .lines()
            .find_map(|l| l.split("resumed from the last sim's state tick=").nth(1))
            .and_then(|tick| tick.trim().parse().ok())
            .unwrap_or_else(|| panic!("{name}: the sim did not resume: {stderr}"));
        assert!(resumed >= KILLED_AT, "{name}: resumed at tick {resumed}");
    }
    let done = rec
        .decode::<MissionStatus>("mission/status")
        .iter()
        .find(|s| s.phase == MissionStatus::PHASE_DONE)
        .expect("the mission ended")
        .stamp
        .cause_seq;
    Flown {
        done,
        states: sent_until::<RovState>(&rec, "rov/state", done),
        cables: sent_until::<TetherPath>(&rec, "sim/tether_truth", done),
    }
}

/// Every message of `topic` up to the tick `done`, once each, as bytes with the wall-clock
/// send time cleared.
fn sent_until<T: PlainBytes + Stamped>(rec: &Recording, topic: &str, done: u64) -> Vec<Vec<u8>> {
    let mut messages = rec.decode::<T>(topic);
    messages.dedup_by_key(|m| m.stamp().seq);
    messages
        .into_iter()
        .filter(|m| m.stamp().seq <= done)
        .map(|mut m| {
            m.stamp_mut().send_time_ns = 0;
            m.as_bytes().to_vec()
        })
        .collect()
}

#[test]
fn lockstep_runs_with_the_cable_are_bit_identical_and_a_killed_sim_resumes_the_cable() {
    let first = fly("cable-a", false);
    assert!(first.states.len() > 500, "{} states", first.states.len());
    assert!(first.cables.len() > 500, "{} cables", first.cables.len());
    let same = |other: &Flown, what: &str| {
        assert_eq!(other.done, first.done, "{what}: ended on another tick");
        assert_eq!(other.states.len(), first.states.len(), "{what}");
        assert_eq!(other.cables.len(), first.cables.len(), "{what}");
        for (k, (x, y)) in first.states.iter().zip(&other.states).enumerate() {
            assert!(x == y, "{what}: rov/state {} differs", k + 1);
        }
        for (k, (x, y)) in first.cables.iter().zip(&other.cables).enumerate() {
            assert!(x == y, "{what}: sim/tether_truth {} differs", k + 1);
        }
    };
    same(&fly("cable-b", false), "run again");
    same(&fly("cable-killed", true), "the sim killed and restarted");
}
