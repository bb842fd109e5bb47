//! Coverage plans on disk: CSV rows `x,y,z,yaw,pitch` (angles in radians; a header row is
//! allowed, and pitch may be left out), so the offline phase is done once and reused.

use std::path::Path;

use shared_types::Waypoint;

use crate::Error;

/// Parses plan rows; errors name the line.
pub fn parse_csv(text: &str) -> Result<Vec<Waypoint>, Error> {
    let mut plan = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let Some(numbers) = numbers.filter(|n| n.iter().all(|v| v.is_finite())) else {
            if k == 0 && plan.is_empty() {
                continue; // A header row.
            }
            return Err(Error::Line {
                line: k + 1,
                message: "expected finite numbers x,y,z,yaw[,pitch]".into(),
            });
        };
        if !(4..=5).contains(&numbers.len()) {
            return Err(Error::Line {
                line: k + 1,
                message: format!("{} values, expected x,y,z,yaw[,pitch]", numbers.len()),
            });
        }
        plan.push(Waypoint {
            position: [numbers[0], numbers[1], numbers[2]],
            yaw: numbers[3],
            pitch: numbers.get(4).copied().unwrap_or(0.0),
        });
    }
    if plan.is_empty() {
        return Err(Error::NoWaypoints);
    }
    Ok(plan)
}

pub fn read_csv(path: &Path) -> Result<Vec<Waypoint>, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_csv(&text).map_err(|e| e.in_file(path.to_path_buf()))
}

pub fn write_csv(path: &Path, plan: &[Waypoint]) -> Result<(), Error> {
    let mut text = String::from("x,y,z,yaw,pitch\n");
    for w in plan {
        let [x, y, z] = w.position;
        text += &format!("{x},{y},{z},{},{}\n", w.yaw, w.pitch);
    }
    std::fs::write(path, text).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Length of the path through the waypoints, starting from `start` (m).
pub fn path_length(start: [f64; 3], plan: &[Waypoint]) -> f64 {
    let mut at = nalgebra::Vector3::from(start);
    let mut length = 0.0;
    for w in plan {
        let p = nalgebra::Vector3::from(w.position);
        length += (p - at).norm();
        at = p;
    }
    length
}
