//! Telling when a mission has stopped moving: no waypoint or path point reached and the
//! target come no closer for a while of mission time. A vehicle held back by a tether caught
//! on the structure (a physical tether at L_phys) pushes against it forever otherwise; the
//! planner reports the mission failed instead.

use crate::planner::Progress;

/// The target must come this much closer (m) to count as progress.
const MIN_GAIN: f64 = 0.1;

#[derive(Debug, Clone)]
pub struct StuckWatch {
    /// Mission time without progress after which the mission is stuck (s).
    limit: f64,
    progress: Option<Progress>,
    /// Closest the vehicle came to the current target (m).
    best_distance: f64,
    /// When the last progress was made (s).
    since: f64,
}

impl StuckWatch {
    pub fn new(limit: f64) -> Self {
        StuckWatch {
            limit,
            progress: None,
            best_distance: f64::INFINITY,
            since: 0.0,
        }
    }

    /// One tick at mission time `time` (s): the planner's `progress` and the vehicle's
    /// distance to its target. True once nothing has moved on for the limit.
    pub fn observe(&mut self, time: f64, progress: Progress, distance: f64) -> bool {
        if self.progress != Some(progress) || distance < self.best_distance - MIN_GAIN {
            self.progress = Some(progress);
            self.best_distance = distance;
            self.since = time;
            return false;
        }
        time - self.since >= self.limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(waypoint: usize) -> Progress {
        Progress {
            waypoint_index: waypoint,
            ..Progress::default()
        }
    }

    #[test]
    fn a_vehicle_held_short_of_its_target_is_stuck_after_the_limit_and_not_before() {
        let mut watch = StuckWatch::new(30.0);
        // Closing in on waypoint 0, then held 2 m short of it.
        for k in 0..=100 {
            let t = k as f64 * 0.1;
            assert!(!watch.observe(t, at(0), 5.0 - 0.03 * k as f64));
        }
        assert!(!watch.observe(39.9, at(0), 2.0));
        assert!(watch.observe(40.1, at(0), 2.0));
    }

    #[test]
    fn reaching_a_waypoint_or_closing_in_resets_the_clock() {
        let mut watch = StuckWatch::new(30.0);
        assert!(!watch.observe(0.0, at(0), 3.0));
        assert!(!watch.observe(29.0, at(0), 2.95));
        // Waypoint 0 reached: a new target, and the clock starts again.
        assert!(!watch.observe(29.5, at(1), 8.0));
        assert!(!watch.observe(59.0, at(1), 7.95));
        // Closer by more than the minimum gain.
        assert!(!watch.observe(59.4, at(1), 7.8));
        assert!(!watch.observe(89.0, at(1), 7.8));
        assert!(watch.observe(89.5, at(1), 7.8));
    }
}
