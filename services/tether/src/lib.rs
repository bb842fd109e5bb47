//! Tether models: the polyline from the anchor to the vehicle. No IPC here.

pub mod straight;
pub mod taut;
