//! The tether of a tethered vehicle: the taut-tether model of REACT (Algorithm 1). No IPC
//! here; `react-tether` publishes what it computes.

pub mod continuity;
mod error;
pub mod points;
pub mod taut;

pub use error::Error;
