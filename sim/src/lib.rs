//! The simulated world of the REACT graph: vehicle dynamics (no IPC here).

pub mod dynamics;
