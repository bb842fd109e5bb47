//! The taut-tether model against the closed form of a taut string wrapped round a cylinder,
//! over the whole range of its parameters: clearances from one voxel to 0.5 m, maps of 2.5,
//! 5 and 10 cm, the vehicle from the clearance plus one voxel to 3 m off the surface, one to
//! three turns, round a horizontal pipe and an upright cylinder.
//!
//! The reference is independent of the model: tangent, arc and tangent on the cylinder grown
//! by the clearance, and the exact distance of the analytic shape for where the bends lie.
//! The maps are real `SdfGrid`s sampled from the shapes, as a built map is.

use std::f64::consts::TAU;

use nalgebra::Vector3;
use react_sdf::scene::Pipe;
use react_sdf::sdf::{Bounds, SdfGrid};
use react_tether_model::taut::{TautTether, TetherParams};

const VOXELS: [f64; 3] = [0.025, 0.05, 0.1];
/// Clearances beside one voxel (which the sweep adds per map).
const CLEARANCES: [f64; 3] = [0.1, 0.25, 0.5];
/// How far the vehicle circles off the obstacle's surface, beside clearance + one voxel.
const OFFSETS: [f64; 2] = [1.0, 3.0];
const TURNS: [u32; 3] = [1, 2, 3];
/// The anchor's distance from the axis.
const ANCHOR_FROM_AXIS: f64 = 3.0;

/// A cylinder the tether wraps, with the plane it is circled in.
struct Cylinder {
    name: &'static str,
    radius: f64,
    /// A point on the axis, in the plane of the circle.
    centre: Vector3<f64>,
    /// Two unit vectors spanning the plane of the circle.
    u: Vector3<f64>,
    w: Vector3<f64>,
    /// Exact signed distance to the shape.
    distance: fn(Vector3<f64>) -> f64,
    /// The map's box.
    bounds: Bounds,
}

fn basin_pipe(p: Vector3<f64>) -> f64 {
    Pipe::BASIN.distance([p.x, p.y, p.z])
}

/// A cylinder of radius 0.5 m about the z axis, 4 m tall, centred on the origin.
fn upright(p: Vector3<f64>) -> f64 {
    let radial = p.x.hypot(p.y) - 0.5;
    let axial = p.z.abs() - 2.0;
    radial.max(0.0).hypot(axial.max(0.0)) + radial.max(axial).min(0.0)
}

fn cylinders() -> [Cylinder; 2] {
    let reach = ANCHOR_FROM_AXIS.max(0.5 + 3.0) + 0.8;
    [
        Cylinder {
            name: "horizontal pipe",
            radius: Pipe::BASIN.radius,
            centre: Vector3::from(Pipe::BASIN.center),
            u: -Vector3::y(),
            w: Vector3::z(),
            distance: basin_pipe,
            bounds: Bounds {
                min: [-1.0, -reach, 1.5 - reach],
                max: [1.0, reach, 1.5 + reach],
            },
        },
        Cylinder {
            name: "upright cylinder",
            radius: 0.5,
            centre: Vector3::zeros(),
            u: Vector3::x(),
            w: Vector3::y(),
            distance: upright,
            bounds: Bounds {
                min: [-reach, -reach, -1.0],
                max: [reach, reach, 1.0],
            },
        },
    ]
}

/// Tangent from the anchor, `turns` times round the circle of radius `rho` less the two
/// tangent angles, tangent to the vehicle (anchor and vehicle on the same ray).
fn wrapped_length(rho: f64, anchor: f64, vehicle: f64, turns: u32) -> f64 {
    let arc = TAU * turns as f64 - (rho / anchor).acos() - (rho / vehicle).acos();
    (anchor * anchor - rho * rho).sqrt() + rho * arc + (vehicle * vehicle - rho * rho).sqrt()
}

/// The vehicle's track: in along the ray from the anchor to `radius` from the axis, then
/// `turns` times round, 2 cm a step.
fn track(cylinder: &Cylinder, radius: f64, turns: u32) -> Vec<Vector3<f64>> {
    let at = |r: f64, angle: f64| {
        cylinder.centre + (cylinder.u * angle.cos() + cylinder.w * angle.sin()) * r
    };
    let radial = ((ANCHOR_FROM_AXIS - radius).abs() / 0.02).ceil() as usize;
    let mut points: Vec<_> = (1..=radial)
        .map(|k| {
            at(
                ANCHOR_FROM_AXIS + (radius - ANCHOR_FROM_AXIS) * k as f64 / radial as f64,
                0.0,
            )
        })
        .collect();
    let round = (turns as f64 * TAU * radius / 0.02).ceil() as usize;
    points.extend((1..=round).map(|k| at(radius, turns as f64 * TAU * k as f64 / round as f64)));
    points
}

struct Case<'a> {
    cylinder: &'a Cylinder,
    grid: &'a SdfGrid,
    voxel: f64,
    clearance: f64,
    vehicle_radius: f64,
    turns: u32,
}

impl Case<'_> {
    fn label(&self) -> String {
        format!(
            "{}, {} cm voxels, clearance {} m, vehicle {:.3} m from the axis, {} turn(s)",
            self.cylinder.name,
            self.voxel * 100.0,
            self.clearance,
            self.vehicle_radius,
            self.turns
        )
    }

    /// Flies the track and back; returns what went wrong, if anything.
    fn run(&self) -> Result<(), String> {
        let field = self.grid.view();
        let cylinder = self.cylinder;
        let (h, c) = (self.voxel, self.clearance);
        let anchor = cylinder.centre + cylinder.u * ANCHOR_FROM_AXIS;
        let params = TetherParams {
            clearance: c,
            delta: 0.05,
        };
        let mut tether = TautTether::new(anchor, params);
        let out = track(cylinder, self.vehicle_radius, self.turns);
        let mut lengths = Vec::with_capacity(out.len());
        let mut continuity = Continuity::new(anchor, h);
        for p in &out {
            tether.update(&field, *p);
            lengths.push(tether.length());
            continuity.check(&tether, *p)?;
        }
        let rho = cylinder.radius + c;
        let (shortest, longest) = (
            wrapped_length(
                rho - 0.5 * h,
                ANCHOR_FROM_AXIS,
                self.vehicle_radius,
                self.turns,
            ),
            wrapped_length(rho, ANCHOR_FROM_AXIS, self.vehicle_radius, self.turns),
        );
        let within = |length: f64| length >= 0.99 * shortest && length <= 1.01 * longest;
        let live = tether.length();
        if !within(live) {
            return Err(format!(
                "as updated: {live:.4} m, closed form {shortest:.4}–{longest:.4} m"
            ));
        }
        self.check_bends(&tether)?;
        tether.settle(&field, 1000);
        let settled = tether.length();
        if !within(settled) {
            return Err(format!(
                "settled: {settled:.4} m, closed form {shortest:.4}–{longest:.4} m"
            ));
        }
        self.check_bends(&tether)?;

        // Back the same way: unwinds to the straight line, through the same lengths.
        let back: Vec<_> = out.iter().rev().skip(1).chain([&anchor]).copied().collect();
        for (k, p) in back.iter().enumerate() {
            tether.update(&field, *p);
            continuity.check(&tether, *p)?;
            let same_point = lengths.len().checked_sub(k + 2);
            if let Some(j) = same_point {
                let (now, then) = (tether.length(), lengths[j]);
                if (now - then).abs() > (0.05 * then).max(0.1) {
                    return Err(format!(
                        "on the way back at {p:?}: {now:.3} m, {then:.3} m on the way out"
                    ));
                }
            }
        }
        let end = *back.last().unwrap();
        if tether.length() > (end - anchor).norm() + h {
            return Err(format!(
                "flown back, {:.4} m of tether for a straight {:.4} m",
                tether.length(),
                (end - anchor).norm()
            ));
        }
        if tether.slips() > 0 {
            return Err(format!(
                "{} slips on a cylinder with nothing to slip off",
                tether.slips()
            ));
        }
        Ok(())
    }

    /// Every bend lies on the clearance surface within half a voxel, by the exact distance,
    /// with the bisector of its turn along the surface normal; every segment keeps the
    /// clearance less half a voxel.
    fn check_bends(&self, tether: &TautTether) -> Result<(), String> {
        let (h, c) = (self.voxel, self.clearance);
        let exact = self.cylinder.distance;
        let v = tether.vertices();
        for i in 1..v.len() - 1 {
            let d = exact(v[i]);
            if (d - c).abs() > 0.5 * h {
                return Err(format!("bend {i} at {:?} is {d:.4} m from the pipe", v[i]));
            }
            let pull = (v[i - 1] - v[i]).normalize() + (v[i + 1] - v[i]).normalize();
            if pull.norm() > 0.1 {
                let normal = gradient(exact, v[i]);
                let angle = (-pull.normalize()).dot(&normal).clamp(-1.0, 1.0).acos();
                if angle > 30f64.to_radians() {
                    return Err(format!(
                        "bend {i} at {:?}: the bisector is {:.1}° off the normal",
                        v[i],
                        angle.to_degrees()
                    ));
                }
            }
        }
        for w in v.windows(2) {
            let steps = ((w[1] - w[0]).norm() / 0.005).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let p = w[0] + (w[1] - w[0]) * (k as f64 / steps as f64);
                if exact(p) < c - 0.5 * h {
                    return Err(format!(
                        "the tether at {p:?} is {:.4} m from the pipe",
                        exact(p)
                    ));
                }
            }
        }
        Ok(())
    }
}

fn gradient(f: fn(Vector3<f64>) -> f64, p: Vector3<f64>) -> Vector3<f64> {
    let e = 1e-5;
    let axis = |a: usize| {
        let mut d = Vector3::zeros();
        d[a] = e;
        (f(p + d) - f(p - d)) / (2.0 * e)
    };
    Vector3::new(axis(0), axis(1), axis(2)).normalize()
}

/// A taut tether's length grows no faster than the vehicle moves (plus half a voxel over any
/// window of updates), and shortens faster than that only in a slip.
pub struct Continuity {
    vehicle: Vector3<f64>,
    length: f64,
    /// Length less distance travelled, and its least value so far.
    slack: f64,
    least_slack: f64,
    voxel: f64,
}

impl Continuity {
    pub fn new(anchor: Vector3<f64>, voxel: f64) -> Self {
        Continuity {
            vehicle: anchor,
            length: 0.0,
            slack: 0.0,
            least_slack: 0.0,
            voxel,
        }
    }

    pub fn check(&mut self, tether: &TautTether, vehicle: Vector3<f64>) -> Result<(), String> {
        let moved = (vehicle - self.vehicle).norm();
        let length = tether.length();
        self.slack += length - self.length - moved;
        self.least_slack = self.least_slack.min(self.slack);
        if self.slack - self.least_slack > 0.5 * self.voxel {
            return Err(format!(
                "at {vehicle:?} the tether has grown {:.4} m more than the vehicle travelled",
                self.slack - self.least_slack
            ));
        }
        if self.length - length > moved + 0.02 && !tether.slipping() {
            return Err(format!(
                "at {vehicle:?} the tether shortened {:.4} m in a {moved:.4} m move, no slip",
                self.length - length
            ));
        }
        self.vehicle = vehicle;
        self.length = length;
        Ok(())
    }
}

#[test]
fn wrapped_round_cylinders_the_tether_has_the_closed_form_length_and_unwinds_on_the_way_back() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for cylinder in &cylinders() {
        for voxel in VOXELS {
            let grid = SdfGrid::sample(&cylinder.bounds, voxel, |p| {
                (cylinder.distance)(Vector3::from(p))
            });
            let clearances = [voxel]
                .into_iter()
                .chain(CLEARANCES.into_iter().filter(|&c| c > voxel));
            for clearance in clearances {
                let nearest = cylinder.radius + clearance + voxel;
                let radii = [nearest]
                    .into_iter()
                    .chain(OFFSETS.map(|off| cylinder.radius + off))
                    .filter(|&r| r >= nearest);
                for vehicle_radius in radii {
                    for turns in TURNS {
                        let case = Case {
                            cylinder,
                            grid: &grid,
                            voxel,
                            clearance,
                            vehicle_radius,
                            turns,
                        };
                        cases += 1;
                        if let Err(why) = case.run() {
                            failures.push(format!("{}: {why}", case.label()));
                        }
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(cases > 100, "{cases} cases");
}

/// The issue's own case: the basin pipe at 5 cm voxels, the anchor 3 m from the axis, once
/// round at 1.2 m; every clearance of the original report.
#[test]
fn one_loop_round_the_basin_pipe_matches_the_closed_form_at_every_clearance() {
    let cylinder = &cylinders()[0];
    let grid = SdfGrid::sample(&cylinder.bounds, 0.05, |p| {
        (cylinder.distance)(Vector3::from(p))
    });
    for clearance in [0.05, 0.1, 0.15, 0.2, 0.3] {
        let case = Case {
            cylinder,
            grid: &grid,
            voxel: 0.05,
            clearance,
            vehicle_radius: 1.2,
            turns: 1,
        };
        case.run()
            .unwrap_or_else(|why| panic!("{}: {why}", case.label()));
    }
}
