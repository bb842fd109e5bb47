//! The physical cable: the time of a sim tick for a 300-segment cable rubbing on the basin
//! pipe with contact and friction, and of a static solve.

use std::time::Instant;

use nalgebra::Vector3;
use react_cable::settle::{SettleOptions, settle};
use react_cable::{Cable, CableParams, End, Surroundings};
use react_sdf::sdf::SdfRef;

use crate::Error;
use crate::bench::BenchError;
use crate::stats::Percentiles;

/// The sim's tick (s).
const TICK: f64 = 0.05;

/// The anchor, 2 m to one side of the basin pipe and above its top.
const ANCHOR: Vector3<f64> = Vector3::new(0.0, -2.0, 0.8);

/// The vehicle at `t` (s): 2 m to the other side, swaying ±0.5 m once every 4 s.
fn vehicle(t: f64) -> Vector3<f64> {
    Vector3::new(
        0.0,
        2.0 + 0.5 * (std::f64::consts::TAU * t / 4.0).sin(),
        0.8,
    )
}

pub fn run(ticks: usize, json: bool) -> Result<(), Error> {
    if ticks == 0 {
        return Err(BenchError::NoTicks.into());
    }
    let grid = crate::map_args::load_map("scene:pipe", 0.05)?;
    let field = grid.view();
    let surroundings = Surroundings::scene(&field);
    let mut cable = cable_on_the_pipe(&surroundings)?;
    let mut tick_us = Vec::with_capacity(ticks);
    let mut touching = 0;
    for k in 1..=ticks {
        let started = Instant::now();
        let end = End::Held(vehicle(TICK * k as f64));
        cable.step(TICK, End::Held(ANCHOR), end, &surroundings);
        tick_us.push(started.elapsed().as_secs_f64() * 1e6);
        touching = touching.max(cable.contacts());
    }
    let segments = cable.nodes().len() - 1;
    let (settle_ms, settle_steps) = settle_catenary()?;
    let tick = Percentiles::of(&mut tick_us);
    if !(tick.p50.is_finite() && tick.p50 >= 0.0 && settle_ms.is_finite() && settle_ms >= 0.0) {
        return Err(BenchError::CableImpossible {
            what: format!("cable tick p50 {} µs, settle {settle_ms} ms", tick.p50),
        }
        .into());
    }
    if touching == 0 {
        return Err(BenchError::CableImpossible {
            what: "the cable never touched the pipe, so contact was not timed".into(),
        }
        .into());
    }
    if json {
        println!(
            "{}",
            serde_json::json!({
                "segments": segments,
                "ticks": ticks,
                "tick_s": TICK,
                "tick_us": tick,
                "most_nodes_touching": touching,
                "settle_ms": settle_ms,
                "settle_steps": settle_steps,
            })
        );
    } else {
        println!(
            "5 m cable, {segments} segments, 0.5 N/m, μ 0.3, over the basin pipe, the vehicle swaying: {ticks} ticks of {} ms",
            TICK * 1e3
        );
        println!(
            "tick p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; up to {touching} nodes touching",
            tick.p50, tick.p99, tick.max
        );
        println!(
            "static solve, 10 m over 8 m at 1 N/m, 300 segments: {settle_ms:.1} ms ({settle_steps} steps)"
        );
    }
    Ok(())
}

/// A 5 m cable of 300 segments, sinking at 0.5 N/m with μ = 0.3, laid just over the pipe's
/// top (at z = 1.1, the top at 1.15) with 0.9 m to spare and brought to rest on it, so that
/// every tick timed has the cable touching the pipe.
fn cable_on_the_pipe(surroundings: &Surroundings<SdfRef<'_>>) -> Result<Cable, Error> {
    let over = [
        ANCHOR,
        Vector3::new(0.0, -0.5, 1.1),
        Vector3::new(0.0, 0.5, 1.1),
        vehicle(0.0),
    ];
    let laid: f64 = over.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let params = CableParams {
        weight_per_m: 0.5,
        segment_length: laid / 300.0,
        ..CableParams::default().with_friction(0.3)
    };
    let mut cable = Cable::laid_along(&over, params)?;
    cable.set_length(5.0)?;
    settle(
        &mut cable,
        ANCHOR,
        vehicle(0.0),
        surroundings,
        &SettleOptions::default(),
    )?;
    Ok(cable)
}

/// Times the static solve of a 300-segment catenary.
fn settle_catenary() -> Result<(f64, usize), Error> {
    let (anchor, end) = (Vector3::new(0.0, 0.0, 2.0), Vector3::new(8.0, 0.0, 2.0));
    let params = CableParams {
        weight_per_m: 1.0,
        ..CableParams::default()
    };
    let mut cable = Cable::with_segments(anchor, end, 10.0, 300, params)?;
    let started = Instant::now();
    let settled = settle(
        &mut cable,
        anchor,
        end,
        &Surroundings::open_water(),
        &SettleOptions::default(),
    )?;
    let ms = started.elapsed().as_secs_f64() * 1e3;
    if !settled.converged {
        return Err(BenchError::CableImpossible {
            what: format!(
                "the catenary did not come to rest in {} steps",
                settled.steps
            ),
        }
        .into());
    }
    Ok((ms, settled.steps))
}

/// The physical cable flown along a track, as the taut model is by `react bench tether
/// --reversal`: frictionless and weightless, keeping `clearance` from every surface, paid out
/// from a winch at the anchor that holds `holding_n`, the vehicle moving from point to point
/// at `speed`.
pub struct CableFlight {
    /// The deployed length after every point of the track (m).
    pub lengths: Vec<f64>,
    pub ms: f64,
}

pub fn fly_track(
    field: &react_sdf::sdf::SdfRef<'_>,
    anchor: Vector3<f64>,
    track: &[Vector3<f64>],
    clearance: f64,
    speed: f64,
    holding_n: f64,
) -> Result<CableFlight, Error> {
    let params = CableParams {
        weight_per_m: 0.0,
        contact_radius: clearance,
        ..CableParams::default().frictionless()
    };
    let start = track[0];
    let span = (start - anchor).norm().max(0.1);
    let mut cable =
        Cable::new(anchor, start, span, params)?.with_payout(react_cable::Payout::Winch {
            holding_n,
            speed: 1.0,
            min_length: 0.1,
            max_length: 200.0,
        })?;
    let surroundings = Surroundings::scene(field);
    let mut lengths = Vec::with_capacity(track.len());
    let started = Instant::now();
    let mut at = start;
    for &p in track {
        let dt = ((p - at).norm() / speed).max(1e-3);
        cable.step(dt, End::Held(anchor), End::Held(p), &surroundings);
        lengths.push(cable.deployed_length());
        at = p;
    }
    Ok(CableFlight {
        lengths,
        ms: started.elapsed().as_secs_f64() * 1e3,
    })
}
