//! What the vehicle does by itself when the planner falls silent, as it does when the link
//! to the topside fails: it holds station once `planner/reference` is older than a first
//! deadline, goes home along the last tether the topside sent once it is older than a
//! second, and follows the planner again as soon as a new reference comes.
//!
//! Ages are measured on the mission clock of the vehicle's own states, so a lockstep run,
//! whose clock stops while the controller waits for a reference, never escalates: its world
//! is paused. In realtime the mission clock is the wall clock.

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, push_out};
use serde::{Deserialize, Serialize};

/// When to escalate, and how to fly home.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeConfig {
    /// The reference's age at which the vehicle holds station (ns of mission time).
    pub hold_after_ns: u64,
    /// The reference's age at which the vehicle goes home along its last tether.
    pub home_after_ns: u64,
    /// How far outside the tether's bends the way home passes (m): the tether lies on its
    /// clearance surface, and the vehicle needs more room than the cable.
    pub home_offset: f64,
    /// A point of the way home counts as reached within this distance (m).
    pub reach_radius: f64,
}

impl Default for FailsafeConfig {
    fn default() -> Self {
        FailsafeConfig {
            hold_after_ns: 500_000_000,
            home_after_ns: 30_000_000_000,
            home_offset: 0.2,
            reach_radius: 0.15,
        }
    }
}

/// A step of the failsafe, for `graph/events`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The reference went stale: holding station.
    Hold,
    /// Stale past the second deadline: going home along the last tether.
    Home,
    /// A new reference came: following the planner again.
    Resume,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Mode {
    Follow,
    Hold {
        station: [f64; 3],
        yaw: f64,
    },
    Home {
        way: Vec<[f64; 3]>,
        next: usize,
        yaw: f64,
        /// Whether the way was moved clear of the map's surfaces yet.
        cleared: bool,
    },
}

/// The failsafe: its deadlines, and the state a restarted controller carries on from.
#[derive(Debug, Clone)]
pub struct Failsafe {
    config: FailsafeConfig,
    state: FailsafeState,
}

/// The newest reference's arrival, the last tether, and the mode: what a restarted
/// controller carries on from, as one restarted while the link is down must still hold
/// station, and still know the way home, with no topside to ask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailsafeState {
    now_ns: u64,
    /// Mission time at which the newest reference came; `None` before the first, when
    /// there is nothing to miss yet.
    reference_at_ns: Option<u64>,
    /// The mission time of the state the newest reference answered: a reference no newer
    /// (one a restarted controller gets again from its topic's history) is not news.
    newest_reference_ns: Option<u64>,
    /// The last tether the topside sent, anchor first.
    tether: Vec<[f64; 3]>,
    mode: Mode,
}

impl FailsafeState {
    /// Whether every position is finite and the way home's next point is on it.
    pub fn is_valid(&self) -> bool {
        let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
        let mode = match &self.mode {
            Mode::Follow => true,
            Mode::Hold { station, yaw } => finite(station) && yaw.is_finite(),
            Mode::Home { way, next, yaw, .. } => {
                *next < way.len() && way.iter().all(finite) && yaw.is_finite()
            }
        };
        mode && self.tether.iter().all(finite)
    }
}

impl Failsafe {
    pub fn new(config: FailsafeConfig) -> Failsafe {
        Failsafe {
            config,
            state: FailsafeState {
                now_ns: 0,
                reference_at_ns: None,
                newest_reference_ns: None,
                tether: Vec::new(),
                mode: Mode::Follow,
            },
        }
    }

    /// A reference came, answering the state of mission time `answers_ns`: if it is newer
    /// than any before, the planner is back, if it was gone.
    pub fn on_reference(&mut self, answers_ns: u64) -> Option<Step> {
        if self
            .state
            .newest_reference_ns
            .is_some_and(|newest| answers_ns <= newest)
        {
            return None;
        }
        self.state.newest_reference_ns = Some(answers_ns);
        self.state.reference_at_ns = Some(self.state.now_ns);
        if self.state.mode == Mode::Follow {
            return None;
        }
        self.state.mode = Mode::Follow;
        Some(Step::Resume)
    }

    /// The topside's newest tether, anchor first: the way home if the link is lost.
    pub fn on_tether(&mut self, nodes: impl IntoIterator<Item = [f64; 3]>) {
        self.state.tether.clear();
        self.state.tether.extend(nodes);
    }

    /// A new vehicle state at `mission_time_ns`: escalates if the reference is too old.
    pub fn on_state(&mut self, mission_time_ns: u64, position: [f64; 3], yaw: f64) -> Option<Step> {
        self.state.now_ns = self.state.now_ns.max(mission_time_ns);
        let age = self.state.now_ns - self.state.reference_at_ns?;
        match self.state.mode {
            Mode::Follow if age > self.config.hold_after_ns => {
                self.state.mode = Mode::Hold {
                    station: position,
                    yaw,
                };
                Some(Step::Hold)
            }
            Mode::Hold { yaw, .. } if age > self.config.home_after_ns => {
                let way = way_home(&self.state.tether, position, self.config.home_offset);
                self.state.mode = Mode::Home {
                    way,
                    next: 0,
                    yaw,
                    cleared: false,
                };
                Some(Step::Home)
            }
            _ => None,
        }
    }

    /// Where to go instead of the planner's reference, and facing where; `None` while
    /// following the planner.
    pub fn target(&mut self, position: [f64; 3]) -> Option<([f64; 3], f64)> {
        match &mut self.state.mode {
            Mode::Follow => None,
            Mode::Hold { station, yaw } => Some((*station, *yaw)),
            Mode::Home { way, next, yaw, .. } => {
                let here = Vector3::from(position);
                while *next + 1 < way.len()
                    && (Vector3::from(way[*next]) - here).norm() <= self.config.reach_radius
                {
                    *next += 1;
                }
                way.get(*next).map(|p| (*p, *yaw))
            }
        }
    }

    /// Moves each point of the way home out to `clearance` from the map's surfaces, once:
    /// the tether rests closer to the structure than the vehicle may fly.
    pub fn clear_way_home(&mut self, field: &impl DistanceField, clearance: f64) {
        if let Mode::Home { way, cleared, .. } = &mut self.state.mode
            && !*cleared
        {
            for p in way.iter_mut() {
                let out = push_out(field, Vector3::from(*p), clearance, 8);
                *p = [out.x, out.y, out.z];
            }
            *cleared = true;
        }
    }

    pub fn state(&self) -> FailsafeState {
        self.state.clone()
    }

    /// Carries on from a saved state, under this failsafe's own deadlines.
    pub fn restore(&mut self, state: FailsafeState) {
        self.state = state;
    }

    /// Whether the vehicle is on its own.
    pub fn engaged(&self) -> bool {
        self.state.mode != Mode::Follow
    }
}

/// The tether flown backwards from the vehicle at `from` to the anchor, each bend moved
/// `offset` outwards: away from the obstacle it wraps, which lies inside the turn. With no
/// tether, home is where the vehicle is.
fn way_home(tether: &[[f64; 3]], from: [f64; 3], offset: f64) -> Vec<[f64; 3]> {
    let points: Vec<Vector3<f64>> = tether.iter().map(|p| Vector3::from(*p)).collect();
    let mut way = Vec::with_capacity(points.len());
    for k in (0..points.len()).rev() {
        let mut p = points[k];
        if k > 0 && k + 1 < points.len() {
            let inwards = (points[k - 1] - p).normalize() + (points[k + 1] - p).normalize();
            if inwards.norm() > 1e-6 {
                p -= inwards.normalize() * offset;
            }
        }
        way.push([p.x, p.y, p.z]);
    }
    // The vehicle's own end of the tether is where the vehicle already is.
    if way.len() > 1 {
        way.remove(0);
    }
    if way.is_empty() {
        way.push(from);
    }
    way
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn config() -> FailsafeConfig {
        FailsafeConfig {
            hold_after_ns: 500 * MS,
            home_after_ns: 3_000 * MS,
            ..FailsafeConfig::default()
        }
    }

    #[test]
    fn nothing_happens_before_the_first_reference() {
        let mut f = Failsafe::new(config());
        for k in 0..200 {
            assert_eq!(f.on_state(k * 50 * MS, [0.0; 3], 0.0), None);
        }
        assert_eq!(f.target([0.0; 3]), None);
    }

    #[test]
    fn a_stale_reference_holds_station_past_the_first_deadline_and_goes_home_past_the_second() {
        let mut f = Failsafe::new(config());
        f.on_state(0, [0.0; 3], 0.0);
        f.on_reference(0);
        f.on_tether([[0.0, -3.0, 1.5], [0.0, -1.0, 1.5], [1.0, 0.0, 1.5]]);
        // Fresh references every tick: nothing happens.
        for k in 1..=20 {
            assert_eq!(f.on_state(k * 50 * MS, [1.0, 0.0, 1.5], 0.3), None);
            assert_eq!(f.on_reference(k * 50 * MS), None);
        }
        let last = 20 * 50 * MS;
        // Exactly at the deadline it still follows; just after, it holds where it is.
        assert_eq!(f.on_state(last + 500 * MS, [1.0, 0.0, 1.5], 0.3), None);
        assert_eq!(
            f.on_state(last + 501 * MS, [1.1, 0.0, 1.5], 0.3),
            Some(Step::Hold)
        );
        assert_eq!(f.target([1.3, 0.1, 1.5]), Some(([1.1, 0.0, 1.5], 0.3)));
        assert_eq!(f.on_state(last + 2_000 * MS, [1.2, 0.0, 1.5], 0.1), None);
        assert_eq!(
            f.on_state(last + 3_001 * MS, [1.0, 0.0, 1.5], 0.1),
            Some(Step::Home)
        );
        // Home along the tether, bend first (moved away from its obstacle), anchor last;
        // the yaw stays the one it held.
        let (bend, yaw) = f.target([1.0, 0.0, 1.5]).unwrap();
        assert_eq!(yaw, 0.3);
        assert!(bend[0] < 0.0 && bend[1] > -1.0, "{bend:?}");
        let distance = ((bend[0]).powi(2) + (bend[1] + 1.0).powi(2)).sqrt();
        assert!((distance - 0.2).abs() < 1e-9, "{distance}");
        assert_eq!(f.target(bend), Some(([0.0, -3.0, 1.5], 0.3)));
        assert_eq!(f.target([0.0, -3.0, 1.5]), Some(([0.0, -3.0, 1.5], 0.3)));
        assert!(f.engaged());
        // The link is back.
        assert_eq!(f.on_reference(last + 3_050 * MS), Some(Step::Resume));
        assert_eq!(f.target([0.0, -3.0, 1.5]), None);
        assert!(!f.engaged());
    }

    #[test]
    fn a_new_reference_while_holding_resumes_and_rearms_the_deadlines() {
        let mut f = Failsafe::new(config());
        f.on_reference(0);
        assert_eq!(f.on_state(600 * MS, [0.0; 3], 0.0), Some(Step::Hold));
        // The reference it had, again, is not the planner coming back.
        assert_eq!(f.on_reference(0), None);
        assert!(f.engaged());
        assert_eq!(f.on_reference(550 * MS), Some(Step::Resume));
        assert_eq!(f.on_state(1_000 * MS, [0.0; 3], 0.0), None);
        assert_eq!(f.on_state(1_101 * MS, [0.0; 3], 0.0), Some(Step::Hold));
    }

    #[test]
    fn with_no_tether_home_is_where_the_vehicle_is() {
        assert_eq!(way_home(&[], [1.0, 2.0, 3.0], 0.1), vec![[1.0, 2.0, 3.0]]);
        // A straight tether: its one point short of the vehicle, the anchor.
        let straight = [[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        assert_eq!(way_home(&straight, [0.0, 2.0, 0.0], 0.1), vec![[0.0; 3]]);
    }

    #[test]
    fn bends_move_outwards_by_the_offset_on_a_wrapped_tether() {
        // A tether wrapped half round a cylinder of radius 1 about z, anchor at the far
        // side: every bend of the way home is 1 + offset from the axis.
        let bends: Vec<[f64; 3]> = (0..=12)
            .map(|k| {
                let a = std::f64::consts::PI * k as f64 / 12.0;
                [a.cos(), a.sin(), 0.0]
            })
            .collect();
        let mut tether = vec![[1.0, -3.0, 0.0]];
        tether.extend(&bends);
        tether.push([-1.0, -3.0, 0.0]);
        let way = way_home(&tether, [-1.0, -3.0, 0.0], 0.2);
        assert_eq!(way.len(), tether.len() - 1);
        for p in &way[..way.len() - 1] {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            if p[1] > 0.01 {
                assert!((r - 1.2).abs() < 0.02, "{p:?} at {r}");
            }
        }
        assert_eq!(way.last(), Some(&[1.0, -3.0, 0.0]));
    }

    #[test]
    fn with_a_map_the_way_home_keeps_the_vehicles_clearance() {
        use react_sdf::sdf::Analytic;
        // A pipe of radius 0.35 along x at z = 0; the tether wraps it at 0.55 (clearance
        // 0.2), and the vehicle must keep 0.7 from it.
        let pipe = Analytic {
            distance: |p: Vector3<f64>| (p.y * p.y + p.z * p.z).sqrt() - 0.35,
            resolution: 0.01,
        };
        let mut tether = vec![[0.0, -3.0, 0.0]];
        tether.extend((0..=18).map(|k| {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 18.0;
            [0.0, 0.55 * a.cos(), 0.55 * a.sin()]
        }));
        tether.push([0.0, -3.0, 0.6]);
        let mut f = Failsafe::new(FailsafeConfig {
            home_offset: 0.0,
            ..config()
        });
        f.on_reference(0);
        f.on_tether(tether);
        f.on_state(600 * MS, [0.0, -3.0, 0.6], 0.0);
        assert_eq!(
            f.on_state(3_100 * MS, [0.0, -3.0, 0.6], 0.0),
            Some(Step::Home)
        );
        f.clear_way_home(&pipe, 0.7);
        let Mode::Home { way, .. } = &f.state.mode else {
            panic!("not going home");
        };
        for p in way {
            let r = (p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!(r >= 0.35 + 0.7 - 1e-6, "{p:?} is {r} from the axis");
        }
    }

    #[test]
    fn a_restored_failsafe_holds_and_goes_home_as_the_saved_one_would() {
        let tether = vec![[0.0, -3.0, 0.0], [0.0, 0.55, 0.0], [1.0, 0.0, 0.0]];
        let mut saved = Failsafe::new(config());
        saved.on_reference(0);
        saved.on_tether(tether.clone());
        saved.on_state(600 * MS, [1.0, 0.0, 0.0], 0.3);
        let state = saved.state();
        assert!(state.is_valid());
        // A restarted controller, with no reference or tether since: it still holds, and
        // goes home along the tether the saved one had.
        let mut restored = Failsafe::new(config());
        restored.restore(state);
        assert!(restored.engaged());
        assert_eq!(
            restored.on_state(3_100 * MS, [1.0, 0.0, 0.0], 0.3),
            Some(Step::Home)
        );
        assert_eq!(
            saved.on_state(3_100 * MS, [1.0, 0.0, 0.0], 0.3),
            Some(Step::Home)
        );
        assert_eq!(restored.state(), saved.state());
        // Without the saved state, a new failsafe has nothing to miss and never holds.
        let mut fresh = Failsafe::new(config());
        assert_eq!(fresh.on_state(3_100 * MS, [1.0, 0.0, 0.0], 0.3), None);
    }

    #[test]
    fn a_saved_state_with_a_position_not_finite_is_refused() {
        let mut f = Failsafe::new(config());
        f.on_reference(0);
        f.on_tether(vec![[0.0, f64::NAN, 0.0]]);
        assert!(!f.state().is_valid());
    }
}
