//! The cable's physical parameters and how it is paid out.

use crate::Error;

/// Density of sea water (kg/m³).
pub const WATER_DENSITY: f64 = 1025.0;

/// The physical parameters of a cable.
///
/// The defaults are a BlueROV2-class tether (Blue Robotics' Fathom Slim): 7.6 mm across,
/// about neutrally buoyant, with a Kevlar strength member.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableParams {
    /// Outer diameter (m).
    pub diameter: f64,
    /// Mass per metre in air (kg/m); the water it carries along is added to it.
    pub mass_per_m: f64,
    /// Net weight in water per metre (N/m): positive sinks (+z, NED), negative floats.
    pub weight_per_m: f64,
    /// Axial stiffness EA (N).
    pub ea: f64,
    /// Internal damping as a fraction of each segment's critical damping (MoorDyn's
    /// negative-BA convention).
    pub damping_ratio: f64,
    /// Drag coefficients across and along the cable (MoorDyn's `Cdn` and `Cdt`, on the
    /// diameter and on the circumference).
    pub drag_normal: f64,
    pub drag_tangential: f64,
    /// Static and kinetic Coulomb friction at contacts.
    pub friction_static: f64,
    pub friction_kinetic: f64,
    /// How far a node's centre keeps from every surface (m): the cable's radius by default.
    /// A larger value models a cable that must keep a margin, as the taut model's clearance.
    pub contact_radius: f64,
    /// The longest segment (m): a cable of length L has ⌈L / this⌉ segments.
    pub segment_length: f64,
}

impl Default for CableParams {
    fn default() -> Self {
        let diameter = 0.0076;
        CableParams {
            diameter,
            mass_per_m: 0.048,
            weight_per_m: 0.01,
            ea: 2.0e5,
            damping_ratio: 0.8,
            drag_normal: 1.2,
            drag_tangential: 0.008,
            friction_static: 0.3,
            friction_kinetic: 0.25,
            contact_radius: 0.5 * diameter,
            segment_length: 1.0 / 30.0,
        }
    }
}

impl CableParams {
    /// The same cable without friction.
    pub fn frictionless(self) -> Self {
        CableParams {
            friction_static: 0.0,
            friction_kinetic: 0.0,
            ..self
        }
    }

    /// Friction μ, kinetic taken as 0.8 of static as for polymer jackets on steel.
    pub fn with_friction(self, mu: f64) -> Self {
        CableParams {
            friction_static: mu,
            friction_kinetic: 0.8 * mu,
            ..self
        }
    }

    /// Mass per metre including the water the cable carries along (added mass Cₐ = 1).
    pub fn moving_mass_per_m(&self) -> f64 {
        self.mass_per_m + WATER_DENSITY * std::f64::consts::PI * self.diameter.powi(2) / 4.0
    }

    /// Refuses parameters a cable cannot have, naming the first that is wrong.
    pub fn check(&self) -> Result<(), Error> {
        let positive = [
            ("diameter", self.diameter),
            ("mass per metre", self.mass_per_m),
            ("EA", self.ea),
            ("contact radius", self.contact_radius),
            ("segment length", self.segment_length),
        ];
        let non_negative = [
            ("damping ratio", self.damping_ratio),
            ("normal drag coefficient", self.drag_normal),
            ("tangential drag coefficient", self.drag_tangential),
            ("static friction", self.friction_static),
            ("kinetic friction", self.friction_kinetic),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::NotPositive { name, value });
            }
        }
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::Negative { name, value });
            }
        }
        if !self.weight_per_m.is_finite() {
            return Err(Error::NotFinite {
                name: "weight per metre",
            });
        }
        if self.friction_kinetic > self.friction_static {
            return Err(Error::KineticOverStatic {
                kinetic: self.friction_kinetic,
                stat: self.friction_static,
            });
        }
        Ok(())
    }
}

/// How the cable is paid out from the deployment point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Payout {
    /// A fixed length, as a cable tied off at the anchor.
    Fixed,
    /// A tether management system: a winch at the anchor whose drum is pulled in with
    /// `holding_n` and turned out by the cable's tension, at most `speed` m/s either way,
    /// keeping between `min_length` and `max_length` deployed.
    Winch {
        holding_n: f64,
        speed: f64,
        min_length: f64,
        max_length: f64,
    },
}

impl Payout {
    /// Refuses a winch that cannot be: a holding force or speed not above zero, or lengths
    /// not with 0 < shortest ≤ longest.
    pub fn check(&self) -> Result<(), Error> {
        let Payout::Winch {
            holding_n,
            speed,
            min_length,
            max_length,
        } = *self
        else {
            return Ok(());
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(holding_n) {
            return Err(Error::BadWinch {
                what: "holding force must be positive",
            });
        }
        if !positive(speed) {
            return Err(Error::BadWinch {
                what: "speed must be positive",
            });
        }
        if !(positive(min_length) && positive(max_length) && min_length <= max_length) {
            return Err(Error::BadWinch {
                what: "longest length must be at least its shortest (0.1 m)",
            });
        }
        Ok(())
    }

    /// A winch holding 2 N that moves at up to 1 m/s, up to `max_length`.
    pub fn winch(max_length: f64) -> Self {
        Payout::Winch {
            holding_n: 2.0,
            speed: 1.0,
            min_length: 0.1,
            max_length,
        }
    }
}
