//! Shared types of the REACT service graph: the fixed-layout messages, the topic table, the
//! run namespace and the typed iceoryx2 bus every process uses.
//!
//! See `ARCHITECTURE.md` at the repository root for how the pieces fit together.

pub mod bus;
pub mod checkpoint;
pub mod digest;
mod error;
pub mod layout;
pub mod messages;
pub mod namespace;
pub mod rng;
pub mod service;
pub mod stamp;
pub mod topics;
pub mod validate;

pub use bus::{Bus, BusError, EventLoop, Exit, Flow, Wake, WakeReason};
pub use error::Error;
pub use layout::{PlainBytes, TypeLayout};
pub use messages::*;
pub use namespace::{ClockMode, Namespace};
pub use stamp::{Stamp, Stamped, monotonic_ns};
pub use validate::Valid;
