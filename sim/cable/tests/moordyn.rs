//! The cable against MoorDyn 2.7 (the lumped-mass mooring model, Python package `moordyn`),
//! an implementation that shares nothing with it: the same cable hung between two fixed
//! points, level and slanted, must come to rest on the same nodes with the same end
//! tensions. (On the seabed MoorDyn's relaxation stops short of the closed form, which
//! `closed_form.rs` checks instead.)

use std::process::Command;

use nalgebra::Vector3;
use react_cable::settle::{SettleOptions, settle};
use react_cable::{Cable, CableParams, Surroundings};

const DIAMETER: f64 = 0.0076;
/// Mass per metre in air (kg/m): 1 N/m in water, as MoorDyn works it out.
const MASS: f64 = 0.148;
const SEGMENTS: usize = 100;

struct Case {
    name: &'static str,
    /// The ends, NED (m).
    anchor: [f64; 3],
    end: [f64; 3],
    length: f64,
}

/// Far below both cases: MoorDyn needs a water depth.
const DEPTH: f64 = 50.0;

/// MoorDyn's rest state of `case`: every node (NED) and the tension at each end (N).
fn moordyn(case: &Case, dir: &std::path::Path) -> (Vec<Vector3<f64>>, f64, f64) {
    let input = dir.join(format!("{}.txt", case.name.replace(' ', "-")));
    let [ax, ay, az] = case.anchor;
    let [bx, by, bz] = case.end;
    // MoorDyn's z is up.
    std::fs::write(
        &input,
        format!(
            "--------------------- MoorDyn Input File ------------------------------------
react-cable reference
----------------------- LINE TYPES ------------------------------------------
TypeName   Diam    Mass/m     EA         BA/-zeta    EI         Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)        (N-s/-)     (N-m^2)    (-)    (-)    (-)     (-)
tether     {DIAMETER}  {MASS}      2.0e5      -0.8        0          1.2    1.0    0.008   0.0
---------------------- POINT PROPERTIES --------------------------------
ID    Type      X       Y       Z       Mass   Volume  CdA    Ca
(#)   (-)       (m)     (m)     (m)     (kg)   (m^3)   (m^2)  (-)
1     Fixed     {ax}     {ay}     {}    0      0       0      0
2     Fixed     {bx}     {by}     {}    0      0       0      0
---------------------- LINES --------------------------------------
ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)  (name)     (#)      (#)      (m)       (-)      (-)
1    tether     1        2        {}      {SEGMENTS}      -
---------------------- OPTIONS -----------------------------------------
0.0001   dtM       - time step (s)
9.81     g         - gravity (m/s^2)
{}     WtrDpth   - water depth (m)
1025.0   rho       - water density (kg/m^3)
120.0    TmaxIC    - max time for ic gen (s)
0.0001   threshIC  - threshold for IC convergence (-)
--------------------------- OUTPUTS --------------------------------------------
END
------------------------- need this line --------------------------------------
",
            -az, -bz, case.length, DEPTH
        ),
    )
    .unwrap();
    let script = format!(
        "import json, moordyn
s = moordyn.Create({:?})
moordyn.Init(s, [], [])
l = moordyn.GetLine(s, 1)
n = moordyn.GetLineNumberNodes(l)
nodes = [moordyn.GetLineNodePos(l, i) for i in range(n)]
ends = [sum(t * t for t in moordyn.GetLineNodeTen(l, i)) ** 0.5 for i in (0, n - 1)]
moordyn.Close(s)
print(json.dumps({{'nodes': nodes, 'ends': ends}}))",
        input.display().to_string()
    );
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .current_dir(dir)
        .output()
        .expect("python3 (with the moordyn package, which .ci/run installs)");
    assert!(
        out.status.success(),
        "MoorDyn failed (pip install moordyn==2.7.2): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().expect("MoorDyn printed nothing");
    let json: serde_json::Value = serde_json::from_str(last).unwrap();
    let nodes = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let c: Vec<f64> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            Vector3::new(c[0], c[1], -c[2])
        })
        .collect();
    let ends = json["ends"].as_array().unwrap();
    (nodes, ends[0].as_f64().unwrap(), ends[1].as_f64().unwrap())
}

#[test]
fn the_cable_rests_where_moordyn_does() {
    let dir = std::env::temp_dir().join(format!("react-cable-moordyn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        Case {
            name: "level",
            anchor: [0.0, 0.0, 2.0],
            end: [8.0, 0.0, 2.0],
            length: 10.0,
        },
        Case {
            name: "slanted",
            anchor: [0.0, 0.0, 1.0],
            end: [6.0, 2.0, 4.0],
            length: 9.0,
        },
    ];
    for case in &cases {
        let (reference, anchor_n, end_n) = moordyn(case, &dir);
        // The same cable: MoorDyn's weight in water from its mass and displaced volume.
        let displaced = 1025.0 * std::f64::consts::PI * DIAMETER * DIAMETER / 4.0;
        let params = CableParams {
            diameter: DIAMETER,
            contact_radius: 0.0005,
            mass_per_m: MASS,
            weight_per_m: (MASS - displaced) * 9.81,
            ..CableParams::default().frictionless()
        };
        let (anchor, end) = (Vector3::from(case.anchor), Vector3::from(case.end));
        let mut cable =
            Cable::with_segments(anchor, end, case.length, 3 * SEGMENTS, params).unwrap();
        let surroundings = Surroundings::open_water();
        let settled = settle(
            &mut cable,
            anchor,
            end,
            &surroundings,
            &SettleOptions::default(),
        )
        .unwrap();
        assert!(settled.converged, "{}: {settled:?}", case.name);
        let worst = reference
            .iter()
            .enumerate()
            .map(|(i, p)| (cable.nodes()[3 * i] - p).norm())
            .fold(0.0, f64::max);
        println!(
            "{}: nodes within {worst:.4} m of MoorDyn's; tensions {:.3}/{:.3} N against {anchor_n:.3}/{end_n:.3} N",
            case.name,
            cable.anchor_tension(),
            cable.end_tension()
        );
        assert!(
            worst < 0.01,
            "{}: a node {worst} m from MoorDyn's",
            case.name
        );
        for (ours, theirs) in [
            (cable.anchor_tension(), anchor_n),
            (cable.end_tension(), end_n),
        ] {
            assert!(
                (ours - theirs).abs() < 0.02 * theirs,
                "{}: an end tension of {ours} N, MoorDyn's {theirs} N",
                case.name
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
