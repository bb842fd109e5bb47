//! Signed distance fields of the scene: building them (no IPC) and querying a grid in place.
//!
//! `react-mapping` publishes a built grid on `map/sdf`; consumers wrap the received slice in
//! an [`sdf::SdfRef`] and query it where it lies in shared memory.

pub mod scene;
pub mod sdf;
