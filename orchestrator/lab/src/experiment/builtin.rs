//! The built-in experiments, and the graph each of their runs flies.

use std::fmt::Write;
use std::path::Path;

use crate::Error;

/// One experiment: a scene, a coverage plan, limits; flown once per planner.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub name: String,
    /// The scene as `react-mapping --scene` takes it: a built-in name or a file.
    pub scene: String,
    /// Scale of a scene file's (and a trajectory file's) coordinates.
    pub scale: f64,
    pub voxel: f64,
    /// Free space around the scene in the planning map (m): the home point must lie in it.
    pub margin: f64,
    /// The deployment point; `None` takes the plan's first waypoint (FC-Planner's
    /// trajectory starts where the vehicle is deployed).
    pub home: Option<[f64; 3]>,
    /// The coverage source's flags (`react coverage plan`'s), without `--home`.
    pub plan: Vec<String>,
    pub l_max: f64,
    /// The physical tether length: a tether that reaches it holds the vehicle back.
    pub l_phys: Option<f64>,
    /// The sim's tether is the physical cable (`react-sim --cable`), L_phys long, instead of
    /// the taut model with a spring at L_phys.
    pub cable: Option<CableSetup>,
    pub seed: u64,
    /// More flags for both planners' `react-replanner` (`--replanner-arg`); the baseline
    /// ignores REACT's.
    pub replanner_args: Vec<String>,
    /// What the paper reports for this experiment, for the report.
    pub paper: &'static str,
}

pub const NAMES: [&str; 2] = ["pipe-sim", "basin"];

/// How the sim's physical cable is deployed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableSetup {
    /// Paid out and reeled in by a winch holding a small tension, up to L_phys (a tether
    /// management system), instead of all of L_phys from the start.
    pub winch: bool,
    /// Static friction at contacts (kinetic is 0.8 of it).
    pub friction: f64,
    /// Where the cable is attached on the vehicle, from its centre in the body frame (m;
    /// forward, right, down): off the centre its pull turns the vehicle too.
    pub attach: [f64; 3],
}

/// What a winch pays out at most when no L_phys is given: a BlueROV2 tether management
/// system's reel, long enough never to hold the vehicle back on these scenes.
pub const WINCH_LENGTH: f64 = 60.0;

/// The paper's simulation study: a pipe structure covered by a coverage plan, L_max = 10 m,
/// no physical tether. By default on the built-in `pipe-network` with the `viewpoints`
/// planner, so it needs no files.
fn pipe_sim() -> Experiment {
    Experiment {
        name: "pipe-sim".into(),
        scene: "pipe-network".into(),
        scale: 1.0,
        voxel: 0.05,
        margin: 1.0,
        // Deployed in the middle of the structure, in free space 0.78 m from the nearest
        // pipe, as in the paper: FC-Planner's trajectory starts near the middle of its pipe
        // (no viewpoint more than 6.3 m away). From a corner such as (-4.5, 0, 0.5) three
        // viewpoints lie over 10 m away in a straight line, beyond any tether within L_max.
        home: Some([0.0, 0.5, 3.5]),
        plan: args(&["--source", "viewpoints", "--scene", "scene:pipe-network"]),
        l_max: 10.0,
        l_phys: None,
        cable: None,
        seed: 7,
        replanner_args: Vec::new(),
        paper: "the paper, FC-Planner's pipe at 1/10 scale with FC-Planner's trajectory, \
                L_max = 10 m: REACT inspection 546 s, recovery 134 s, total 680 s, coverage \
                99.91 %, max tether 10.52 m, 10.36 s over L_max; the conventional CPP 429 s, \
                426 s, 855 s, 99.82 %, 31.16 m, 327.37 s",
    }
}

/// The paper's real-world test: the basin's pipe (0.7 m x 2.5 m) inspected along a helix
/// with an 8 m soft limit, and a physical tether that stops a tangled vehicle.
fn basin() -> Experiment {
    Experiment {
        name: "basin".into(),
        scene: "pipe".into(),
        scale: 1.0,
        voxel: 0.05,
        margin: 1.0,
        home: Some([0.0, -2.5, 1.5]),
        plan: args(&[
            "--source",
            "helix",
            "--axis-start",
            "-1.0,0,1.5",
            "--axis-end",
            "1.0,0,1.5",
            "--radius",
            "1.0",
            "--turns",
            "3",
            "--points-per-turn",
            "8",
        ]),
        l_max: 8.0,
        l_phys: Some(9.5),
        cable: None,
        seed: 7,
        replanner_args: Vec::new(),
        paper: "the paper's basin test (a pipe 0.7 m x 2.5 m, a helix, an 8 m soft limit): \
                the baseline got tangled at t = 124 s and stopped at 80.9 % coverage; REACT \
                finished with 95.6 %; its slowest replanning took 0.4822 s",
    }
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// The built-in experiment `name`.
pub fn named(name: &str) -> Result<Experiment, Error> {
    match name {
        "pipe-sim" => Ok(pipe_sim()),
        "basin" => Ok(basin()),
        other => Err(Error::UnknownExperiment {
            name: other.to_string(),
            known: &NAMES,
        }),
    }
}

/// A planner the experiment flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Planner {
    React,
    Baseline,
}

impl Planner {
    pub const BOTH: [Planner; 2] = [Planner::React, Planner::Baseline];

    pub fn name(self) -> &'static str {
        match self {
            Planner::React => "react",
            Planner::Baseline => "baseline",
        }
    }
}

/// The builds an experiment made once for both runs, as saved files; a node whose file is
/// `None` builds its own from the scene.
#[derive(Debug, Clone, Copy, Default)]
pub struct Saved<'a> {
    pub mapping_map: Option<&'a Path>,
    pub sim_map: Option<&'a Path>,
    pub surface: Option<&'a Path>,
}

/// The graph of one run: the experiment's scene (or its `saved` builds) and saved plan,
/// `planner` in the loop, lockstep with the experiment's seed. The two planners' graphs
/// differ in `--mode` alone.
pub fn graph(
    experiment: &Experiment,
    planner: Planner,
    plan: &Path,
    home: [f64; 3],
    saved: &Saved,
) -> String {
    let quote = |items: &[String]| {
        let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
        format!("[{}]", quoted.join(", "))
    };
    let mut mapping = scene_args(experiment, saved.mapping_map);
    mapping.extend(["--margin".into(), experiment.margin.to_string()]);
    let coverage = vec![
        format!("--home={}", point(home)),
        "--source".into(),
        "csv".into(),
        "--file".into(),
        plan.display().to_string(),
    ];
    let sim = sim_args(experiment, home, saved);
    let tether = vec![
        format!("--anchor={}", point(home)),
        "--clearance".into(),
        "0.2".into(),
    ];
    let mut replanner = vec![
        "--mode".to_string(),
        planner.name().into(),
        "--lmax".into(),
        experiment.l_max.to_string(),
    ];
    replanner.extend(experiment.replanner_args.iter().cloned());
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# Experiment {}, planner {}: written by `react experiment`.\n\n[graph]\nname = \"{}-{}\"\nclock = \"lockstep\"\nseed = {}\n# A large scene's map and coverage surface take a while to build.\nready_timeout_ms = 600000\n",
        experiment.name,
        planner.name(),
        experiment.name,
        planner.name(),
        experiment.seed
    );
    for (id, run, args) in [
        ("mapping", "react-mapping", mapping),
        ("coverage", "react-coverage", coverage),
        ("sim", "react-sim", sim),
        ("tether", "react-tether", tether),
        ("replanner", "react-replanner", replanner),
        ("control", "react-control", Vec::new()),
    ] {
        let _ = writeln!(
            text,
            "[[node]]\nid = \"{id}\"\nrun = \"{run}\"\nargs = {}\n",
            quote(&args)
        );
    }
    text
}

fn point(p: [f64; 3]) -> String {
    format!("{},{},{}", p[0], p[1], p[2])
}

/// The scene flags of a node: the experiment's scene, or the `saved` build of it.
fn scene_args(experiment: &Experiment, saved: Option<&Path>) -> Vec<String> {
    vec![
        "--scene".to_string(),
        saved.map_or(experiment.scene.clone(), |p| p.display().to_string()),
        "--voxel".into(),
        experiment.voxel.to_string(),
        "--scale".into(),
        experiment.scale.to_string(),
    ]
}

/// The sim's flags: where the vehicle starts, the scene and coverage surface, and the
/// physical tether.
fn sim_args(experiment: &Experiment, home: [f64; 3], saved: &Saved) -> Vec<String> {
    let mut sim = vec![format!("--start={}", point(home))];
    sim.extend(scene_args(experiment, saved.sim_map));
    if let Some(surface) = saved.surface {
        sim.extend(["--surface".into(), surface.display().to_string()]);
    }
    if let Some(l_phys) = experiment.l_phys {
        sim.extend(["--tether-length".into(), l_phys.to_string()]);
    }
    if let Some(cable) = experiment.cable {
        sim.extend([
            "--cable".into(),
            "--friction".into(),
            cable.friction.to_string(),
        ]);
        if cable.winch {
            sim.push("--winch".into());
        }
        if cable.attach != [0.0; 3] {
            sim.push(format!("--cable-attach={}", point(cable.attach)));
        }
    }
    sim
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_graphs_of_an_experiment_differ_in_the_planner_mode_alone() {
        for name in NAMES {
            let e = named(name).unwrap();
            let plan = Path::new("/tmp/plan.csv");
            let saved = Saved::default();
            let react = graph(&e, Planner::React, plan, [0.0, -2.5, 1.5], &saved);
            let baseline = graph(&e, Planner::Baseline, plan, [0.0, -2.5, 1.5], &saved);
            let differing: Vec<(&str, &str)> = react
                .lines()
                .zip(baseline.lines())
                .filter(|(a, b)| a != b)
                .collect();
            assert_eq!(differing.len(), 3, "{differing:?}");
            assert!(
                differing
                    .iter()
                    .any(|(a, _)| a.contains("\"--mode\", \"react\""))
            );
            assert!(react.parse::<toml::Table>().is_ok(), "{react}");
        }
    }

    #[test]
    fn the_sim_gets_the_cable_and_its_attachment_only_when_set() {
        let mut e = named("basin").unwrap();
        let home = [0.0, -2.5, 1.5];
        let saved = Saved::default();
        assert!(!sim_args(&e, home, &saved).contains(&"--cable".to_string()));
        e.cable = Some(CableSetup {
            winch: false,
            friction: 0.3,
            attach: [0.0; 3],
        });
        let centred = sim_args(&e, home, &saved);
        assert!(centred.contains(&"--cable".to_string()), "{centred:?}");
        assert!(!centred.iter().any(|a| a.starts_with("--cable-attach")));
        e.cable = Some(CableSetup {
            attach: [-0.2, 0.0, 0.05],
            ..e.cable.unwrap()
        });
        let behind = sim_args(&e, home, &saved);
        assert!(
            behind.contains(&"--cable-attach=-0.2,0,0.05".to_string()),
            "{behind:?}"
        );
    }

    #[test]
    fn an_unknown_experiment_names_the_built_in_ones() {
        let err = named("lake").unwrap_err().to_string();
        assert_eq!(err, "no experiment 'lake' (built-in: pipe-sim, basin)");
    }
}
