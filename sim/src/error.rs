//! The errors of the sim: its command line, the scene it is to build, and a saved world it
//! cannot go on from. One variant per kind of failure, each displayed as the one-line
//! message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A failure of a crate below, passed on as that crate reported it (a flag out of range,
    /// the camera's settings, saved coverage that does not fit the camera's model).
    #[error(transparent)]
    Below(Box<dyn std::error::Error + Send + Sync>),
    /// The `--scene` that does not name a map, or whose map cannot be built.
    #[error("--scene '{scene}': {source}")]
    Scene {
        scene: String,
        #[source]
        source: react_sdf::Error,
    },
    #[error("--dt {dt} must be in (0, 1] s")]
    BadDt { dt: f64 },
    #[error("--mismatch {mismatch}: must be between -0.9 and 10")]
    BadMismatch { mismatch: f64 },
    #[error("--disturbance {disturbance} N must not be negative")]
    NegativeDisturbance { disturbance: f64 },
    #[error("--friction {friction} must not be negative")]
    BadFriction { friction: f64 },
    #[error("saved with another --cable setting")]
    OtherCable,
    #[error(
        "--tether-length {length} m is shorter than the {span:.3} m from the anchor to --start"
    )]
    TetherShorterThanStart { length: f64, span: f64 },
    #[error("--tether-length needs --scene (the tether wraps around it)")]
    TetherNeedsScene,
    #[error("not a state of a running sim")]
    NotRunning,
    #[error("the saved vehicle state is not finite")]
    NonFiniteVehicle,
    #[error("saved with another scene setting (--scene)")]
    OtherScene,
    #[error("the saved tether starts elsewhere than --anchor")]
    TetherOffAnchor,
    #[error("the saved tether has fewer than two vertices")]
    TooFewTetherVertices,
    #[error("saved with another --tether-length setting")]
    OtherTetherLength,
    #[error("saved with another --current/--disturbance setting")]
    OtherDisturbance,
    #[error("{digits} hex digits of coverage for {triangles} triangles")]
    CoverageLength { digits: usize, triangles: usize },
    #[error("'{digit}' in the coverage bits is not a hex digit")]
    NotHex { digit: char },
    #[error("coverage bits past the last triangle")]
    CoveragePastEnd,
    #[error(
        "the physical cable came apart at tick {tick}: {stretched} m along its nodes, \
         {longest} m at most deployed"
    )]
    CableDiverged {
        tick: u64,
        stretched: f64,
        longest: f64,
    },
}

shared_types::passed_on!(Error: shared_types::Error, react_camera::Error, react_cable::Error);
