//! The typed bus between two nodes of one process (each on its own thread).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use shared_types::bus::{Exit, Flow, WakeReason};
use shared_types::topics::{MISSION_WAYPOINTS, ROV_STATE};
use shared_types::*;

fn namespace(test: &str) -> Namespace {
    Namespace::new(&format!("t{}-{test}", std::process::id())).unwrap()
}

/// Removes what iceoryx2 keeps of a namespace once its nodes are gone.
struct Sweep(Vec<Namespace>);
impl Drop for Sweep {
    fn drop(&mut self) {
        for ns in &self.0 {
            let _ = ns.sweep_files();
        }
    }
}

#[test]
fn a_late_subscriber_of_a_latched_topic_gets_the_plan_from_an_idle_publisher() {
    let ns = namespace("latched");
    let _sweep = Sweep(vec![ns.clone()]);
    let (published_tx, published_rx) = mpsc::channel();
    let (done_tx, done_rx) = mpsc::channel::<()>();
    let publisher_ns = ns.clone();
    let publisher = std::thread::spawn(move || {
        let bus = Bus::open("planner", &publisher_ns).unwrap();
        let waypoints = bus.publisher(&MISSION_WAYPOINTS).unwrap();
        waypoints
            .send_with(|plan| {
                plan.count = 3;
                for (i, w) in plan.waypoints[..3].iter_mut().enumerate() {
                    w.position = [i as f64, 2.0, -1.5];
                }
            })
            .unwrap();
        published_tx.send(()).unwrap();
        // Idle: only the event loop serving the connect requests can reach late joiners.
        bus.event_loop()
            .serve(&waypoints)
            .tick_every(Duration::from_millis(20))
            .run(|_| {
                Ok(if done_rx.try_recv().is_ok() {
                    Flow::Stop
                } else {
                    Flow::Continue
                })
            })
            .unwrap()
    });
    published_rx.recv().unwrap();
    std::thread::sleep(Duration::from_millis(100));

    let bus = Bus::open("follower", &ns).unwrap();
    let waypoints = bus.subscriber(&MISSION_WAYPOINTS).unwrap();
    let mut received = None;
    let started = Instant::now();
    bus.event_loop()
        .wake_on(&waypoints)
        .run(|wake| {
            if let Some(plan) = waypoints.receive()? {
                received = Some((plan.count, plan.waypoints[2].position));
                return Ok(Flow::Stop);
            }
            if wake.reason == WakeReason::Started {
                wake.set_deadline(started + Duration::from_secs(5));
            } else if wake.reason == WakeReason::Deadline {
                return Ok(Flow::Stop);
            }
            Ok(Flow::Continue)
        })
        .unwrap();
    done_tx.send(()).unwrap();
    assert_eq!(publisher.join().unwrap(), Exit::Stopped);
    assert_eq!(received, Some((3, [2.0, 2.0, -1.5])));
}

#[test]
fn a_stream_delivers_every_message_in_order_with_its_send_time() {
    let ns = namespace("stream");
    let _sweep = Sweep(vec![ns.clone()]);
    let bus = Bus::open("a", &ns).unwrap();
    let other = Bus::open("b", &ns).unwrap();
    let state_in = other.subscriber(&ROV_STATE).unwrap();
    let state_out = bus.publisher(&ROV_STATE).unwrap();
    let before = monotonic_ns();
    for k in 1..=100u64 {
        let mut s = RovState::zeroed();
        s.stamp = Stamp::new(k, k * 50_000_000, k);
        s.position = [k as f64, 0.0, 0.0];
        state_out.send(&s).unwrap();
    }
    let mut seqs = Vec::new();
    while let Some(sample) = state_in.receive().unwrap() {
        assert!(sample.stamp.send_time_ns >= before);
        assert_eq!(sample.position[0], sample.stamp.seq as f64);
        seqs.push(sample.stamp.seq);
    }
    assert_eq!(seqs, (1..=100).collect::<Vec<_>>());
}

#[test]
fn two_namespaces_do_not_see_each_other() {
    let _sweep = Sweep(vec![namespace("iso-a"), namespace("iso-b")]);
    let a = Bus::open("n", &namespace("iso-a")).unwrap();
    let b = Bus::open("n", &namespace("iso-b")).unwrap();
    let a_in = a.subscriber(&ROV_STATE).unwrap();
    let b_in = b.subscriber(&ROV_STATE).unwrap();
    let a_out = a.publisher(&ROV_STATE).unwrap();
    a_out.send(&RovState::zeroed()).unwrap();
    assert!(a_in.receive().unwrap().is_some());
    assert!(b_in.receive().unwrap().is_none());
}

#[test]
fn the_map_is_read_in_place_from_the_received_sample() {
    let ns = namespace("map");
    let _sweep = Sweep(vec![ns.clone()]);
    let bus = Bus::open("mapping", &ns).unwrap();
    let map_out = bus.map_publisher(1000).unwrap();
    let map_in = bus.map_subscriber().unwrap();
    let header = SdfHeader {
        origin: [1.0, 2.0, 3.0],
        voxel_size: 0.05,
        dims: [10, 10, 10],
        ..SdfHeader::zeroed()
    };
    map_out
        .send_with(&header, |grid| {
            for (i, v) in grid.iter_mut().enumerate() {
                *v = i as f32 * 0.5;
            }
        })
        .unwrap();
    let view = map_in.receive().unwrap().expect("map delivered");
    assert_eq!(view.header().dims, [10, 10, 10]);
    assert_eq!(view.values().len(), 1000);
    assert_eq!(view.values()[999], 499.5);
}

use iceoryx2::prelude::ZeroCopySend;

shared_types::fixed_layout! {
    #[layout(type_name = "react::RovState", size = 8, align = 8)]
    /// A foreign peer's idea of `rov/state`: the right type name, the wrong size.
    pub struct WrongSizeState {
        pub stamp_seq: u64,
    }
}

impl Stamped for WrongSizeState {
    fn stamp(&self) -> &Stamp {
        unreachable!("never sent")
    }
    fn stamp_mut(&mut self) -> &mut Stamp {
        unreachable!("never sent")
    }
}

#[test]
fn a_peer_with_the_wrong_message_size_is_refused_with_an_error_naming_the_topic() {
    let ns = namespace("wrong-size");
    let _sweep = Sweep(vec![ns.clone()]);
    let graph = Bus::open("graph", &ns).unwrap();
    let states = graph.publisher(&ROV_STATE).unwrap();
    let inbox = graph.subscriber(&ROV_STATE).unwrap();
    let peer = Bus::open("peer", &ns).unwrap();
    let wrong = topics::Topic::<WrongSizeState>::new("rov/state", topics::Qos::STREAM);
    let Err(err) = peer.publisher(&wrong) else {
        panic!("a publisher of the wrong size was let in");
    };
    let err = err.to_string();
    assert!(err.contains("rov/state"), "{err}");
    assert!(peer.subscriber(&wrong).is_err());
    // The graph's own topic is untouched.
    states.send(&RovState::zeroed()).unwrap();
    assert!(inbox.receive().unwrap().is_some());
}
