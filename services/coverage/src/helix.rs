//! A helical inspection path around a straight pipe axis, as in the paper's basin test.

use nalgebra::Vector3;
use shared_types::Waypoint;

use crate::Error;

/// Which way the helix turns, seen looking from the axis start towards its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Turn {
    Clockwise,
    Counterclockwise,
}

/// A helix around the segment `axis_start`–`axis_end`; also the `helix` source's options.
#[derive(Debug, Clone, clap::Args)]
pub struct Helix {
    /// Start of the pipe axis (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3, default_value = "-0.9,0,1.5")]
    pub axis_start: [f64; 3],
    /// End of the pipe axis (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3, default_value = "0.9,0,1.5")]
    pub axis_end: [f64; 3],
    /// Distance from the axis (m): the pipe radius plus the inspection distance.
    #[arg(long, default_value_t = 1.0)]
    pub radius: f64,
    #[arg(long, default_value_t = 2.0)]
    pub turns: f64,
    /// Advance along the axis per turn (m). Unset, the turns spread over the whole axis;
    /// set, the helix starts at the axis start and the axis end gives only the direction.
    #[arg(long)]
    pub pitch: Option<f64>,
    #[arg(long, default_value_t = 8)]
    pub points_per_turn: usize,
    #[arg(long, value_enum, default_value_t = Turn::Clockwise)]
    pub turn: Turn,
}

/// Builds the waypoints: evenly spaced in angle, each looking at the axis.
pub fn waypoints(helix: &Helix) -> Result<Vec<Waypoint>, Error> {
    let start = Vector3::from(helix.axis_start);
    let axis = Vector3::from(helix.axis_end) - start;
    let length = axis.norm();
    if length < 1e-9 {
        return Err(Error::HelixAxisCoincides);
    }
    if !(helix.radius > 0.0 && helix.radius.is_finite()) {
        return Err(Error::HelixRadius {
            radius: helix.radius,
        });
    }
    if !(helix.turns > 0.0 && helix.turns.is_finite()) {
        return Err(Error::HelixTurns { turns: helix.turns });
    }
    if helix.points_per_turn < 3 {
        return Err(Error::HelixPointsPerTurn);
    }
    let along = axis / length;
    let axis = match helix.pitch {
        Some(pitch) if pitch > 0.0 && pitch.is_finite() => along * pitch * helix.turns,
        Some(pitch) => return Err(Error::HelixPitch { pitch }),
        None => axis,
    };
    // A unit vector across the axis, preferring "up" (-z in NED) so the helix starts above.
    let up = Vector3::new(0.0, 0.0, -1.0);
    let u = {
        let candidate = up - along * along.dot(&up);
        if candidate.norm() > 1e-6 {
            candidate.normalize()
        } else {
            Vector3::x()
        }
    };
    let v = along.cross(&u);
    let sign = match helix.turn {
        Turn::Clockwise => 1.0,
        Turn::Counterclockwise => -1.0,
    };
    let count = (helix.turns * helix.points_per_turn as f64).round() as usize + 1;
    let mut last_yaw = 0.0;
    let points = (0..count)
        .map(|i| {
            let s = i as f64 / (count - 1) as f64;
            let angle = sign * s * helix.turns * std::f64::consts::TAU;
            let radial = u * angle.cos() + v * angle.sin();
            let position = start + axis * s + radial * helix.radius;
            let look = -radial;
            let horizontal = (look.x * look.x + look.y * look.y).sqrt();
            // Straight above or below the axis the heading is free: keep the last one.
            if horizontal > 0.2 {
                last_yaw = look.y.atan2(look.x);
            }
            Waypoint {
                position: position.into(),
                yaw: last_yaw,
                // Positive looking down (+z in NED), as the camera model takes it.
                pitch: look.z.atan2(horizontal),
            }
        })
        .collect();
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pipe_helix(turn: Turn) -> Helix {
        Helix {
            axis_start: [-1.5, 0.0, 1.5],
            axis_end: [1.5, 0.0, 1.5],
            radius: 1.0,
            turns: 3.0,
            pitch: None,
            points_per_turn: 12,
            turn,
        }
    }

    #[test]
    fn every_point_lies_on_the_cylinder_and_advances_along_the_axis() {
        let points = waypoints(&pipe_helix(Turn::Clockwise)).unwrap();
        assert_eq!(points.len(), 37);
        for pair in points.windows(2) {
            assert!(pair[1].position[0] > pair[0].position[0]);
        }
        for p in &points {
            let [_, y, z] = p.position;
            let r = (y * y + (z - 1.5) * (z - 1.5)).sqrt();
            assert!((r - 1.0).abs() < 1e-12, "radius {r}");
        }
        assert_eq!(
            points[0].position,
            [-1.5, 0.0, 0.5],
            "starts above the pipe"
        );
        assert_eq!(points[36].position[0], 1.5);
    }

    #[test]
    fn the_two_directions_mirror_each_other() {
        let cw = waypoints(&pipe_helix(Turn::Clockwise)).unwrap();
        let ccw = waypoints(&pipe_helix(Turn::Counterclockwise)).unwrap();
        for (a, b) in cw.iter().zip(&ccw) {
            assert!((a.position[1] + b.position[1]).abs() < 1e-12);
            assert!((a.position[2] - b.position[2]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_camera_looks_at_the_axis() {
        let points = waypoints(&pipe_helix(Turn::Clockwise)).unwrap();
        // A quarter turn in, the vehicle is beside the pipe and looks straight across at it.
        let beside = &points[3];
        assert!((beside.position[2] - 1.5).abs() < 1e-9);
        let facing_east = beside.yaw.sin();
        assert!(beside.yaw.cos().abs() < 1e-9);
        assert_eq!(facing_east.signum(), -beside.position[1].signum());
        assert!(beside.pitch.abs() < 1e-9);
        // Above the pipe (smaller z in NED) it looks straight down: pitch is positive down.
        assert!(points[0].position[2] < 1.5);
        assert!((points[0].pitch - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn degenerate_inputs_are_refused() {
        let mut h = pipe_helix(Turn::Clockwise);
        h.axis_end = h.axis_start;
        assert!(waypoints(&h).unwrap_err().to_string().contains("coincide"));
        let mut h = pipe_helix(Turn::Clockwise);
        h.radius = f64::NAN;
        assert!(waypoints(&h).is_err());
        let mut h = pipe_helix(Turn::Clockwise);
        h.pitch = Some(0.0);
        assert!(waypoints(&h).unwrap_err().to_string().contains("pitch"));
    }

    #[test]
    fn a_pitch_sets_the_advance_per_turn_from_the_axis_start() {
        let mut h = pipe_helix(Turn::Clockwise);
        h.pitch = Some(0.4);
        let points = waypoints(&h).unwrap();
        // Three turns of 12 points: one turn on, the helix is 0.4 m further along x.
        for (a, b) in points.iter().zip(&points[12..]) {
            assert!((b.position[0] - a.position[0] - 0.4).abs() < 1e-12);
        }
        assert!((points.last().unwrap().position[0] - (-1.5 + 1.2)).abs() < 1e-12);
    }
}
