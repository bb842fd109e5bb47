//! The `foxglove.SceneUpdate` entities: one per thing drawn, replaced by id on each update.

use foxglove::messages::{
    ArrowPrimitive, Color, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, TriangleListPrimitive, Vector3, line_primitive,
};
use shared_types::{PlainBytes, RecoveryPath, RovState, TetherPath, WaypointList};

use super::stamp;

/// The frame every entity is drawn in: the graph's own, z down.
pub const FRAME: &str = "ned";

const GREY: Color = Color {
    r: 0.6,
    g: 0.6,
    b: 0.65,
    a: 1.0,
};
const TETHER: Color = Color {
    r: 0.9,
    g: 0.2,
    b: 0.1,
    a: 1.0,
};
const RECOVERY: Color = Color {
    r: 0.1,
    g: 0.8,
    b: 0.3,
    a: 1.0,
};
const WAYPOINT: Color = Color {
    r: 0.2,
    g: 0.4,
    b: 1.0,
    a: 0.8,
};
const ROV: Color = Color {
    r: 1.0,
    g: 0.8,
    b: 0.0,
    a: 1.0,
};

fn point(p: [f64; 3]) -> Point3 {
    Point3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn point32(p: [f32; 3]) -> Point3 {
    point(p.map(f64::from))
}

fn entity(id: &str, mission_time_ns: u64) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp(mission_time_ns)),
        frame_id: FRAME.into(),
        id: id.into(),
        ..SceneEntity::default()
    }
}

fn update(entity: SceneEntity) -> SceneUpdate {
    SceneUpdate {
        entities: vec![entity],
        ..SceneUpdate::default()
    }
}

fn line(points: Vec<Point3>, color: Color, thickness: f64) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        thickness,
        scale_invariant: false,
        points,
        color: Some(color),
        ..LinePrimitive::default()
    }
}

/// The scene's surface, extracted from a `map/sdf` message (header, then voxels).
pub fn surface(bytes: &[u8]) -> Option<SceneUpdate> {
    let grid = react_sdf::sdf::SdfGrid::from_message_bytes(bytes).ok()?;
    // A signed map's surface is its zero level; an unsigned scan's, half a voxel out.
    let signed = grid.values.iter().any(|&v| v < 0.0);
    let level = if signed {
        0.0
    } else {
        0.5 * grid.voxel_size as f32
    };
    let mesh = react_sdf::surface::extract(&grid, level);
    let mut scene = entity("scene", 0);
    scene.triangles.push(TriangleListPrimitive {
        pose: None,
        points: mesh.vertices.iter().map(|&v| point(v)).collect(),
        color: Some(GREY),
        colors: Vec::new(),
        indices: mesh.triangles.iter().flatten().copied().collect(),
    });
    Some(update(scene))
}

/// The coverage waypoints, as spheres joined in order.
pub fn waypoints(bytes: &[u8]) -> Option<SceneUpdate> {
    let plan = WaypointList::from_bytes(bytes)?;
    let count = (plan.count as usize).min(plan.waypoints.len());
    let points: Vec<Point3> = plan.waypoints[..count]
        .iter()
        .map(|w| point(w.position))
        .collect();
    let mut e = entity("waypoints", 0);
    e.spheres = points
        .iter()
        .map(|p| SpherePrimitive {
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                }),
                orientation: None,
            }),
            size: Some(Vector3 {
                x: 0.1,
                y: 0.1,
                z: 0.1,
            }),
            color: Some(WAYPOINT),
        })
        .collect();
    e.lines.push(line(points, WAYPOINT, 0.01));
    Some(update(e))
}

/// The vehicle: an arrow along its heading.
pub fn rov(state: &RovState) -> SceneUpdate {
    let [x, y, z] = state.position;
    let half = state.yaw * 0.5;
    let mut e = entity("rov", state.stamp.mission_time_ns);
    e.arrows.push(ArrowPrimitive {
        pose: Some(Pose {
            position: Some(Vector3 { x, y, z }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: half.sin(),
                w: half.cos(),
            }),
        }),
        shaft_length: 0.3,
        shaft_diameter: 0.1,
        head_length: 0.15,
        head_diameter: 0.2,
        color: Some(ROV),
    });
    update(e)
}

/// The tether model's polyline.
pub fn tether(tether: &TetherPath) -> SceneUpdate {
    let count = (tether.node_count as usize).min(tether.nodes.len());
    let mut e = entity("tether", tether.stamp.mission_time_ns);
    e.lines.push(line(
        tether.nodes[..count].iter().map(|&n| point32(n)).collect(),
        TETHER,
        0.03,
    ));
    update(e)
}

/// The latest recovery path, and its mission time.
pub fn recovery_path(bytes: &[u8]) -> Option<(SceneUpdate, u64)> {
    let path = RecoveryPath::from_bytes(bytes)?;
    let count = (path.count as usize).min(path.points.len());
    let mut e = entity("recovery_path", path.stamp.mission_time_ns);
    e.lines.push(line(
        path.points[..count].iter().map(|&p| point32(p)).collect(),
        RECOVERY,
        0.04,
    ));
    Some((update(e), path.stamp.mission_time_ns))
}
