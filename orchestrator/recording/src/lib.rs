//! Recordings of REACT runs: the MCAP recorder that subscribes to every topic of a run,
//! the readers and schema decoding behind `inspect`, `echo` and the experiments, replay onto
//! a live bus, and the chunk check.

mod error;
pub mod inspect;
pub mod mcap_check;
pub mod mcap_read;
pub mod pattern;
pub mod recorded;
pub mod recorder;
pub mod replay;

pub use error::Error;

#[cfg(test)]
mod fuzz_tests;
