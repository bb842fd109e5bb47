//! Every scene format: what it holds is read back exactly, and broken files are refused with
//! the file and the problem named, never a panic.

use std::path::PathBuf;

use react_sdf::load::{Format, Input, load, parse};
use react_sdf::mesh::{Transform, TriangleMesh, closed_and_outward};
use react_sdf::scene::primitives::cuboid;

/// A scan-like cloud: rows of a regular grid, whose planes repeat enough for LZF to shrink
/// them (it refuses input it cannot).
fn points() -> Vec<[f64; 3]> {
    (0..500)
        .map(|i| {
            [
                (i % 20) as f64 * 0.125,
                ((i / 20) % 5) as f64 * -0.5,
                1.5 + (i / 100) as f64,
            ]
        })
        .collect()
}

/// The triangles as corner coordinates, in order: equal meshes however vertices are numbered.
fn corners(mesh: &TriangleMesh) -> Vec<[[f64; 3]; 3]> {
    (0..mesh.triangles.len()).map(|t| mesh.corners(t)).collect()
}

fn block() -> TriangleMesh {
    cuboid([0.0, 0.0, 0.0].into(), [1.0, 2.0, 0.5].into())
}

fn cloud(input: Input) -> Vec<[f64; 3]> {
    match input {
        Input::Cloud(c) => c.points,
        Input::Mesh(_) => panic!("expected a point cloud"),
    }
}

fn mesh(input: Input) -> TriangleMesh {
    match input {
        Input::Mesh(m) => m,
        Input::Cloud(_) => panic!("expected a mesh"),
    }
}

fn assert_same_points(got: &[[f64; 3]], want: &[[f64; 3]]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        for a in 0..3 {
            // Stored as f32.
            assert!((g[a] - w[a]).abs() < 1e-6, "{g:?} vs {w:?}");
        }
    }
}

fn pcd_header(data: &str, fields: &str, sizes: &str, types: &str, n: usize) -> String {
    format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\n\
         TYPE {types}\nCOUNT {}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\n\
         DATA {data}\n",
        vec!["1"; fields.split(' ').count()].join(" ")
    )
}

#[test]
fn pcd_ascii_binary_and_binary_compressed_hold_the_same_points() {
    let want = points();
    let f32s = |p: &[f64; 3]| p.map(|c| c as f32);
    // ASCII, with an extra intensity field between the coordinates.
    let mut ascii = pcd_header("ascii", "x y intensity z", "4 4 4 4", "F F F F", want.len());
    for p in &want {
        let [x, y, z] = f32s(p);
        ascii += &format!("{x} {y} 7 {z}\n");
    }
    // Binary: point-major records, with a padding field PCL calls `_`.
    let mut binary = pcd_header("binary", "x y z _", "4 4 4 4", "F F F U", want.len()).into_bytes();
    for p in &want {
        for c in f32s(p) {
            binary.extend_from_slice(&c.to_le_bytes());
        }
        binary.extend_from_slice(&[0; 4]);
    }
    // binary_compressed, as PCL writes it: the fields' planes one after another (padding
    // left out), LZF-compressed by the reference encoder, behind both sizes.
    let mut planes = Vec::new();
    for axis in 0..3 {
        for p in &want {
            planes.extend_from_slice(&f32s(p)[axis].to_le_bytes());
        }
    }
    let packed = lzf::compress(&planes).expect("compressible");
    let mut compressed = pcd_header(
        "binary_compressed",
        "x y z _",
        "4 4 4 4",
        "F F F U",
        want.len(),
    )
    .into_bytes();
    compressed.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&(planes.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&packed);
    for bytes in [ascii.into_bytes(), binary, compressed] {
        let got = cloud(parse(Format::Pcd, &bytes).unwrap());
        assert_same_points(&got, &want);
    }
}

#[test]
fn pcd_drops_nan_points_and_reads_double_and_integer_fields() {
    let text =
        pcd_header("ascii", "x y z", "8 2 1", "F I U", 3) + "1.5 -3 200\nnan nan nan\n0.25 7 0\n";
    let input = parse(Format::Pcd, text.as_bytes()).unwrap();
    let Input::Cloud(c) = input else { panic!() };
    assert_eq!(c.points, vec![[1.5, -3.0, 200.0], [0.25, 7.0, 0.0]]);
    assert_eq!(c.dropped, 1);
}

/// `points()` as PCL writes a `binary_compressed` cloud: the x, y and z planes one after
/// another, LZF-compressed by the reference encoder, behind both sizes.
fn compressed_pcd() -> Vec<u8> {
    let mut planes = Vec::new();
    for axis in 0..3 {
        for p in points() {
            planes.extend_from_slice(&(p[axis] as f32).to_le_bytes());
        }
    }
    let packed = lzf::compress(&planes).unwrap();
    let mut b = pcd_header("binary_compressed", "x y z", "4 4 4", "F F F", 500).into_bytes();
    b.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    b.extend_from_slice(&(planes.len() as u32).to_le_bytes());
    b.extend_from_slice(&packed);
    b
}

/// `mesh` as a binary STL, written by `stl_io` (a triangle soup: every corner repeated).
fn stl_bytes(mesh: &TriangleMesh) -> Vec<u8> {
    let triangles: Vec<stl_io::Triangle> = (0..mesh.triangles.len())
        .map(|t| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0; 3]),
            vertices: mesh
                .corners(t)
                .map(|c| stl_io::Vertex::new(c.map(|v| v as f32))),
        })
        .collect();
    let mut stl = Vec::new();
    stl_io::write_stl(&mut stl, triangles.iter()).unwrap();
    stl
}

fn ply_ascii(mesh: &TriangleMesh) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment made by a test\nelement vertex {}\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar red\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len() / 2
    );
    for v in &mesh.vertices {
        s += &format!("{} {} {} 255\n", v[0], v[1], v[2]);
    }
    // The box's faces as quads: two triangles (a, b, c) and (a, c, d) make one.
    for pair in mesh.triangles.chunks(2) {
        let [a, b, c] = pair[0];
        let d = pair[1][2];
        s += &format!("4 {a} {b} {c} {d}\n");
    }
    s
}

fn ply_binary(mesh: &TriangleMesh, big_endian: bool) -> Vec<u8> {
    let order = if big_endian { "big" } else { "little" };
    let mut bytes = format!(
        "ply\nformat binary_{order}_endian 1.0\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\n\
         property list uchar uint vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    )
    .into_bytes();
    for v in &mesh.vertices {
        for c in v {
            bytes.extend(if big_endian {
                c.to_be_bytes()
            } else {
                c.to_le_bytes()
            });
        }
    }
    for t in &mesh.triangles {
        bytes.push(3);
        for i in t {
            bytes.extend(if big_endian {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
    }
    bytes
}

#[test]
fn ply_meshes_in_every_encoding_and_ply_clouds() {
    let want = block();
    let from_ascii = mesh(parse(Format::Ply, ply_ascii(&want).as_bytes()).unwrap());
    assert_eq!(from_ascii.triangles, want.triangles);
    assert_eq!(from_ascii.vertices, want.vertices);
    for big_endian in [false, true] {
        let got = mesh(parse(Format::Ply, &ply_binary(&want, big_endian)).unwrap());
        assert_eq!(got, want);
    }
    let cloud_ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                     property float z\nend_header\n1 2 3\n4 5 6\n";
    assert_eq!(
        cloud(parse(Format::Ply, cloud_ply.as_bytes()).unwrap()),
        vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    );
}

#[test]
fn obj_and_stl_meshes_come_back_closed() {
    let want = block();
    let mut obj = String::from("# a box\no block\n");
    for v in &want.vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &want.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let got = mesh(parse(Format::Obj, obj.as_bytes()).unwrap());
    assert_eq!(corners(&got), corners(&want));

    let stl = stl_bytes(&want);
    let got = mesh(parse(Format::Stl, &stl).unwrap());
    assert_eq!(got.triangles.len(), 12);
    let volume = closed_and_outward(&got).unwrap();
    assert!((volume - 1.0).abs() < 1e-9, "{volume}");
}

fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("react-loaders-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Broken files of every format: each error is one line naming the file and the problem.
#[test]
fn malformed_truncated_and_empty_files_are_refused_by_name() {
    let want = block();
    let good_pcd = compressed_pcd();
    let good_ply = ply_binary(&want, false);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.pcd", vec![], "empty"),
        ("empty.ply", vec![], "empty"),
        ("empty.obj", vec![], "no points or triangles"),
        ("empty.stl", vec![], ""),
        (
            "cut.pcd",
            good_pcd[..good_pcd.len() - 100].to_vec(),
            "compressed bytes",
        ),
        (
            "cut-header.pcd",
            {
                let data = good_pcd.windows(4).position(|w| w == b"DATA").unwrap();
                good_pcd[..data].to_vec()
            },
            "no DATA",
        ),
        (
            "cut-word.pcd",
            good_pcd[..60].to_vec(),
            "line 3: unknown header entry",
        ),
        (
            "bad-number.pcd",
            (pcd_header("ascii", "x y z", "4 4 4", "F F F", 2) + "1 2 3\n1 two 3\n").into_bytes(),
            "line 13: 'two'",
        ),
        (
            "short.pcd",
            (pcd_header("ascii", "x y z", "4 4 4", "F F F", 3) + "1 2 3\n").into_bytes(),
            "promises 3",
        ),
        (
            "no-z.pcd",
            (pcd_header("ascii", "x y", "4 4", "F F", 1) + "1 2\n").into_bytes(),
            "no 'z'",
        ),
        (
            "cut.ply",
            good_ply[..good_ply.len() - 7].to_vec(),
            "ends before",
        ),
        ("not.ply", b"plx\nformat ascii 1.0\n".to_vec(), "line 1"),
        (
            "bad-index.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
              property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
              end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"
                .to_vec(),
            "names vertex [0, 1, 9]",
        ),
        (
            "bad.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 x 2\n".to_vec(),
            "line 5",
        ),
        (
            "cut.stl",
            {
                let mut s = vec![0u8; 80];
                s.extend_from_slice(&10u32.to_le_bytes());
                s.extend_from_slice(&[0; 120]);
                s
            },
            "",
        ),
        ("scene.xyz", b"1 2 3\n".to_vec(), "unknown scene format"),
    ];
    for (name, bytes, expect) in cases {
        let path = temp_file(name, &bytes);
        let e = load(&path, &Transform::IDENTITY)
            .expect_err(name)
            .to_string();
        assert!(e.starts_with(&path.display().to_string()), "{name}: {e}");
        assert!(e.contains(expect), "{name}: {e}");
        assert!(!e.contains('\n'), "{name}: {e}");
    }
    let missing = load(
        &PathBuf::from("/nonexistent/scan.pcd"),
        &Transform::IDENTITY,
    )
    .unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/scan.pcd"),
        "{missing}"
    );
}

#[test]
fn the_transform_scales_then_offsets() {
    let path = temp_file(
        "one.pcd",
        (pcd_header("ascii", "x y z", "4 4 4", "F F F", 1) + "10 20 30\n").as_bytes(),
    );
    let t = Transform {
        scale: 0.1,
        offset: [1.0, -1.0, 0.5],
    };
    let got = cloud(load(&path, &t).unwrap());
    assert_same_points(&got, &[[2.0, 1.0, 3.5]]);
}

/// Random damage to valid files of every format — cuts, flipped bytes, inserted bytes —
/// gives an error or a result, never a panic. (The bounded-time fuzzing of `tests/tests/fuzz.rs`
/// goes further; this runs in every test pass.)
#[test]
fn damaged_files_never_panic_a_parser() {
    let want = block();
    let pcd = compressed_pcd();
    let ascii_pcd =
        (pcd_header("ascii", "x y z", "4 4 4", "F F F", 2) + "1 2 3\n4 5 6\n").into_bytes();
    let mut obj = String::new();
    for v in &want.vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &want.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let stl = stl_bytes(&want);
    let samples: Vec<(Format, Vec<u8>)> = vec![
        (Format::Pcd, pcd),
        (Format::Pcd, ascii_pcd),
        (Format::Ply, ply_binary(&want, false)),
        (Format::Ply, ply_ascii(&want).into_bytes()),
        (Format::Obj, obj.into_bytes()),
        (Format::Stl, stl),
    ];
    let mut rng = shared_types::rng::SplitMix64::new(99);
    for (format, good) in &samples {
        for round in 0..1500 {
            let mut bytes = good.clone();
            match round % 3 {
                0 => bytes.truncate(rng.below(bytes.len())),
                1 => {
                    for _ in 0..1 + rng.below(8) {
                        let i = rng.below(bytes.len());
                        bytes[i] = rng.next_u64() as u8;
                    }
                }
                _ => {
                    let i = rng.below(bytes.len());
                    let junk: Vec<u8> = (0..1 + rng.below(16))
                        .map(|_| rng.next_u64() as u8)
                        .collect();
                    bytes.splice(i..i, junk);
                }
            }
            let _ = parse(*format, &bytes);
        }
    }
}

/// Headers that promise more than the file holds are refused at once, not believed: no
/// hang, no giant allocation.
#[test]
fn lying_headers_are_refused_without_hanging_or_allocating() {
    // An element with no properties and an absurd count holds no data.
    let empty_element = b"ply\nformat ascii 1.0\nelement junk 18446744073709551615\n\
        element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    let cloud = parse(Format::Ply, empty_element).unwrap();
    assert!(matches!(cloud, Input::Cloud(c) if c.points.len() == 1));
    // A vertex count far beyond the data.
    let too_many = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
        property float x\nproperty float y\nproperty float z\nend_header\n\x00\x00\x00\x00";
    let e = parse(Format::Ply, too_many).unwrap_err();
    assert!(e.message.contains("more than the file holds"), "{e}");
    // binary_compressed promising 4 GB from a handful of bytes.
    let mut pcd =
        pcd_header("binary_compressed", "x y z", "4 4 4", "F F F", 357_913_941).into_bytes();
    pcd.extend_from_slice(&4u32.to_le_bytes());
    pcd.extend_from_slice(&(357_913_941u32 * 12).to_le_bytes());
    pcd.extend_from_slice(&[0, 1, 2, 3]);
    assert!(parse(Format::Pcd, &pcd).is_err());
}
