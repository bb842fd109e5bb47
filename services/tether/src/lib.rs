//! The tether service's node: the taut-tether model of `react-tether-model` run on the
//! vehicle's states, its command line, and the state it keeps across restarts. No IPC here;
//! `react-tether` wires it to `rov/state`, `map/sdf` and `tether/path`.

mod error;
pub mod node;

pub use error::Error;
