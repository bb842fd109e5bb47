//! The taut-tether model's speed: per-update time while a tether wraps the pipe to 10 m, and
//! the whole-path simulation of a 10 m candidate path from there.

use std::path::Path;
use std::time::Instant;

use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::{TautTether, TetherParams};

use super::BenchError;
use crate::Error;
use crate::stats::Percentiles;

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

pub fn run(json: bool) -> Result<(), Error> {
    let grid = crate::map_args::load_map("scene:pipe", 0.05)?;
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
        return Err(BenchError::TetherTooShort {
            length: tether.length(),
        }
        .into());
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

/// What `react bench tether --reversal` flies.
#[derive(clap::Args, Debug)]
pub struct ReversalArgs {
    /// A trajectory in FC-Planner's format, flown out and then back through the same points.
    #[arg(
        long,
        default_value = "../shared/data/fc-planner-pipe/TrajInfoPipe.txt"
    )]
    pub trajectory: std::path::PathBuf,
    /// The map it is flown over: a scene file or `scene:NAME`, built at 5 cm.
    #[arg(long, default_value = "../shared/data/fc-planner-pipe/pipe.pcd")]
    pub scan: String,
    /// Scale of both (FC-Planner's pipe is used at 0.1).
    #[arg(long, default_value_t = 0.1)]
    pub scale: f64,
    /// Clearances to fly it at (m).
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.2")]
    pub clearances: Vec<f64>,
    /// Spacing of the vehicle positions along the trajectory (m).
    #[arg(long, default_value_t = 0.02)]
    pub step: f64,
    /// Also write the track to `DIR/reversal-track.csv` (`x,y,z` rows, which `react tether
    /// simulate --path` replays bit for bit from the trajectory's first point as anchor) and
    /// each clearance's tether after every update to `DIR/reversal-<clearance>.csv`
    /// (`update,length,slips,slipping,bend_offset`).
    #[arg(long, value_name = "DIR")]
    pub trace: Option<std::path::PathBuf>,
    /// Also fly the physical cable (`react-cable`) along the same track at each clearance:
    /// frictionless and weightless, keeping the clearance, paid out by a winch (with
    /// `--trace`, its deployed length after every update goes to
    /// `DIR/reversal-cable-<clearance>.csv`).
    #[arg(long)]
    pub cable: bool,
    /// The vehicle's speed along the track when the cable is flown (m/s): slow enough for the
    /// cable's drag to leave it taut.
    #[arg(long, default_value_t = 0.1)]
    pub cable_speed: f64,
    /// The tension the cable's winch holds (N).
    #[arg(long, default_value_t = 2.0)]
    pub cable_holding: f64,
}

/// The physical cable's out-and-back beside the model's.
#[derive(Debug, serde::Serialize)]
struct CableReversal {
    at_turn_m: f64,
    home_m: f64,
    max_growth_m: f64,
    /// The largest |model − cable| over the flight, and its median (m).
    max_model_error_m: f64,
    median_model_error_m: f64,
    ms: f64,
}

/// One clearance's out-and-back.
#[derive(Debug, serde::Serialize)]
struct Reversal {
    clearance_m: f64,
    updates: usize,
    at_turn_m: f64,
    home_m: f64,
    /// The straight line from the anchor to where the vehicle ends.
    straight_home_m: f64,
    /// How much longer the tether was on the way back than at the same point on the way out,
    /// at most (m).
    max_growth_m: f64,
    slips_out: u32,
    slips: u32,
    jumps: u32,
    max_bend_offset_m: f64,
    updates_ms: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    cable: Option<CableReversal>,
}

/// Points `step` apart along the polyline through `positions`.
fn resampled(positions: &[Vector3<f64>], step: f64) -> Vec<Vector3<f64>> {
    let mut out = vec![positions[0]];
    for &p in &positions[1..] {
        let mut from = *out.last().expect("not empty");
        while (p - from).norm() >= step {
            from += (p - from).normalize() * step;
            out.push(from);
        }
    }
    out
}

/// Flies the trajectory out and back at every clearance: a taut tether retracing its track
/// must not end longer than it went.
pub fn reversal(args: &ReversalArgs, json: bool) -> Result<(), Error> {
    shared_types::service::require_positive("--step", args.step)?;
    for &c in &args.clearances {
        shared_types::service::require_positive("--clearances", c)?;
    }
    let samples = react_coverage::fc_planner::read(&args.trajectory, args.scale, [0.0; 3])?;
    if samples.len() < 2 {
        return Err(BenchError::ShortTrajectory {
            path: args.trajectory.clone(),
        }
        .into());
    }
    let positions: Vec<_> = samples.iter().map(|s| Vector3::from(s.position)).collect();
    let out = resampled(&positions, args.step);
    let anchor = out[0];
    let track: Vec<_> = out[1..]
        .iter()
        .chain(out.iter().rev().skip(1))
        .copied()
        .collect();
    let grid = crate::map_args::MapArgs {
        map: args.scan.clone(),
        voxel: 0.05,
        margin: 3.0,
        scale: args.scale,
    }
    .load()?;
    let field = grid.view();
    if let Some(dir) = &args.trace {
        write_track(dir, &track)?;
    }
    let trace = args.trace.as_deref();
    let mut results = Vec::new();
    for &clearance in &args.clearances {
        let (mut flown, lengths) =
            out_and_back(&field, anchor, &track, out.len(), clearance, trace)?;
        if args.cable {
            flown.cable = Some(cable_beside(
                &field,
                args,
                (anchor, &track),
                out.len(),
                clearance,
                &lengths,
            )?);
        }
        results.push(flown);
    }
    if json {
        println!("{}", serde_json::json!({ "reversal": results }));
        return Ok(());
    }
    print_reversals(args, &out, &results);
    Ok(())
}

/// Writes the track to `DIR/reversal-track.csv`, creating `DIR`.
fn write_track(dir: &Path, track: &[Vector3<f64>]) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    // `{:?}` prints the shortest text that reads back as the same f64.
    let rows: String = std::iter::once("x,y,z\n".to_string())
        .chain(
            track
                .iter()
                .map(|p| format!("{:?},{:?},{:?}\n", p.x, p.y, p.z)),
        )
        .collect();
    let path = dir.join("reversal-track.csv");
    std::fs::write(&path, rows).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })
}

/// One clearance's flight along `track`, out through the `out_len` − 1 points after the anchor
/// and back; its tether after every update is written to `trace` if given.
fn out_and_back(
    field: &SdfRef<'_>,
    anchor: Vector3<f64>,
    track: &[Vector3<f64>],
    out_len: usize,
    clearance: f64,
    trace: Option<&Path>,
) -> Result<(Reversal, Vec<f64>), Error> {
    let params = TetherParams {
        clearance,
        delta: 0.05,
    };
    let mut tether = TautTether::new(anchor, params);
    let mut continuity = react_tether_model::continuity::Continuity::default();
    let mut lengths = Vec::with_capacity(track.len());
    let (mut max_bend_offset, mut slips_out, mut elapsed) = (0.0f64, 0, 0.0);
    let mut rows = String::from("update,length,slips,slipping,bend_offset\n");
    for (k, p) in track.iter().enumerate() {
        let started = Instant::now();
        tether.update(field, *p);
        elapsed += started.elapsed().as_secs_f64();
        lengths.push(tether.length());
        continuity.record(tether.length(), *p, tether.slips(), tether.slipping());
        let bend_offset = tether.bend_offset(field);
        max_bend_offset = max_bend_offset.max(bend_offset);
        if trace.is_some() {
            rows.push_str(&format!(
                "{},{},{},{},{bend_offset}\n",
                k + 1,
                tether.length(),
                tether.slips(),
                u8::from(tether.slipping())
            ));
        }
        if k + 2 == out_len {
            slips_out = tether.slips();
        }
    }
    if let Some(dir) = trace {
        let path = dir.join(format!("reversal-{clearance}.csv"));
        std::fs::write(&path, rows).map_err(|source| Error::Io {
            path: path.clone(),
            source,
        })?;
    }
    let n = lengths.len();
    // Update k of the way back (0 at the turn) is at the point of update n − 1 − k out.
    let turn = out_len - 2;
    let max_growth_m = growth_over_way_out(&lengths, turn);
    Ok((
        Reversal {
            clearance_m: clearance,
            updates: n,
            at_turn_m: lengths[turn],
            home_m: tether.length(),
            straight_home_m: (tether.vehicle() - anchor).norm(),
            max_growth_m,
            slips_out,
            slips: tether.slips(),
            jumps: continuity.jumps,
            max_bend_offset_m: max_bend_offset,
            updates_ms: elapsed * 1e3,
            cable: None,
        },
        lengths,
    ))
}

/// The most the way back at a point exceeds the way out at the same point (m): `lengths` has
/// one entry per update, the turn at `turn`.
fn growth_over_way_out(lengths: &[f64], turn: usize) -> f64 {
    let n = lengths.len();
    (0..=turn)
        .map(|k| lengths[n - 1 - k] - lengths[k])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Flies the physical cable along the same track and compares it with the model's lengths.
fn cable_beside(
    field: &SdfRef<'_>,
    args: &ReversalArgs,
    (anchor, track): (Vector3<f64>, &[Vector3<f64>]),
    out_len: usize,
    clearance: f64,
    model: &[f64],
) -> Result<CableReversal, Error> {
    shared_types::service::require_positive("--cable-speed", args.cable_speed)?;
    shared_types::service::require_positive("--cable-holding", args.cable_holding)?;
    let flight = super::cable::fly_track(
        field,
        anchor,
        track,
        clearance,
        args.cable_speed,
        args.cable_holding,
    )?;
    if let Some(dir) = &args.trace {
        let rows: String = std::iter::once("update,deployed\n".to_string())
            .chain(
                flight
                    .lengths
                    .iter()
                    .enumerate()
                    .map(|(k, l)| format!("{},{l}\n", k + 1)),
            )
            .collect();
        let path = dir.join(format!("reversal-cable-{clearance}.csv"));
        std::fs::write(&path, rows).map_err(|source| Error::Io {
            path: path.clone(),
            source,
        })?;
    }
    let turn = out_len - 2;
    let mut errors: Vec<f64> = flight
        .lengths
        .iter()
        .zip(model)
        .map(|(c, m)| (c - m).abs())
        .collect();
    let spread = Percentiles::of(&mut errors);
    Ok(CableReversal {
        at_turn_m: flight.lengths[turn],
        home_m: *flight.lengths.last().expect("a track"),
        max_growth_m: growth_over_way_out(&flight.lengths, turn),
        max_model_error_m: spread.max,
        median_model_error_m: spread.p50,
        ms: flight.ms,
    })
}

/// Prints the out-and-backs as a table, one clearance a row.
fn print_reversals(args: &ReversalArgs, out: &[Vector3<f64>], results: &[Reversal]) {
    println!(
        "{} out and back, {:.1} m each way, {} cm steps, 5 cm map of {}:",
        args.trajectory.display(),
        fc_length(out),
        args.step * 100.0,
        args.scan
    );
    println!(
        "clearance  at turn  home (straight)  max growth  slips out/all  jumps  bend offset  updates"
    );
    for r in results {
        println!(
            "{:>7.2} m {:>7.2} m {:>6.2} m ({:.2} m) {:>8.2} m {:>9}/{:<4} {:>6} {:>10.3} m {:>7.0} ms",
            r.clearance_m,
            r.at_turn_m,
            r.home_m,
            r.straight_home_m,
            r.max_growth_m,
            r.slips_out,
            r.slips,
            r.jumps,
            r.max_bend_offset_m,
            r.updates_ms
        );
        if let Some(c) = &r.cable {
            println!(
                "  cable:  {:>7.2} m {:>6.2} m         {:>8.2} m   model error p50 {:.2} m, max {:.2} m ({:.0} ms)",
                c.at_turn_m,
                c.home_m,
                c.max_growth_m,
                c.median_model_error_m,
                c.max_model_error_m,
                c.ms
            );
        }
    }
}

fn fc_length(points: &[Vector3<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}
