//! FC-Planner's trajectory files: lines
//! `TIMESTAMP: t, X: x, Y: y, Z: z, PITCH: p, YAW: y` (angles in radians), as FC-Planner
//! writes its coverage trajectory. The dense trajectory (10 Hz) becomes waypoints by keeping
//! a sample whenever the path has run on by the spacing or the view has turned by the angle.

use std::path::Path;

use shared_types::Waypoint;

use crate::Error;

/// One trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time: f64,
    pub position: [f64; 3],
    pub pitch: f64,
    pub yaw: f64,
}

const KEYS: [&str; 6] = ["TIMESTAMP", "X", "Y", "Z", "PITCH", "YAW"];

/// Parses a whole file; errors name the line.
pub fn parse(text: &str) -> Result<Vec<Sample>, Error> {
    let mut samples = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let bad = |message: String| Error::Line {
            line: k + 1,
            message,
        };
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != KEYS.len() {
            return Err(bad(format!(
                "{} fields, expected TIMESTAMP, X, Y, Z, PITCH, YAW",
                fields.len()
            )));
        }
        let mut values = [0.0; 6];
        for (i, field) in fields.iter().enumerate() {
            let (key, value) = field
                .split_once(':')
                .ok_or_else(|| bad(format!("'{field}' is not KEY: value")))?;
            if key.trim() != KEYS[i] {
                return Err(bad(format!(
                    "field {} is '{}', expected {}",
                    i + 1,
                    key.trim(),
                    KEYS[i]
                )));
            }
            values[i] = value
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "{}: '{}' is not a finite number",
                        KEYS[i],
                        value.trim()
                    ))
                })?;
        }
        if let Some(last) = samples.last().map(|s: &Sample| s.time)
            && values[0] < last
        {
            return Err(bad(format!("TIMESTAMP {} goes back in time", values[0])));
        }
        samples.push(Sample {
            time: values[0],
            position: [values[1], values[2], values[3]],
            pitch: values[4],
            yaw: values[5],
        });
    }
    if samples.is_empty() {
        return Err(Error::NoSamples);
    }
    Ok(samples)
}

/// Reads a trajectory file and places it in the world (`p * scale + offset`).
pub fn read(path: &Path, scale: f64, offset: [f64; 3]) -> Result<Vec<Sample>, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut samples = parse(&text).map_err(|e| e.in_file(path.to_path_buf()))?;
    for s in &mut samples {
        s.position = [0, 1, 2].map(|a| s.position[a] * scale + offset[a]);
    }
    Ok(samples)
}

/// Decimation of a dense trajectory into waypoints.
#[derive(Debug, Clone, Copy, PartialEq, clap::Args)]
pub struct Decimation {
    /// Keep a sample once the path has run on this far since the last kept one (m).
    #[arg(long, default_value_t = 0.5)]
    pub spacing: f64,
    /// ... or once the view (yaw or pitch) has turned this far (degrees).
    #[arg(long, default_value_t = 30.0)]
    pub max_turn: f64,
}

/// The first and last samples, and every sample where the path has run on by `spacing` or
/// the view has turned by `max_turn` since the last one kept.
pub fn decimate(samples: &[Sample], d: &Decimation) -> Vec<Waypoint> {
    let waypoint = |s: &Sample| Waypoint {
        position: s.position,
        yaw: s.yaw,
        pitch: s.pitch,
    };
    let Some(first) = samples.first() else {
        return Vec::new();
    };
    let turn = d.max_turn.to_radians();
    let mut kept = vec![waypoint(first)];
    let mut last = *first;
    let mut run = 0.0;
    for pair in samples.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        run += distance(a.position, b.position);
        let turned = angle_between(last.yaw, b.yaw).max((b.pitch - last.pitch).abs());
        if run >= d.spacing || turned >= turn {
            kept.push(waypoint(&b));
            last = b;
            run = 0.0;
        }
    }
    let end = samples[samples.len() - 1];
    if last != end {
        kept.push(waypoint(&end));
    }
    kept
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The absolute difference of two angles, across ±π.
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Length of the trajectory itself (m).
pub fn length(samples: &[Sample]) -> f64 {
    samples
        .windows(2)
        .map(|p| distance(p[0].position, p[1].position))
        .sum()
}
