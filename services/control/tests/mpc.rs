//! The MPC on the sim's own BlueROV2 model: a step in position, path tracking at 0.3 m/s,
//! saturation, a turn across ±π, and the fallback.

use nalgebra::Vector3;
use react_control::mpc::{Mpc, MpcConfig, Reference, Status, approach};
use react_vehicle::{Params, Surroundings, VehicleState, step, wrap_angle};

const DT: f64 = 0.05;
const P: Params = Params::BLUEROV2;

fn within_limits(force: &[f64; 4]) -> bool {
    force.iter().zip(P.limits).all(|(f, l)| f.abs() <= l + 1e-6)
}

/// Runs the closed loop for `seconds`, the reference from `reference(t, state)`.
fn closed_loop(
    mut state: VehicleState,
    seconds: f64,
    mut reference: impl FnMut(f64, &VehicleState) -> Vec<Reference>,
    mut each: impl FnMut(f64, &VehicleState, &[f64; 4]),
) -> (VehicleState, Mpc) {
    let mut mpc = Mpc::new(P, MpcConfig::default()).unwrap();
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let command = mpc.solve(&state, &reference(t, &state));
        assert_eq!(command.status, Status::Solved, "at t = {t}");
        assert!(within_limits(&command.force), "{:?}", command.force);
        each(t, &state, &command.force);
        state = step(&P, &state, &command.force, &Surroundings::default(), DT).yaw_wrapped();
    }
    (state, mpc)
}

#[test]
fn a_one_metre_step_settles_within_five_seconds_within_the_limits() {
    let target = Vector3::new(1.0, 0.0, 2.0);
    let start = VehicleState::at_rest([0.0, 0.0, 2.0], 0.0);
    let config = MpcConfig::default();
    let mut settled_at = None;
    closed_loop(
        start,
        15.0,
        |_, s| approach(s.position(), target, 0.0, 0.5, &config),
        |t, s, _| {
            let close = (s.position() - target).norm() < 0.05 && s.nu.xyz().norm() < 0.05;
            if close && settled_at.is_none() {
                settled_at = Some(t);
            } else if !close {
                settled_at = None;
            }
        },
    );
    let t = settled_at.expect("settled");
    eprintln!("1 m step settled (within 5 cm, 5 cm/s) after {t:.2} s");
    assert!(t < 5.0, "settled after {t} s");
}

#[test]
fn a_path_at_three_tenths_of_a_metre_a_second_is_tracked_within_a_decimetre() {
    // A horizontal circle of 2 m radius at 0.3 m/s, facing along the path, from on it.
    let (radius, speed) = (2.0, 0.3);
    let omega = speed / radius;
    let at = |t: f64| Vector3::new(radius * (omega * t).cos(), radius * (omega * t).sin(), 2.0);
    let heading = |t: f64| wrap_angle(omega * t + std::f64::consts::FRAC_PI_2);
    let config = MpcConfig::default();
    let mut start = VehicleState::at_rest([radius, 0.0, 2.0], heading(0.0));
    start.nu[0] = speed;
    let mut squared = Vec::new();
    closed_loop(
        start,
        40.0,
        |t, _| {
            (1..=config.horizon)
                .map(|k| {
                    let tk = t + k as f64 * config.dt;
                    Reference {
                        position: at(tk),
                        yaw: heading(tk),
                        velocity: Vector3::new(-(omega * tk).sin(), (omega * tk).cos(), 0.0)
                            * speed,
                    }
                })
                .collect()
        },
        |t, s, _| {
            if t > 2.0 {
                squared.push((s.position() - at(t)).norm_squared());
            }
        },
    );
    let rmse = (squared.iter().sum::<f64>() / squared.len() as f64).sqrt();
    eprintln!("circle at 0.3 m/s: RMSE {rmse:.4} m");
    assert!(rmse < 0.1, "RMSE {rmse} m");
}

#[test]
fn far_targets_saturate_the_thrusters_but_never_exceed_them() {
    let target = Vector3::new(10.0, -10.0, 8.0);
    let start = VehicleState::at_rest([0.0, 0.0, 1.0], 0.0);
    let mut saturated = false;
    closed_loop(
        start,
        3.0,
        |_, s| approach(s.position(), target, 2.5, 5.0, &MpcConfig::default()),
        |_, _, force| {
            saturated |= force
                .iter()
                .zip(P.limits)
                .any(|(f, l)| (f.abs() - l).abs() < 1e-3);
        },
    );
    assert!(saturated, "a 5 m/s demand should saturate some thruster");
}

#[test]
fn a_turn_across_pi_takes_the_short_way() {
    // From 170° to −170°: 20° through ±180°, not 340° back through 0.
    let start = VehicleState::at_rest([0.0, 0.0, 2.0], 170f64.to_radians());
    let goal = -170f64.to_radians();
    let mut min_abs = f64::INFINITY;
    let (end, _) = closed_loop(
        start,
        8.0,
        |_, s| approach(s.position(), s.position(), goal, 0.3, &MpcConfig::default()),
        |_, s, _| min_abs = min_abs.min(s.eta[3].abs()),
    );
    assert!(
        wrap_angle(end.eta[3] - goal).abs() < 0.02,
        "ended at {}",
        end.eta[3]
    );
    assert!(min_abs > 150f64.to_radians(), "swung through {min_abs} rad");
}

#[test]
fn a_non_finite_state_falls_back_to_holding_and_is_counted() {
    let mut mpc = Mpc::new(P, MpcConfig::default()).unwrap();
    let mut state = VehicleState::at_rest([0.0, 0.0, 2.0], 0.0);
    state.nu[0] = f64::NAN;
    let reference = approach(Vector3::zeros(), Vector3::zeros(), 0.0, 0.3, mpc.config());
    let command = mpc.solve(&state, &reference);
    assert_eq!(command.status, Status::Fallback);
    assert!(command.force.iter().all(|f| f.is_finite()) && within_limits(&command.force));
    assert_eq!(mpc.failures, 1);
}
