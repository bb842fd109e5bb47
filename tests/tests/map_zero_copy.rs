//! The map crosses processes without a copy: a second process's view of `map/sdf` points
//! into the shared memory the publisher wrote, and obstacle points sent on `map/points` come
//! back as a republished, grown map.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use react_e2e::*;
use react_sdf::sdf::SdfRef;
use shared_types::bus::MapView;
use shared_types::topics::MAP_POINTS;
use shared_types::{Bus, Namespace, ObstaclePoints};

/// The file of the shared-memory mapping of this process that holds `address`.
fn mapping_of(address: usize) -> Option<String> {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    maps.lines().find_map(|line| {
        let mut fields = line.split_whitespace();
        let (start, end) = fields.next()?.split_once('-')?;
        let (start, end) = (
            usize::from_str_radix(start, 16).ok()?,
            usize::from_str_radix(end, 16).ok()?,
        );
        let path = fields.nth(4).unwrap_or_default();
        (start <= address && address < end).then(|| path.to_string())
    })
}

fn next_map(maps: &shared_types::bus::MapSubscriber, after_seq: u64) -> MapView {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Some(view) = maps.receive().unwrap()
            && view.header().stamp.seq > after_seq
        {
            return view;
        }
        assert!(Instant::now() < deadline, "no map after seq {after_seq}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_subscriber_reads_the_map_in_the_publishers_shared_memory_and_sees_it_grow() {
    let id = run_id("zerocopy");
    let namespace = Namespace::new(&id).unwrap();
    let mut mapping = Command::new(bin_dir().join("react-mapping"))
        .args(["--scene", "pipe", "--voxel", "0.05", "--margin", "1.0"])
        .env("REACT_NAMESPACE", &id)
        .env("REACT_NODE_ID", "mapping")
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let bus = Bus::open("probe", &namespace).unwrap();
    let maps = bus.map_subscriber().unwrap();
    let view = next_map(&maps, 0);

    // The values live in this run's iceoryx2 data segment, mapped from /dev/shm: the
    // subscriber reads the publisher's sample, not a copy on its heap.
    let values = view.values();
    let file = mapping_of(values.as_ptr() as usize).expect("the values are mapped");
    assert!(
        file.starts_with("/dev/shm/") && file.contains(&format!("rx_{id}_")),
        "the map's values are in {file:?}, not in this run's shared memory"
    );
    let field = SdfRef::new(view.header(), values).unwrap();
    assert_eq!(
        field.values().as_ptr(),
        values.as_ptr(),
        "the view copies nothing"
    );
    // Beside the pipe's barrel: 1 m from its axis, 0.65 m from its surface.
    let beside = Vector3::new(0.0, 1.0, 1.5);
    assert!((field.distance(beside) - 0.65).abs() < 0.01);

    // An obstacle point seen 0.2 m from there: the republished map knows it.
    let updates = bus.publisher(&MAP_POINTS).unwrap();
    updates
        .send_with(|m: &mut ObstaclePoints| {
            m.stamp.seq = 41;
            m.count = 1;
            m.points[0] = [0.0, 1.2, 1.5];
        })
        .unwrap();
    let seq = view.header().stamp.seq;
    drop(view);
    let grown = next_map(&maps, seq);
    assert_eq!(grown.header().stamp.cause_seq, 41);
    let field = SdfRef::new(grown.header(), grown.values()).unwrap();
    let d = field.distance(beside);
    assert!((d - 0.2).abs() < 0.05, "distance {d} after the update");
    drop(grown);

    unsafe { libc::kill(mapping.id() as i32, libc::SIGTERM) };
    let status = mapping.wait().unwrap();
    assert!(status.success(), "react-mapping exited with {status}");
    drop((maps, updates, bus));
    // Nothing of the services is left; iceoryx2 keeps only its per-prefix management segment
    // after a clean exit, which the orchestrator sweeps (as done here).
    let left = leftover_files(&id);
    assert!(
        left.iter()
            .all(|f| f.to_string_lossy().ends_with("global_mgmt")),
        "{left:?}"
    );
    namespace.sweep_files().unwrap();
    assert!(leftover_files(&id).is_empty());
}
