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

/// The pipe's map and a vehicle at the helix's start, facing along it.
fn world_at_the_pipe() -> World {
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
    world.map = Some(map.grid);
    world
}

/// The deployment point, beside the middle of the pipe.
const ANCHOR: [f64; 3] = [-0.3, 1.5, 1.5];

/// What flying round the pipe for 90 s showed.
struct Flight {
    /// When the state first said the tether was taut (s).
    stuck_at: f64,
    /// The longest the tether got (m).
    longest: f64,
    /// Progress round the pipe (rad, unwrapped) after each step, by time.
    progress: Vec<(f64, f64)>,
}

/// The MPC asks the vehicle to go on round the pipe for 90 s; `length` reads the tether.
fn fly_round(world: &mut World, length: impl Fn(&World) -> f64) -> Flight {
    let mut mpc = Mpc::new(Params::BLUEROV2, MpcConfig::default()).unwrap();
    let config = *mpc.config();
    let (mut stuck_at, mut longest) = (None, 0.0f64);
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
        longest = longest.max(length(world));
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
    Flight {
        stuck_at: stuck_at.expect("the tether never became taut"),
        longest,
        progress,
    }
}

/// From `settle` s after the tether went taut to the end, how much further round the pipe
/// the vehicle went (rad), after going more than a radian in the 10 s before.
fn progress_while_held(flight: &Flight, settle: f64) -> f64 {
    let held: Vec<f64> = flight
        .progress
        .iter()
        .filter(|(t, _)| *t >= flight.stuck_at + settle)
        .map(|&(_, a)| a)
        .collect();
    assert!(held.len() > 600, "held for only {} ticks", held.len());
    let before = flight
        .progress
        .iter()
        .find(|(t, _)| *t >= flight.stuck_at - 10.0)
        .unwrap()
        .1;
    assert!(
        held[0] - before > 1.0,
        "the vehicle was making progress before the tether held it"
    );
    held.iter()
        .map(|a| a - held[0])
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn a_vehicle_circling_the_pipe_stops_when_the_taut_tether_reaches_its_length() {
    let mut world = world_at_the_pipe();
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    world.tether = Some(PhysicalTether::new(Vector3::from(ANCHOR), L_PHYS, params));
    let flight = fly_round(&mut world, |w| w.tether.as_ref().unwrap().model.length());
    eprintln!(
        "taut at t = {:.2} s; longest taut path {:.3} m; {} steps in contact",
        flight.stuck_at, flight.longest, world.collisions
    );
    // The thrust (at most about 80 N) against a 2000 N/m cable: centimetres of stretch.
    assert!(
        flight.longest < L_PHYS + 0.1,
        "the tether stretched to {} m",
        flight.longest
    );
    // Once the cable has settled against the pipe (5 s after it went taut; it slides some
    // 9 cm as it does) to the end, 60 s on, the vehicle goes no further round the pipe,
    // however hard it is asked to.
    let further = progress_while_held(&flight, 5.0);
    eprintln!("progress round the pipe while held: {further:.3} rad");
    assert!(
        further < 0.02,
        "the vehicle went {further} rad further round the pipe"
    );
}

/// The same with the physical cable (`react-cable`, 4 m, μ = 0.3) as the tether: it wraps the
/// pipe, goes taut, and holds the vehicle back by its own tension.
#[test]
fn the_physical_cable_holds_back_a_vehicle_circling_the_pipe() {
    let mut world = world_at_the_pipe();
    let params = react_cable::CableParams::default().with_friction(0.3);
    let anchor = Vector3::from(ANCHOR);
    let cable = react_cable::Cable::new(anchor, world.state.position(), L_PHYS, params).unwrap();
    world.cable = Some(react_sim::world::CableTether {
        cable,
        anchor,
        attach: Vector3::zeros(),
    });
    let flight = fly_round(&mut world, |w| {
        w.cable.as_ref().unwrap().cable.stretched_length()
    });
    eprintln!(
        "cable taut at t = {:.2} s; longest {:.3} m; {} steps in contact",
        flight.stuck_at, flight.longest, world.collisions
    );
    // EA = 2·10⁵ N: the thrust stretches 4 m of it by millimetres, the snatch as it goes
    // taut by centimetres.
    assert!(
        flight.longest < L_PHYS * 1.01,
        "the cable stretched to {} m",
        flight.longest
    );
    let further = progress_while_held(&flight, 5.0);
    eprintln!("progress round the pipe while held: {further:.3} rad");
    assert!(
        further < 0.05,
        "the vehicle went {further} rad further round the pipe"
    );
}
