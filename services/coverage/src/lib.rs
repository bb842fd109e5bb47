//! Coverage-path sources: each turns its inputs into the ordered inspection waypoints that the
//! planner follows. No IPC here; `react-coverage` publishes what these compute.

pub mod helix;
