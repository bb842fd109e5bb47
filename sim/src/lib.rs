//! The simulated world of the REACT graph: vehicle dynamics and camera coverage (no IPC here).

pub mod camera;
pub mod dynamics;
