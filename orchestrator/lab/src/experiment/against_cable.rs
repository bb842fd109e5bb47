//! The taut-tether model judged against the sim's physical cable over a run: how far their
//! lengths part, and how often they disagree about a wrap.
//!
//! Two tethers from the same anchor to the same vehicle agree about every wrap when one can
//! be slid onto the other through free space. The test here is the ruled surface between
//! them: both polylines are matched by the share of their length, and the straight rulings
//! between matched points are sampled against the map. A ruling that goes through an
//! obstacle means that an obstacle lies between the two tethers, so one of them is wrapped
//! round it and the other is not.

use nalgebra::Vector3;
use react_sdf::sdf::{DistanceField, SdfRef};
use serde::Serialize;
use shared_types::TetherPath;

/// Matched points per tick along both tethers.
const RULINGS: usize = 64;

/// Spread of a quantity over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

impl Spread {
    /// Of `values` (sorted in place); `None` when empty.
    pub fn of(values: &mut [f64]) -> Option<Spread> {
        values.sort_by(f64::total_cmp);
        let last = values.len().checked_sub(1)?;
        let at = |q: f64| values[(last as f64 * q).round() as usize];
        Some(Spread {
            p50: at(0.5),
            p95: at(0.95),
            max: values[last],
        })
    }
}

/// The model against the cable, over every tick both were sent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelAgainstCable {
    /// |L_model − L_cable| (m), the cable's length along its nodes.
    pub length_error_m: Spread,
    /// Share of the ticks in which an obstacle lies between the two tethers (0–1); `None`
    /// without a signed map, where what is inside an obstacle is not known.
    pub wrap_disagreement: Option<f64>,
    /// Ticks compared.
    pub ticks: usize,
}

/// One tick of a tether: when, how long, where.
#[derive(Debug, Clone, PartialEq)]
pub struct Tether {
    pub mission_time_ns: u64,
    pub length: f64,
    pub nodes: Vec<Vector3<f64>>,
}

impl Tether {
    pub fn of(path: &TetherPath) -> Tether {
        let count = (path.node_count as usize).min(path.nodes.len());
        Tether {
            mission_time_ns: path.stamp.mission_time_ns,
            length: path.length,
            nodes: path.nodes[..count]
                .iter()
                .map(|n| Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64))
                .collect(),
        }
    }
}

/// Pairs each of `cables` with the model's tether of the same mission time in `models`
/// (both in time order) and compares them; an obstacle lies between them where a ruling
/// passes more than `depth` into one of `field`'s. `None` when no tick has both.
pub fn compare(
    models: &[Tether],
    cables: &[Tether],
    field: Option<&SdfRef>,
    depth: f64,
) -> Option<ModelAgainstCable> {
    let mut errors = Vec::new();
    let mut disagreeing = 0;
    let mut next = 0;
    for cable in cables {
        let at = cable.mission_time_ns;
        while next + 1 < models.len() && models[next + 1].mission_time_ns <= at {
            next += 1;
        }
        let Some(model) = models.get(next).filter(|m| m.mission_time_ns == at) else {
            continue;
        };
        errors.push((model.length - cable.length).abs());
        if field.is_some_and(|f| obstacle_between(&model.nodes, &cable.nodes, f, depth)) {
            disagreeing += 1;
        }
    }
    let ticks = errors.len();
    Some(ModelAgainstCable {
        length_error_m: Spread::of(&mut errors)?,
        wrap_disagreement: field.map(|_| disagreeing as f64 / ticks as f64),
        ticks,
    })
}

/// Whether a ruling between `a` and `b`, matched by the share of their length, passes more
/// than `depth` into an obstacle of `field`.
pub fn obstacle_between(
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    field: &impl DistanceField,
    depth: f64,
) -> bool {
    if a.len() < 2 || b.len() < 2 {
        return false;
    }
    let step = field.resolution() * 0.5;
    let (along_a, along_b) = (Along::new(a), Along::new(b));
    (1..RULINGS).any(|k| {
        let share = k as f64 / RULINGS as f64;
        let (p, q) = (along_a.at(share), along_b.at(share));
        let samples = ((q - p).norm() / step).ceil() as usize;
        (1..samples).any(|s| field.distance(p + (q - p) * (s as f64 / samples as f64)) < -depth)
    })
}

/// A polyline walked by the share of its length.
struct Along<'a> {
    points: &'a [Vector3<f64>],
    /// Length from the first point to each point.
    cumulative: Vec<f64>,
}

impl<'a> Along<'a> {
    fn new(points: &'a [Vector3<f64>]) -> Self {
        let mut cumulative = vec![0.0];
        for w in points.windows(2) {
            cumulative.push(cumulative.last().unwrap() + (w[1] - w[0]).norm());
        }
        Along { points, cumulative }
    }

    fn at(&self, share: f64) -> Vector3<f64> {
        let total = *self.cumulative.last().unwrap();
        let s = share * total;
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .clamp(1, self.points.len() - 1);
        let span = self.cumulative[i] - self.cumulative[i - 1];
        let t = if span > 0.0 {
            (s - self.cumulative[i - 1]) / span
        } else {
            0.0
        };
        self.points[i - 1] + (self.points[i] - self.points[i - 1]) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An upright round post of radius 0.5 m at the origin.
    struct Post;

    impl DistanceField for Post {
        fn distance(&self, p: Vector3<f64>) -> f64 {
            (p.x * p.x + p.y * p.y).sqrt() - 0.5
        }
        fn resolution(&self) -> f64 {
            0.05
        }
    }

    /// From (−2, 0) to (2, 0) round one side of the post at radius `r`, `n` points on the
    /// arc.
    fn round(side: f64, r: f64, n: usize) -> Vec<Vector3<f64>> {
        let mut points = vec![Vector3::new(-2.0, 0.0, 0.0)];
        for k in 0..=n {
            let angle = std::f64::consts::PI * (1.0 - k as f64 / n as f64);
            points.push(Vector3::new(r * angle.cos(), side * r * angle.sin(), 0.0));
        }
        points.push(Vector3::new(2.0, 0.0, 0.0));
        points
    }

    #[test]
    fn tethers_on_the_same_side_of_a_post_agree_and_on_opposite_sides_do_not() {
        let taut = round(1.0, 0.7, 16);
        let hugging = round(1.0, 0.51, 16);
        let other_side = round(-1.0, 0.51, 16);
        assert!(!obstacle_between(&taut, &hugging, &Post, 0.1));
        assert!(obstacle_between(&taut, &other_side, &Post, 0.1));
        // A straight tether beside the post, clear of it, agrees with one that bends round
        // the same side.
        let beside = vec![Vector3::new(-2.0, 1.0, 0.0), Vector3::new(2.0, 1.0, 0.0)];
        let bent = vec![
            Vector3::new(-2.0, 1.0, 0.0),
            Vector3::new(0.0, 0.8, 0.0),
            Vector3::new(2.0, 1.0, 0.0),
        ];
        assert!(!obstacle_between(&beside, &bent, &Post, 0.1));
    }

    #[test]
    fn the_spread_takes_the_nearest_rank() {
        let mut values: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        let spread = Spread::of(&mut values).unwrap();
        assert_eq!(
            spread,
            Spread {
                p50: 50.0,
                p95: 95.0,
                max: 100.0
            }
        );
        assert_eq!(Spread::of(&mut []), None);
    }
}
