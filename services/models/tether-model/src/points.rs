//! Point lists in CSV (`x,y,z` rows), as vehicle paths and tether polylines are exchanged.

use std::path::Path;

use nalgebra::Vector3;

/// Reads `x,y,z` rows (a header row, blank lines and `#` comments are allowed). Errors name
/// the file and the line.
pub fn read_csv(path: &Path) -> Result<Vec<Vector3<f64>>, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    let mut points = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let parsed: Option<Vec<f64>> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>().ok())
            .collect();
        match parsed {
            Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                points.push(Vector3::new(v[0], v[1], v[2]))
            }
            None if points.is_empty() && !line.chars().any(|c| c.is_ascii_digit()) => {} // header
            _ => {
                return Err(format!(
                    "{file}:{}: expected three finite numbers x,y,z, got '{line}'",
                    index + 1
                ));
            }
        }
    }
    if points.is_empty() {
        return Err(format!("{file}: no points"));
    }
    Ok(points)
}

/// Writes `x,y,z` rows under a header.
pub fn write_csv(path: &Path, points: impl IntoIterator<Item = [f64; 3]>) -> Result<(), String> {
    let mut text = String::from("x,y,z\n");
    for [x, y, z] in points {
        text.push_str(&format!("{x},{y},{z}\n"));
    }
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_names_the_bad_line() {
        let path = std::env::temp_dir().join(format!("react-points-{}.csv", std::process::id()));
        write_csv(&path, [[1.0, 2.0, 3.5], [-1.0, 0.0, 1e-3]]).unwrap();
        let back = read_csv(&path).unwrap();
        assert_eq!(
            back,
            vec![Vector3::new(1.0, 2.0, 3.5), Vector3::new(-1.0, 0.0, 1e-3)]
        );
        std::fs::write(&path, "x,y,z\n1,2,3\n1,2\n").unwrap();
        let err = read_csv(&path).unwrap_err();
        assert!(
            err.ends_with(":3: expected three finite numbers x,y,z, got '1,2'"),
            "{err}"
        );
        std::fs::write(&path, "1,2,NaN\n").unwrap();
        assert!(read_csv(&path).unwrap_err().contains(":1:"));
        std::fs::write(&path, "").unwrap();
        assert!(read_csv(&path).unwrap_err().contains("no points"));
        std::fs::remove_file(&path).unwrap();
    }
}
