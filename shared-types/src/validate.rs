//! What a message must be before a service acts on it. Messages come from any process in
//! the namespace, a Python or C++ peer included, and iceoryx2 checks only their type name,
//! size and alignment: a NaN, or a count beyond the capacity, reaches the subscriber. Each
//! service receives through [`crate::bus::Subscriber::receive_valid`], which asks
//! [`Valid::problem`] of each message and rejects (and counts) what has one, so the service
//! keeps its last good input.

use crate::messages::*;

/// A message's invariants.
pub trait Valid {
    /// What is wrong with the message, if anything.
    fn problem(&self) -> Option<String>;
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn nonfinite(what: &str) -> Option<String> {
    Some(format!("a non-finite {what}"))
}

fn over_capacity(what: &str, count: u32, capacity: usize) -> Option<String> {
    Some(format!("{what} {count} exceeds the capacity {capacity}"))
}

impl Valid for RovState {
    fn problem(&self) -> Option<String> {
        if !finite(&self.position) || !self.yaw.is_finite() {
            return nonfinite("position or yaw");
        }
        if !finite(&self.velocity) || !self.yaw_rate.is_finite() || !finite(&self.tether_force) {
            return nonfinite("velocity or tether force");
        }
        None
    }
}

impl Valid for PlannerReference {
    fn problem(&self) -> Option<String> {
        let values = [self.yaw, self.camera_pitch, self.tether_length];
        if !finite(&self.position) || !finite(&values) {
            return nonfinite("position, yaw, camera pitch or tether length");
        }
        None
    }
}

impl Valid for Wrench {
    fn problem(&self) -> Option<String> {
        (!finite(&self.force)).then(|| "a non-finite force".to_string())
    }
}

impl Valid for TetherPath {
    fn problem(&self) -> Option<String> {
        if self.node_count as usize > self.nodes.len() {
            return over_capacity("node_count", self.node_count, self.nodes.len());
        }
        if self.contact_count as usize > self.contacts.len() {
            return over_capacity("contact_count", self.contact_count, self.contacts.len());
        }
        let nodes = &self.nodes[..self.node_count as usize];
        if nodes.iter().flatten().any(|v| !v.is_finite())
            || !self.length.is_finite()
            || !self.bend_offset.is_finite()
            || !finite(&self.slip_at.map(f64::from))
        {
            return nonfinite("node, length, bend offset or slip place");
        }
        let contacts = &self.contacts[..self.contact_count as usize];
        if contacts.iter().any(|&c| c >= self.node_count) {
            return Some("a contact beyond the last node".into());
        }
        if contacts.windows(2).any(|w| w[0] >= w[1]) {
            return Some("contacts out of order along the tether".into());
        }
        None
    }
}

impl Valid for WaypointList {
    fn problem(&self) -> Option<String> {
        if self.count as usize > self.waypoints.len() {
            return over_capacity("count", self.count, self.waypoints.len());
        }
        if !finite(&self.home) {
            return nonfinite("home");
        }
        let waypoints = &self.waypoints[..self.count as usize];
        let bad = waypoints
            .iter()
            .position(|w| !finite(&w.position) || !w.yaw.is_finite() || !w.pitch.is_finite());
        bad.map(|k| format!("waypoint {k} is not finite"))
    }
}

impl Valid for ObstaclePoints {
    fn problem(&self) -> Option<String> {
        if self.count as usize > self.points.len() {
            return over_capacity("count", self.count, self.points.len());
        }
        let points = &self.points[..self.count as usize];
        if points.iter().flatten().any(|v| !v.is_finite()) {
            return nonfinite("point");
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_of_bad_message_is_named_and_good_ones_pass() {
        assert_eq!(RovState::default().problem(), None);
        let state = RovState {
            velocity: [0.0, f64::INFINITY, 0.0],
            ..RovState::default()
        };
        assert!(state.problem().unwrap().contains("velocity"));

        let mut path = TetherPath::zeroed();
        path.node_count = 3;
        path.contact_count = 1;
        path.contacts[0] = 1;
        assert_eq!(path.problem(), None);
        path.contacts[0] = 3;
        assert!(path.problem().unwrap().contains("beyond"));
        path.contact_count = 2;
        path.contacts[..2].copy_from_slice(&[2, 1]);
        assert!(path.problem().unwrap().contains("order"));
        path.node_count = u32::MAX;
        assert!(path.problem().unwrap().contains("capacity"));
        path.node_count = 3;
        path.contact_count = 0;
        path.nodes[2][1] = f32::NAN;
        assert!(path.problem().unwrap().contains("non-finite"));

        let mut plan = WaypointList::zeroed();
        plan.count = 2;
        assert_eq!(plan.problem(), None);
        plan.waypoints[1].pitch = f64::NAN;
        assert_eq!(plan.problem().unwrap(), "waypoint 1 is not finite");
        plan.count = u32::MAX;
        assert!(plan.problem().unwrap().contains("capacity"));

        let wrench = Wrench {
            force: [0.0, 0.0, f64::NAN, 0.0],
            ..Wrench::zeroed()
        };
        assert!(wrench.problem().is_some());
        let reference = PlannerReference {
            camera_pitch: f64::NEG_INFINITY,
            ..PlannerReference::zeroed()
        };
        assert!(reference.problem().is_some());
        let mut points = ObstaclePoints::zeroed();
        points.count = u32::MAX;
        assert!(points.problem().is_some());
    }
}
