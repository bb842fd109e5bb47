//! `react cable`: the physical cable from the command line.

use std::path::PathBuf;
use std::time::Instant;

use nalgebra::Vector3;
use react_cable::settle::{SettleOptions, settle};
use react_cable::{Cable, CableParams, Payout, Surroundings};
use react_lab::map_args::MapArgs;
use react_sdf::sdf::SdfGrid;
use shared_types::service::{parse_vec3, require_positive};

#[derive(clap::Subcommand, Debug)]
pub enum CableCommand {
    /// Find the equilibrium of a cable with both ends held, and print it.
    Settle(SettleArgs),
}

#[derive(clap::Args, Debug)]
pub struct SettleArgs {
    /// Deployment point (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    anchor: [f64; 3],
    /// The other end (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    end: [f64; 3],
    /// Unstretched length of the cable (m).
    #[arg(long, allow_hyphen_values = true)]
    length: f64,
    /// A scene the cable rests on: `scene:NAME`, a scene file or a saved map (.sdf).
    #[arg(long)]
    map: Option<String>,
    /// Voxel size of the map (m), when it is built here.
    #[arg(long, default_value_t = 0.05)]
    voxel: f64,
    /// Free space kept around the scene (m), when the map is built here.
    #[arg(long, default_value_t = 3.0)]
    margin: f64,
    /// Scale of a scene file's coordinates.
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Depth of a flat seabed (m, NED).
    #[arg(long, allow_hyphen_values = true)]
    seabed: Option<f64>,
    /// Segments (default: one per 3.3 cm of cable).
    #[arg(long)]
    segments: Option<usize>,
    /// Net weight in water (N/m; positive sinks) [default: 0.01, about neutral].
    #[arg(long, allow_hyphen_values = true)]
    weight: Option<f64>,
    /// Axial stiffness EA (N) [default: 2e5].
    #[arg(long)]
    ea: Option<f64>,
    /// Diameter (m) [default: 0.0076].
    #[arg(long)]
    diameter: Option<f64>,
    /// Static friction at contacts (kinetic is 0.8 of it) [default: 0.3].
    #[arg(long)]
    friction: Option<f64>,
    /// Pay the cable out from a winch at the anchor holding 2 N, up to this length (m),
    /// starting from `--length`.
    #[arg(long)]
    winch: Option<f64>,
    /// Water current (m/s, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3)]
    current: Option<[f64; 3]>,
    /// Write the nodes here as `x,y,z` rows.
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

impl SettleArgs {
    /// The cable's parameters: the defaults with the options given.
    fn params(&self) -> CableParams {
        let defaults = CableParams::default();
        let diameter = self.diameter.unwrap_or(defaults.diameter);
        let params = CableParams {
            diameter,
            contact_radius: 0.5 * diameter,
            weight_per_m: self.weight.unwrap_or(defaults.weight_per_m),
            ea: self.ea.unwrap_or(defaults.ea),
            ..defaults
        };
        match self.friction {
            Some(mu) => params.with_friction(mu),
            None => params,
        }
    }
}

pub fn run(command: CableCommand) -> anyhow::Result<()> {
    let CableCommand::Settle(args) = command;
    require_positive("--length", args.length)?;
    let grid: Option<SdfGrid> = match &args.map {
        Some(map) => Some(
            MapArgs {
                map: map.clone(),
                voxel: args.voxel,
                margin: args.margin,
                scale: args.scale,
            }
            .load()?,
        ),
        None => None,
    };
    let params = args.params();
    let (anchor, end) = (Vector3::from(args.anchor), Vector3::from(args.end));
    let mut cable = match args.segments {
        Some(segments) => Cable::with_segments(anchor, end, args.length, segments, params)?,
        None => Cable::new(anchor, end, args.length, params)?,
    };
    if let Some(max_length) = args.winch {
        require_positive("--winch", max_length)?;
        cable = cable.with_payout(Payout::winch(max_length))?;
    }
    let started = Instant::now();
    let view = grid.as_ref().map(SdfGrid::view);
    let current = args.current.map_or_else(Vector3::zeros, Vector3::from);
    let surroundings = Surroundings {
        field: view.as_ref(),
        seabed: args.seabed,
        current,
    };
    let settled = settle(
        &mut cable,
        anchor,
        end,
        &surroundings,
        &SettleOptions::default(),
    )?;
    let ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(out) = &args.out {
        react_tether_model::points::write_csv(out, cable.nodes().iter().map(|p| [p.x, p.y, p.z]))?;
    }
    print_settled(&cable, settled.converged, settled.steps, ms, args.json);
    if !settled.converged {
        anyhow::bail!(
            "no equilibrium found in {} steps: the cable is still moving",
            settled.steps
        );
    }
    Ok(())
}

fn print_settled(cable: &Cable, converged: bool, steps: usize, ms: f64, json: bool) {
    let nodes: Vec<[f64; 3]> = cable.nodes().iter().map(|p| [p.x, p.y, p.z]).collect();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "converged": converged,
                "iterations": steps,
                "ms": ms,
                "nodes": nodes,
                "tension_anchor_n": cable.anchor_tension(),
                "tension_end_n": cable.end_tension(),
                "contacts": cable.contacts(),
                "stretched_length": cable.stretched_length(),
                "deployed_length": cable.deployed_length(),
            })
        );
    } else {
        println!(
            "{} after {steps} steps ({ms:.1} ms): {} nodes, {:.3} m along them, tension {:.3} N at the anchor and {:.3} N at the end, {} contacts",
            if converged { "at rest" } else { "still moving" },
            nodes.len(),
            cable.stretched_length(),
            cable.anchor_tension(),
            cable.end_tension(),
            cable.contacts()
        );
    }
}
