//! Point lists in CSV (`x,y,z` rows), as vehicle paths and tether polylines are exchanged.

use std::path::Path;

use nalgebra::Vector3;

use crate::Error;

/// Reads `x,y,z` rows (a header row, blank lines and `#` comments are allowed). Errors name
/// the file and the line.
pub fn read_csv(path: &Path) -> Result<Vec<Vector3<f64>>, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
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
                return Err(Error::BadRow {
                    path: path.to_path_buf(),
                    line: index + 1,
                    text: line.to_string(),
                });
            }
        }
    }
    if points.is_empty() {
        return Err(Error::NoPoints {
            path: path.to_path_buf(),
        });
    }
    Ok(points)
}

/// Writes `x,y,z` rows under a header.
pub fn write_csv(path: &Path, points: impl IntoIterator<Item = [f64; 3]>) -> Result<(), Error> {
    let mut text = String::from("x,y,z\n");
    for [x, y, z] in points {
        text.push_str(&format!("{x},{y},{z}\n"));
    }
    std::fs::write(path, text).map_err(|source| Error::Write {
        path: path.to_path_buf(),
        source,
    })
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
        let err = read_csv(&path).unwrap_err().to_string();
        assert!(
            err.ends_with(":3: expected three finite numbers x,y,z, got '1,2'"),
            "{err}"
        );
        std::fs::write(&path, "1,2,NaN\n").unwrap();
        assert!(read_csv(&path).unwrap_err().to_string().contains(":1:"));
        std::fs::write(&path, "").unwrap();
        assert!(
            read_csv(&path)
                .unwrap_err()
                .to_string()
                .contains("no points")
        );
        std::fs::remove_file(&path).unwrap();
    }
}
