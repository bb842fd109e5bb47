//! The simulated world of the REACT graph: the vehicle of `react-vehicle` stepped a tick at a
//! time with a physical tether, contact with the scene, and the coverage of `react-camera`'s
//! camera (no IPC here).

mod error;
pub mod node;
pub mod snapshot;
pub mod world;

pub use error::Error;
