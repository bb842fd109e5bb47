//! The sim's world against closed forms: a vehicle left alone in a current drifts with it,
//! and seeded disturbances are reproducible.

use nalgebra::Vector3;
use react_sim::world::{Disturbance, World};
use react_vehicle::{Params, VehicleState};

#[test]
fn a_vehicle_left_alone_in_a_current_drifts_with_the_water() {
    let current = Vector3::new(0.2, -0.1, 0.0);
    let mut world = World::new(Params::BLUEROV2, VehicleState::at_rest([0.0; 3], 0.7), 0.05);
    world.disturbance = Some(Disturbance::new(current, 0.0, 1));
    // Thrust that cancels the net buoyancy, so only the current moves it.
    let hover = [0.0, 0.0, -Params::BLUEROV2.net_weight(), 0.0];
    // Ten minutes: near rest relative to the water only the small linear damping acts
    // (surge time constant (m − X_u̇) / X_u ≈ 155 s).
    for _ in 0..12_000 {
        world.step(hover, 0.0);
    }
    let (sin, cos) = world.state.eta[3].sin_cos();
    let nu = world.state.nu;
    let world_velocity = Vector3::new(nu[0] * cos - nu[1] * sin, nu[0] * sin + nu[1] * cos, nu[2]);
    assert!(
        (world_velocity - current).norm() < 1e-3,
        "{world_velocity:?}"
    );
}

#[test]
fn seeded_disturbances_repeat_and_a_mismatched_plant_differs() {
    let run = |seed: u64, mismatch: f64| {
        let mut world = World::new(
            Params::BLUEROV2.mismatched(mismatch),
            VehicleState::at_rest([0.0; 3], 0.0),
            0.05,
        );
        world.disturbance = Some(Disturbance::new(Vector3::zeros(), 5.0, seed));
        for _ in 0..200 {
            world.step([20.0, 0.0, 0.0, 0.0], 0.0);
        }
        world.state
    };
    assert_eq!(run(3, 0.0), run(3, 0.0));
    assert_ne!(run(3, 0.0), run(4, 0.0));
    // Heavier and draggier by 20 %: the same thrust makes it slower.
    assert!(run(3, 0.2).nu[0] < run(3, 0.0).nu[0]);
}

/// A sim whose physical cable has come apart (a node flung a kilometre off, as a solver
/// that lost the cable leaves it) refuses to go on, naming the tick; one whose cable is
/// whole goes on.
#[test]
fn a_sim_refuses_to_go_on_from_a_cable_that_came_apart() {
    use clap::Parser;
    use react_sim::node::{Args, Sim};
    let args = Args::parse_from([
        "react-sim",
        "--scene",
        "pipe",
        "--tether-length",
        "10",
        "--cable",
    ]);
    let mut sim = Sim::from_args(&args, shared_types::ClockMode::Lockstep).unwrap();
    assert!(sim.check_cable().is_ok());
    let cable = &mut sim.world.cable.as_mut().unwrap().cable;
    let mut state = cable.state();
    let middle = state.positions.len() / 2;
    state.positions[middle].x += 1000.0;
    cable.restore(state).unwrap();
    let refused = sim.check_cable().unwrap_err().to_string();
    assert!(
        refused.starts_with("the physical cable came apart at tick 1: "),
        "{refused}"
    );
    assert_eq!(refused.lines().count(), 1);
}
