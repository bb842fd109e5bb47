//! Refinement of a recovery path, as in the paper: offset from the obstacles by δ_obst, a
//! seeded stochastic perturbation, overlapping cubic least-squares smoothing, repeated until
//! the path is collision-free with the clearance.
//!
//! The raw candidate of Algorithm 3 hugs the clearance surface (a retrace along the tether's
//! bends, then a taut shortest path) and turns sharply at its bends, which a vehicle tracks
//! badly. The refined path keeps its ends, leaves the surface by δ_obst where it came close,
//! and is smooth. Each attempt is checked (every point clear, every segment in line of sight
//! with the clearance); a failed attempt retries with a larger offset and a smaller
//! perturbation, and if none passes the raw path (collision-free by construction) is kept.

use nalgebra::{Matrix4, Vector3, Vector4};
use react_sdf::sdf::{DistanceField, SdfRef, line_of_sight, push_out};
use shared_types::rng::SplitMix64;

/// How a path is refined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Extra distance from obstacles beyond the clearance (m): the paper's δ_obst.
    pub offset: f64,
    /// Standard deviation of the perturbation of interior points (m).
    pub perturbation: f64,
    /// Points per least-squares window (≥ 5); windows overlap by half.
    pub window: usize,
    /// Smoothing passes over the whole path.
    pub passes: usize,
    /// Spacing the path is resampled to before smoothing (m).
    pub spacing: f64,
    /// Attempts before the raw path is kept.
    pub attempts: usize,
    pub seed: u64,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            offset: 0.1,
            perturbation: 0.01,
            window: 7,
            passes: 3,
            spacing: 0.15,
            attempts: 4,
            seed: 7,
        }
    }
}

/// A refined path and how it came about.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    pub path: Vec<Vector3<f64>>,
    /// The attempt that passed the collision check (1-based), or `None` if the raw path was kept.
    pub attempt: Option<usize>,
}

/// Refines `path` (its first and last points stay) keeping `clearance` from every surface.
pub fn refine(
    field: &SdfRef,
    path: &[Vector3<f64>],
    clearance: f64,
    params: &RefineParams,
) -> Refined {
    if path.len() < 3 {
        return Refined {
            path: path.to_vec(),
            attempt: None,
        };
    }
    let raw = resample(path, params.spacing);
    let tapers = end_tapers(&raw);
    let mut rng = SplitMix64::new(params.seed);
    let (mut offset, mut sigma) = (params.offset, params.perturbation);
    for attempt in 1..=params.attempts {
        let mut p = raw.clone();
        let last = p.len() - 1;
        // The offset ramps in over the first and last `RAMP` metres, so the path leaves the
        // vehicle and reaches the waypoint without a kink.
        for (q, taper) in p[1..last].iter_mut().zip(&tapers[1..last]) {
            *q = push_out(field, *q, clearance + offset * taper, 8);
        }
        for q in &mut p[1..last] {
            *q += Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)) * sigma;
        }
        let mut smoothed = p;
        for _ in 0..params.passes.max(1) {
            smoothed = smooth(&smoothed, params.window.max(5));
        }
        if is_clear(field, &smoothed, clearance) {
            return Refined {
                path: smoothed,
                attempt: Some(attempt),
            };
        }
        offset *= 1.5;
        sigma *= 0.5;
    }
    Refined {
        path: path.to_vec(),
        attempt: None,
    }
}

/// Every point and every segment keeps `clearance` (segments by sphere tracing). The path's
/// start is where the vehicle is, which may already be closer: the first segment needs only
/// to get no closer than that.
pub fn is_clear(field: &SdfRef, path: &[Vector3<f64>], clearance: f64) -> bool {
    let Some(&start) = path.first() else {
        return true;
    };
    let step = field.resolution() * 0.25;
    let first = clearance.min(field.distance(start) - 1e-3);
    path[1..].iter().all(|p| field.distance(*p) >= clearance)
        && path.windows(2).enumerate().all(|(k, s)| {
            let needed = if k == 0 { first } else { clearance };
            line_of_sight(field, s[0], s[1], needed, step)
        })
}

/// Arc length over which the offset ramps in from either end (m).
const RAMP: f64 = 0.6;

/// For each point, how far the offset applies there: 0 at the ends, 1 from `RAMP` in.
fn end_tapers(path: &[Vector3<f64>]) -> Vec<f64> {
    let mut arc = vec![0.0; path.len()];
    for i in 1..path.len() {
        arc[i] = arc[i - 1] + (path[i] - path[i - 1]).norm();
    }
    let total = arc[arc.len() - 1];
    arc.iter()
        .map(|&s| (s / RAMP).min((total - s) / RAMP).clamp(0.0, 1.0))
        .collect()
}

/// Points along `path` at equal steps of arc length of about `spacing`, from its first
/// point to its last: the raw path's own vertices are not kept, so no short segment remains
/// to put a kink into the smoothed path.
fn resample(path: &[Vector3<f64>], spacing: f64) -> Vec<Vector3<f64>> {
    let total: f64 = path.windows(2).map(|s| (s[1] - s[0]).norm()).sum();
    let pieces = (total / spacing).ceil().max(1.0) as usize;
    let step = total / pieces as f64;
    let mut out = vec![path[0]];
    let (mut segment, mut along) = (0, 0.0);
    for k in 1..pieces {
        let wanted = k as f64 * step;
        loop {
            let length = (path[segment + 1] - path[segment]).norm();
            if wanted - along <= length || segment + 2 >= path.len() {
                let t = if length > 0.0 {
                    ((wanted - along) / length).min(1.0)
                } else {
                    0.0
                };
                out.push(path[segment] + (path[segment + 1] - path[segment]) * t);
                break;
            }
            along += length;
            segment += 1;
        }
    }
    out.push(path[path.len() - 1]);
    out
}

/// Overlapping cubic least-squares smoothing: a cubic in arc length fitted to each window of
/// `window` points (windows every `window / 2` points), each interior point replaced by the
/// average of the fits of the windows that hold it. The ends stay.
fn smooth(path: &[Vector3<f64>], window: usize) -> Vec<Vector3<f64>> {
    let n = path.len();
    if n < window {
        return path.to_vec();
    }
    let mut arc = vec![0.0; n];
    for i in 1..n {
        arc[i] = arc[i - 1] + (path[i] - path[i - 1]).norm();
    }
    let mut sum = vec![Vector3::zeros(); n];
    let mut count = vec![0usize; n];
    let stride = (window / 2).max(1);
    let mut start = 0;
    loop {
        let end = (start + window).min(n);
        let first = end.saturating_sub(window);
        if let Some(fit) = cubic_fit(&path[first..end], &arc[first..end]) {
            for i in first..end {
                sum[i] += fit(arc[i]);
                count[i] += 1;
            }
        }
        if end == n {
            break;
        }
        start += stride;
    }
    (0..n)
        .map(|i| {
            if i == 0 || i == n - 1 || count[i] == 0 {
                path[i]
            } else {
                sum[i] / count[i] as f64
            }
        })
        .collect()
}

/// The least-squares cubic through `points` at parameters `t` (centred and scaled for a
/// well-conditioned normal equation), per coordinate.
fn cubic_fit(points: &[Vector3<f64>], t: &[f64]) -> Option<impl Fn(f64) -> Vector3<f64>> {
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let (mid, half) = (0.5 * (t0 + t1), (0.5 * (t1 - t0)).max(1e-9));
    let basis = move |s: f64| {
        let u = (s - mid) / half;
        Vector4::new(1.0, u, u * u, u * u * u)
    };
    let mut normal = Matrix4::zeros();
    let mut rhs = [Vector4::zeros(); 3];
    for (p, &s) in points.iter().zip(t) {
        let b = basis(s);
        normal += b * b.transpose();
        for a in 0..3 {
            rhs[a] += b * p[a];
        }
    }
    let inverse = normal.try_inverse()?;
    let coefficients = rhs.map(|r| inverse * r);
    Some(move |s: f64| {
        let b = basis(s);
        Vector3::new(
            coefficients[0].dot(&b),
            coefficients[1].dot(&b),
            coefficients[2].dot(&b),
        )
    })
}

/// A standard normal sample (Box–Muller).
fn gaussian(rng: &mut SplitMix64) -> f64 {
    let u = rng.unit().max(1e-300);
    let v = rng.unit();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The sharpest turn of a path: the largest turning angle at a vertex over the mean length
/// of its two segments (1/m), a discrete curvature.
pub fn max_curvature(path: &[Vector3<f64>]) -> f64 {
    path.windows(3)
        .filter_map(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            let (la, lb) = (a.norm(), b.norm());
            if la < 1e-9 || lb < 1e-9 {
                return None;
            }
            let angle = (a.dot(&b) / (la * lb)).clamp(-1.0, 1.0).acos();
            Some(angle / (0.5 * (la + lb)))
        })
        .fold(0.0, f64::max)
}
