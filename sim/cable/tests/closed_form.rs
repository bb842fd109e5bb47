//! The cable against closed forms that share no code with it: the catenary, the capstan
//! equation, a frictionless wrap's tangent–arc–tangent, and a cable lying on the seabed.
//! Every case is stepped to rest by the stepper missions run (`Cable::step`), not only
//! through the static solve.

use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::Vector3;
use react_cable::settle::{SettleOptions, settle};
use react_cable::{Cable, CableParams, End, Payout, Surroundings};
use react_sdf::scene::Pipe;
use react_sdf::sdf::{Bounds, SdfGrid};
use react_tether_model::taut::{TautTether, TetherParams};

/// The catenary parameter a of a cable of length `length` over the level span `span`:
/// length = 2a·sinh(span/2a), by bisection.
fn catenary_parameter(span: f64, length: f64) -> f64 {
    let (mut lo, mut hi) = (1e-3_f64, 1e4_f64);
    for _ in 0..200 {
        let a = (lo * hi).sqrt();
        if 2.0 * a * (span / (2.0 * a)).sinh() > length {
            lo = a;
        } else {
            hi = a;
        }
    }
    (lo * hi).sqrt()
}

fn heavy(weight: f64) -> CableParams {
    CableParams {
        weight_per_m: weight,
        ..CableParams::default()
    }
}

#[test]
fn a_hanging_cable_is_a_catenary() {
    for (span, length, weight) in [(8.0, 10.0, 1.0), (5.0, 6.0, 0.5), (9.0, 9.5, 2.0)] {
        let anchor = Vector3::new(0.0, 0.0, 2.0);
        let end = Vector3::new(span, 0.0, 2.0);
        let mut cable = Cable::new(anchor, end, length, heavy(weight)).unwrap();
        let started = Instant::now();
        let settled = settle(
            &mut cable,
            anchor,
            end,
            &Surroundings::open_water(),
            &SettleOptions::default(),
        )
        .unwrap();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        assert!(settled.converged, "span {span}: {settled:?}");
        let a = catenary_parameter(span, length);
        let segments = cable.nodes().len() - 1;
        let mut worst: f64 = 0.0;
        for (i, p) in cable.nodes().iter().enumerate() {
            let s = i as f64 * length / segments as f64 - 0.5 * length;
            let x = a * (s / a).asinh();
            let sag = a * ((span / (2.0 * a)).cosh() - (x / a).cosh());
            let expected = Vector3::new(0.5 * span + x, 0.0, 2.0 + sag);
            worst = worst.max((p - expected).norm());
        }
        let end_tension = weight * a * (span / (2.0 * a)).cosh();
        println!(
            "span {span} length {length} w {weight}: worst {worst:.4} m, tension {:.3}/{:.3} vs {end_tension:.3} N, {} steps, {ms:.1} ms",
            cable.anchor_tension(),
            cable.end_tension(),
            settled.steps
        );
        assert!(
            worst < 0.01 * span,
            "span {span}: a node {worst} m off the catenary"
        );
        for t in [cable.anchor_tension(), cable.end_tension()] {
            assert!(
                (t - end_tension).abs() < 0.01 * end_tension,
                "span {span}: end tension {t} N, catenary {end_tension} N"
            );
        }
    }
}

/// The stepper missions run, at the sim's 50 ms tick and without the static solve's kinetic
/// damping, comes to rest on the same catenary: the water's drag alone brings it there.
#[test]
fn the_mission_stepper_comes_to_rest_on_the_catenary() {
    let (span, length, weight) = (8.0, 10.0, 1.0);
    let anchor = Vector3::new(0.0, 0.0, 2.0);
    let end = Vector3::new(span, 0.0, 2.0);
    let mut cable = Cable::new(anchor, end, length, heavy(weight)).unwrap();
    let surroundings = Surroundings::open_water();
    let mut ticks = 0;
    while ticks < 4000 {
        cable.step(0.05, End::Held(anchor), End::Held(end), &surroundings);
        ticks += 1;
        if cable.max_speed() < 1e-3 {
            break;
        }
    }
    assert!(
        cable.max_speed() < 1e-3,
        "still moving at {} m/s after {ticks} ticks",
        cable.max_speed()
    );
    let a = catenary_parameter(span, length);
    let middle = cable.nodes()[cable.nodes().len() / 2];
    let sag = a * ((span / (2.0 * a)).cosh() - 1.0);
    assert!(
        (middle.z - 2.0 - sag).abs() < 0.01 * span,
        "the middle hangs {} m low, the catenary {sag} m",
        middle.z - 2.0
    );
    let tension = weight * a * (span / (2.0 * a)).cosh();
    assert!((cable.anchor_tension() - tension).abs() < 0.01 * tension);
}

/// A heavy cable longer than its span lies partly on the seabed; without friction the
/// grounded part carries the horizontal tension of the hanging parts and no more, w·a for the
/// catenary from the touchdown point (a from the hanging parts' height h and the slack:
/// √(h² + 2ah) − a·acosh(1 + h/a) = (L − S)/2), and with friction it holds still.
#[test]
fn a_cable_on_a_frictionless_seabed_carries_the_horizontal_tension() {
    let (anchor, end) = (Vector3::new(0.0, 0.0, 2.0), Vector3::new(9.5, 0.0, 2.0));
    let seabed = 2.5;
    for mu in [0.0, 0.3] {
        let params = heavy(2.0).with_friction(mu);
        let mut cable = Cable::new(anchor, end, 10.0, params).unwrap();
        let surroundings = Surroundings {
            seabed: Some(seabed),
            ..Surroundings::open_water()
        };
        let settled = settle(
            &mut cable,
            anchor,
            end,
            &surroundings,
            &SettleOptions::default(),
        )
        .unwrap();
        assert!(settled.converged, "μ {mu}: {settled:?}");
        let nodes = cable.nodes();
        let floor = seabed - params.contact_radius;
        let grounded: Vec<usize> = (1..nodes.len() - 1)
            .filter(|&k| nodes[k].z > floor - 1e-4 && nodes[k + 1].z > floor - 1e-4)
            .collect();
        println!(
            "μ {mu}: {} segments grounded, {} steps",
            grounded.len(),
            settled.steps
        );
        assert!(
            grounded.len() > 20,
            "μ {mu}: {} segments on the seabed",
            grounded.len()
        );
        if mu > 0.0 {
            continue;
        }
        let h = floor - anchor.z;
        let slack = 0.5 * (10.0 - (end - anchor).norm());
        let (mut lo, mut hi) = (1e-3_f64, 1e3_f64);
        for _ in 0..200 {
            let a = (lo * hi).sqrt();
            if (h * h + 2.0 * a * h).sqrt() - a * (1.0 + h / a).acosh() > slack {
                lo = a;
            } else {
                hi = a;
            }
        }
        let horizontal = params.weight_per_m * lo;
        let first = nodes[1] - nodes[0];
        let at_anchor = cable.anchor_tension() * first.x.abs() / first.norm();
        assert!(
            (at_anchor - horizontal).abs() < 0.02 * horizontal,
            "the anchor's horizontal pull is {at_anchor} N, the catenary's {horizontal} N"
        );
        for &k in &grounded {
            let t = cable.tensions()[k];
            assert!(
                (t - horizontal).abs() < 0.02 * horizontal,
                "segment {k} on the seabed carries {t} N, the horizontal tension is {horizontal} N"
            );
        }
    }
}

/// The basin pipe (r = 0.35 m along x, centre (0, 0, 1.5)) sampled into a 2.5 cm grid, as a
/// built map is.
fn basin_pipe_map() -> SdfGrid {
    pipe_map(Pipe::BASIN, 0.025)
}

/// `pipe` sampled into a grid of `voxel`.
fn pipe_map(pipe: Pipe, voxel: f64) -> SdfGrid {
    SdfGrid::sample(
        &Bounds {
            min: [-1.5, -2.0, -0.5],
            max: [1.5, 2.0, 3.5],
        },
        voxel,
        |p| pipe.distance(p),
    )
}

/// A wrap of `theta` over the top of the basin pipe at radius `radius`, symmetric about the
/// top, with straight leads of `lead` m: the polyline, and the outward directions of its
/// two ends.
fn wrap_over_pipe(
    theta: f64,
    radius: f64,
    lead: f64,
) -> (Vec<Vector3<f64>>, Vector3<f64>, Vector3<f64>) {
    let centre = Vector3::from(Pipe::BASIN.center);
    let at = |phi: f64| centre + Vector3::new(0.0, phi.sin(), -phi.cos()) * radius;
    let tangent = |phi: f64| Vector3::new(0.0, phi.cos(), phi.sin());
    let (start, end) = (-0.5 * theta, 0.5 * theta);
    let mut polyline = vec![at(start) - tangent(start) * lead];
    let pieces = 200;
    for i in 0..=pieces {
        polyline.push(at(start + theta * i as f64 / pieces as f64));
    }
    polyline.push(at(end) + tangent(end) * lead);
    (polyline, -tangent(start), tangent(end))
}

/// Where a point lies round the basin pipe, as arc length at `radius` from the top (m).
fn round_pipe(p: Vector3<f64>, radius: f64) -> f64 {
    let centre = Vector3::from(Pipe::BASIN.center);
    radius * (p.y - centre.y).atan2(centre.z - p.z)
}

/// How far the middle of the wrap slides round the pipe in 10 s with the ends pulled by `low` and
/// `high` N, the higher pull ramped up from rest.
fn slide_of_wrap(theta: f64, mu: f64, low: f64, high: f64) -> f64 {
    slide_of_wrap_on(Pipe::BASIN, 0.025, theta, mu, low, high)
}

/// [`slide_of_wrap`] over `pipe` (centred as the basin pipe) on a map of `voxel`.
fn slide_of_wrap_on(pipe: Pipe, voxel: f64, theta: f64, mu: f64, low: f64, high: f64) -> f64 {
    let map = pipe_map(pipe, voxel);
    let field = map.view();
    let params = CableParams {
        weight_per_m: 0.0,
        ..CableParams::default().with_friction(mu)
    };
    let (polyline, out_a, out_b) = wrap_over_pipe(theta, pipe.radius + params.contact_radius, 1.0);
    let mut cable = Cable::laid_along(&polyline, params).unwrap();
    let middle = cable.nodes().len() / 2;
    let surroundings = Surroundings::scene(&field);
    let a = End::Pulled(out_a * low);
    let tick = 0.05;
    // From rest: both ends pulled alike, then the higher pull ramped up over a second.
    for i in 0..40 {
        let ramp = ((i as f64 - 19.0) / 20.0).clamp(0.0, 1.0);
        cable.step(
            tick,
            a,
            End::Pulled(out_b * (low + (high - low) * ramp)),
            &surroundings,
        );
    }
    let b = End::Pulled(out_b * high);
    let radius = pipe.radius;
    let before = round_pipe(cable.nodes()[middle], radius);
    for i in 0..200 {
        cable.step(tick, a, b, &surroundings);
        if std::env::var("TRACE").is_ok() && i % 20 == 0 {
            println!(
                "  t {:.1}: slid {:.4}",
                0.5 + i as f64 * tick,
                (round_pipe(cable.nodes()[middle], radius) - before).abs()
            );
        }
    }
    (round_pipe(cable.nodes()[middle], radius) - before).abs()
}

/// Coulomb's bound, the capstan ratio e^{μθ}: a wrap over the basin pipe holds its ends
/// pulled 2 % under it apart (less than 1 cm of slip in 10 s) and slides when they pull 2 %
/// over it, for a quarter, a half and a whole wrap and two frictions, at the default 3.3 cm
/// segments; without friction it slides at once.
#[test]
fn friction_holds_a_wrap_up_to_the_capstan_ratio_within_two_percent() {
    let frictionless = slide_of_wrap(PI, 0.0, 10.0, 11.0);
    assert!(
        frictionless > 0.01,
        "without friction a wrap pulled 10 % apart held ({frictionless} m)"
    );
    for theta in [0.5 * PI, PI, 2.0 * PI] {
        for mu in [0.2, 0.4] {
            let capstan = (mu * theta).exp();
            let low = 10.0;
            let held = slide_of_wrap(theta, mu, low, 0.98 * capstan * low);
            assert!(
                held < 0.01,
                "θ {theta} μ {mu}: at 0.98 e^μθ the wrap slid {held} m"
            );
            let past = slide_of_wrap(theta, mu, low, 1.02 * capstan * low);
            assert!(
                past > 0.01,
                "θ {theta} μ {mu}: at 1.02 e^μθ the wrap held ({past} m)"
            );
        }
    }
}

/// The capstan on thin pipes, as FC-Planner's scan has at a tenth of its scale: r = 5 and
/// 10 cm on a 5 cm map, where a 3.3 cm segment turns by up to 0.6 rad. Known to fail: a half
/// wrap slides at 0.9 e^{μθ} there (`cargo test --release -p react-cable --test closed_form
/// -- --ignored`), so friction on such pipes holds less than Coulomb's bound.
#[test]
#[ignore = "friction on pipes a few segments round does not yet hold the capstan ratio"]
fn friction_holds_a_wrap_on_a_thin_pipe_up_to_the_capstan_ratio() {
    for radius in [0.05, 0.1] {
        let pipe = Pipe {
            radius,
            ..Pipe::BASIN
        };
        let capstan = (0.3 * PI).exp();
        let held = slide_of_wrap_on(pipe, 0.05, PI, 0.3, 10.0, 0.9 * capstan * 10.0);
        assert!(
            held < 0.01,
            "r {radius}: at 0.9 e^μθ the wrap slid {held} m"
        );
        let past = slide_of_wrap_on(pipe, 0.05, PI, 0.3, 10.0, 1.1 * capstan * 10.0);
        assert!(past > 0.01, "r {radius}: at 1.1 e^μθ the wrap held");
    }
}

/// Tangent from the anchor, once round the circle of radius `rho` less the two tangent
/// angles, tangent to the vehicle (anchor and vehicle on the same ray, `anchor` and
/// `vehicle` m from the axis).
fn looped_length(rho: f64, anchor: f64, vehicle: f64) -> f64 {
    let arc = 2.0 * PI - (rho / anchor).acos() - (rho / vehicle).acos();
    (anchor * anchor - rho * rho).sqrt() + rho * arc + (vehicle * vehicle - rho * rho).sqrt()
}

/// A point in the plane x = 0 round the basin pipe's axis: `r` from it, `angle` from −y
/// towards +z.
fn round_axis(r: f64, angle: f64) -> Vector3<f64> {
    Vector3::from(Pipe::BASIN.center) + Vector3::new(0.0, -angle.cos(), angle.sin()) * r
}

/// A frictionless cable wound once round the basin pipe and pulled taut settles onto tangent,
/// arc and tangent at the pipe's radius plus its own, within 1 %, and onto the taut-tether
/// model's length for the same loop: the model's "taut" judged by a cable that shares no
/// code with it. The anchor at (0, −3, 1.5), the vehicle at 1.2 m from the axis on the same
/// ray, clearances from 5 to 30 cm.
#[test]
fn a_frictionless_cable_wound_round_the_pipe_settles_onto_the_taut_tether() {
    let map = basin_pipe_map();
    let field = map.view();
    let (anchor_r, vehicle_r) = (3.0, 1.2);
    let (anchor, vehicle) = (round_axis(anchor_r, 0.0), round_axis(vehicle_r, 0.0));
    for clearance in [0.05, 0.1, 0.2, 0.3] {
        let rho = Pipe::BASIN.radius + clearance;
        let expected = looped_length(rho, anchor_r, vehicle_r);
        // Laid 2 cm out from where it will rest, then drawn in by a rest length 0.2 % short.
        let laid = rho + 0.02;
        let (from, to) = (
            (laid / anchor_r).acos(),
            2.0 * PI - (laid / vehicle_r).acos(),
        );
        let mut polyline = vec![anchor];
        polyline.extend((0..=400).map(|i| round_axis(laid, from + (to - from) * i as f64 / 400.0)));
        polyline.push(vehicle);
        let params = CableParams {
            weight_per_m: 0.0,
            contact_radius: clearance,
            ..CableParams::default().frictionless()
        };
        let mut cable = Cable::laid_along(&polyline, params).unwrap();
        cable.set_length(0.998 * expected).unwrap();
        let settled = settle(
            &mut cable,
            anchor,
            vehicle,
            &Surroundings::scene(&field),
            &SettleOptions::default(),
        )
        .unwrap();
        let length = cable.stretched_length();

        let mut model = TautTether::new(
            anchor,
            TetherParams {
                clearance,
                delta: 0.05,
            },
        );
        let steps = ((anchor_r - vehicle_r) / 0.02).ceil() as usize;
        for k in 1..=steps {
            model.update(
                &field,
                round_axis(
                    anchor_r + (vehicle_r - anchor_r) * k as f64 / steps as f64,
                    0.0,
                ),
            );
        }
        let round = (2.0 * PI * vehicle_r / 0.02).ceil() as usize;
        for k in 1..=round {
            model.update(
                &field,
                round_axis(vehicle_r, 2.0 * PI * k as f64 / round as f64),
            );
        }
        model.settle(&field, 500);
        println!(
            "clearance {clearance}: cable {length:.4} m ({} steps, {} contacts, {:.0} N), closed form {expected:.4} m, taut model {:.4} m",
            settled.steps,
            cable.contacts(),
            cable.anchor_tension(),
            model.length()
        );
        assert!(settled.converged, "clearance {clearance}: {settled:?}");
        assert!(
            (length - expected).abs() < 0.01 * expected,
            "clearance {clearance}: the cable is {length} m, tangent-arc-tangent {expected} m"
        );
        assert!(
            (length - model.length()).abs() < 0.01 * length,
            "clearance {clearance}: the cable is {length} m, the taut model {} m",
            model.length()
        );
    }
}

/// The winch reels in slack until the tension at the anchor is what it holds: the cable then
/// runs straight, deployed as long as the span to within the stretch; moved further off, it
/// pays out and holds the same tension.
#[test]
fn the_winch_reels_in_slack_and_pays_out_at_its_holding_tension() {
    let params = CableParams {
        weight_per_m: 0.0,
        ..CableParams::default()
    };
    let anchor = Vector3::new(0.0, 0.0, 2.0);
    let payout = Payout::winch(20.0);
    let Payout::Winch { holding_n, .. } = payout else {
        unreachable!()
    };
    let surroundings = Surroundings::open_water();
    let mut end = Vector3::new(6.0, 0.0, 2.0);
    let mut cable = Cable::new(anchor, end, 8.0, params)
        .unwrap()
        .with_payout(payout)
        .unwrap();
    for (target, ticks) in [(6.0, 600), (9.0, 600)] {
        for _ in 0..ticks {
            end.x += (target - end.x).clamp(-0.025, 0.025);
            cable.step(0.05, End::Held(anchor), End::Held(end), &surroundings);
        }
        println!(
            "span {target}: deployed {:.4} m, tension {:.3} N, {} nodes",
            cable.deployed_length(),
            cable.anchor_tension(),
            cable.nodes().len()
        );
        assert!(
            (cable.deployed_length() - target).abs() < 0.01,
            "span {target}: deployed {} m",
            cable.deployed_length()
        );
        assert!(
            (cable.anchor_tension() - holding_n).abs() < 0.05 * holding_n,
            "span {target}: {} N at the anchor, the winch holds {holding_n} N",
            cable.anchor_tension()
        );
    }
}

/// A vehicle that pulls away faster than the winch pays out stretches the cable, and the
/// drum, turning as fast as it can, pays out until the tension is back to what it holds. The
/// first segment must not be left stretched by what the drum could not pay out: that pulls
/// harder each substep and flings the nodes by the anchor away.
#[test]
fn a_vehicle_outrunning_the_winch_is_followed_at_the_drum_speed_without_a_runaway() {
    let params = CableParams {
        weight_per_m: 0.0,
        ..CableParams::default()
    };
    let anchor = Vector3::new(0.0, 0.0, 2.0);
    let payout = Payout::winch(30.0);
    let Payout::Winch {
        holding_n, speed, ..
    } = payout
    else {
        unreachable!()
    };
    let surroundings = Surroundings::open_water();
    let mut end = Vector3::new(4.0, 0.0, 2.0);
    let mut cable = Cable::new(anchor, end, 4.0, params)
        .unwrap()
        .with_payout(payout)
        .unwrap();
    let mut fastest: f64 = 0.0;
    // Three times the drum's speed for 2 s, then held still for 20 s.
    for tick in 0..440 {
        if tick < 40 {
            end.x += 3.0 * speed * 0.05;
        }
        cable.step(0.05, End::Held(anchor), End::Held(end), &surroundings);
        fastest = fastest.max(cable.max_speed());
        assert!(
            cable
                .nodes()
                .iter()
                .all(|p| p.iter().all(|c| c.is_finite())),
            "tick {tick}: the cable's nodes are no longer finite"
        );
    }
    let span = end.x - anchor.x;
    println!(
        "fastest node {fastest:.2} m/s; deployed {:.4} m, stretched {:.4} m over {span} m, {:.3} N",
        cable.deployed_length(),
        cable.stretched_length(),
        cable.anchor_tension()
    );
    // No node moves much faster than the vehicle's end does (3 m/s).
    assert!(fastest < 4.0 * 3.0 * speed, "a node reached {fastest} m/s");
    assert!(
        (cable.stretched_length() - span).abs() < 0.01 * span,
        "{} m of cable over a {span} m span",
        cable.stretched_length()
    );
    assert!(
        (cable.deployed_length() - span).abs() < 0.01 * span,
        "deployed {} m over a {span} m span",
        cable.deployed_length()
    );
    assert!(
        (cable.anchor_tension() - holding_n).abs() < 0.05 * holding_n,
        "{} N at the anchor, the winch holds {holding_n} N",
        cable.anchor_tension()
    );
}
