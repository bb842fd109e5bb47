//! Coverage-path sources: each turns its inputs into the ordered inspection waypoints that the
//! planner follows. No IPC here; `react-coverage` publishes what these compute, and
//! `react coverage plan` saves it.

mod error;
pub mod fc_planner;
pub mod helix;
pub mod plan;
pub mod sources;
pub mod tour;
pub mod viewpoints;

pub use error::Error;
