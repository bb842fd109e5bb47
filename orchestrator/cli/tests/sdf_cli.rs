//! `react sdf build` and `react sdf query`: what they print, the reuse of saved builds, and
//! their errors on bad input.

use std::path::PathBuf;
use std::process::{Command, Output};

fn react(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_react"))
        .args(args)
        .output()
        .expect("run react")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn one_line_error(out: &Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(expected), "{stderr}");
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("react-sdf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn build_reports_the_grid_reuses_it_and_query_reads_it_back() {
    let map = temp("pipe.sdf");
    let map_arg = map.to_str().unwrap();
    let args = [
        "sdf",
        "build",
        "scene:pipe",
        "--voxel",
        "0.05",
        "--margin",
        "1",
        "-o",
        map_arg,
        "--json",
    ];
    let first = json(&react(&args));
    // The pipe's box (2.5 x 0.7 x 0.7 m) plus 1 m on every side, in 5 cm voxels.
    assert_eq!(first["dims"], serde_json::json!([91, 55, 55]));
    assert_eq!(first["cached"], false);
    assert_eq!(first["signed"], true);
    let min = first["bounds"]["min"].as_array().unwrap();
    assert!((min[0].as_f64().unwrap() + 2.25).abs() < 1e-9);
    let again = json(&react(&args));
    assert_eq!(again["cached"], true);
    // Another voxel size is another build.
    let other = json(&react(&[
        "sdf",
        "build",
        "scene:pipe",
        "--voxel",
        "0.1",
        "--margin",
        "1",
        "-o",
        map_arg,
        "--json",
    ]));
    assert_eq!(other["cached"], false);
    json(&react(&args));

    let points = temp("points.csv");
    std::fs::write(&points, "x,y,z\n0,1,1.5\n0,0,1.5\n2,0,1.5\n").unwrap();
    let out = react(&[
        "sdf",
        "query",
        map_arg,
        "--points",
        points.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let rows: Vec<Vec<f64>> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // Beside the barrel, on the axis inside, and beyond the cap.
    for (row, want) in rows.iter().zip([0.65, -0.35, 0.75]) {
        assert_eq!(row.len(), 4);
        assert!((row[3] - want).abs() < 0.01, "{row:?} vs {want}");
    }
}

#[test]
fn bad_scenes_maps_and_points_are_one_line_errors() {
    one_line_error(
        &react(&["sdf", "build", "scene:nope", "-o", "/tmp/x.sdf"]),
        "unknown scene 'nope'",
    );
    one_line_error(
        &react(&["sdf", "build", "/nonexistent/scan.pcd", "-o", "/tmp/x.sdf"]),
        "/nonexistent/scan.pcd: no such file",
    );
    let broken = temp("broken.pcd");
    std::fs::write(
        &broken,
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2\n",
    )
    .unwrap();
    one_line_error(
        &react(&["sdf", "build", broken.to_str().unwrap(), "-o", "/tmp/x.sdf"]),
        "broken.pcd: line 7: 2 values, the fields need 3",
    );
    one_line_error(
        &react(&[
            "sdf",
            "build",
            "scene:pipe",
            "--voxel",
            "0",
            "-o",
            "/tmp/x.sdf",
        ]),
        "--voxel",
    );
    // A saved map cut short is refused, not half-read.
    let map = temp("cut.sdf");
    json(&react(&[
        "sdf",
        "build",
        "scene:pipe",
        "--voxel",
        "0.1",
        "-o",
        map.to_str().unwrap(),
        "--json",
    ]));
    let bytes = std::fs::read(&map).unwrap();
    std::fs::write(&map, &bytes[..bytes.len() / 2]).unwrap();
    let points = temp("p.csv");
    std::fs::write(&points, "0,1,1.5\n").unwrap();
    one_line_error(
        &react(&[
            "sdf",
            "query",
            map.to_str().unwrap(),
            "--points",
            points.to_str().unwrap(),
        ]),
        "cut.sdf: corrupt map",
    );
    std::fs::write(&points, "0,1,1.5\n0,x,1\n").unwrap();
    one_line_error(
        &react(&[
            "sdf",
            "query",
            "scene:pipe",
            "--points",
            points.to_str().unwrap(),
        ]),
        "p.csv:2",
    );
}

/// A saved map's header: magic, version, build key, checksum.
const HEADER: usize = 8 + 4 + 8 + 8;

/// Writes the checksum of a crafted map's body into its header (FNV-1a, 64 bits, of the
/// body's bytes and then its length as u64 LE), so that the crafted body itself is judged.
fn reseal(bytes: &mut [u8]) {
    let body = &bytes[HEADER..];
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in body.iter().chain(&(body.len() as u64).to_le_bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    bytes[20..28].copy_from_slice(&h.to_le_bytes());
}

#[test]
fn grids_too_large_and_crafted_maps_are_refused() {
    one_line_error(
        &react(&[
            "sdf",
            "build",
            "scene:pipe",
            "--voxel",
            "1e-9",
            "-o",
            "/tmp/never.sdf",
        ]),
        "more than",
    );
    // A saved map whose dims multiply past usize and wrap round to its (empty) values.
    let map = temp("crafted.sdf");
    json(&react(&[
        "sdf",
        "build",
        "scene:pipe",
        "--voxel",
        "0.2",
        "-o",
        map.to_str().unwrap(),
        "--json",
    ]));
    let mut bytes = std::fs::read(&map).unwrap();
    // Header (28 bytes), then the source string (varint length + bytes), the origin (3 f64),
    // the voxel (f64), then dims: overwrite them with 2^22, 2^21, 2^21 as bincode varints.
    let source_len = bytes[HEADER] as usize;
    let dims_at = HEADER + 1 + source_len + 4 * 8;
    let varint = |v: u32| {
        let mut out = vec![252u8];
        out.extend_from_slice(&v.to_le_bytes());
        out
    };
    let old_dims_len: usize = (0..3)
        .scan(dims_at, |at, _| {
            let len = if bytes[*at] < 251 { 1 } else { 5 };
            *at += len;
            Some(len)
        })
        .sum();
    let mut new_dims = varint(1 << 22);
    new_dims.extend(varint(1 << 21));
    new_dims.extend(varint(1 << 21));
    bytes.splice(dims_at..dims_at + old_dims_len, new_dims);
    reseal(&mut bytes);
    std::fs::write(&map, &bytes).unwrap();
    let points = temp("crafted.csv");
    std::fs::write(&points, "0,1,1.5\n").unwrap();
    let out = react(&[
        "sdf",
        "query",
        map.to_str().unwrap(),
        "--points",
        points.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("dims [4194304, 2097152, 2097152] do not match"),
        "{stderr}"
    );
}
