//! BlueROV2 dynamics in 4 DOF (surge, sway, heave, yaw), Fossen form, integrated with RK4.
//!
//! M ν̇ + C(ν) ν + D(ν) ν + g = τ, with η = (x, y, z, ψ) in NED and ν = (u, v, w, r) in the
//! body frame. Roll and pitch are passively stable on the BlueROV2 and left out, as in the
//! authors' model. Parameters are those published for the vehicle.

use nalgebra::{Vector3, Vector4};

/// Physical parameters of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub mass: f64,
    /// Buoyancy force (N), upwards.
    pub buoyancy: f64,
    pub gravity: f64,
    pub izz: f64,
    /// Added-mass derivatives X_u̇, Y_v̇, Z_ẇ, N_ṙ (negative).
    pub added_mass: [f64; 4],
    /// Linear damping X_u, Y_v, Z_w, N_r (negative).
    pub linear_damping: [f64; 4],
    /// Quadratic damping X_u|u|, Y_v|v|, Z_w|w|, N_r|r| (negative).
    pub quadratic_damping: [f64; 4],
    /// Input limits |Fx|, |Fy|, |Fz| (N), |Mz| (N·m).
    pub limits: [f64; 4],
}

impl Params {
    /// The BlueROV2 (heavy-configuration-free, standard frame) of the authors' model.
    pub const BLUEROV2: Params = Params {
        mass: 11.4,
        buoyancy: 1026.0 * 0.0115 * 9.82,
        gravity: 9.82,
        izz: 0.245,
        added_mass: [-2.6, -18.5, -13.3, -0.28],
        linear_damping: [-0.09, -0.26, -0.19, -4.64],
        quadratic_damping: [-34.96, -103.25, -74.23, -0.43],
        limits: [80.0, 80.0, 160.0, 160.0],
    };

    /// Weight minus buoyancy (N): negative means the vehicle floats up.
    pub fn net_weight(&self) -> f64 {
        self.mass * self.gravity - self.buoyancy
    }

    /// Diagonal of the inertia matrix including added mass.
    pub fn inertia(&self) -> [f64; 4] {
        let m = self.mass;
        let a = self.added_mass;
        [m - a[0], m - a[1], m - a[2], self.izz - a[3]]
    }

    /// The vehicle as it really is when the model is off by `factor` (0.1 is 10 %): mass,
    /// added mass and damping all scaled by 1 + factor, buoyancy and limits unchanged. The
    /// sim's plant for model-mismatch runs, while the controller keeps the nominal model.
    pub fn mismatched(&self, factor: f64) -> Params {
        let k = 1.0 + factor;
        Params {
            mass: self.mass * k,
            izz: self.izz * k,
            added_mass: self.added_mass.map(|v| v * k),
            linear_damping: self.linear_damping.map(|v| v * k),
            quadratic_damping: self.quadratic_damping.map(|v| v * k),
            ..*self
        }
    }

    /// Clamps a command to the thrust limits.
    pub fn saturate(&self, tau: [f64; 4]) -> [f64; 4] {
        let mut out = tau;
        for (v, limit) in out.iter_mut().zip(self.limits) {
            *v = v.clamp(-limit, limit);
        }
        out
    }
}

/// Pose and velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// x, y, z (m, NED) and ψ (rad).
    pub eta: Vector4<f64>,
    /// u, v, w (m/s, body) and r (rad/s).
    pub nu: Vector4<f64>,
}

impl VehicleState {
    pub fn at_rest(position: [f64; 3], yaw: f64) -> Self {
        VehicleState {
            eta: Vector4::new(position[0], position[1], position[2], yaw),
            nu: Vector4::zeros(),
        }
    }

    pub fn position(&self) -> Vector3<f64> {
        self.eta.xyz()
    }

    /// The state with its yaw wrapped to (-π, π].
    pub fn yaw_wrapped(mut self) -> Self {
        self.eta[3] = wrap_angle(self.eta[3]);
        self
    }
}

/// What acts on the vehicle besides its thrusters, held constant over a step. The default
/// is still water and no other force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Surroundings {
    /// A world-frame force (N): the tether, a disturbance.
    pub external: Vector3<f64>,
    /// The water's velocity (world frame, m/s): damping acts on the velocity relative to the
    /// water, so a vehicle left alone drifts with the current.
    pub current: Vector3<f64>,
}

/// Time derivative of the state under body-frame command `tau` in `around`.
pub fn derivative(
    p: &Params,
    s: &VehicleState,
    tau: &[f64; 4],
    around: &Surroundings,
) -> VehicleState {
    let Surroundings { external, current } = around;
    let [u, v, w, r] = [s.nu[0], s.nu[1], s.nu[2], s.nu[3]];
    let psi = s.eta[3];
    let (sin, cos) = psi.sin_cos();
    // The current in the body frame, and the velocity through the water.
    let current_body = [
        cos * current.x + sin * current.y,
        -sin * current.x + cos * current.y,
        current.z,
        0.0,
    ];
    let eta_dot = Vector4::new(u * cos - v * sin, u * sin + v * cos, w, r);

    let m = p.mass;
    let [xa, ya, _, _] = p.added_mass;
    // Coriolis and centripetal terms, planar part: the rigid body's on the velocity over
    // ground, the added mass's (and the Munk moment) on the velocity through the water.
    let (ur, vr) = (u - current_body[0], v - current_body[1]);
    let coriolis = [
        -m * r * v + ya * r * vr,
        m * r * u - xa * r * ur,
        0.0,
        (xa - ya) * ur * vr,
    ];
    let nu = [u, v, w, r];
    let damping: [f64; 4] = std::array::from_fn(|i| {
        let relative = nu[i] - current_body[i];
        -(p.linear_damping[i] + p.quadratic_damping[i] * relative.abs()) * relative
    });
    // External world force into the body frame.
    let ext_body = [
        cos * external.x + sin * external.y,
        -sin * external.x + cos * external.y,
        external.z,
    ];
    let restoring_z = -p.net_weight();
    let inertia = p.inertia();
    let generalized = [
        tau[0] + ext_body[0],
        tau[1] + ext_body[1],
        tau[2] + ext_body[2],
        tau[3],
    ];
    let nu_dot: [f64; 4] = std::array::from_fn(|i| {
        let g = if i == 2 { restoring_z } else { 0.0 };
        (generalized[i] - coriolis[i] - damping[i] - g) / inertia[i]
    });
    VehicleState {
        eta: eta_dot,
        nu: Vector4::from(nu_dot),
    }
}

/// One RK4 step of `dt` seconds with the command and the surroundings held constant. Yaw is
/// left continuous, which is what a predictive controller linearises (a wrapped yaw jumps by
/// 2π); [`VehicleState::yaw_wrapped`] gives the state as the world reports it.
pub fn step(
    p: &Params,
    s: &VehicleState,
    tau: &[f64; 4],
    around: &Surroundings,
    dt: f64,
) -> VehicleState {
    let add = |a: &VehicleState, k: &VehicleState, h: f64| VehicleState {
        eta: a.eta + k.eta * h,
        nu: a.nu + k.nu * h,
    };
    let f = |s: &VehicleState| derivative(p, s, tau, around);
    let k1 = f(s);
    let k2 = f(&add(s, &k1, dt / 2.0));
    let k3 = f(&add(s, &k2, dt / 2.0));
    let k4 = f(&add(s, &k3, dt));
    VehicleState {
        eta: s.eta + (k1.eta + k2.eta * 2.0 + k3.eta * 2.0 + k4.eta) * (dt / 6.0),
        nu: s.nu + (k1.nu + k2.nu * 2.0 + k3.nu * 2.0 + k4.nu) * (dt / 6.0),
    }
}

/// Wraps an angle to (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let wrapped =
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if wrapped == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Params = Params::BLUEROV2;
    const DT: f64 = 0.05;

    fn run(tau: [f64; 4], seconds: f64) -> VehicleState {
        let mut s = VehicleState::at_rest([0.0, 0.0, 2.0], 0.0);
        for _ in 0..(seconds / DT) as usize {
            s = step(&P, &s, &tau, &Surroundings::default(), DT).yaw_wrapped();
        }
        s
    }

    /// Terminal speed where linear plus quadratic damping balance the force.
    fn terminal(force: f64, linear: f64, quadratic: f64) -> f64 {
        let (a, b) = (-quadratic, -linear);
        (-b + (b * b + 4.0 * a * force.abs()).sqrt()) / (2.0 * a) * force.signum()
    }

    #[test]
    fn zero_input_drifts_up_at_the_net_buoyancy_terminal_speed() {
        let s = run([0.0; 4], 60.0);
        // Net buoyancy 3.91 N upwards, i.e. towards negative z in NED.
        let expected = terminal(P.net_weight(), P.linear_damping[2], P.quadratic_damping[2]);
        assert!(expected < 0.0);
        assert!(
            (s.nu[2] - expected).abs() < 1e-6,
            "{} vs {expected}",
            s.nu[2]
        );
        assert!(s.eta[2] < 2.0);
        assert!(s.nu[0].abs() < 1e-12 && s.nu[1].abs() < 1e-12);
    }

    #[test]
    fn a_constant_surge_force_converges_to_the_analytic_terminal_velocity() {
        for force in [5.0, 20.0, 80.0] {
            let s = run([force, 0.0, 0.0, 0.0], 60.0);
            let expected = terminal(force, P.linear_damping[0], P.quadratic_damping[0]);
            assert!(
                (s.nu[0] - expected).abs() < 1e-6,
                "{force} N: {} vs {expected}",
                s.nu[0]
            );
        }
    }

    #[test]
    fn kinetic_energy_never_grows_without_input() {
        let inertia = P.inertia();
        let energy = |s: &VehicleState| {
            (0..4)
                .map(|i| 0.5 * inertia[i] * s.nu[i] * s.nu[i])
                .sum::<f64>()
        };
        let mut s = VehicleState {
            eta: Vector4::new(0.0, 0.0, 2.0, 0.0),
            nu: Vector4::new(1.5, -1.0, 0.0, 2.0),
        };
        // Neutral buoyancy so only damping and the (energy-neutral) Coriolis terms act.
        let neutral = Params {
            buoyancy: P.mass * P.gravity,
            ..P
        };
        let mut last = energy(&s);
        for _ in 0..2000 {
            s = step(&neutral, &s, &[0.0; 4], &Surroundings::default(), DT).yaw_wrapped();
            let e = energy(&s);
            assert!(e <= last + 1e-12, "energy grew from {last} to {e}");
            last = e;
        }
        assert!(last < 1e-3);
    }

    #[test]
    fn yaw_stays_wrapped() {
        let s = run([0.0, 0.0, 0.0, 2.0], 30.0);
        assert!(s.eta[3] > -std::f64::consts::PI && s.eta[3] <= std::f64::consts::PI);
        assert!(s.nu[3] > 0.1);
        assert_eq!(wrap_angle(3.0 * std::f64::consts::PI), std::f64::consts::PI);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
    }
}
