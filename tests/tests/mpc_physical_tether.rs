//! The physical tether stops the vehicle: commanded around the pipe by the MPC with
//! L_phys = 4 m, the vehicle's progress stops once the taut tether reaches 4 m, and the
//! tether never stretches past it by more than the thrust can pull against its stiffness.
//! It all happens in the middle of the pipe, deployed beside it: a frictionless tether
//! wrapped near a free end slips off it, and then nothing holds the vehicle.

use nalgebra::Vector3;
use react_control::mpc::{Mpc, MpcConfig, Reference};
use react_sdf::map::{BuildOptions, obtain};
use react_sim::world::{PhysicalTether, World};
use react_tether_model::taut::TetherParams;
use react_vehicle::{Params, VehicleState};

const L_PHYS: f64 = 4.0;

/// A helix about the pipe's axis (x, at depth 1.5 m), 1 m out, by its angle: from 0.3 m
/// before the pipe's middle, 1 cm along it per radian.
fn helix(theta: f64) -> Vector3<f64> {
    Vector3::new(-0.3 + theta / 100.0, theta.cos(), 1.5 + theta.sin())
}

/// The angle of `p` about the pipe's axis, on the branch nearest `near`.
fn angle_near(p: &Vector3<f64>, near: f64) -> f64 {
    let a = (p.z - 1.5).atan2(p.y);
    near + react_vehicle::wrap_angle(a - near)
}

#[test]
fn a_vehicle_circling_the_pipe_stops_when_the_taut_tether_reaches_its_length() {
    let map = obtain(
        "scene:pipe",
        &BuildOptions {
            margin: 3.0,
            ..BuildOptions::default()
        },
        None,
    )
    .unwrap();
    let start = helix(0.0);
    let mut world = World::new(
        Params::BLUEROV2,
        VehicleState::at_rest(start.into(), std::f64::consts::FRAC_PI_2),
        0.05,
    );
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    world.tether = Some(PhysicalTether::new(
        Vector3::new(-0.3, 1.5, 1.5),
        L_PHYS,
        params,
    ));
    world.map = Some(map.grid);
    let mut mpc = Mpc::new(Params::BLUEROV2, MpcConfig::default()).unwrap();
    let config = *mpc.config();
    let (mut stuck_at, mut longest) = (None, 0.0f64);
    // Progress round the pipe (rad, unwrapped) after each step.
    let mut progress: Vec<(f64, f64)> = Vec::new();
    let mut theta = 0.0;
    for k in 0..1800 {
        let t = k as f64 * 0.05;
        // A path follower's command: the helix from 0.3 rad ahead of where the vehicle is,
        // at 0.3 m/s, so the vehicle is always asked to go on round the pipe.
        let reference: Vec<Reference> = (1..=config.horizon)
            .map(|i| {
                let ahead = theta + 0.3 + 0.03 * i as f64;
                let tangent = (helix(ahead + 1e-4) - helix(ahead)).normalize();
                Reference {
                    position: helix(ahead),
                    yaw: std::f64::consts::FRAC_PI_2,
                    velocity: tangent * 0.3,
                }
            })
            .collect();
        let command = mpc.solve(&world.state, &reference);
        let report = world.step(command.force, 0.0);
        theta = angle_near(&world.state.position(), theta);
        let length = world.tether.as_ref().unwrap().model.length();
        longest = longest.max(length);
        if report.tether_taut && stuck_at.is_none() {
            stuck_at = Some(t);
        }
        progress.push((t, theta));
        // Held back and pulled round the pipe, it may touch it; contact keeps it outside.
        let clear = world
            .map
            .as_ref()
            .unwrap()
            .view()
            .distance(world.state.position());
        assert!(clear > 0.0, "the vehicle went into the pipe at t = {t:.2}");
    }
    let stuck_at = stuck_at.expect("the tether never became taut");
    eprintln!(
        "taut at t = {stuck_at:.2} s; longest taut path {longest:.3} m; {} steps in contact",
        world.collisions
    );
    // The thrust (at most about 80 N) against a 2000 N/m cable: centimetres of stretch.
    assert!(
        longest < L_PHYS + 0.1,
        "the tether stretched to {longest} m"
    );
    // Once the cable has settled against the pipe (5 s after it went taut; it slides some
    // 9 cm as it does) to the end, 60 s on, the vehicle goes no further round the pipe,
    // however hard it is asked to.
    let held: Vec<f64> = progress
        .iter()
        .filter(|(t, _)| *t >= stuck_at + 5.0)
        .map(|&(_, a)| a)
        .collect();
    assert!(held.len() > 600, "held for only {} ticks", held.len());
    let further = held
        .iter()
        .map(|a| a - held[0])
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!("progress round the pipe while held: {further:.3} rad");
    assert!(
        further < 0.02,
        "the vehicle went {further} rad further round the pipe"
    );
    let before = progress
        .iter()
        .find(|(t, _)| *t >= stuck_at - 10.0)
        .unwrap()
        .1;
    assert!(
        held[0] - before > 1.0,
        "the vehicle was making progress before the tether held it"
    );
}
