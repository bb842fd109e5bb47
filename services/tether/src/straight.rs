//! STAND-IN for the taut-tether model (Algorithm 1, issue 4): a straight line from the anchor
//! to the vehicle, ignoring obstacles. It speaks the real `tether/path` type so the graph runs
//! end to end; it never wraps and never reports contacts.

use nalgebra::Vector3;
use shared_types::{MAX_TETHER_NODES, TetherPath};

/// A straight tether sampled at resolution `delta`.
#[derive(Debug, Clone)]
pub struct StraightTether {
    pub anchor: Vector3<f64>,
    pub delta: f64,
}

impl StraightTether {
    /// Fills `out` with the tether to `rov`: nodes every `delta` from the anchor, the vehicle
    /// last. Returns the length.
    pub fn fill(&self, rov: Vector3<f64>, out: &mut TetherPath) -> f64 {
        let span = rov - self.anchor;
        let length = span.norm();
        let segments = ((length / self.delta).ceil() as usize).clamp(1, MAX_TETHER_NODES - 1);
        for (i, node) in out.nodes[..=segments].iter_mut().enumerate() {
            let p = self.anchor + span * (i as f64 / segments as f64);
            *node = [p.x as f32, p.y as f32, p.z as f32];
        }
        out.node_count = segments as u32 + 1;
        out.contact_count = 0;
        out.length = length;
        length
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn length_is_the_straight_distance_and_nodes_are_delta_apart() {
        let tether = StraightTether {
            anchor: Vector3::new(0.0, 0.0, 0.0),
            delta: 0.05,
        };
        let mut path = TetherPath::zeroed();
        let length = tether.fill(Vector3::new(3.0, 4.0, 0.0), &mut path);
        assert!((length - 5.0).abs() < 1e-12);
        assert_eq!(path.node_count, 101);
        assert_eq!(path.nodes[100], [3.0, 4.0, 0.0]);
        assert_eq!(path.nodes[0], [0.0, 0.0, 0.0]);
    }
}
