//! The errors of the camera coverage model: camera settings out of range, a scene mesh that
//! cannot be ray cast, a saved tally of another surface. One variant per kind of failure,
//! each displayed as the one-line message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A command-line aspect ratio that is neither `W:H` nor a positive number.
    #[error("'{text}' is not an aspect ratio like 4:3")]
    NotAspect { text: String },
    /// A horizontal field of view outside (0, 180) degrees.
    #[error("--hfov {hfov}: must be between 0 and 180 degrees")]
    Hfov { hfov: f64 },
    /// A camera range that is not finite and above zero.
    #[error("--range {range}: must be positive")]
    Range { range: f64 },
    /// A scene mesh parry3d refuses for occlusion ray casts.
    #[error("the scene mesh: {source}")]
    SceneMesh {
        #[source]
        source: parry3d::shape::TriMeshBuilderError,
    },
    /// A saved tally whose triangle count is not the surface's.
    #[error("{seen} triangles seen of a surface of {triangles}")]
    SeenCount { seen: usize, triangles: usize },
}
