//! Planning for the REACT graph. No IPC here.

pub mod follower;
pub mod recovery;
pub mod shortest;
