//! Planning for the REACT graph: shortest paths with clearance, the disentanglement search
//! and the planner state machine. No IPC here; `react-replanner` publishes what they decide.

pub mod follow;
pub mod lattice;
pub mod path_error;
pub mod paths_to;
pub mod planner;
pub mod recovery;
pub mod refine;
pub mod settings;
pub mod shortest;
pub mod stuck;
