//! The errors of the controller: its command line, the MPC's settings, and a saved state it
//! cannot go on from. One variant per kind of failure, each displayed as the one-line
//! message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A flag out of range.
    #[error(transparent)]
    Shared(#[from] shared_types::Error),
    #[error("MPC horizon {horizon} and step {dt} s are unusable")]
    UnusableMpc { horizon: usize, dt: f64 },
    #[error("--home-offset must be zero or more, not {value}")]
    NegativeOffset { value: f64 },
    #[error("--home-after-s must be longer than --hold-after-ms")]
    HomeBeforeHold,
    #[error("not a wrench")]
    NotAWrench,
    #[error("the warm start is not finite or longer than the horizon")]
    BadWarmStart,
    #[error("the failsafe's saved state has a position that is not finite")]
    BadFailsafe,
}
