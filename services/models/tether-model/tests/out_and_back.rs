//! Out and back without slips: seeded random tracks winding round a pipe that no wrap can
//! slip off (it runs from wall to wall), each followed by its own reverse. A taut tether
//! retraces its lengths on the way back and ends straight; every bend lies on the clearance
//! surface and every segment keeps the clearance, by the exact distance of the shape.

use nalgebra::Vector3;
use react_sdf::sdf::{Bounds, SdfGrid};
use react_tether_model::taut::{TautTether, TetherParams};

const PIPE_RADIUS: f64 = 0.35;
/// The walls stand at x = ±WALL.
const WALL: f64 = 1.0;
/// The pipe's axis: along x through (0, 0, 1.5).
const AXIS_Z: f64 = 1.5;

/// The small pipe of [`Scene::TwoPipes`]: its axis along x through (0, 0, AXIS_Z + 1.1), and
/// its radius.
const SMALL_PIPE: (f64, f64) = (1.1, 0.1);

/// A scene no wrap can slip off: pipes along x, capped at both ends by walls.
#[derive(Debug, Clone, Copy)]
enum Scene {
    OnePipe,
    /// A smaller pipe beside the first: segments that leave one pipe rest on the other.
    TwoPipes,
}

impl Scene {
    /// Exact signed distance (outside the union).
    fn distance(self, p: Vector3<f64>) -> f64 {
        let mut radial = p.y.hypot(p.z - AXIS_Z) - PIPE_RADIUS;
        if let Scene::TwoPipes = self {
            let (offset, radius) = SMALL_PIPE;
            radial = radial.min(p.y.hypot(p.z - AXIS_Z - offset) - radius);
        }
        radial.min(p.x + WALL).min(WALL - p.x)
    }

    /// The radius about the main axis inside which the pipes lie.
    fn extent(self) -> f64 {
        match self {
            Scene::OnePipe => PIPE_RADIUS,
            Scene::TwoPipes => SMALL_PIPE.0 + SMALL_PIPE.1,
        }
    }
}

/// xorshift64*: the same tracks on every machine.
struct Seeded(u64);

impl Seeded {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A track from the anchor that winds round the axis (a random walk in angle with a drift
/// of one sign, in radius and along the axis), about 2 cm a step, keeping `margin` from the
/// clearance surface.
fn winding_track(
    scene: Scene,
    seed: u64,
    clearance: f64,
    margin: f64,
    steps: usize,
) -> Vec<Vector3<f64>> {
    let mut random = Seeded(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let drift = if random.next() < 0.5 { -1.0 } else { 1.0 } * (0.3 + 0.7 * random.next());
    let inner = scene.extent() + clearance + margin;
    let outer = inner + 1.2;
    let (x_min, x_max) = (-WALL + clearance + margin, WALL - clearance - margin);
    let (mut angle, mut radius, mut x) = (0.0f64, 2.0f64, 0.0f64);
    let mut points = Vec::with_capacity(steps);
    let at = |angle: f64, radius: f64, x: f64| {
        Vector3::new(x, -radius * angle.cos(), AXIS_Z + radius * angle.sin())
    };
    // In from the anchor's radius to the band the track winds in.
    let start = inner + (outer - inner) * random.next();
    while radius > start + 0.02 {
        radius -= 0.02;
        points.push(at(angle, radius, x));
    }
    while points.len() < steps {
        let step_angle = (drift + (random.next() - 0.5) * 2.0) * 0.015 / radius;
        radius = (radius + (random.next() - 0.5) * 0.02).clamp(inner, outer);
        x = (x + (random.next() - 0.5) * 0.02).clamp(x_min, x_max);
        angle += step_angle;
        points.push(at(angle, radius, x));
    }
    points
}

/// After every update, no bend hangs off the surface: a vertex the vehicle left behind is
/// drawn onto the surface or removed in the update that leaves it.
fn bends_on_surface(
    scene: Scene,
    tether: &TautTether,
    clearance: f64,
    voxel: f64,
) -> Result<(), String> {
    let v = tether.vertices();
    match v[1..v.len() - 1]
        .iter()
        .map(|p| (scene.distance(*p) - clearance).abs())
        .fold(0.0, f64::max)
    {
        off if off > 0.5 * voxel => Err(format!(
            "at {:?}: a bend hangs {off:.4} m off the clearance surface",
            tether.vehicle()
        )),
        _ => Ok(()),
    }
}

fn check_state(
    scene: Scene,
    tether: &TautTether,
    clearance: f64,
    voxel: f64,
) -> Result<(), String> {
    bends_on_surface(scene, tether, clearance, voxel)?;
    let v = tether.vertices();
    for w in v.windows(2) {
        let steps = ((w[1] - w[0]).norm() / 0.005).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / steps as f64);
            if scene.distance(p) < clearance - 0.5 * voxel {
                return Err(format!(
                    "the tether at {p:?} is {:.4} m from the surface",
                    scene.distance(p)
                ));
            }
        }
    }
    Ok(())
}

fn out_and_back(
    scene: Scene,
    seed: u64,
    clearance: f64,
    voxel: f64,
    grid: &SdfGrid,
) -> Result<(), String> {
    let field = grid.view();
    let anchor = Vector3::new(0.0, -2.0, AXIS_Z);
    let mut tether = TautTether::new(
        anchor,
        TetherParams {
            clearance,
            delta: 0.05,
        },
    );
    let track = winding_track(scene, seed, clearance, voxel, 1500);
    let mut out = Vec::with_capacity(track.len());
    let (mut grown, mut least, mut last, mut from) = (0.0f64, 0.0f64, 0.0, anchor);
    let mut step = |tether: &TautTether, p: Vector3<f64>| -> Result<(), String> {
        let moved = (p - from).norm();
        grown += tether.length() - last - moved;
        least = least.min(grown);
        if grown - least > 0.5 * voxel {
            return Err(format!(
                "at {p:?} grown {:.4} m past the distance travelled",
                grown - least
            ));
        }
        if last - tether.length() > moved + 0.02 {
            return Err(format!(
                "at {p:?} shortened {:.4} m in a {moved:.4} m move",
                last - tether.length()
            ));
        }
        (last, from) = (tether.length(), p);
        Ok(())
    };
    for p in &track {
        tether.update(&field, *p);
        step(&tether, *p)?;
        bends_on_surface(scene, &tether, clearance, voxel)?;
        out.push(tether.length());
    }
    check_state(scene, &tether, clearance, voxel)?;
    let wound = tether.length();
    let back: Vec<_> = track.iter().rev().skip(1).copied().collect();
    for (k, p) in back.iter().enumerate() {
        tether.update(&field, *p);
        step(&tether, *p)?;
        bends_on_surface(scene, &tether, clearance, voxel)?;
        let then = out[out.len() - 2 - k];
        let now = tether.length();
        if (now - then).abs() > (0.05 * then).max(0.1) {
            return Err(format!(
                "back at {p:?}: {now:.3} m, {then:.3} m on the way out"
            ));
        }
    }
    check_state(scene, &tether, clearance, voxel)?;
    let end = *back.last().expect("a track");
    let straight = (end - anchor).norm();
    if tether.length() > straight + voxel {
        return Err(format!(
            "home: {:.4} m of tether for a straight {straight:.4} m (wound {wound:.2} m)",
            tether.length()
        ));
    }
    for p in tether.vertices() {
        let t = (p - anchor).dot(&(end - anchor)) / straight.powi(2);
        let off = (p - (anchor + (end - anchor) * t.clamp(0.0, 1.0))).norm();
        if off > voxel {
            return Err(format!("home: a vertex {off:.3} m off the straight line"));
        }
    }
    if tether.slips() > 0 {
        return Err(format!(
            "{} slips off a pipe with no free end",
            tether.slips()
        ));
    }
    Ok(())
}

fn grid_of(scene: Scene, voxel: f64) -> SdfGrid {
    let bounds = Bounds {
        min: [-WALL - 0.3, -3.0, AXIS_Z - 3.0],
        max: [WALL + 0.3, 3.0, AXIS_Z + 3.0],
    };
    SdfGrid::sample(&bounds, voxel, |p| scene.distance(Vector3::from(p)))
}

/// Every voxel size, clearance and seed in `scene` must pass; the failures, one line each.
fn assert_out_and_back(scene: Scene, seeds: u64) {
    let mut failures = Vec::new();
    let mut runs = 0;
    for voxel in [0.025, 0.05] {
        let grid = grid_of(scene, voxel);
        for clearance in [0.1, 0.2, 0.3] {
            for seed in 1..=seeds {
                runs += 1;
                if let Err(why) = out_and_back(scene, seed, clearance, voxel, &grid) {
                    failures.push(format!(
                        "{scene:?}, seed {seed}, {} cm voxels, clearance {clearance} m: {why}",
                        voxel * 100.0
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {runs} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn winding_tracks_flown_back_retrace_their_lengths_and_end_straight() {
    assert_out_and_back(Scene::OnePipe, 4);
}

#[test]
fn tracks_round_two_pipes_leave_no_bend_hanging_and_unwind() {
    // Segments from a bend on one pipe rest on the other: each needs a bend of its own.
    assert_out_and_back(Scene::TwoPipes, 3);
}

#[test]
fn the_tracks_wind_round_the_pipe() {
    // The properties above mean little unless the tracks really wrap the tether.
    // Round two pipes the track's band is wider, so the same steps make fewer turns.
    for (scene, least) in [(Scene::OnePipe, 0.75), (Scene::TwoPipes, 0.5)] {
        let grid = grid_of(scene, 0.05);
        let field = grid.view();
        for seed in 1..=4 {
            let mut tether = TautTether::new(
                Vector3::new(0.0, -2.0, AXIS_Z),
                TetherParams {
                    clearance: 0.2,
                    delta: 0.05,
                },
            );
            for p in winding_track(scene, seed, 0.2, 0.05, 1500) {
                tether.update(&field, p);
            }
            let turns = tether
                .turns_about(Vector3::new(0.0, 0.0, AXIS_Z), Vector3::x())
                .abs();
            assert!(turns > least, "{scene:?}, seed {seed}: {turns:.2} turns");
        }
    }
}
