//! Controllers that turn the planner's reference into body-frame forces, and the control
//! service's node that answers each vehicle state with one. No IPC here; `react-control`
//! wires the node to `rov/state`, `planner/reference` and `control/wrench`.

mod error;
pub mod mpc;
pub mod node;
pub mod pd;

pub use error::Error;
