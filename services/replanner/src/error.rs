//! The errors of the replanner: its command line, and a saved state it cannot go on from.
//! One variant per kind of failure, each displayed as the one-line message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A flag out of range, a checkpoint or point log that cannot be read or written.
    #[error(transparent)]
    Shared(#[from] shared_types::Error),
    #[error("--stuck-after {value} must not be negative")]
    NegativeStuckAfter { value: f64 },
    #[error("waypoint index {index} beyond the plan's {count} waypoints")]
    WaypointBeyondPlan { index: usize, count: usize },
    #[error("a non-finite point in the track")]
    NonFiniteTrack,
    #[error("a followed path of {points} points, at point {next}, or with a non-finite point")]
    BadFollowedPath { points: usize, next: usize },
    #[error("a recovery towards no waypoint")]
    RecoveryTowardsNoWaypoint,
    #[error("no plan to resume")]
    NoPlanToResume,
    /// The planner refused the saved state; boxed because it is an [`Error`] itself.
    #[error("the saved state: {source}")]
    SavedState {
        #[source]
        source: Box<Error>,
    },
}
