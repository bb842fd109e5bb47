//! The fixed-layout messages of the service graph.
//!
//! Every message is `#[repr(C)]`, with explicit padding fields (`_pad*`), an explicit iceoryx2
//! type name `react::<Name>`, and begins with a [`Stamp`]. Sizes and alignments are asserted at
//! compile time by [`fixed_layout!`](crate::fixed_layout), so a change that would break a
//! foreign-language peer does not compile. Variable-length data lives in fixed-capacity arrays
//! with an explicit count; the capacities are the `MAX_*` constants below.
//!
//! Positions are in metres in the world frame, north-east-down as in Fossen's marine-craft
//! models: x north, y east, z down, so z is depth below the surface. Angles are radians; yaw
//! is about +z (clockwise seen from above), zero facing north.

use iceoryx2::prelude::ZeroCopySend;

use crate::fixed_layout;
use crate::stamp::Stamp;

/// Capacity of a tether polyline: 4096 nodes is 204 m of tether at δ = 5 cm.
pub const MAX_TETHER_NODES: usize = 4096;
/// Capacity of the contact list of a tether: an arc gets a bend every 0.2–0.3 m, so 1024
/// hold a tether wound around pipes for most of its 204 m.
pub const MAX_TETHER_CONTACTS: usize = 1024;
/// Capacity of a coverage plan.
pub const MAX_WAYPOINTS: usize = 4096;
/// Capacity of a published recovery path.
pub const MAX_RECOVERY_POINTS: usize = 1024;
/// Obstacle points one `map/points` message can carry.
pub const MAX_OBSTACLE_POINTS: usize = 1024;
/// Capacity of a node id in heartbeats and graph events (UTF-8, zero-padded).
pub const NODE_ID_BYTES: usize = 48;

fixed_layout! {
    #[layout(type_name = "react::RovState", size = 128, align = 8)]
    /// `rov/state`: the vehicle's true state, published by the sim once per tick.
    ///
    /// In lockstep, `stamp.seq` is the tick number k; the sim steps when the `control/wrench`
    /// with `cause_seq` k arrives.
    pub struct RovState {
        pub stamp: Stamp,
        /// World-frame position (m).
        pub position: [f64; 3],
        /// Heading about +z (rad), wrapped to (-π, π].
        pub yaw: f64,
        /// Body-frame velocity: surge, sway, heave (m/s).
        pub velocity: [f64; 3],
        /// Yaw rate (rad/s).
        pub yaw_rate: f64,
        /// Force the physical tether exerts on the vehicle, world frame (N).
        pub tether_force: [f64; 3],
        /// Bit set of [`RovState::FLAG_COLLISION`], [`RovState::FLAG_TETHER_TAUT`].
        pub flags: u32,
        pub _pad0: [u8; 4],
    }
}

impl RovState {
    /// The vehicle touches the scene.
    pub const FLAG_COLLISION: u32 = 1;
    /// The physical tether is at its length and holds the vehicle back.
    pub const FLAG_TETHER_TAUT: u32 = 2;
}

fixed_layout! {
    #[layout(type_name = "react::TetherPath", size = 53336, align = 8)]
    /// `tether/path` (the model's estimate) and `sim/tether_truth` (the sim's physical tether):
    /// a polyline from the anchor to the vehicle.
    pub struct TetherPath {
        pub stamp: Stamp,
        /// Length along the polyline (m).
        pub length: f64,
        /// Number of valid entries in `nodes`, anchor first.
        pub node_count: u32,
        /// Number of valid entries in `contacts`.
        pub contact_count: u32,
        /// Polyline nodes (m). Single precision keeps a 200 m tether within 50 kB.
        pub nodes: [[f32; 3]; MAX_TETHER_NODES],
        /// Indices into `nodes` where the tether bends around an obstacle.
        pub contacts: [u32; MAX_TETHER_CONTACTS],
        /// Net winding angle about the most-wound obstacle (rad), signed.
        pub winding: f64,
        /// Largest distance of a bend from the clearance surface (m): about 0 for a taut
        /// tether; a bend left hanging in free space shows here.
        pub bend_offset: f64,
        /// Slips so far: wraps that left the free end or edge of an obstacle.
        pub slips: u32,
        /// 1 when this update was part of a slip.
        pub slipping: u32,
        /// Where the last slip let go of the tether (m); zero before the first.
        pub slip_at: [f32; 3],
        pub _pad0: [u8; 4],
    }
}

fixed_layout! {
    #[layout(type_name = "react::Waypoint", size = 40, align = 8)]
    /// One coverage waypoint: where to be and where to look.
    pub struct Waypoint {
        pub position: [f64; 3],
        pub yaw: f64,
        pub pitch: f64,
    }
}

fixed_layout! {
    #[layout(type_name = "react::WaypointList", size = 163904, align = 8)]
    /// `mission/waypoints`: the nominal coverage plan, latched (history 1).
    pub struct WaypointList {
        pub stamp: Stamp,
        pub count: u32,
        pub _pad0: [u8; 4],
        /// Tether deployment point; the mission starts and ends here.
        pub home: [f64; 3],
        pub waypoints: [Waypoint; MAX_WAYPOINTS],
    }
}

fixed_layout! {
    #[layout(type_name = "react::PlannerReference", size = 104, align = 8)]
    /// `planner/reference`: the target the controller tracks.
    pub struct PlannerReference {
        pub stamp: Stamp,
        pub position: [f64; 3],
        pub yaw: f64,
        /// One of the `MODE_*` constants.
        pub mode: u32,
        /// Index of the waypoint being approached.
        pub waypoint_index: u32,
        /// Tether length the planner saw when it chose this reference (m).
        pub tether_length: f64,
        /// Time the planner spent on this tick (ns).
        pub planning_time_ns: u64,
        /// Count of recovery events so far.
        pub recovery_events: u32,
        pub _pad0: [u8; 4],
        /// Camera tilt the waypoint asks for (rad, positive looking down).
        pub camera_pitch: f64,
    }
}

impl PlannerReference {
    /// Following the coverage waypoints.
    pub const MODE_NORMAL: u32 = 0;
    /// Following a disentangling recovery path (Algorithm 3).
    pub const MODE_RECOVERY: u32 = 1;
    /// No pivot kept the tether within L_max: heading straight for the waypoint.
    pub const MODE_SOFT_LIMIT: u32 = 2;
    /// All waypoints visited: returning to the deployment point.
    pub const MODE_RETURN_HOME: u32 = 3;
    /// Mission complete: holding position.
    pub const MODE_DONE: u32 = 4;
}

fixed_layout! {
    #[layout(type_name = "react::RecoveryPath", size = 12336, align = 8)]
    /// `planner/recovery_path`: the refined recovery path, for visualisation.
    pub struct RecoveryPath {
        pub stamp: Stamp,
        pub count: u32,
        /// Index of the tether node chosen as pivot.
        pub pivot_index: u32,
        pub points: [[f32; 3]; MAX_RECOVERY_POINTS],
        /// Predicted tether length at the end of the path (m).
        pub predicted_length: f64,
    }
}

fixed_layout! {
    #[layout(type_name = "react::ObstaclePoints", size = 12328, align = 8)]
    /// `map/points`: newly observed obstacle points (m, world frame) for the mapping service
    /// to add to the map, which it then republishes: the map grows online.
    pub struct ObstaclePoints {
        pub stamp: Stamp,
        pub count: u32,
        pub _pad0: [u8; 4],
        pub points: [[f32; 3]; MAX_OBSTACLE_POINTS],
    }
}

fixed_layout! {
    #[layout(type_name = "react::Wrench", size = 80, align = 8)]
    /// `control/wrench`: body-frame forces [Fx, Fy, Fz] (N) and yaw moment Mz (N·m).
    pub struct Wrench {
        pub stamp: Stamp,
        pub force: [f64; 4],
        /// Solver time for this command (ns).
        pub solve_time_ns: u64,
        /// Solver status: 0 solved, otherwise solver-specific.
        pub status: u32,
        pub _pad0: [u8; 4],
    }
}

fixed_layout! {
    #[layout(type_name = "react::Coverage", size = 80, align = 8)]
    /// `sim/coverage`: unique scene triangles seen by the camera so far, by two metrics.
    /// The paper's counts a triangle whose centroid is in range and in the field of view,
    /// facing the camera; the occluded one also needs nothing of the scene in between.
    pub struct Coverage {
        pub stamp: Stamp,
        /// Triangles seen by the occluded metric (by the paper's when `occlusion` is 0).
        pub seen_triangles: u32,
        pub total_triangles: u32,
        /// `seen_triangles / total_triangles`, in [0, 1]: it depends on how the surface is
        /// tessellated.
        pub fraction: f64,
        /// The share of the surface's area seen, in [0, 1]: the same for any tessellation
        /// fine enough for the camera.
        pub area_fraction: f64,
        /// Triangles seen by the paper's metric.
        pub paper_seen_triangles: u32,
        /// 1 when the first three figures count with occlusion; 0 when the sim was run
        /// without it, and they are the paper's.
        pub occlusion: u32,
        /// `paper_seen_triangles / total_triangles`.
        pub paper_fraction: f64,
        /// The share of the area seen by the paper's metric.
        pub paper_area_fraction: f64,
    }
}

fixed_layout! {
    #[layout(type_name = "react::MissionStatus", size = 56, align = 8)]
    /// `mission/status`: mission progress, published by the planner.
    ///
    /// The orchestrator stops the graph when `phase` becomes [`MissionStatus::PHASE_DONE`].
    pub struct MissionStatus {
        pub stamp: Stamp,
        pub phase: u32,
        pub waypoint_index: u32,
        pub waypoint_count: u32,
        pub recovery_events: u32,
        /// [`WaypointList::digest`] of the plan the planner follows: proof of what it
        /// received, whoever published it.
        pub plan_digest: u64,
    }
}

impl WaypointList {
    /// A digest of the plan (count, home and the waypoints in use, byte for byte).
    pub fn digest(&self) -> u64 {
        let count = (self.count as usize).min(MAX_WAYPOINTS);
        let mut h = crate::digest::Fnv1a::default();
        h.bytes(&self.count.to_le_bytes());
        for c in self.home {
            h.number(c);
        }
        for w in &self.waypoints[..count] {
            h.bytes(crate::layout::PlainBytes::as_bytes(w));
        }
        h.finish()
    }
}

impl MissionStatus {
    pub const PHASE_WAITING: u32 = 0;
    pub const PHASE_INSPECTING: u32 = 1;
    pub const PHASE_RETURNING: u32 = 2;
    pub const PHASE_DONE: u32 = 3;
    pub const PHASE_FAILED: u32 = 4;
}

fixed_layout! {
    #[layout(type_name = "react::SdfHeader", size = 80, align = 8)]
    /// `map/sdf` user header: a dense signed distance grid follows as a `[f32]` slice of
    /// `dims[0] * dims[1] * dims[2]` values, x fastest.
    pub struct SdfHeader {
        pub stamp: Stamp,
        /// World position of voxel (0, 0, 0)'s centre (m).
        pub origin: [f64; 3],
        /// Edge length of one voxel (m).
        pub voxel_size: f64,
        pub dims: [u32; 3],
        pub _pad0: [u8; 4],
    }
}

impl SdfHeader {
    /// Number of voxels the slice must hold.
    pub fn voxel_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }
}

fixed_layout! {
    #[layout(type_name = "react::NodeHeartbeat", size = 88, align = 8)]
    /// `graph/heartbeat`: every node's liveness and readiness, several times a second.
    pub struct NodeHeartbeat {
        pub stamp: Stamp,
        /// The node's id from the graph file, UTF-8, zero-padded.
        pub node_id: [u8; NODE_ID_BYTES],
        pub pid: u32,
        /// One of the `STATE_*` constants.
        pub state: u32,
    }
}

impl NodeHeartbeat {
    pub const STATE_STARTING: u32 = 0;
    pub const STATE_READY: u32 = 1;
    pub const STATE_STOPPING: u32 = 2;
}

fixed_layout! {
    #[layout(type_name = "react::GraphCommand", size = 40, align = 8)]
    /// `graph/command`: the orchestrator's commands to the graph, latched so that a restarted
    /// node sees the last one.
    pub struct GraphCommand {
        pub stamp: Stamp,
        /// One of the `COMMAND_*` constants.
        pub command: u32,
        pub _pad0: [u8; 4],
    }
}

impl GraphCommand {
    /// Every node is ready: the mission clock may start.
    pub const COMMAND_START: u32 = 1;
    /// The graph is shutting down.
    pub const COMMAND_STOP: u32 = 2;
}

fixed_layout! {
    #[layout(type_name = "react::GraphEvent", size = 104, align = 8)]
    /// `graph/events`: lifecycle events of the graph's processes, for the recording.
    pub struct GraphEvent {
        pub stamp: Stamp,
        pub node_id: [u8; NODE_ID_BYTES],
        /// One of the `KIND_*` constants.
        pub kind: u32,
        pub pid: u32,
        /// Exit code, or the negated signal number when killed by a signal.
        pub exit_status: i32,
        pub restart_count: u32,
        pub _pad0: [u8; 8],
    }
}

impl GraphEvent {
    pub const KIND_STARTED: u32 = 1;
    pub const KIND_READY: u32 = 2;
    pub const KIND_EXITED: u32 = 3;
    pub const KIND_RESTARTING: u32 = 4;
    pub const KIND_HUNG_KILLED: u32 = 5;
    pub const KIND_GAVE_UP: u32 = 6;
    pub const KIND_MISSION_STARTED: u32 = 7;
    pub const KIND_MISSION_DONE: u32 = 8;
    /// `react run --chaos` killed (SIGKILL) or stalled (SIGSTOP) the node on purpose;
    /// `exit_status` holds the signal number.
    pub const KIND_FAULT_INJECTED: u32 = 9;
    /// The controller's failsafe: `planner/reference` went stale, so the vehicle holds
    /// station.
    pub const KIND_FAILSAFE_HOLD: u32 = 10;
    /// Stale past the second deadline: the vehicle goes home along its last tether.
    pub const KIND_FAILSAFE_HOME: u32 = 11;
    /// References came again: the vehicle follows the planner from where it stopped.
    pub const KIND_FAILSAFE_RESUMED: u32 = 12;
}

fixed_layout! {
    #[layout(type_name = "react::RecorderProgress", size = 40, align = 8)]
    /// `graph/recorder`: how far the recorder has got. In lockstep the sim does not run more
    /// than a few ticks ahead of it, so a recorder that falls behind slows the mission instead
    /// of losing messages.
    pub struct RecorderProgress {
        pub stamp: Stamp,
        /// The newest `rov/state` sequence number written to the recording.
        pub state_seq: u64,
    }
}

/// Writes `id` into a fixed node-id field, truncated to a UTF-8 boundary and zero-padded.
pub fn encode_node_id(id: &str) -> [u8; NODE_ID_BYTES] {
    let mut out = [0u8; NODE_ID_BYTES];
    let mut end = id.len().min(NODE_ID_BYTES);
    while !id.is_char_boundary(end) {
        end -= 1;
    }
    out[..end].copy_from_slice(&id.as_bytes()[..end]);
    out
}

/// Reads a node-id field written by [`encode_node_id`] (or a foreign peer).
pub fn decode_node_id(bytes: &[u8; NODE_ID_BYTES]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

fixed_layout! {
    #[layout(type_name = "react::ClockOffset", size = 360, align = 8)]
    /// `graph/clock`: another host's monotonic clock against this host's, as this host's
    /// bridge measures it from its own pings (NTP-style: the remote time at the midpoint of
    /// the round trip). Never forwarded: each host's recording holds its own view.
    pub struct ClockOffset {
        pub stamp: Stamp,
        /// The peer's clock minus this host's (ns), from the ping with the shortest round trip
        /// of the last few.
        pub offset_ns: i64,
        /// That ping's round trip (ns): the offset is known within half of it.
        pub rtt_ns: u64,
        /// Pings the estimate was chosen from.
        pub pings: u32,
        pub _pad0: [u8; 4],
        /// The peer host's name, UTF-8, zero-padded.
        pub peer: [u8; NODE_ID_BYTES],
        /// The topics this host receives from the peer, comma-separated, zero-padded: their
        /// send times are on the peer's clock.
        pub imported: [u8; CLOCK_TOPICS_BYTES],
    }
}

/// Room for the names of the topics [`ClockOffset::imported`] lists.
pub const CLOCK_TOPICS_BYTES: usize = 256;

impl ClockOffset {
    /// The topics whose send times are on the peer's clock.
    pub fn imported_topics(&self) -> Vec<String> {
        let end = self
            .imported
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.imported.len());
        String::from_utf8_lossy(&self.imported[..end])
            .split(',')
            .filter(|t| !t.is_empty())
            .map(str::to_string)
            .collect()
    }
}

// Every message carries a `Stamp` as its field `stamp`.
crate::stamp::impl_stamped!(
    RovState,
    TetherPath,
    WaypointList,
    PlannerReference,
    RecoveryPath,
    Wrench,
    Coverage,
    MissionStatus,
    SdfHeader,
    NodeHeartbeat,
    GraphCommand,
    GraphEvent,
    RecorderProgress,
    ObstaclePoints,
    ClockOffset,
);
