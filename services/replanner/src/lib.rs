//! Planning for the REACT graph: the planner state machine (Algorithm 2), the
//! disentanglement search (Algorithm 3) and the refinement of its paths, on the shortest
//! paths of `react-paths` and the tether model of `react-tether-model`. No IPC here;
//! `react-replanner` publishes what they decide.

mod error;
pub mod follow;
pub mod node;
pub mod planner;
pub mod recovery;
pub mod refine;
pub mod settings;
pub mod stuck;

pub use error::Error;
