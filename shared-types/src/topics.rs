//! The topic table: every iceoryx2 service of the graph, its message type and its QoS.
//!
//! Every process opens services through these descriptors, so all openers agree on the
//! QoS settings iceoryx2 checks when a service is opened.

use std::marker::PhantomData;

use crate::messages::*;

/// Quality-of-service settings of one topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a late subscriber receives on connect (1 = latched).
    pub history: usize,
    /// Samples each subscriber can queue before the oldest is overwritten.
    pub buffer: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub max_nodes: usize,
    /// Whether a send wakes subscribers. Topics without it are polled (heartbeats).
    pub notify: bool,
}

impl Qos {
    /// A per-tick stream: deep queues so the recorder keeps up with lockstep bursts, and the
    /// last sample kept for a restarted subscriber.
    pub const STREAM: Qos = Qos {
        history: 1,
        buffer: 256,
        max_publishers: 2,
        max_subscribers: 8,
        max_nodes: 20,
        notify: true,
    };
    /// A stream of large samples: shallower queues bound the shared memory they take.
    pub const LARGE_STREAM: Qos = Qos {
        buffer: 64,
        ..Qos::STREAM
    };
    /// Rarely sent state that late joiners must still see (plans, commands).
    pub const LATCHED: Qos = Qos {
        history: 1,
        buffer: 4,
        max_publishers: 2,
        max_subscribers: 8,
        max_nodes: 64,
        notify: true,
    };
    /// Many publishers, polled by the orchestrator and the recorder.
    pub const HEARTBEAT: Qos = Qos {
        history: 0,
        buffer: 64,
        max_publishers: 64,
        max_subscribers: 4,
        max_nodes: 64,
        notify: false,
    };
}

/// A typed topic.
#[derive(Debug)]
pub struct Topic<T> {
    /// Name within the run's namespace, e.g. `rov/state`; also the MCAP channel name.
    pub name: &'static str,
    pub qos: Qos,
    message: PhantomData<fn() -> T>,
}

impl<T> Topic<T> {
    pub const fn new(name: &'static str, qos: Qos) -> Self {
        Topic {
            name,
            qos,
            message: PhantomData,
        }
    }
}

/// The SDF map: a [`SdfHeader`] user header plus a `[f32]` slice, history 1, read in place.
#[derive(Debug)]
pub struct MapTopic {
    pub name: &'static str,
}

pub const ROV_STATE: Topic<RovState> = Topic::new("rov/state", Qos::STREAM);
pub const TETHER_PATH: Topic<TetherPath> = Topic::new("tether/path", Qos::LARGE_STREAM);
pub const MISSION_WAYPOINTS: Topic<WaypointList> = Topic::new("mission/waypoints", Qos::LATCHED);
pub const MISSION_STATUS: Topic<MissionStatus> = Topic::new("mission/status", Qos::LATCHED);
pub const PLANNER_REFERENCE: Topic<PlannerReference> = Topic::new("planner/reference", Qos::STREAM);
pub const PLANNER_RECOVERY_PATH: Topic<RecoveryPath> =
    Topic::new("planner/recovery_path", Qos::LATCHED);
pub const CONTROL_WRENCH: Topic<Wrench> = Topic::new("control/wrench", Qos::STREAM);
pub const SIM_COVERAGE: Topic<Coverage> = Topic::new("sim/coverage", Qos::STREAM);
pub const SIM_TETHER_TRUTH: Topic<TetherPath> = Topic::new("sim/tether_truth", Qos::LARGE_STREAM);
pub const GRAPH_HEARTBEAT: Topic<NodeHeartbeat> = Topic::new("graph/heartbeat", Qos::HEARTBEAT);
pub const GRAPH_COMMAND: Topic<GraphCommand> = Topic::new("graph/command", Qos::LATCHED);
/// Lifecycle events; the history lets the recorder, which starts first, see its own start.
pub const GRAPH_EVENTS: Topic<GraphEvent> = Topic::new(
    "graph/events",
    Qos {
        history: 16,
        ..Qos::STREAM
    },
);
pub const GRAPH_RECORDER: Topic<RecorderProgress> = Topic::new("graph/recorder", Qos::LATCHED);
/// Obstacle points to add to the map at runtime; the map is republished after each.
pub const MAP_POINTS: Topic<ObstaclePoints> = Topic::new(
    "map/points",
    Qos {
        history: 0,
        buffer: 16,
        ..Qos::LATCHED
    },
);
pub const MAP_SDF: MapTopic = MapTopic { name: "map/sdf" };
