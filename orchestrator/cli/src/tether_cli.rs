//! `react tether`: the taut-tether model from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::{TautTether, TetherParams};

use react_lab::map_args::MapArgs;
use react_lab::stats::Percentiles;

#[derive(clap::Subcommand, Debug)]
pub enum TetherCommand {
    /// Feed a vehicle path to the model and report the final tether.
    Simulate {
        #[command(flatten)]
        map: MapArgs,
        /// Deployment point (m, NED).
        #[arg(long, allow_hyphen_values = true, value_parser = shared_types::service::parse_vec3)]
        anchor: [f64; 3],
        /// Vehicle positions, one `x,y,z` row each, in order (a header row is allowed).
        #[arg(long)]
        path: PathBuf,
        /// Node spacing δ (m).
        #[arg(long, default_value_t = 0.05)]
        delta: f64,
        /// Clearance from surfaces (m).
        #[arg(long, default_value_t = 0.2)]
        clearance: f64,
        /// Then settle the final tether: at most this many passes over all its bends.
        #[arg(long, default_value_t = 0)]
        settle: usize,
        /// Write the final tether's nodes here as `x,y,z` rows.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the tether after every update here:
        /// `update,length,contacts,slips,slipping,bend_offset,us` rows (`bend_offset`: the
        /// largest distance of a bend from the clearance surface, m; `us`: the update's time
        /// in µs).
        #[arg(long)]
        trace: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(command: TetherCommand) -> anyhow::Result<()> {
    let TetherCommand::Simulate {
        map,
        anchor,
        path,
        delta,
        clearance,
        settle,
        out,
        trace,
        json,
    } = command;
    shared_types::service::require_positive("--delta", delta)?;
    shared_types::service::require_positive("--clearance", clearance)?;
    let grid = map.load()?;
    let field = grid.view();
    let positions = react_tether_model::points::read_csv(&path)?;
    let mut tether = TautTether::new(Vector3::from(anchor), TetherParams { clearance, delta });
    let times_us = feed(&mut tether, &field, &positions, trace.as_deref())?;
    if settle > 0 {
        tether.settle(&field, settle);
    }
    let mut message = shared_types::TetherPath::zeroed();
    tether.fill(&mut message);
    let nodes = &message.nodes[..message.node_count as usize];
    if let Some(out) = &out {
        react_tether_model::points::write_csv(out, nodes.iter().map(|n| n.map(f64::from)))?;
    }
    print_tether(&tether, &field, nodes.len(), times_us, json);
    Ok(())
}

/// Updates `tether` with each of `positions` in turn, timing every update (µs), and writes
/// the tether after every update to `trace` if given.
fn feed(
    tether: &mut TautTether,
    field: &SdfRef<'_>,
    positions: &[Vector3<f64>],
    trace: Option<&Path>,
) -> anyhow::Result<Vec<f64>> {
    let mut times_us = Vec::with_capacity(positions.len());
    let mut rows = String::from("update,length,contacts,slips,slipping,bend_offset,us\n");
    for (i, p) in positions.iter().enumerate() {
        let started = Instant::now();
        tether.update(field, *p);
        times_us.push(started.elapsed().as_secs_f64() * 1e6);
        if trace.is_some() {
            let contacts = tether.contacts().len();
            rows.push_str(&format!(
                "{},{},{contacts},{},{},{:.4},{:.1}\n",
                i + 1,
                tether.length(),
                tether.slips(),
                u8::from(tether.slipping()),
                tether.bend_offset(field),
                times_us[i]
            ));
        }
    }
    if let Some(trace) = trace {
        std::fs::write(trace, rows).map_err(|e| anyhow::anyhow!("{}: {e}", trace.display()))?;
    }
    Ok(times_us)
}

/// Prints the final tether of `node_count` nodes and the updates' times (one a position),
/// as JSON or text.
fn print_tether(
    tether: &TautTether,
    field: &SdfRef<'_>,
    node_count: usize,
    mut times_us: Vec<f64>,
    json: bool,
) {
    let updates = times_us.len();
    let total_ms = times_us.iter().sum::<f64>() / 1e3;
    let update = Percentiles::of(&mut times_us);
    let contacts: Vec<[f64; 3]> = tether.contacts().iter().map(|c| [c.x, c.y, c.z]).collect();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "length": tether.length(),
                "node_count": node_count,
                "contacts": contacts,
                "winding": tether.winding(),
                "slips": tether.slips(),
                "last_slip": tether.last_slip().map(|p| [p.x, p.y, p.z]),
                "bend_offset_m": tether.bend_offset(field),
                "updates": updates,
                "update_us": update,
                "updates_ms": total_ms,
            })
        );
    } else {
        println!(
            "tether length {:.3} m, {} nodes, {} contacts, winding {:.2} rad, {} slips, \
             bends at most {:.3} m off the clearance surface",
            tether.length(),
            node_count,
            contacts.len(),
            tether.winding(),
            tether.slips(),
            tether.bend_offset(field)
        );
        println!(
            "{} updates: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            updates, update.p50, update.p99, update.max
        );
    }
}
