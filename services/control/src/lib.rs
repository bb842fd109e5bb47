//! Controllers that turn the planner's reference into body-frame forces. No IPC here.

pub mod mpc;
pub mod pd;
