//! FC-Planner's trajectory format: read back exactly, decimated by arc length and turn, and
//! malformed lines refused by line number.

use react_coverage::fc_planner::{Decimation, decimate, length, parse, read};

/// A trajectory in FC-Planner's format: a straight run along x at 1 m/s, 10 Hz, then a turn
/// on the spot by 90° of yaw.
fn trajectory() -> String {
    let mut text = String::new();
    for i in 0..=50 {
        let t = i as f64 * 0.1;
        text += &format!(
            "TIMESTAMP: {t:.6}, X: {:.6}, Y: 2.000000, Z: -1.000000, PITCH: 0.100000, YAW: 0.000000\n",
            t
        );
    }
    for i in 1..=10 {
        let t = 5.0 + i as f64 * 0.1;
        let yaw = std::f64::consts::FRAC_PI_2 * i as f64 / 10.0;
        text += &format!(
            "TIMESTAMP: {t:.6}, X: 5.000000, Y: 2.000000, Z: -1.000000, PITCH: 0.100000, YAW: {yaw:.6}\n"
        );
    }
    text
}

#[test]
fn a_trajectory_file_reads_back_scaled_and_decimates_by_distance_and_turn() {
    let samples = parse(&trajectory()).unwrap();
    assert_eq!(samples.len(), 61);
    assert_eq!(samples[10].position, [1.0, 2.0, -1.0]);
    assert!((length(&samples) - 5.0).abs() < 1e-9);
    let waypoints = decimate(
        &samples,
        &Decimation {
            // Just under the 1 m between kept samples, which sums of 0.1 m steps round below.
            spacing: 0.95,
            max_turn: 30.0,
        },
    );
    // Every metre along the run (0..5 m: 6 points), then the turn: at 36° and 72° (the
    // first 9° steps past 30° from the last kept), and the end.
    let xs: Vec<f64> = waypoints.iter().map(|w| w.position[0]).collect();
    assert_eq!(xs.len(), 9, "{xs:?}");
    for (k, x) in xs[..6].iter().enumerate() {
        assert!((x - k as f64).abs() < 1e-6, "{xs:?}");
    }
    let last = waypoints.last().unwrap();
    assert!((last.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    assert_eq!(last.pitch, 0.1);

    let path = std::env::temp_dir().join(format!("react-traj-{}.txt", std::process::id()));
    std::fs::write(&path, trajectory()).unwrap();
    let scaled = read(&path, 0.1, [1.0, 0.0, 0.0]).unwrap();
    assert!((scaled[50].position[0] - 1.5).abs() < 1e-9);
    assert!((scaled[50].position[1] - 0.2).abs() < 1e-9);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn malformed_lines_are_refused_by_number() {
    let good = "TIMESTAMP: 0.0, X: 1, Y: 2, Z: 3, PITCH: 0, YAW: 0\n";
    let cases = [
        (
            format!("{good}TIMESTAMP: 0.1, X: 1, Y: 2, Z: 3, PITCH: 0\n"),
            "line 2: 5 fields",
        ),
        (
            format!("{good}{good}TIMESTAMP: 0.2, X: 1, Y: two, Z: 3, PITCH: 0, YAW: 0\n"),
            "line 3: Y: 'two'",
        ),
        (
            format!("{good}TIMESTAMP: 0.1, X: 1, Z: 2, Y: 3, PITCH: 0, YAW: 0\n"),
            "line 2: field 3 is 'Z'",
        ),
        (
            format!("TIMESTAMP: 1.0, X: 1, Y: 2, Z: 3, PITCH: 0, YAW: 0\n{good}"),
            "line 2: TIMESTAMP 0 goes back",
        ),
        (
            format!("{good}TIMESTAMP: 0.1, X: nan, Y: 2, Z: 3, PITCH: 0, YAW: 0\n"),
            "line 2: X: 'nan'",
        ),
        (
            format!("{good}TIMESTAMP 0.1, X: 1, Y: 2, Z: 3, PITCH: 0, YAW: 0\n"),
            "line 2: 'TIMESTAMP 0.1'",
        ),
        (String::new(), "no samples"),
    ];
    for (text, expected) in cases {
        let e = parse(&text).unwrap_err();
        assert!(
            e.to_string().contains(expected),
            "{e} does not contain {expected}"
        );
    }
}
