//! The lab: experiments that fly a scene with REACT and with the baseline, latency profiles
//! of recordings, their charts, and the `react bench` measurements.

pub mod bench;
pub mod charts;
mod error;
pub mod experiment;
pub mod map_args;
pub mod profile;
pub mod recorded_run;
pub mod stats;

pub use error::Error;
