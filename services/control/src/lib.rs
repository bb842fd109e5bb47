//! Controllers that turn the planner's reference into body-frame forces, and the control
//! service's node that answers each vehicle state with one, and the failsafe that takes over
//! when the planner falls silent. No IPC here; `react-control` wires the node to
//! `rov/state`, `planner/reference`, `tether/path`, `control/wrench` and `graph/events`.

mod error;
pub mod failsafe;
pub mod mpc;
pub mod node;
pub mod pd;

pub use error::Error;
