//! Shortest paths through free space that keep a clearance from every surface of the SDF: a
//! lattice over the map, A* on it, string pulling, and the taut pull that puts the bends on
//! the clearance surface. The replanner's recovery paths and the coverage tour both use them.
//! No IPC here.

pub mod lattice;
pub mod path_error;
pub mod paths_to;
pub mod shortest;
