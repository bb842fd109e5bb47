//! Waypoint following: the normal mode of Algorithm 2 and the conventional coverage planner
//! ("baseline"), which ignores the tether. Visits the waypoints in order, then returns home.
//!
//! The entanglement-aware recovery (Algorithm 3) is issue 5; until then this is the whole
//! planner, so the graph behaves like the paper's CPP baseline.

use nalgebra::Vector3;
use shared_types::{MissionStatus, PlannerReference, Waypoint};

/// Where the planner is in the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Inspecting { index: usize },
    ReturningHome,
    Done,
}

/// The reference for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub position: Vector3<f64>,
    pub yaw: f64,
    pub mode: u32,
    pub waypoint_index: usize,
}

/// Follows the waypoints in order.
#[derive(Debug, Clone)]
pub struct Follower {
    waypoints: Vec<Waypoint>,
    home: Vector3<f64>,
    /// Distance at which a waypoint counts as reached (m).
    tolerance: f64,
    phase: Phase,
}

impl Follower {
    pub fn new(waypoints: Vec<Waypoint>, home: [f64; 3], tolerance: f64) -> Self {
        let phase = if waypoints.is_empty() {
            Phase::ReturningHome
        } else {
            Phase::Inspecting { index: 0 }
        };
        Follower {
            waypoints,
            home: Vector3::from(home),
            tolerance,
            phase,
        }
    }

    pub fn waypoint_count(&self) -> usize {
        self.waypoints.len()
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The `mission/status` phase code of the current phase.
    pub fn status_phase(&self) -> u32 {
        match self.phase {
            Phase::Inspecting { .. } => MissionStatus::PHASE_INSPECTING,
            Phase::ReturningHome => MissionStatus::PHASE_RETURNING,
            Phase::Done => MissionStatus::PHASE_DONE,
        }
    }

    /// Advances past reached waypoints and returns the reference for a vehicle at `position`
    /// heading `yaw`.
    pub fn step(&mut self, position: Vector3<f64>, yaw: f64) -> Target {
        loop {
            match self.phase {
                Phase::Inspecting { index } => {
                    let w = &self.waypoints[index];
                    if (Vector3::from(w.position) - position).norm() > self.tolerance {
                        return Target {
                            position: Vector3::from(w.position),
                            yaw: w.yaw,
                            mode: PlannerReference::MODE_NORMAL,
                            waypoint_index: index,
                        };
                    }
                    self.phase = if index + 1 < self.waypoints.len() {
                        Phase::Inspecting { index: index + 1 }
                    } else {
                        Phase::ReturningHome
                    };
                }
                Phase::ReturningHome => {
                    if (self.home - position).norm() > self.tolerance {
                        return Target {
                            position: self.home,
                            yaw,
                            mode: PlannerReference::MODE_RETURN_HOME,
                            waypoint_index: self.waypoints.len(),
                        };
                    }
                    self.phase = Phase::Done;
                }
                Phase::Done => {
                    return Target {
                        position: self.home,
                        yaw,
                        mode: PlannerReference::MODE_DONE,
                        waypoint_index: self.waypoints.len(),
                    };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(x: f64) -> Waypoint {
        Waypoint {
            position: [x, 0.0, 1.0],
            yaw: 0.5,
            pitch: 0.0,
        }
    }

    #[test]
    fn visits_in_order_then_returns_home_then_is_done() {
        let mut f = Follower::new(vec![wp(1.0), wp(2.0)], [0.0, 0.0, 0.0], 0.1);
        let t = f.step(Vector3::new(0.0, 0.0, 0.0), 0.0);
        assert_eq!(
            (t.waypoint_index, t.mode),
            (0, PlannerReference::MODE_NORMAL)
        );
        assert_eq!(t.yaw, 0.5);
        let t = f.step(Vector3::new(1.05, 0.0, 1.0), 0.0);
        assert_eq!(t.waypoint_index, 1);
        let t = f.step(Vector3::new(2.0, 0.0, 1.0), 0.3);
        assert_eq!(t.mode, PlannerReference::MODE_RETURN_HOME);
        assert_eq!(t.position, Vector3::zeros());
        assert_eq!(f.status_phase(), MissionStatus::PHASE_RETURNING);
        let t = f.step(Vector3::new(0.0, 0.05, 0.0), 0.3);
        assert_eq!(t.mode, PlannerReference::MODE_DONE);
        assert_eq!(f.phase(), Phase::Done);
    }

    #[test]
    fn several_waypoints_reached_at_once_are_all_passed() {
        let mut f = Follower::new(vec![wp(1.0), wp(1.0), wp(3.0)], [0.0; 3], 0.1);
        let t = f.step(Vector3::new(1.0, 0.0, 1.0), 0.0);
        assert_eq!(t.waypoint_index, 2);
    }
}
