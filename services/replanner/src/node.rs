//! The replanner as a node: the coverage plan, the vehicle's states and the tether in; one
//! reference out per tether estimate, with the recovery it chose and the mission's phase
//! when they change.
//!
//! Supervised, its state (mode, waypoint index, path followed) is saved whenever it
//! changes, before the reference goes out, and a restarted replanner goes on from it. The
//! baseline's track grows while its progress may not, and a restarted baseline must go home
//! the whole way it came: it is appended to a point log of its own.

use std::time::Instant;

use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::TautTether;
use shared_types::checkpoint::{Durable, Persistence, PointLog};
use shared_types::service::LastAnswer;
use shared_types::{
    MAX_RECOVERY_POINTS, MissionStatus, PlannerReference, RecoveryPath, RovState, Stamp,
    TetherPath, WaypointList,
};

use crate::Error;
use crate::planner::{Planner, PlannerConfig, PlannerState, Progress, Step};
use crate::recovery::Recovery;
use crate::settings::PlannerArgs;
use crate::stuck::StuckWatch;

#[derive(clap::Parser, Debug)]
#[command(version, about = "Publishes the reference on planner/reference")]
pub struct Args {
    #[command(flatten)]
    pub planner: PlannerArgs,
}

/// What one tether estimate is answered with.
pub struct Answer {
    pub reference: PlannerReference,
    /// The recovery the planner chose on this step, for `planner/recovery_path`.
    pub recovery: Option<(Stamp, Recovery)>,
    /// The mission's phase, when it changed.
    pub status: Option<MissionStatus>,
}

pub struct ReplannerNode {
    args: PlannerArgs,
    config: PlannerConfig,
    planner: Option<Planner>,
    plan_digest: u64,
    track_log: Option<PointLog>,
    latest_state: Option<RovState>,
    answered: Option<u64>,
    /// The reference to send again: the newest state was one answered already.
    resend: Option<PlannerReference>,
    last: LastAnswer<PlannerReference>,
    seq: u64,
    status_seq: u64,
    recovery_seq: u64,
    last_phase: u32,
    saved_progress: Option<Progress>,
    logged_track: usize,
    stuck_watch: StuckWatch,
}

impl ReplannerNode {
    /// A node for `args`, checked before the bus is touched.
    pub fn new(Args { planner: args }: Args, seed: u64) -> Result<ReplannerNode, Error> {
        Ok(ReplannerNode {
            config: args.config(seed)?,
            stuck_watch: StuckWatch::new(args.stuck_after),
            args,
            planner: None,
            plan_digest: 0,
            track_log: None,
            resend: None,
            latest_state: None,
            answered: None,
            last: LastAnswer::default(),
            seq: 0,
            status_seq: 0,
            recovery_seq: 0,
            last_phase: MissionStatus::PHASE_WAITING,
            saved_progress: None,
            logged_track: 0,
        })
    }

    /// Where a supervised baseline keeps its track.
    pub fn keep_track_in(&mut self, track_log: Option<PointLog>) {
        self.track_log = track_log;
    }

    pub fn has_plan(&self) -> bool {
        self.planner.is_some()
    }

    /// Takes a coverage plan: a new one is followed from the state `persistence` saved for
    /// it, or afresh; the one being followed already changes nothing.
    pub fn on_plan(&mut self, plan: &WaypointList, persistence: &Persistence) -> Result<(), Error> {
        if self.planner.is_some() && plan.digest() == self.plan_digest {
            return Ok(());
        }
        self.start_plan(plan);
        if !persistence.resume(self)? {
            self.forget_track()?;
        }
        Ok(())
    }

    /// Starts following `plan` afresh.
    fn start_plan(&mut self, plan: &WaypointList) {
        let count = plan.count as usize;
        self.plan_digest = plan.digest();
        tracing::info!(count, digest = self.plan_digest, mode = ?self.args.mode, "received the coverage plan");
        self.planner = Some(Planner::new(
            self.config,
            plan.waypoints[..count].to_vec(),
            plan.home,
        ));
        self.plan_started();
    }

    /// Called once the plan's state is settled, resumed or fresh.
    fn plan_started(&mut self) {
        if let Some(planner) = &self.planner {
            self.saved_progress = Some(planner.progress());
            self.logged_track = planner.track().len();
        }
    }

    /// A fresh start on the current plan has no track yet.
    fn forget_track(&self) -> Result<(), Error> {
        if let Some(log) = &self.track_log {
            log.clear()?;
        }
        Ok(())
    }

    /// Takes the newest state.
    pub fn on_state(&mut self, state: &RovState) {
        self.latest_state = Some(*state);
        self.resend = self.last.to(state.stamp.seq);
    }

    /// The reference sent already, once, if the newest state is one answered before: the
    /// controller missed it and the sim sends the state again.
    pub fn take_resend(&mut self) -> Option<PlannerReference> {
        self.resend.take()
    }

    /// The reference for the state the newest tether was computed from, once both are in
    /// (they arrive from different processes in either order); `None` when there is
    /// nothing new to answer. `save` runs before the reference is handed out, with the
    /// node's state changed: a replanner killed after sending it comes back past it.
    pub fn answer(
        &mut self,
        field: &SdfRef,
        message: &TetherPath,
        save: impl FnOnce(&Self) -> Result<(), shared_types::Error>,
    ) -> Result<Option<Answer>, Error> {
        let Some(state) = self.latest_state else {
            return Ok(None);
        };
        if self.planner.is_none()
            || message.stamp.cause_seq != state.stamp.seq
            || self.answered == Some(state.stamp.seq)
        {
            return Ok(None);
        }
        self.answered = Some(state.stamp.seq);
        let params = self.args.tether_params(field.voxel_size());
        let Some(tether) = TautTether::from_message(message, params) else {
            return Ok(None);
        };
        let planner = self.planner.as_mut().expect("checked above");
        let started = Instant::now();
        let mut step = planner.step(field, &tether, Vector3::from(state.position), state.yaw);
        let planning_time_ns = started.elapsed().as_nanos() as u64;
        self.log_track()?;
        let planner = self.planner.as_ref().expect("checked above");
        if self.saved_progress != Some(planner.progress()) {
            save(self)?;
            self.saved_progress = self.planner.as_ref().map(Planner::progress);
        }
        self.seq += 1;
        let reference = self.reference(&state, &step, message.length, planning_time_ns);
        self.last.record(state.stamp.seq, reference);
        let recovery = step.recovery.take().map(|recovery| {
            self.log_recovery(&recovery, &tether, message.length, planning_time_ns);
            self.recovery_seq += 1;
            let stamp = Stamp::new(
                self.recovery_seq,
                state.stamp.mission_time_ns,
                state.stamp.seq,
            );
            (stamp, recovery)
        });
        let status = self.status(&state, &step);
        Ok(Some(Answer {
            reference,
            recovery,
            status,
        }))
    }

    /// Appends the track points gained since the last time to the track log.
    fn log_track(&mut self) -> Result<(), Error> {
        let (Some(log), Some(planner)) = (&self.track_log, &self.planner) else {
            return Ok(());
        };
        if planner.track().len() > self.logged_track {
            let new: Vec<[f64; 3]> = planner.track()[self.logged_track..]
                .iter()
                .map(|p| (*p).into())
                .collect();
            log.append(&new)?;
            self.logged_track = planner.track().len();
        }
        Ok(())
    }

    fn reference(
        &self,
        state: &RovState,
        step: &Step,
        tether_length: f64,
        planning_time_ns: u64,
    ) -> PlannerReference {
        PlannerReference {
            stamp: Stamp::new(self.seq, state.stamp.mission_time_ns, state.stamp.seq),
            position: step.position.into(),
            yaw: step.yaw,
            camera_pitch: step.camera_pitch,
            mode: step.mode,
            waypoint_index: step.waypoint_index as u32,
            tether_length,
            planning_time_ns,
            recovery_events: self.planner.as_ref().map_or(0, Planner::recovery_events),
            ..PlannerReference::zeroed()
        }
    }

    fn log_recovery(
        &self,
        recovery: &Recovery,
        tether: &TautTether,
        length: f64,
        planning_time_ns: u64,
    ) {
        tracing::info!(
            pivot = ?recovery.pivot,
            soft_limit = recovery.soft_limit,
            pivots_tried = recovery.evaluated,
            vertices = tether.vertices().len(),
            predicted = recovery.predicted_length,
            tether = length,
            ms = planning_time_ns as f64 * 1e-6,
            "recovery"
        );
    }

    /// The mission's status after `step`, if its phase changed. A mission that makes no
    /// progress for `--stuck-after` s has failed, and once failed it stays failed.
    fn status(&mut self, state: &RovState, step: &Step) -> Option<MissionStatus> {
        let planner = self.planner.as_ref()?;
        let time = state.stamp.mission_time_ns as f64 * 1e-9;
        let distance = (step.position - Vector3::from(state.position)).norm();
        let stuck = self.last_phase == MissionStatus::PHASE_FAILED
            || (self.args.stuck_after > 0.0
                && self.stuck_watch.observe(time, planner.progress(), distance));
        let phase = if stuck {
            if self.last_phase != MissionStatus::PHASE_FAILED {
                tracing::error!(
                    waypoint = step.waypoint_index,
                    seconds = self.args.stuck_after,
                    "stuck: no progress towards the target: the mission failed"
                );
            }
            MissionStatus::PHASE_FAILED
        } else {
            planner.status_phase()
        };
        if phase == self.last_phase {
            return None;
        }
        self.last_phase = phase;
        self.status_seq += 1;
        tracing::info!(phase, "mission phase changed");
        Some(MissionStatus {
            stamp: Stamp::new(
                self.status_seq,
                state.stamp.mission_time_ns,
                state.stamp.seq,
            ),
            phase,
            waypoint_index: step.waypoint_index as u32,
            waypoint_count: planner.waypoint_count() as u32,
            recovery_events: planner.recovery_events(),
            plan_digest: self.plan_digest,
        })
    }
}

/// Fills `path` with `recovery`, stamped `stamp`.
pub fn fill_recovery_path(path: &mut RecoveryPath, stamp: Stamp, recovery: &Recovery) {
    path.stamp = stamp;
    let count = recovery.path.len().min(MAX_RECOVERY_POINTS);
    for (slot, q) in path.points.iter_mut().zip(&recovery.path[..count]) {
        *slot = [q.x as f32, q.y as f32, q.z as f32];
    }
    path.count = count as u32;
    path.pivot_index = recovery.pivot.map_or(u32::MAX, |i| i as u32);
    path.predicted_length = recovery.predicted_length;
}

impl Durable for ReplannerNode {
    type Saved = PlannerState;
    type Error = Error;

    fn saved(&self) -> PlannerState {
        self.planner
            .as_ref()
            .map(|planner| planner.state_without_track(self.plan_digest))
            .expect("a replanner saves its state only once it has a plan")
    }

    fn restore(&mut self, mut saved: PlannerState) -> Result<(), Error> {
        let planner = self.planner.as_mut().ok_or(Error::NoPlanToResume)?;
        if saved.plan_digest != self.plan_digest {
            tracing::warn!("the saved state is of another plan: starting afresh");
            return self.forget_track();
        }
        if let Some(log) = &self.track_log {
            saved.track = log.load()?.into_iter().map(Vector3::from).collect();
        }
        planner.resume(saved).map_err(|source| Error::SavedState {
            source: Box::new(source),
        })?;
        tracing::info!(
            waypoint = planner.waypoint_index(),
            mode = planner.mode().name(),
            "resumed from the last replanner's state"
        );
        self.plan_started();
        Ok(())
    }
}
