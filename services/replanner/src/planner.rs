//! The planner state machine (REACT's Algorithm 2) and the conventional baseline.
//!
//! Each tick the planner gets the vehicle's position and the tether estimate and returns the
//! controller's target. In `react` mode it follows the coverage waypoints while the tether is
//! within L_max; when it exceeds L_max it runs the disentanglement search and follows the
//! recovery path (or, under the soft limit, the direct path) to the waypoint, then goes on.
//! After the last waypoint it returns home by retracing the tether, which unwinds it. In
//! `baseline` mode it ignores the tether: waypoints in order, then home by the way it came,
//! flown backwards ([`BaselineHome::Track`]): a planner with no tether estimate knows no
//! other way that unwinds the tether, and the paper's CPP recovery (426 s after 429 s of
//! inspection) is about as long as such a retrace. The track is where the vehicle was,
//! 0.3 m apart, not the waypoints, which let the controller cut corners on the way back.
//!
//! [`BaselineHome::Tether`] sends the baseline home back along the modelled tether instead,
//! as REACT goes: a baseline that borrows REACT's tether estimate for its way home, the
//! cheapest way home there is. Neither is a sure way to unwind the modelled tether: on
//! `pipe-network` from the corner deployment the tether slips along pipes on the way out
//! and does not slip back, and it grew from 40 m to 86 m on the retrace (measured with the
//! previous tether model, `docs/results/`).

use nalgebra::Vector3;
use react_sdf::sdf::{SdfRef, push_out};
use react_tether_model::taut::TautTether;
use serde::{Deserialize, Serialize};
use shared_types::{MissionStatus, PlannerReference, Waypoint};

use crate::Error;
use crate::follow::{carrot, first_unpassed};
use crate::recovery::{Limits, PUSH_STEPS, Recovery, SoftLimit, search_towards};
use crate::refine::RefineParams;
use react_paths::shortest::shortest_path;

/// Which planner runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlannerKind {
    /// Entanglement-aware: Algorithms 2 and 3.
    React,
    /// The conventional coverage planner: the waypoints, ignoring the tether.
    Baseline,
}

/// Settings of the planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    pub kind: PlannerKind,
    /// Tether length limit L_max (m).
    pub l_max: f64,
    /// Clearance the vehicle's paths keep (m).
    pub clearance: f64,
    /// Distance at which a waypoint or path point counts as reached (m).
    pub tolerance: f64,
    /// How recovery paths are refined; `None` follows Algorithm 3's raw paths.
    pub refine: Option<RefineParams>,
    /// Look ahead to each waypoint (REACT only): search for the recovery before heading
    /// there when the tether simulated along the straight way would end beyond L_max.
    pub look_ahead: bool,
    /// Where to go when no pivot keeps the tether within L_max.
    pub soft_limit: SoftLimit,
    /// Send the controller a carrot along followed paths ([`crate::follow`]) instead of
    /// their points one by one.
    pub carrot: bool,
    /// The baseline's way home.
    pub baseline_home: BaselineHome,
}

/// How the baseline goes home after its coverage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BaselineHome {
    /// Back along its own track: the one way home a planner without a tether estimate has.
    #[default]
    Track,
    /// Back along the tether as the model estimates it, as REACT does.
    Tether,
}

/// What the planner is doing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Mode {
    /// Heading for waypoint `index`.
    Normal,
    /// Following a recovery (or, under the soft limit, direct) path to the current waypoint.
    Recovery {
        path: Vec<Vector3<f64>>,
        next: usize,
        soft_limit: bool,
    },
    /// Following the way home.
    ReturnHome {
        path: Vec<Vector3<f64>>,
        next: usize,
    },
    Done,
}

impl Mode {
    /// The mode in a word, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Normal => "normal",
            Mode::Recovery { .. } => "recovery",
            Mode::ReturnHome { .. } => "return-home",
            Mode::Done => "done",
        }
    }
}

/// The reference for one tick, and the search run in it, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub position: Vector3<f64>,
    pub yaw: f64,
    /// Camera tilt (rad, positive down): the waypoint's while inspecting, level otherwise.
    pub camera_pitch: f64,
    /// A `PlannerReference::MODE_*` code.
    pub mode: u32,
    pub waypoint_index: usize,
    pub recovery: Option<Recovery>,
}

/// What a restarted planner needs to go on exactly where the last one stopped: no waypoint
/// skipped, none repeated, a recovery or the way home followed on from the same point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerState {
    /// `WaypointList::digest` of the plan this state belongs to.
    pub plan_digest: u64,
    pub waypoint_index: usize,
    pub recovery_events: u32,
    pub mode: Mode,
    /// The waypoint whose way was last looked ahead along (`--look-ahead`).
    #[serde(default)]
    pub looked_ahead: Option<usize>,
    /// The baseline's track so far, for its way home.
    #[serde(default)]
    pub track: Vec<Vector3<f64>>,
}

/// How far the mission has got: the waypoint, the mode, the point of a followed path.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Progress {
    pub waypoint_index: usize,
    pub recovery_events: u32,
    /// 0 normal, 1 recovery, 2 return home, 3 done.
    pub mode: u8,
    /// The next point of the followed path.
    pub path_point: usize,
    pub looked_ahead: Option<usize>,
}

/// Algorithm 2.
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    waypoints: Vec<Waypoint>,
    home: Vector3<f64>,
    index: usize,
    mode: Mode,
    recovery_events: u32,
    looked_ahead: Option<usize>,
    /// Where the baseline's vehicle has been, [`TRACK_SPACING`] apart: its way home.
    track: Vec<Vector3<f64>>,
}

/// Points of the baseline's track are this far apart (m): as close as the points of a
/// followed path, so that the retrace passes each obstacle as the coverage did.
const TRACK_SPACING: f64 = 0.3;

impl Planner {
    pub fn new(config: PlannerConfig, waypoints: Vec<Waypoint>, home: [f64; 3]) -> Self {
        Planner {
            config,
            waypoints,
            home: Vector3::from(home),
            index: 0,
            mode: Mode::Normal,
            recovery_events: 0,
            looked_ahead: None,
            track: Vec::new(),
        }
    }

    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    pub fn waypoint_index(&self) -> usize {
        self.index
    }

    pub fn waypoint_count(&self) -> usize {
        self.waypoints.len()
    }

    pub fn recovery_events(&self) -> u32 {
        self.recovery_events
    }

    /// The baseline's track so far.
    pub fn track(&self) -> &[Vector3<f64>] {
        &self.track
    }

    /// The whole state to save, for the plan with digest `plan_digest`.
    pub fn state(&self, plan_digest: u64) -> PlannerState {
        PlannerState {
            track: self.track.clone(),
            ..self.state_without_track(plan_digest)
        }
    }

    /// [`Planner::state`] but for the track, which only grows and is saved apart, appended
    /// point by point ([`Planner::track`]).
    pub fn state_without_track(&self, plan_digest: u64) -> PlannerState {
        PlannerState {
            plan_digest,
            waypoint_index: self.index,
            recovery_events: self.recovery_events,
            mode: self.mode.clone(),
            looked_ahead: self.looked_ahead,
            track: Vec::new(),
        }
    }

    /// Changes whenever [`Planner::state`] does (cheap, to tell when to save it again), and
    /// whenever the mission moves on.
    pub fn progress(&self) -> Progress {
        let (mode, path_point) = match &self.mode {
            Mode::Normal => (0, 0),
            Mode::Recovery { next, .. } => (1, *next),
            Mode::ReturnHome { next, .. } => (2, *next),
            Mode::Done => (3, 0),
        };
        Progress {
            waypoint_index: self.index,
            recovery_events: self.recovery_events,
            mode,
            path_point,
            looked_ahead: self.looked_ahead,
        }
    }

    /// Goes on from a saved `state`, after checking it fits this plan.
    pub fn resume(&mut self, state: PlannerState) -> Result<(), Error> {
        if state.waypoint_index > self.waypoints.len() {
            return Err(Error::WaypointBeyondPlan {
                index: state.waypoint_index,
                count: self.waypoints.len(),
            });
        }
        let followed = match &state.mode {
            Mode::Recovery { path, next, .. } | Mode::ReturnHome { path, next } => {
                Some((path, *next))
            }
            Mode::Normal | Mode::Done => None,
        };
        if state.track.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::NonFiniteTrack);
        }
        if let Some((path, next)) = followed {
            if next > path.len() || path.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
                return Err(Error::BadFollowedPath {
                    points: path.len(),
                    next,
                });
            }
            if matches!(state.mode, Mode::Recovery { .. })
                && state.waypoint_index >= self.waypoints.len()
            {
                return Err(Error::RecoveryTowardsNoWaypoint);
            }
        }
        self.index = state.waypoint_index;
        self.recovery_events = state.recovery_events;
        self.mode = state.mode;
        self.looked_ahead = state.looked_ahead;
        self.track = state.track;
        Ok(())
    }

    /// The `mission/status` phase code.
    pub fn status_phase(&self) -> u32 {
        match self.mode {
            Mode::Normal | Mode::Recovery { .. } => MissionStatus::PHASE_INSPECTING,
            Mode::ReturnHome { .. } => MissionStatus::PHASE_RETURNING,
            Mode::Done => MissionStatus::PHASE_DONE,
        }
    }

    /// One tick: the vehicle is at `position` heading `yaw`, the tether is `tether`.
    pub fn step(
        &mut self,
        field: &SdfRef,
        tether: &TautTether,
        position: Vector3<f64>,
        yaw: f64,
    ) -> Step {
        let mut recovery = None;
        if self.retraces() && self.mode == Mode::Normal {
            self.extend_track(position);
        }
        loop {
            match &mut self.mode {
                Mode::Normal => {
                    if let Some(step) =
                        self.towards_waypoint(field, tether, position, &mut recovery)
                    {
                        return step;
                    }
                }
                Mode::Recovery {
                    path,
                    next,
                    soft_limit,
                } => {
                    let (passed, target) = follow(&self.config, field, path, *next, position);
                    *next = passed;
                    let Some(target) = target else {
                        // The recovery path ends at the waypoint: it is reached.
                        self.index += 1;
                        self.mode = Mode::Normal;
                        continue;
                    };
                    let mode = if *soft_limit {
                        PlannerReference::MODE_SOFT_LIMIT
                    } else {
                        PlannerReference::MODE_RECOVERY
                    };
                    let yaw = self.waypoints[self.index].yaw;
                    return self.target(target, yaw, mode, recovery);
                }
                Mode::ReturnHome { path, next } => {
                    let (passed, target) = follow(&self.config, field, path, *next, position);
                    *next = passed;
                    let Some(target) = target else {
                        self.mode = Mode::Done;
                        continue;
                    };
                    return self.target(target, yaw, PlannerReference::MODE_RETURN_HOME, recovery);
                }
                Mode::Done => {
                    return self.target(self.home, yaw, PlannerReference::MODE_DONE, recovery);
                }
            }
        }
    }

    /// Normal mode's tick: heads for the current waypoint, or moves on (the next waypoint, a
    /// recovery, the way home) and returns `None`, the tick to go on in the new mode. A
    /// recovery found is left in `recovery`.
    fn towards_waypoint(
        &mut self,
        field: &SdfRef,
        tether: &TautTether,
        position: Vector3<f64>,
        recovery: &mut Option<Recovery>,
    ) -> Option<Step> {
        let tolerance = self.config.tolerance;
        let Some(w) = self.waypoints.get(self.index) else {
            self.mode = self.way_home(field, tether, position);
            return None;
        };
        let target = Vector3::from(w.position);
        if (target - position).norm() <= tolerance {
            self.index += 1;
            return None;
        }
        let react = self.config.kind == PlannerKind::React;
        let over = react && tether.length() > self.config.l_max;
        let predicted_over =
            react && self.config.look_ahead && !over && self.looked_ahead != Some(self.index) && {
                self.looked_ahead = Some(self.index);
                let straight = densify(&[position, target], PATH_SPACING);
                tether.simulate(field, &straight[1..]).length() > self.config.l_max
            };
        let found = (over || predicted_over)
            .then(|| self.recovery_to(field, tether, target))
            .flatten()
            // Looking ahead acts only on a pivot that works; under the soft limit
            // the vehicle goes on as it would have.
            .filter(|found| over || !found.soft_limit);
        if let Some(found) = found {
            self.recovery_events += 1;
            self.mode = Mode::Recovery {
                path: densify(&found.path, PATH_SPACING),
                next: 1,
                soft_limit: found.soft_limit,
            };
            *recovery = Some(found);
            return None;
        }
        Some(self.target(
            target,
            w.yaw,
            PlannerReference::MODE_NORMAL,
            recovery.take(),
        ))
    }

    /// The disentanglement search towards `target`, refined as configured; `None` if no
    /// path leads there.
    fn recovery_to(
        &self,
        field: &SdfRef,
        tether: &TautTether,
        target: Vector3<f64>,
    ) -> Option<Recovery> {
        let refine = self.config.refine.as_ref();
        let limits = Limits {
            l_max: self.config.l_max,
            clearance: self.path_clearance(),
            soft_limit: self.config.soft_limit,
        };
        search_towards(field, tether, target, &limits, refine).ok()
    }

    fn target(
        &self,
        position: Vector3<f64>,
        yaw: f64,
        mode: u32,
        recovery: Option<Recovery>,
    ) -> Step {
        // The camera tilts as the waypoint asks on the way to it: in normal mode, and on the
        // last leg of a recovery path, which ends at the waypoint.
        let towards_waypoint = mode == PlannerReference::MODE_NORMAL
            || matches!(&self.mode, Mode::Recovery { path, next, .. } if *next + 1 >= path.len());
        let camera_pitch = self
            .waypoints
            .get(self.index)
            .filter(|_| towards_waypoint)
            .map_or(0.0, |w| w.pitch);
        Step {
            position,
            yaw,
            camera_pitch,
            mode,
            waypoint_index: self.index.min(self.waypoints.len()),
            recovery,
        }
    }

    /// The clearance recovery and homing paths are planned with: the vehicle's clearance
    /// plus the tolerance within which a point counts as reached, so that a vehicle cutting
    /// a corner still passes outside the tether it is unwinding (on the tether's own
    /// clearance surface it could not unwind it).
    fn path_clearance(&self) -> f64 {
        self.config.clearance + self.config.tolerance
    }

    /// Records `position` in the baseline's track once it is [`TRACK_SPACING`] from the last
    /// point, and always the first.
    fn extend_track(&mut self, position: Vector3<f64>) {
        if self
            .track
            .last()
            .is_none_or(|last| (position - last).norm() >= TRACK_SPACING)
        {
            self.track.push(position);
        }
    }

    /// The way home: REACT's back along its tether, which unwinds it (short by then); the
    /// baseline's back along its track ([`Planner::retrace`]). The paper's recovery time is
    /// how long it takes.
    ///
    /// The way back visits the tether's bends, pushed out to the vehicle's clearance. A thin
    /// tether can be drawn through gaps the vehicle cannot pass, so where two of them do not
    /// see each other with the clearance the vehicle goes round by the shortest path between
    /// them, which stays on the same side of the structure; a bend that cannot be cleared at
    /// all is left out.
    fn way_home(&self, field: &SdfRef, tether: &TautTether, position: Vector3<f64>) -> Mode {
        if self.retraces() {
            return self.retrace(position);
        }
        let clearance = self.path_clearance();
        let stops = tether
            .contacts()
            .iter()
            .rev()
            .map(|v| push_out(field, *v, clearance, PUSH_STEPS))
            .filter(|p| field.distance(*p) >= clearance - field.voxel_size() * 0.25)
            .chain([self.home]);
        let mut path: Vec<Vector3<f64>> = vec![position];
        for stop in stops {
            let from = *path.last().expect("starts with the position");
            match shortest_path(field, from, stop, clearance) {
                Ok(leg) => path.extend(leg.into_iter().skip(1)),
                Err(_) => path.push(stop),
            }
        }
        Mode::ReturnHome {
            path: densify(&path, PATH_SPACING),
            next: 1,
        }
    }
}

impl Planner {
    /// Whether this planner goes home along its track.
    fn retraces(&self) -> bool {
        self.config.kind == PlannerKind::Baseline
            && self.config.baseline_home == BaselineHome::Track
    }

    /// The baseline's way home: its track backwards, from where the vehicle is.
    fn retrace(&self, position: Vector3<f64>) -> Mode {
        let path: Vec<Vector3<f64>> = [position]
            .into_iter()
            .chain(self.track.iter().rev().copied())
            .chain([self.home])
            .collect();
        Mode::ReturnHome {
            path: densify(&path, PATH_SPACING),
            next: 1,
        }
    }
}

/// The index of the first point of `path` from `next` on not yet passed, and the target to
/// send for it: the carrot ([`crate::follow`]) or the point itself; no target at the end.
fn follow(
    config: &PlannerConfig,
    field: &SdfRef,
    path: &[Vector3<f64>],
    next: usize,
    position: Vector3<f64>,
) -> (usize, Option<Vector3<f64>>) {
    let tolerance = config.tolerance;
    if !config.carrot {
        let next = (next..path.len())
            .find(|&j| (path[j] - position).norm() > tolerance)
            .unwrap_or(path.len());
        return (next, path.get(next).copied());
    }
    let next = first_unpassed(path, next, position, tolerance);
    let target = (next < path.len()).then(|| carrot(field, path, next, position, config.clearance));
    (next, target)
}

/// Points of a followed path are at most this far apart, so that the controller tracks the
/// planned line closely instead of cutting towards a distant corner.
const PATH_SPACING: f64 = 0.3;

/// `path` with points inserted so that none are more than `spacing` apart.
fn densify(path: &[Vector3<f64>], spacing: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(path.len());
    for (i, p) in path.iter().enumerate() {
        if let Some(previous) = i.checked_sub(1).map(|j| path[j]) {
            let pieces = ((p - previous).norm() / spacing).ceil().max(1.0) as usize;
            out.extend((1..pieces).map(|k| previous + (p - previous) * (k as f64 / pieces as f64)));
        }
        out.push(*p);
    }
    out
}
