//! The taut-tether model's speed: per-update time while a tether wraps the pipe to 10 m, and
//! the whole-path simulation of a 10 m candidate path from there.

use std::time::Instant;

use nalgebra::Vector3;
use react_tether::taut::{TautTether, TetherParams};

use super::Percentiles;

/// A helix around the built-in pipe's axis (x, at depth 1.5 m), `step` apart.
fn helix(radius: f64, length: f64, step: f64, from: f64) -> Vec<Vector3<f64>> {
    let pitch = 0.6; // metres along the axis per turn
    let per_turn = (std::f64::consts::TAU * radius).hypot(pitch);
    let n = (length / step).ceil() as usize;
    (1..=n)
        .map(|k| {
            let turns = from + k as f64 * step / per_turn;
            let a = turns * std::f64::consts::TAU;
            Vector3::new(
                -1.0 + (turns * pitch).rem_euclid(2.0),
                radius * a.sin(),
                1.5 - radius * a.cos(),
            )
        })
        .collect()
}

pub fn run(json: bool) -> Result<(), String> {
    let grid = crate::tether_cli::load_map("scene:pipe", 0.05)?;
    let field = grid.view();
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    let anchor = Vector3::new(-1.0, 0.0, 0.7);
    let mut tether = TautTether::new(anchor, params);
    // Wrap: the vehicle circles the pipe at 0.8 m from the axis, 2 cm a step, until the
    // tether is 10 m long.
    let mut updates_us = Vec::new();
    let mut travelled = 0.0;
    let step = 0.02;
    for p in helix(0.8, 200.0, step, 0.0) {
        let started = Instant::now();
        tether.update(&field, p);
        updates_us.push(started.elapsed().as_secs_f64() * 1e6);
        travelled += step;
        if tether.length() >= 10.0 {
            break;
        }
    }
    if tether.length() < 10.0 {
        return Err(format!(
            "the benchmark tether reached only {:.2} m",
            tether.length()
        ));
    }
    // A 10 m candidate path onward from there, at δ spacing, simulated 30 times.
    let turns_so_far = travelled / (std::f64::consts::TAU * 0.8f64).hypot(0.6);
    let candidate = helix(0.8, 10.0, params.delta, turns_so_far);
    let mut simulate_us: Vec<f64> = (0..30)
        .map(|_| {
            let started = Instant::now();
            let end = tether.simulate(&field, &candidate);
            std::hint::black_box(end.length());
            started.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    let update = Percentiles::of(&mut updates_us);
    let simulate = Percentiles::of(&mut simulate_us);
    if json {
        println!(
            "{}",
            serde_json::json!({
                "tether_m": tether.length(), "contacts": tether.contacts().len(),
                "updates": updates_us.len(), "update_us": update,
                "path_points": candidate.len(), "simulate_10m_us": simulate,
            })
        );
    } else {
        println!(
            "tether wrapped to {:.2} m around the pipe ({} contacts), δ = 5 cm, 5 cm voxels",
            tether.length(),
            tether.contacts().len()
        );
        println!(
            "update ({} updates):            p50 {:>8.1} µs  p99 {:>8.1} µs  max {:>8.1} µs",
            updates_us.len(),
            update.p50,
            update.p99,
            update.max
        );
        println!(
            "10 m path simulation ({} pts):  p50 {:>8.1} µs  p99 {:>8.1} µs  max {:>8.1} µs",
            candidate.len(),
            simulate.p50,
            simulate.p99,
            simulate.max
        );
    }
    Ok(())
}
