//! The simulated world of the REACT graph: vehicle dynamics, camera coverage, and the world
//! that steps them with a physical tether and contact (no IPC here).

pub mod camera;
pub mod dynamics;
pub mod snapshot;
pub mod world;
