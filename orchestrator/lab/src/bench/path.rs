//! Shortest paths with clearance around the basin pipe: query time and length against the
//! analytic optima.

use std::time::Instant;

use nalgebra::Vector3;
use react_paths::shortest::{path_length, shortest_path};

use crate::Error;
use crate::stats::Percentiles;

pub fn run(json: bool) -> Result<(), Error> {
    let grid = crate::map_args::load_map("scene:pipe", 0.05)?;
    let field = grid.view();
    let cases = [
        (
            "along the axis, over the pipe",
            Vector3::new(-2.0, 0.0, 1.5),
            Vector3::new(2.0, 0.0, 1.5),
            4.52725,
        ),
        (
            "across the pipe",
            Vector3::new(0.0, -2.0, 1.5),
            Vector3::new(0.0, 2.0, 1.5),
            4.21317,
        ),
    ];
    let mut rows = Vec::new();
    for (name, start, goal, optimum) in cases {
        let mut times_ms = Vec::new();
        let mut length = 0.0;
        for _ in 0..21 {
            let started = Instant::now();
            let path = shortest_path(&field, start, goal, 0.3)?;
            times_ms.push(started.elapsed().as_secs_f64() * 1e3);
            length = path_length(&path);
        }
        rows.push((name, Percentiles::of(&mut times_ms), length, optimum));
    }
    if json {
        let results: Vec<_> = rows
            .iter()
            .map(|(name, t, length, optimum)| {
                serde_json::json!({ "case": name, "time_ms": t, "length_m": length, "optimum_m": optimum })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "clearance_m": 0.3, "voxel_m": 0.05, "results": results })
        );
    } else {
        println!("shortest path, 0.3 m clearance, 5 cm voxels, 21 queries each");
        for (name, t, length, optimum) in rows {
            println!(
                "{name:<30} p50 {:>6.2} ms  max {:>6.2} ms  length {length:.4} m (optimum {optimum} m, {:+.2} %)",
                t.p50,
                t.max,
                (length - optimum) / optimum * 100.0
            );
        }
    }
    Ok(())
}
