//! Fuzz targets for every parser of files a user hands to REACT: PCD (ascii, binary, LZF
//! compressed), PLY (ascii, binary), OBJ, STL (ascii, binary), FC-Planner trajectories and
//! plan CSVs. (Graph files and the MCAP reader are fuzzed in `react`'s own tests.)
//!
//! Properties, beyond not panicking: an error is one line; what is accepted holds only
//! finite coordinates, and a mesh's triangles only name vertices it has.

use react_e2e::fuzz::{fuzz, one_line};
use react_sdf::load::{self, Format, Input};

fn scene_accepted(input: Result<Input, load::ParseError>) -> Result<bool, String> {
    let input = match input {
        Ok(input) => input,
        Err(e) => return one_line(&e.to_string()),
    };
    let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
    match input {
        Input::Cloud(cloud) => {
            if !cloud.points.iter().all(finite) {
                return Err("a cloud with a non-finite point".into());
            }
        }
        Input::Mesh(mesh) => {
            if !mesh.vertices.iter().all(finite) {
                return Err("a mesh with a non-finite vertex".into());
            }
            let n = mesh.vertices.len() as u32;
            if mesh.triangles.iter().flatten().any(|&i| i >= n) {
                return Err("a triangle names a vertex the mesh lacks".into());
            }
        }
    }
    Ok(true)
}

fn target(name: &str, format: Format, seeds: Vec<Vec<u8>>) {
    fuzz(name, seeds, |bytes| {
        scene_accepted(load::parse(format, bytes))
    });
}

const POINTS: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.5],
    [0.0, 1.0, -0.5],
    [0.25, 0.25, 2.0],
];

fn pcd_header(data: &str, fields: &str, sizes: &str, types: &str, counts: &str) -> String {
    format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT {counts}\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n",
        n = POINTS.len()
    )
}

/// LZF as literal runs only (control byte n-1, then n bytes): valid input for any decoder.
fn lzf_literal(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for run in data.chunks(32) {
        out.push(run.len() as u8 - 1);
        out.extend_from_slice(run);
    }
    out
}

#[test]
fn pcd() {
    let mut ascii = pcd_header("ascii", "x y z", "4 4 4", "F F F", "1 1 1");
    for p in POINTS {
        ascii += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    let mut binary =
        pcd_header("binary", "x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1").into_bytes();
    for p in POINTS {
        for v in p {
            binary.extend_from_slice(&v.to_le_bytes());
        }
        binary.extend_from_slice(&0x00ff_8040u32.to_le_bytes());
    }
    // binary_compressed stores the fields one after the other (x of every point, then y...).
    let mut columns = Vec::new();
    for axis in 0..3 {
        for p in POINTS {
            columns.extend_from_slice(&p[axis].to_le_bytes());
        }
    }
    let packed = lzf_literal(&columns);
    let mut compressed =
        pcd_header("binary_compressed", "x y z", "4 4 4", "F F F", "1 1 1").into_bytes();
    compressed.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&(columns.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&packed);
    target(
        "pcd",
        Format::Pcd,
        vec![ascii.into_bytes(), binary, compressed],
    );
}

const TETRAHEDRON: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

#[test]
fn ply() {
    let header = |format: &str| {
        format!(
            "ply\nformat {format} 1.0\ncomment a tetrahedron\nelement vertex 4\n\
             property float x\nproperty float y\nproperty float z\nelement face 4\n\
             property list uchar int vertex_indices\nend_header\n"
        )
    };
    let mut ascii = header("ascii");
    for p in POINTS {
        ascii += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in TETRAHEDRON {
        ascii += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    let mut binary = header("binary_little_endian").into_bytes();
    for p in POINTS {
        for v in p {
            binary.extend_from_slice(&v.to_le_bytes());
        }
    }
    for t in TETRAHEDRON {
        binary.push(3);
        for i in t {
            binary.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    let cloud = "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n\
                 property double z\nend_header\n0 0 0\n1 2 3\n";
    target(
        "ply",
        Format::Ply,
        vec![ascii.into_bytes(), binary, cloud.as_bytes().to_vec()],
    );
}

#[test]
fn obj() {
    let mut text = String::from("# a tetrahedron\no tet\n");
    for p in POINTS {
        text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    text += "vn 0 0 1\nvt 0 0\n";
    for t in TETRAHEDRON {
        text += &format!("f {}/1/1 {}/1/1 {}/1/1\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    text += "f -1 -2 -3 -4\n";
    target("obj", Format::Obj, vec![text.into_bytes()]);
}

#[test]
fn stl() {
    let mut ascii = String::from("solid tet\n");
    for t in TETRAHEDRON {
        ascii += "facet normal 0 0 0\nouter loop\n";
        for i in t {
            let p = POINTS[i as usize];
            ascii += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        ascii += "endloop\nendfacet\n";
    }
    ascii += "endsolid tet\n";
    let mut binary = vec![0u8; 80];
    binary.extend_from_slice(&(TETRAHEDRON.len() as u32).to_le_bytes());
    for t in TETRAHEDRON {
        binary.extend_from_slice(&[0u8; 12]);
        for i in t {
            for v in POINTS[i as usize] {
                binary.extend_from_slice(&v.to_le_bytes());
            }
        }
        binary.extend_from_slice(&[0u8; 2]);
    }
    target("stl", Format::Stl, vec![ascii.into_bytes(), binary]);
}

#[test]
fn fc_planner_trajectory() {
    let text: String = (0..6)
        .map(|k| {
            let t = k as f64 * 0.1;
            format!(
                "TIMESTAMP: {t:.1}, X: {:.3}, Y: {:.3}, Z: 1.5, PITCH: 0.1, YAW: {:.3}\n",
                t.cos(),
                t.sin(),
                t
            )
        })
        .collect();
    fuzz("fc-planner", vec![text.into_bytes()], |bytes| {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return Ok(false);
        };
        match react_coverage::fc_planner::parse(text) {
            Err(e) => one_line(&e.to_string()),
            Ok(samples) => {
                let finite = samples.iter().all(|s| {
                    s.position
                        .iter()
                        .chain([&s.time, &s.pitch, &s.yaw])
                        .all(|v| v.is_finite())
                });
                if finite {
                    Ok(true)
                } else {
                    Err("a non-finite sample".into())
                }
            }
        }
    });
}

#[test]
fn plan_csv() {
    let with_header =
        "x,y,z,yaw,pitch\n0,0,1.5,0,0.1\n1,0,1.5,1.57,0\n# a comment\n2,1,1.5,3.14,0\n";
    let bare = "0.5,-1,2,0\n1.5,-1,2,0.5\n";
    fuzz("plan-csv", vec![with_header.into(), bare.into()], |bytes| {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return Ok(false);
        };
        match react_coverage::plan::parse_csv(text) {
            Err(e) => one_line(&e.to_string()),
            Ok(plan) => {
                let finite = plan.iter().all(|w| {
                    w.position
                        .iter()
                        .chain([&w.yaw, &w.pitch])
                        .all(|v| v.is_finite())
                });
                if finite {
                    Ok(true)
                } else {
                    Err("a non-finite waypoint".into())
                }
            }
        }
    });
}
