//! The `viewpoints` source: a coverage planner for any scene mesh.
//!
//! 1. Candidate viewpoints at the inspection distance along the surface normals (farther
//!    where the vehicle's clearance demands), each looking back at its surface point.
//! 2. What each candidate sees, by the sim's camera model (range, facing, field of view,
//!    occlusion by ray casts), computed on all cores.
//! 3. A small covering set, by greedy set cover.
//! 4. A short tour from the deployment point: nearest neighbour, then 2-opt, on leg costs
//!    that are straight lines where the vehicle's clearance allows and shortest paths around
//!    the structure where it does not; those detours become transit waypoints, so every leg
//!    of the plan is clear.

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel, CoverageTally, Pose};
use react_paths::paths_to::PathsTo;
use react_paths::shortest::shortest_path;
use react_sdf::mesh::TriangleMesh;
use react_sdf::sdf::{SdfRef, line_of_sight};
use shared_types::Waypoint;

use crate::Error;

/// The planner's options (also the `viewpoints` source's command line).
#[derive(Debug, Clone, clap::Args)]
pub struct ViewpointOptions {
    /// Distance from the surface at which viewpoints are placed (m).
    #[arg(long, default_value_t = 1.0)]
    pub distance: f64,
    /// Clearance the vehicle keeps from every surface, at viewpoints and along legs (m).
    #[arg(long, default_value_t = 0.5)]
    pub clearance: f64,
    /// Share of the surface's triangles to cover before the set cover stops.
    #[arg(long, default_value_t = 0.999)]
    pub target: f64,
    /// Candidate viewpoints to choose from (spread over the surface by area).
    #[arg(long, default_value_t = 1200)]
    pub candidates: usize,
    /// Ignore occlusion (faster; for convex scenes it changes nothing).
    #[arg(long)]
    pub no_occlusion: bool,
    #[command(flatten)]
    pub camera: Camera,
}

impl ViewpointOptions {
    pub fn check(&self) -> Result<(), Error> {
        shared_types::service::require_positive("--distance", self.distance)?;
        shared_types::service::require_positive("--clearance", self.clearance)?;
        if !(self.target > 0.0 && self.target <= 1.0) {
            return Err(Error::Target {
                target: self.target,
            });
        }
        if self.candidates == 0 {
            return Err(Error::NoCandidates);
        }
        Ok(self.camera.check()?)
    }
}

/// A plan and what it is predicted to achieve.
#[derive(Debug, Clone)]
pub struct ViewpointPlan {
    /// Viewpoints in tour order, with transit waypoints where a leg must go around.
    pub waypoints: Vec<Waypoint>,
    pub viewpoints: usize,
    pub candidates: usize,
    /// Share of the surface's triangles the waypoints see, by the camera model.
    pub predicted_coverage: f64,
    /// From the deployment point through every waypoint (m).
    pub tour_length: f64,
    /// From the last waypoint back to the deployment point (m).
    pub return_length: f64,
}

pub fn plan(
    surface: &TriangleMesh,
    field: &SdfRef,
    home: [f64; 3],
    options: &ViewpointOptions,
) -> Result<ViewpointPlan, Error> {
    options.check()?;
    let home = Vector3::from(home);
    if field.distance(home) < options.clearance {
        return Err(Error::HomeTooClose {
            home,
            distance: field.distance(home),
            clearance: options.clearance,
        });
    }
    let model = CoverageModel::new(surface, options.camera, !options.no_occlusion)?;
    let candidates = reachable(field, home, candidates(surface, field, options), options);
    if candidates.is_empty() {
        return Err(Error::NoClearCandidate);
    }
    let sets = visibility(&model, &candidates);
    let chosen = greedy_cover(&sets, model.triangle_count(), options.target);
    let stops: Vec<Vector3<f64>> = chosen.iter().map(|&c| candidates[c].position).collect();
    let order = tour(field, home, &stops, options.clearance)?;
    // Expand the legs into waypoints: transit points where a leg must go around.
    let mut waypoints = Vec::new();
    let mut at = home;
    let mut tour_length = 0.0;
    for &i in &order {
        let pose = candidates[chosen[i]];
        let leg = leg(field, at, pose.position, options.clearance)?;
        tour_length += polyline_length(&leg);
        for p in &leg[1..leg.len() - 1] {
            waypoints.push(Waypoint {
                position: [p.x, p.y, p.z],
                yaw: pose.yaw,
                pitch: 0.0,
            });
        }
        waypoints.push(Waypoint {
            position: [pose.position.x, pose.position.y, pose.position.z],
            yaw: pose.yaw,
            pitch: pose.pitch,
        });
        at = pose.position;
    }
    let return_length = polyline_length(&leg(field, at, home, options.clearance)?);
    let mut tally = CoverageTally::new(&model);
    for w in &waypoints {
        tally.add(&model, &pose_of(w));
    }
    Ok(ViewpointPlan {
        viewpoints: chosen.len(),
        candidates: candidates.len(),
        predicted_coverage: tally.fraction(),
        tour_length,
        return_length,
        waypoints,
    })
}

/// The camera pose a waypoint stands for.
pub fn pose_of(w: &Waypoint) -> Pose {
    Pose {
        position: Vector3::from(w.position),
        yaw: w.yaw,
        pitch: w.pitch,
    }
}

/// Candidates spread over the surface by area: one per `area / count` of surface, at the
/// inspection distance along the normal, or farther (up to twice) to keep the clearance.
fn candidates(surface: &TriangleMesh, field: &SdfRef, options: &ViewpointOptions) -> Vec<Pose> {
    let total = surface.area();
    let step = total / options.candidates as f64;
    let mut owed = 0.0;
    let mut out = Vec::new();
    for t in 0..surface.triangles.len() {
        let [a, b, c] = surface.corners(t).map(Vector3::from);
        let cross = (b - a).cross(&(c - a));
        owed += cross.norm() * 0.5;
        if owed < step {
            continue;
        }
        owed -= step;
        let Some(normal) = cross.try_normalize(1e-12) else {
            continue;
        };
        let centroid = (a + b + c) / 3.0;
        for factor in [1.0, 1.25, 1.5, 2.0] {
            let p = centroid + normal * options.distance * factor;
            let bounds = field.bounds();
            let inside = (0..3).all(|k| p[k] >= bounds.min[k] && p[k] <= bounds.max[k]);
            if inside && field.distance(p) >= options.clearance {
                out.push(Pose::looking_at(p, centroid));
                break;
            }
        }
    }
    out
}

/// The candidates a vehicle can get to from `home` keeping the clearance: in a dense
/// structure some lie in pockets closed off by pipes nearer each other than twice the
/// clearance. One search from home (grown only as far as the candidates need) decides them
/// all.
fn reachable(
    field: &SdfRef,
    home: Vector3<f64>,
    candidates: Vec<Pose>,
    options: &ViewpointOptions,
) -> Vec<Pose> {
    let Ok(mut from_home) = PathsTo::new(field, home, leg_clearance(field, options.clearance))
    else {
        return Vec::new();
    };
    candidates
        .into_iter()
        .filter(|c| {
            let node = from_home.lattice().nearest(c.position);
            node.is_some_and(|n| from_home.cost_to_go(n).ok().flatten().is_some())
        })
        .collect()
}

/// What each candidate sees, split across all cores, with a progress bar on a terminal.
fn visibility(model: &CoverageModel, candidates: &[Pose]) -> Vec<Vec<u32>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = candidates.len().div_ceil(threads).max(1);
    let bar = indicatif::ProgressBar::new(candidates.len() as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "viewpoints [{elapsed_precise}] {wide_bar} {pos}/{len}",
    ) {
        bar.set_style(style);
    }
    let sets = std::thread::scope(|scope| {
        let handles: Vec<_> = candidates
            .chunks(chunk)
            .map(|part| {
                let bar = &bar;
                scope.spawn(move || {
                    part.iter()
                        .map(|p| {
                            bar.inc(1);
                            model.seen_by(p)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a visibility worker panicked"))
            .collect()
    });
    bar.finish_and_clear();
    sets
}

/// Greedy set cover: take the candidate that sees the most triangles not yet seen, until
/// `target` of all triangles are seen or nothing more can be.
///
/// Lazily: a set's gain only shrinks as others are chosen, so a gain computed earlier bounds
/// it from above. The heap holds such bounds; the top's gain is computed afresh, and once it
/// still beats the next bound it is the best of all. Ties go to the lower index, as a scan of
/// every set would choose, so the result is that scan's.
fn greedy_cover(sets: &[Vec<u32>], triangles: usize, target: f64) -> Vec<usize> {
    use std::cmp::Reverse;
    let mut covered = vec![false; triangles];
    let mut count = 0;
    let mut chosen = Vec::new();
    let goal = (target * triangles as f64).ceil() as usize;
    let gain = |covered: &[bool], s: &[u32]| s.iter().filter(|&&t| !covered[t as usize]).count();
    let mut bounds: std::collections::BinaryHeap<(usize, Reverse<usize>)> = sets
        .iter()
        .enumerate()
        .map(|(i, s)| (s.len(), Reverse(i)))
        .collect();
    while count < goal {
        let Some((_, Reverse(i))) = bounds.pop() else {
            break;
        };
        let g = gain(&covered, &sets[i]);
        if bounds.peek().is_some_and(|&top| (g, Reverse(i)) < top) {
            bounds.push((g, Reverse(i)));
            continue;
        }
        if g == 0 {
            break;
        }
        for &t in &sets[i] {
            covered[t as usize] = true;
        }
        count += g;
        chosen.push(i);
    }
    chosen
}

/// A clear leg from `a` to `b`: the straight segment, or the shortest path around.
fn leg(
    field: &SdfRef,
    a: Vector3<f64>,
    b: Vector3<f64>,
    clearance: f64,
) -> Result<Vec<Vector3<f64>>, Error> {
    if line_of_sight(field, a, b, clearance, field.voxel_size() * 0.5) {
        return Ok(vec![a, b]);
    }
    shortest_path(field, a, b, leg_clearance(field, clearance)).map_err(|source| {
        Error::NoClearWay {
            from: a,
            to: b,
            source,
        }
    })
}

/// Shortest paths are pulled taut onto their clearance surface, and their chords may dip up
/// to half a voxel into it: legs are planned that much wider, so the plan keeps the
/// clearance it promises.
fn leg_clearance(field: &SdfRef, clearance: f64) -> f64 {
    clearance + field.voxel_size() * 0.5
}

fn polyline_length(points: &[Vector3<f64>]) -> f64 {
    points.windows(2).map(|p| (p[1] - p[0]).norm()).sum()
}

/// The order to visit `stops` in from `home` and back ([`crate::tour`]).
fn tour(
    field: &SdfRef,
    home: Vector3<f64>,
    stops: &[Vector3<f64>],
    clearance: f64,
) -> Result<Vec<usize>, Error> {
    let nodes: Vec<Vector3<f64>> = std::iter::once(home).chain(stops.iter().copied()).collect();
    let mut legs = crate::tour::Legs::new(&nodes, |a, b| {
        leg(field, a, b, clearance)
            .ok()
            .map(|p| polyline_length(&p))
    });
    let order = crate::tour::tour(&mut legs).ok_or(Error::Unreachable)?;
    Ok(order.into_iter().map(|i| i - 1).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Greedy set cover by a scan of every set each round: the definition.
    fn scanned(sets: &[Vec<u32>], triangles: usize, target: f64) -> Vec<usize> {
        let mut covered = vec![false; triangles];
        let (mut count, mut chosen) = (0, Vec::new());
        let goal = (target * triangles as f64).ceil() as usize;
        while count < goal {
            let gains = sets
                .iter()
                .map(|s| s.iter().filter(|&&t| !covered[t as usize]).count());
            let Some((best, g)) = gains
                .enumerate()
                .max_by_key(|&(i, g)| (g, std::cmp::Reverse(i)))
            else {
                break;
            };
            if g == 0 {
                break;
            }
            sets[best].iter().for_each(|&t| covered[t as usize] = true);
            count += g;
            chosen.push(best);
        }
        chosen
    }

    #[test]
    fn the_lazy_greedy_cover_chooses_what_a_scan_of_every_set_chooses() {
        let mut rng = shared_types::rng::SplitMix64::new(5);
        for round in 0..60 {
            let triangles = 50 + rng.below(400);
            let sets: Vec<Vec<u32>> = (0..1 + rng.below(80))
                .map(|_| {
                    // Overlapping runs, many of equal size, so ties are common.
                    let start = rng.below(triangles);
                    let len = 1 + rng.below(40.min(triangles - start));
                    (start..start + len).map(|t| t as u32).collect()
                })
                .collect();
            for target in [0.3, 0.8, 1.0] {
                assert_eq!(
                    greedy_cover(&sets, triangles, target),
                    scanned(&sets, triangles, target),
                    "round {round}, target {target}"
                );
            }
        }
    }
}
