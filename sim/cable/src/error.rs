//! The errors of the cable: parameters it cannot have and equilibria that do not exist. One
//! variant per kind of failure, each displayed as the one-line message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cable {name} {value} must be positive")]
    NotPositive { name: &'static str, value: f64 },
    #[error("cable {name} {value} must not be negative")]
    Negative { name: &'static str, value: f64 },
    #[error("cable {name} must be a finite number")]
    NotFinite { name: &'static str },
    #[error("kinetic friction {kinetic} is above static friction {stat}")]
    KineticOverStatic { kinetic: f64, stat: f64 },
    #[error("the {which} ({x}, {y}, {z}) is not a finite point")]
    NotAPoint {
        which: &'static str,
        x: f64,
        y: f64,
        z: f64,
    },
    #[error("a cable needs 2 to 100000 segments, not {segments}")]
    Segments { segments: usize },
    #[error("the winch's {what}")]
    BadWinch { what: &'static str },
    #[error("a saved cable of another kind (parameters or payout)")]
    OtherCable,
    #[error(
        "no equilibrium: the ends are {span:.3} m apart, more than the {length:.3} m cable stretches to ({strain_pct:.1} % strain at most)"
    )]
    TooShort {
        span: f64,
        length: f64,
        strain_pct: f64,
    },
    #[error(
        "a saved cable whose nodes, lengths and tensions do not fit together or are not finite"
    )]
    BadState,
    #[error("the {which} ({x:.3}, {y:.3}, {z:.3}) is inside the scene")]
    InsideScene {
        which: &'static str,
        x: f64,
        y: f64,
        z: f64,
    },
}
