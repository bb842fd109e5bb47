//! The topic table: every iceoryx2 service of the graph, its message type and its QoS.
//!
//! Every process opens services through these descriptors, so all openers agree on the
//! QoS settings iceoryx2 checks when a service is opened.

use std::marker::PhantomData;

use crate::bus::Message;
use crate::layout::HasLayout;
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
    /// Whether each message supersedes the one before (a per-tick stream). Between hosts such
    /// a topic goes best-effort, a lost message being replaced within a tick, and a host
    /// that joins late is not handed the last one: the next comes soon enough.
    pub stream: bool,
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
        stream: true,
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
        stream: false,
    };
    /// Many publishers, polled by the orchestrator and the recorder.
    pub const HEARTBEAT: Qos = Qos {
        history: 0,
        buffer: 64,
        max_publishers: 64,
        max_subscribers: 4,
        max_nodes: 64,
        notify: false,
        stream: true,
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

/// Visits the fixed-layout topics of the table with their message types, so that type-erased
/// users (the recorder, the replayer, the layout checks) list exactly the declared topics.
pub trait TopicVisitor {
    fn visit<T: Message + HasLayout>(&mut self, topic: &Topic<T>);
}

/// Declares each fixed-layout topic once: its constant, and its place in
/// [`visit_fixed_topics`].
macro_rules! topic_table {
    ($( $(#[$doc:meta])* $konst:ident: $message:ty = ($name:literal, $qos:expr); )*) => {
        $( $(#[$doc])* pub const $konst: Topic<$message> = Topic::new($name, $qos); )*

        /// Calls `visitor` once for every fixed-layout topic, in the order of the table.
        pub fn visit_fixed_topics(visitor: &mut impl TopicVisitor) {
            $( visitor.visit(&$konst); )*
        }
    };
}

topic_table! {
    ROV_STATE: RovState = ("rov/state", Qos::STREAM);
    TETHER_PATH: TetherPath = ("tether/path", Qos::LARGE_STREAM);
    MISSION_WAYPOINTS: WaypointList = ("mission/waypoints", Qos::LATCHED);
    MISSION_STATUS: MissionStatus = ("mission/status", Qos::LATCHED);
    PLANNER_REFERENCE: PlannerReference = ("planner/reference", Qos::STREAM);
    PLANNER_RECOVERY_PATH: RecoveryPath = ("planner/recovery_path", Qos::LATCHED);
    CONTROL_WRENCH: Wrench = ("control/wrench", Qos::STREAM);
    SIM_COVERAGE: Coverage = ("sim/coverage", Qos::STREAM);
    SIM_TETHER_TRUTH: TetherPath = ("sim/tether_truth", Qos::LARGE_STREAM);
    GRAPH_HEARTBEAT: NodeHeartbeat = ("graph/heartbeat", Qos::HEARTBEAT);
    GRAPH_COMMAND: GraphCommand = ("graph/command", Qos::LATCHED);
    /// Lifecycle events; the history lets the recorder, which starts first, see its own start.
    /// Published by `react`, by the controller's failsafe, and by a bridge from another host.
    GRAPH_EVENTS: GraphEvent = (
        "graph/events",
        Qos {
            history: 16,
            // A bridge sends each sender's events with a publisher of its own.
            max_publishers: 16,
            // A log: every event must reach the recording.
            stream: false,
            ..Qos::STREAM
        }
    );
    GRAPH_RECORDER: RecorderProgress = ("graph/recorder", Qos::LATCHED);
    /// Each bridge's estimate of the other host's clock, about once a second.
    GRAPH_CLOCK: ClockOffset = (
        "graph/clock",
        Qos {
            buffer: 16,
            max_publishers: 4,
            ..Qos::LATCHED
        }
    );
    /// Obstacle points to add to the map at runtime; the map is republished after each.
    MAP_POINTS: ObstaclePoints = (
        "map/points",
        Qos {
            history: 0,
            buffer: 16,
            ..Qos::LATCHED
        }
    );
}

/// The map, the one topic of the table without a fixed layout.
pub const MAP_SDF: MapTopic = MapTopic { name: "map/sdf" };
