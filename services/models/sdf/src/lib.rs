//! Signed distance fields of the scene: loading scene files, building grids from meshes and
//! point clouds, caching them, and querying a grid in place. No IPC here.
//!
//! `react-mapping` publishes a built grid on `map/sdf`; consumers wrap the received slice in
//! an [`sdf::SdfRef`] and query it where it lies in shared memory.

pub mod build;
pub mod cache;
mod error;
pub mod load;
pub mod map;
pub mod mesh;
pub mod scene;
pub mod sdf;
pub mod surface;

pub use error::Error;
