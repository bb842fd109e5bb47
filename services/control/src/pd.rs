//! A saturated PD position and heading controller with buoyancy feed-forward, on the same
//! BlueROV2 parameters as the MPC: `react-control --controller pd`, a simple reference to
//! compare the MPC with.

use nalgebra::Vector3;
use react_vehicle::{Params, VehicleState, wrap_angle};

/// Gains of the PD controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    pub kp: f64,
    pub kd: f64,
    pub kp_yaw: f64,
    pub kd_yaw: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            kp: 20.0,
            kd: 25.0,
            kp_yaw: 2.0,
            kd_yaw: 1.0,
        }
    }
}

/// The body-frame command [Fx, Fy, Fz, Mz] that drives `state` towards the reference.
pub fn command(
    params: &Params,
    gains: &Gains,
    state: &VehicleState,
    target: Vector3<f64>,
    target_yaw: f64,
) -> [f64; 4] {
    let psi = state.eta[3];
    let (sin, cos) = psi.sin_cos();
    let error = target - state.position();
    // Body-frame position error and velocity.
    let e_body = Vector3::new(
        cos * error.x + sin * error.y,
        -sin * error.x + cos * error.y,
        error.z,
    );
    let v_body = state.nu.xyz();
    let force = e_body * gains.kp - v_body * gains.kd;
    let yaw_moment = gains.kp_yaw * wrap_angle(target_yaw - psi) - gains.kd_yaw * state.nu[3];
    // Cancel the net buoyancy (weight minus buoyancy acts along +z) so the vehicle holds
    // depth without a steady error.
    let heave = force.z - params.net_weight();
    params.saturate([force.x, force.y, heave, yaw_moment])
}

#[cfg(test)]
mod tests {
    use super::*;
    use react_vehicle::{Surroundings, step};

    #[test]
    fn reaches_a_step_target_and_holds_it_within_limits() {
        let p = Params::BLUEROV2;
        let mut s = VehicleState::at_rest([0.0, 0.0, 2.0], 0.0);
        let target = Vector3::new(2.0, -1.0, 1.5);
        for _ in 0..(40.0 / 0.05) as usize {
            let tau = command(&p, &Gains::default(), &s, target, 1.0);
            for (v, limit) in tau.iter().zip(p.limits) {
                assert!(v.abs() <= limit);
            }
            s = step(&p, &s, &tau, &Surroundings::default(), 0.05).yaw_wrapped();
        }
        assert!((s.position() - target).norm() < 0.05, "{:?}", s.position());
        assert!((s.eta[3] - 1.0).abs() < 0.05);
    }
}
