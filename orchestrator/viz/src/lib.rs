//! Visualisation channels for Foxglove, derived from the graph's streams: what the recorder
//! writes beside the raw topics and `react run --live` serves over Foxglove's WebSocket
//! protocol, as foxglove_bridge does for ROS.
//!
//! - `/viz/scene` — `foxglove.SceneUpdate` (protobuf, Foxglove's own schema): the scene's
//!   surface (extracted from `map/sdf` once), the coverage waypoints, the ROV, the tether and
//!   the latest recovery path, each its own entity, in frame `ned`.
//! - `/viz/transforms` — `foxglove.FrameTransform`: `world` (z up, as Foxglove draws) to
//!   `ned` (z down, the graph's frame).
//! - `/viz/metrics` — JSON with a JSON schema, for the plot panel: tether length, coverage,
//!   planner mode, waypoint, planning time, recovery events.
//!
//! The ROV, tether and metrics are sent at most every [`PERIOD_NS`] of mission time.

mod error;
pub mod live;
mod scene;

pub use error::Error;

use foxglove::Encode;
use foxglove::messages::{FrameTransform, Quaternion, SceneUpdate, Timestamp, Vector3};
use shared_types::topics;
use shared_types::{Coverage, PlainBytes, PlannerReference, RovState, TetherPath};

/// ROV, tether and metrics updates are this far apart in mission time at most (10 Hz).
pub const PERIOD_NS: u64 = 100_000_000;

pub const SCENE: &str = "/viz/scene";
pub const TRANSFORMS: &str = "/viz/transforms";
pub const METRICS: &str = "/viz/metrics";

/// A visualisation channel's description.
#[derive(Debug, Clone)]
pub struct VizChannel {
    pub topic: &'static str,
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema: Vec<u8>,
    pub message_encoding: String,
}

/// One message for a visualisation channel.
#[derive(Debug, Clone)]
pub struct VizMessage {
    pub topic: &'static str,
    /// Mission time (ns).
    pub mission_time_ns: u64,
    pub bytes: Vec<u8>,
}

const METRICS_SCHEMA: &str = r#"{"type":"object","properties":{
"mission_time_s":{"type":"number"},"tether_length_m":{"type":"number"},
"coverage_percent":{"type":"number"},"coverage_paper_percent":{"type":"number"},
"mode":{"type":"integer"},
"waypoint_index":{"type":"integer"},"planning_ms":{"type":"number"},
"recovery_events":{"type":"integer"}}}"#;

fn foxglove_channel<T: Encode>(topic: &'static str) -> VizChannel {
    let schema = T::get_schema().expect("Foxglove's well-known types carry their schema");
    VizChannel {
        topic,
        schema_name: schema.name,
        schema_encoding: schema.encoding,
        schema: schema.data.into_owned(),
        message_encoding: T::get_message_encoding(),
    }
}

/// The visualisation channels, in a fixed order.
pub fn channels() -> Vec<VizChannel> {
    vec![
        foxglove_channel::<SceneUpdate>(SCENE),
        foxglove_channel::<FrameTransform>(TRANSFORMS),
        VizChannel {
            topic: METRICS,
            schema_name: "react.Metrics".into(),
            schema_encoding: "jsonschema".into(),
            schema: METRICS_SCHEMA.as_bytes().to_vec(),
            message_encoding: "json".into(),
        },
    ]
}

fn encoded(message: &impl Encode) -> Vec<u8> {
    let mut bytes = Vec::new();
    message
        .encode(&mut bytes)
        .expect("encoding into a Vec cannot run out of room");
    bytes
}

/// A mission time as a Foxglove timestamp.
fn stamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Turns the graph's messages into visualisation messages.
#[derive(Debug, Default)]
pub struct Visualiser {
    sent_transform: bool,
    last_rov_ns: Option<u64>,
    last_tether_ns: Option<u64>,
    last_metrics_ns: Option<u64>,
    /// Of the area, by the sim's metric (with occlusion unless the sim runs without it).
    coverage_percent: f64,
    /// Of the triangles, by the paper's metric.
    coverage_paper_percent: f64,
}

impl Visualiser {
    /// The visualisation messages a message of bus topic `topic` gives (often none).
    pub fn on_message(&mut self, topic: &str, bytes: &[u8]) -> Vec<VizMessage> {
        let mut out = Vec::new();
        if !self.sent_transform {
            self.sent_transform = true;
            out.push(self.transform());
        }
        let due = |last: &mut Option<u64>, now: u64| {
            let due = last.is_none_or(|l| now >= l + PERIOD_NS || now < l);
            if due {
                *last = Some(now);
            }
            due
        };
        let scene = |update: SceneUpdate, mission_time_ns| VizMessage {
            topic: SCENE,
            mission_time_ns,
            bytes: encoded(&update),
        };
        match topic {
            t if t == topics::MAP_SDF.name => {
                if let Some(update) = scene::surface(bytes) {
                    out.push(scene(update, 0));
                }
            }
            t if t == topics::MISSION_WAYPOINTS.name => {
                if let Some(update) = scene::waypoints(bytes) {
                    out.push(scene(update, 0));
                }
            }
            t if t == topics::ROV_STATE.name => {
                if let Some(state) = RovState::from_bytes(bytes)
                    && due(&mut self.last_rov_ns, state.stamp.mission_time_ns)
                {
                    out.push(scene(scene::rov(&state), state.stamp.mission_time_ns));
                }
            }
            t if t == topics::TETHER_PATH.name => {
                if let Some(tether) = TetherPath::from_bytes(bytes)
                    && due(&mut self.last_tether_ns, tether.stamp.mission_time_ns)
                {
                    out.push(scene(scene::tether(&tether), tether.stamp.mission_time_ns));
                }
            }
            t if t == topics::PLANNER_RECOVERY_PATH.name => {
                if let Some(update) = scene::recovery_path(bytes) {
                    out.push(scene(update.0, update.1));
                }
            }
            t if t == topics::SIM_COVERAGE.name => {
                if let Some(c) = Coverage::from_bytes(bytes) {
                    self.coverage_percent = c.area_fraction * 100.0;
                    self.coverage_paper_percent = c.paper_fraction * 100.0;
                }
            }
            t if t == topics::PLANNER_REFERENCE.name => {
                if let Some(r) = PlannerReference::from_bytes(bytes)
                    && due(&mut self.last_metrics_ns, r.stamp.mission_time_ns)
                {
                    out.push(self.metrics(&r));
                }
            }
            _ => {}
        }
        out
    }

    fn transform(&self) -> VizMessage {
        // NED to z-up: half a turn about x.
        let transform = FrameTransform {
            timestamp: Some(stamp(0)),
            parent_frame_id: "world".into(),
            child_frame_id: scene::FRAME.into(),
            translation: Some(Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            rotation: Some(Quaternion {
                x: 1.0,
                y: 0.0,
                z: 0.0,
                w: 0.0,
            }),
        };
        VizMessage {
            topic: TRANSFORMS,
            mission_time_ns: 0,
            bytes: encoded(&transform),
        }
    }

    fn metrics(&self, r: &PlannerReference) -> VizMessage {
        let json = serde_json::json!({
            "mission_time_s": r.stamp.mission_time_ns as f64 * 1e-9,
            "tether_length_m": r.tether_length,
            "coverage_percent": self.coverage_percent,
            "coverage_paper_percent": self.coverage_paper_percent,
            "mode": r.mode,
            "waypoint_index": r.waypoint_index,
            "planning_ms": r.planning_time_ns as f64 * 1e-6,
            "recovery_events": r.recovery_events,
        });
        VizMessage {
            topic: METRICS,
            mission_time_ns: r.stamp.mission_time_ns,
            bytes: json.to_string().into_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use foxglove::Decode;
    use shared_types::{Stamp, Waypoint, WaypointList};

    use super::*;

    fn scene_of(message: &VizMessage) -> SceneUpdate {
        assert_eq!(message.topic, SCENE);
        SceneUpdate::decode(message.bytes.as_slice()).expect("a valid SceneUpdate")
    }

    #[test]
    fn the_graph_s_messages_become_scene_entities_in_the_ned_frame() {
        let mut viz = Visualiser::default();
        let mut plan = WaypointList {
            count: 3,
            ..WaypointList::default()
        };
        for (k, w) in plan.waypoints[..3].iter_mut().enumerate() {
            *w = Waypoint {
                position: [k as f64, 0.0, 1.5],
                ..Waypoint::default()
            };
        }
        let out = viz.on_message(topics::MISSION_WAYPOINTS.name, plan.as_bytes());
        // The frame transform comes first, once.
        assert_eq!(out[0].topic, TRANSFORMS);
        let transform = FrameTransform::decode(out[0].bytes.as_slice()).unwrap();
        assert_eq!(
            (
                transform.parent_frame_id.as_str(),
                transform.child_frame_id.as_str()
            ),
            ("world", "ned")
        );
        let waypoints = scene_of(&out[1]);
        assert_eq!(waypoints.entities[0].id, "waypoints");
        assert_eq!(waypoints.entities[0].frame_id, "ned");
        assert_eq!(waypoints.entities[0].spheres.len(), 3);

        let tether = TetherPath {
            node_count: 4,
            stamp: Stamp::new(1, 1_000_000_000, 1),
            ..TetherPath::default()
        };
        let out = viz.on_message(topics::TETHER_PATH.name, tether.as_bytes());
        let line = &scene_of(&out[0]).entities[0].lines[0];
        assert_eq!(line.points.len(), 4);
    }

    #[test]
    fn the_rov_is_sent_at_most_every_tenth_of_a_second_of_mission_time() {
        let mut viz = Visualiser::default();
        let mut sent = 0;
        for k in 0..40u64 {
            let state = RovState {
                stamp: Stamp::new(k + 1, k * 50_000_000, k + 1),
                position: [k as f64 * 0.01, 0.0, 1.0],
                ..RovState::default()
            };
            sent += viz
                .on_message(topics::ROV_STATE.name, state.as_bytes())
                .iter()
                .filter(|m| m.topic == SCENE)
                .count();
        }
        // 40 states 50 ms apart span 1.95 s: 20 updates.
        assert_eq!(sent, 20);
    }

    #[test]
    fn the_metrics_carry_the_coverage_by_both_metrics() {
        let mut viz = Visualiser::default();
        let coverage = Coverage {
            area_fraction: 0.25,
            paper_fraction: 0.75,
            ..Coverage::default()
        };
        viz.on_message(topics::SIM_COVERAGE.name, coverage.as_bytes());
        let reference = PlannerReference {
            stamp: Stamp::new(1, 1_000_000_000, 1),
            ..PlannerReference::default()
        };
        let out = viz.on_message(topics::PLANNER_REFERENCE.name, reference.as_bytes());
        let metrics = out
            .iter()
            .find(|m| m.topic == METRICS)
            .expect("metrics sent");
        let json: serde_json::Value = serde_json::from_slice(&metrics.bytes).unwrap();
        assert_eq!(json["coverage_percent"], 25.0);
        assert_eq!(json["coverage_paper_percent"], 75.0);
    }
}
