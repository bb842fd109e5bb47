//! The `pipe-network` scene: a procedurally generated network of straight pipes, elbows and
//! tees of several diameters, about 7.4 x 6.7 x 4.1 m.
//!
//! STAND-IN for FC-Planner's pipe structure at 1/10 scale, the scene of the paper's
//! simulation study (GPL data that may not ship), so that the study runs without data files;
//! the real scan and trajectory load as they are. Pipes run on a lattice of about 0.5 m
//! and never share a lattice point (except where a tee branches off), so they only meet at
//! tees; the three trunks span the full extent.

use nalgebra::Vector3;
use shared_types::rng::SplitMix64;

use super::primitives::{Ring, cylinder, elbow};
use crate::mesh::TriangleMesh;

/// Lattice size in points and spacing (m): the trunks span 7.4 x 6.7 x 3.8 m between their
/// end points, and their radius brings the height to about 4.1 m.
const POINTS: [i32; 3] = [15, 14, 8];
const SPACING: [f64; 3] = [7.4 / 14.0, 6.7 / 13.0, 3.8 / 7.0];
const RADII: [f64; 4] = [0.05, 0.08, 0.11, 0.15];
const BRANCHES: usize = 14;

type Point = [i32; 3];

const DIRECTIONS: [Point; 6] = [
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
];

fn step(p: Point, d: Point, n: i32) -> Point {
    [p[0] + d[0] * n, p[1] + d[1] * n, p[2] + d[2] * n]
}

fn inside(p: Point) -> bool {
    (0..3).all(|a| p[a] >= 0 && p[a] < POINTS[a])
}

/// One pipe run: its lattice corners in order, and its radius.
struct Run {
    corners: Vec<Point>,
    radius: f64,
}

struct Network {
    used: std::collections::HashSet<Point>,
    runs: Vec<Run>,
}

impl Network {
    fn free(&self, p: Point) -> bool {
        inside(p) && !self.used.contains(&p)
    }

    /// Claims the lattice points of a straight stretch, if all are free (the first may
    /// already be claimed: it is where the stretch starts).
    fn claim(&mut self, from: Point, d: Point, n: i32) -> bool {
        if !(1..=n).all(|k| self.free(step(from, d, k))) {
            return false;
        }
        for k in 0..=n {
            self.used.insert(step(from, d, k));
        }
        true
    }
}

/// The network for `seed`, as closed meshes that overlap only where a branch meets its main.
pub fn pipe_network(seed: u64, origin: Vector3<f64>) -> Vec<TriangleMesh> {
    let mut rng = SplitMix64::new(seed);
    let mut net = Network {
        used: Default::default(),
        runs: Vec::new(),
    };
    let [nx, ny, nz] = POINTS;
    // Trunks spanning each axis, so the network fills its box.
    let trunks = [
        ([0, 2, nz - 1], [1, 0, 0], nx - 1),
        ([nx - 3, 0, nz - 3], [0, 1, 0], ny - 1),
        ([3, ny - 2, 0], [0, 0, 1], nz - 1),
    ];
    for (start, d, n) in trunks {
        if net.claim(start, d, n) {
            net.runs.push(Run {
                corners: vec![start, step(start, d, n)],
                radius: RADII[3],
            });
        }
    }
    // Branches: tee off a straight stretch of an existing run, then walk with turns.
    let mut attempts = 0;
    while net.runs.len() < 3 + BRANCHES && attempts < 2000 {
        attempts += 1;
        let parent = rng.below(net.runs.len());
        let corners = &net.runs[parent].corners;
        let leg = rng.below(corners.len() - 1);
        let (a, b) = (corners[leg], corners[leg + 1]);
        let length = (0..3).map(|k| (b[k] - a[k]).abs()).max().unwrap();
        if length < 3 {
            continue;
        }
        let along = 1 + rng.below(length as usize - 1) as i32;
        let unit = [0, 1, 2].map(|k| (b[k] - a[k]).signum());
        let tee = step(a, unit, along);
        let radius = RADII[rng.below(3).min(rng.below(3))].min(net.runs[parent].radius);
        let mut corners = vec![tee];
        let mut heading: Option<Point> = None;
        for _ in 0..3 {
            let last = *corners.last().unwrap();
            let choices: Vec<Point> = DIRECTIONS
                .iter()
                .copied()
                .filter(|d| {
                    let parallel_to_parent =
                        heading.is_none() && (d == &unit || d == &unit.map(|c| -c));
                    let reverses = heading.is_some_and(|h| h == *d || h == d.map(|c| -c));
                    !parallel_to_parent && !reverses
                })
                .collect();
            let d = choices[rng.below(choices.len())];
            let n = 2 + rng.below(5) as i32;
            // Leave a lattice point between the tee and anything else.
            if !net.claim(last, d, n) {
                break;
            }
            corners.push(step(last, d, n));
            heading = Some(d);
        }
        if corners.len() >= 2 {
            net.runs.push(Run { corners, radius });
        }
    }
    net.runs
        .iter()
        .flat_map(|run| run_meshes(run, origin))
        .collect()
}

/// Straight pieces between corners, an elbow at each inner corner.
fn run_meshes(run: &Run, origin: Vector3<f64>) -> Vec<TriangleMesh> {
    let world = |p: Point| origin + Vector3::from([0, 1, 2].map(|a| p[a] as f64 * SPACING[a]));
    let bend = 2.0 * run.radius;
    let points: Vec<Vector3<f64>> = run.corners.iter().map(|&p| world(p)).collect();
    let mut meshes = Vec::new();
    let mut start = points[0];
    for i in 1..points.len() {
        let direction = (points[i] - points[i - 1]).normalize();
        let is_corner = i + 1 < points.len();
        let end = if is_corner {
            points[i] - direction * bend
        } else {
            points[i]
        };
        meshes.push(cylinder(start, end, run.radius));
        if is_corner {
            let next = (points[i + 1] - points[i]).normalize();
            let ring = Ring::facing(end, direction);
            meshes.push(elbow(
                ring,
                end + next * bend,
                std::f64::consts::FRAC_PI_2,
                run.radius,
            ));
            start = points[i] + next * bend;
        }
    }
    meshes
}
