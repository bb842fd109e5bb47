//! The mapping service's node: the scene's SDF built (or read back from the cache) by
//! `react-sdf`, grown by the obstacle points that arrive. No IPC here; `react-mapping` wires
//! it to `map/points` and `map/sdf`.

mod error;
pub mod node;

pub use error::Error;
