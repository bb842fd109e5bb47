//! `react bench sim`: MPC solve time, sim step time with and without camera coverage and the
//! physical tether, and how much faster than real time the whole lockstep pipe mission runs
//! with every process in the loop.

use std::time::Instant;

use nalgebra::Vector3;
use react_camera::{Camera, CoverageModel};
use react_control::mpc::{Mpc, MpcConfig, approach};
use react_sdf::map::{BuildOptions, MapSource, coverage_surface, obtain};
use react_sim::world::{CameraCoverage, PhysicalTether, World};
use react_tether_model::taut::TetherParams;
use react_vehicle::{Params, VehicleState};
use shared_types::topics::ROV_STATE;

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

/// A closed loop around the pipe (MPC driving the world along the helix of the pipe
/// mission), timing each part of each tick.
struct Timings {
    mpc_us: Vec<f64>,
    step_us: Vec<f64>,
}

fn helix_point(k: usize) -> Vector3<f64> {
    let angle = k as f64 * 0.02;
    Vector3::new(
        -1.5 + 3.0 * (k as f64 / 1500.0),
        angle.cos(),
        1.5 + angle.sin(),
    )
}

fn closed_loop(world: &mut World, ticks: usize) -> Timings {
    let mut mpc = Mpc::new(Params::BLUEROV2, MpcConfig::default()).expect("valid MPC");
    let mut timings = Timings {
        mpc_us: Vec::with_capacity(ticks),
        step_us: Vec::with_capacity(ticks),
    };
    for k in 0..ticks {
        let target = helix_point(k + 20);
        let started = Instant::now();
        let reference = approach(world.state.position(), target, 0.0, 0.5, mpc.config());
        let command = mpc.solve(&world.state, &reference);
        timings.mpc_us.push(started.elapsed().as_secs_f64() * 1e6);
        let started = Instant::now();
        world.step(command.force, 0.3);
        timings.step_us.push(started.elapsed().as_secs_f64() * 1e6);
    }
    timings
}

pub fn run(json: bool) -> Result<(), Error> {
    let ticks = 1500;
    let start = VehicleState::at_rest(helix_point(0).into(), 0.0);
    let options = BuildOptions {
        margin: 3.0,
        ..BuildOptions::default()
    };
    let map = obtain("scene:pipe", &options, None)?;
    let surface = coverage_surface(&MapSource::parse("scene:pipe")?, &options, Some(&map), 0.1)?;

    let mut open_water = World::new(Params::BLUEROV2, start, 0.05);
    let bare = closed_loop(&mut open_water, ticks);

    let mut full = World::new(Params::BLUEROV2, start, 0.05);
    let model = CoverageModel::new(&surface, Camera::default(), true)?;
    full.coverage = Some(CameraCoverage::new(model));
    full.tether = Some(PhysicalTether::new(
        Vector3::new(0.0, -2.5, 1.5),
        50.0,
        TetherParams {
            clearance: 0.2,
            delta: 0.05,
        },
    ));
    full.map = Some(map.grid);
    let loaded = closed_loop(&mut full, ticks);
    let (seen, total) = full.coverage_counts();

    let mut mpc_us = bare.mpc_us.clone();
    mpc_us.extend_from_slice(&loaded.mpc_us);
    let mpc = Percentiles::of(&mut mpc_us);
    let mut bare_step = bare.step_us;
    let mut full_step = loaded.step_us;
    let bare_step = Percentiles::of(&mut bare_step);
    let full_step = Percentiles::of(&mut full_step);
    let mission = mission_speed()?;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "mpc_solve_us": mpc,
                "sim_step_us": bare_step,
                "sim_step_with_coverage_and_tether_us": full_step,
                "coverage_seen": seen as f64 / total.max(1) as f64,
                "mission": mission,
            })
        );
        return Ok(());
    }
    println!("closed loop around the pipe, {ticks} ticks of 50 ms each run:");
    println!(
        "  MPC solve (N = 20, clarabel): p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        mpc.p50, mpc.p99, mpc.max
    );
    println!(
        "  sim step, dynamics only:      p50 {:.1} µs, p99 {:.1} µs",
        bare_step.p50, bare_step.p99
    );
    println!(
        "  sim step with coverage ({total} triangles, both metrics) and physical tether: p50 {:.0} µs, p99 {:.0} µs",
        full_step.p50, full_step.p99
    );
    println!(
        "whole lockstep pipe mission ({LONG_TURNS}-turn helix, every process, recorded): {:.1} s of mission in {:.2} s of wall time, {:.0}x real time",
        mission["mission_s"].as_f64().unwrap_or(0.0),
        mission["wall_s"].as_f64().unwrap_or(0.0),
        mission["speedup"].as_f64().unwrap_or(0.0)
    );
    Ok(())
}

/// Helix turns of the long mission: the built-in pipe mission's helix wound 28 times instead
/// of twice, some 700 s of mission.
pub const LONG_TURNS: u32 = 28;

/// Runs the long mission and times its loop.
fn mission_speed() -> Result<serde_json::Value, Error> {
    let loaded = super::mission::run_long_pipe_mission(LONG_TURNS)?;
    // The mission loop itself: from the first vehicle state to the last (start-up, such as
    // the map builds before every node is ready, does not count).
    let states = super::mission::on(&loaded, ROV_STATE.name);
    let (Some(first), Some(last)) = (states.first(), states.last()) else {
        return Err(BenchError::NoRovState.into());
    };
    let wall_s = (last.log_time - first.log_time) as f64 * 1e-9;
    let mission_s = (last.publish_time - first.publish_time) as f64 * 1e-9;
    Ok(serde_json::json!({
        "mission_s": mission_s,
        "wall_s": wall_s,
        "ticks": states.len(),
        "speedup": mission_s / wall_s.max(1e-9),
    }))
}
