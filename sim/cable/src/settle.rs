//! The static solve: the equilibrium of a cable with both ends held, found by stepping the
//! mission's own stepper to rest with kinetic damping (dynamic relaxation).

use nalgebra::Vector3;
use react_sdf::sdf::DistanceField;

use crate::Error;
use crate::cable::{Cable, End, Surroundings};

/// How the static solve stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleOptions {
    /// The step of the relaxation (s).
    pub dt: f64,
    /// Rest: no node faster than this (m/s) over a step.
    pub speed_tolerance: f64,
    pub max_steps: usize,
    /// Velocity kept after each step: the kinetic damping that brings the cable to rest
    /// without changing where rest is.
    pub keep: f64,
}

impl Default for SettleOptions {
    fn default() -> Self {
        SettleOptions {
            dt: 0.02,
            speed_tolerance: 1e-4,
            max_steps: 5000,
            keep: 0.9,
        }
    }
}

/// The most a cable is allowed to stretch before there is no equilibrium (a real tether
/// breaks well before).
pub const MAX_STRAIN: f64 = 0.05;

/// What the static solve reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    pub converged: bool,
    pub steps: usize,
}

/// Steps `cable` with both ends held at `anchor` and `end` until it is at rest.
pub fn settle<F: DistanceField>(
    cable: &mut Cable,
    anchor: Vector3<f64>,
    end: Vector3<f64>,
    surroundings: &Surroundings<F>,
    options: &SettleOptions,
) -> Result<Settled, Error> {
    let span = (end - anchor).norm();
    let length = cable.longest();
    if span > length * (1.0 + MAX_STRAIN) {
        return Err(Error::TooShort {
            span,
            length,
            strain_pct: 100.0 * MAX_STRAIN,
        });
    }
    if let Some(field) = surroundings.field {
        for (which, p) in [("anchor", anchor), ("end", end)] {
            if field.distance(p) < 0.0 {
                return Err(Error::InsideScene {
                    which,
                    x: p.x,
                    y: p.y,
                    z: p.z,
                });
            }
        }
    }
    for step in 1..=options.max_steps {
        cable.step(options.dt, End::Held(anchor), End::Held(end), surroundings);
        if cable.max_speed() < options.speed_tolerance
            && cable.drum_speed().abs() < options.speed_tolerance
        {
            return Ok(Settled {
                converged: true,
                steps: step,
            });
        }
        cable.damp(options.keep);
    }
    Ok(Settled {
        converged: false,
        steps: options.max_steps,
    })
}
