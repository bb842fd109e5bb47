//! Micro-benchmark of one MPC solve (N = 20, the BlueROV2's model), warm-started as in a run,
//! the vehicle 0.5 m off a reference that moves at 0.5 m/s: `cargo bench -p react-control`.
//! The graph's end-to-end control latency is in `react profile`.

use nalgebra::Vector3;
use react_control::mpc::{Mpc, MpcConfig, Reference};
use react_vehicle::{Params, VehicleState};

fn main() {
    divan::main();
}

#[divan::bench]
fn solve(bencher: divan::Bencher) {
    let mut mpc = Mpc::new(Params::BLUEROV2, MpcConfig::default()).expect("the default MPC");
    let config = *mpc.config();
    let reference: Vec<Reference> = (0..config.horizon)
        .map(|k| Reference {
            position: Vector3::new(0.5 + 0.5 * config.dt * k as f64, 0.0, 1.5),
            yaw: 0.0,
            velocity: Vector3::new(0.5, 0.0, 0.0),
        })
        .collect();
    let state = VehicleState::at_rest([0.0, 0.0, 1.5], 0.0);
    mpc.solve(&state, &reference);
    bencher.bench_local(move || divan::black_box(mpc.solve(&state, &reference)));
}
