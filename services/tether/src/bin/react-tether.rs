//! `react-tether`: the taut-tether model as a service. Reads the map in place from `map/sdf`
//! and, for every `rov/state`, publishes the tether on `tether/path` with the state's
//! sequence as `cause_seq`.
//!
//! Supervised, it saves the tether to the run's checkpoint before each path goes out; a
//! restarted tether service goes on from the wraps its predecessor had found rather than
//! from a fresh tether at the anchor, which would have forgotten every one of them.

use std::process::ExitCode;

use clap::Parser;
use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::{TautTether, TetherParams};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Checkpoint;
use shared_types::service::{Rejections, parse_vec3, require_positive, run_main};
use shared_types::topics::{ROV_STATE, TETHER_PATH};
use shared_types::{Bus, Flow, Stamp, Valid};

#[derive(Parser, Debug)]
#[command(version, about = "Publishes the taut-tether estimate on tether/path")]
struct Args {
    /// Deployment point of the tether (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,-2.5,1.5")]
    anchor: [f64; 3],
    /// Node spacing δ of the published polyline (m).
    #[arg(long, default_value_t = 0.05)]
    delta: f64,
    /// Distance the tether keeps from surfaces (m).
    #[arg(long, default_value_t = 0.2)]
    clearance: f64,
    /// Start from this tether instead of a fresh one at the anchor: `x,y,z` rows from the
    /// anchor to the vehicle, e.g. written by `react tether simulate --out`.
    #[arg(long)]
    resume: Option<std::path::PathBuf>,
}

/// What the checkpoint holds.
#[derive(Serialize, Deserialize)]
struct Saved {
    seq: u64,
    /// Anchor first, vehicle last.
    vertices: Vec<Vector3<f64>>,
    /// The slip log, so that a restart neither forgets nor repeats a slip.
    #[serde(default)]
    slips: u32,
    #[serde(default)]
    last_slip: Option<Vector3<f64>>,
}

/// The tether the checkpoint holds, if a tether service of this run saved one.
fn resume(
    checkpoint: &Checkpoint,
    anchor: Vector3<f64>,
    params: TetherParams,
) -> Result<Option<(TautTether, u64)>, String> {
    let Some(saved) = checkpoint.load::<Saved>()? else {
        return Ok(None);
    };
    let fail = |what: &str| format!("{}: {what}", checkpoint.path().display());
    if !saved
        .vertices
        .iter()
        .all(|v| v.iter().all(|c| c.is_finite()))
    {
        return Err(fail("a vertex is not finite"));
    }
    if saved.vertices.first() != Some(&anchor) {
        return Err(fail("the saved tether does not start at --anchor"));
    }
    let tether = TautTether::from_vertices(saved.vertices, params)
        .ok_or_else(|| fail("a tether needs at least two vertices"))?
        .with_slips(saved.slips, saved.last_slip);
    tracing::info!(
        seq = saved.seq,
        bends = tether.vertices().len() - 2,
        "resumed from the last tether service's state"
    );
    Ok(Some((tether, saved.seq)))
}

fn main() -> ExitCode {
    run_main("react-tether", || {
        let args = Args::parse();
        require_positive("--delta", args.delta)?;
        require_positive("--clearance", args.clearance)?;
        let params = TetherParams {
            clearance: args.clearance,
            delta: args.delta,
        };
        // Everything given on the command line is checked before the bus is touched.
        let mut tether = match &args.resume {
            Some(file) => {
                let nodes = react_tether_model::points::read_csv(file)?;
                if (nodes[0] - Vector3::from(args.anchor)).norm() > 1e-3 {
                    return Err(format!(
                        "{}: the tether starts at {:?}, not at the anchor {:?}",
                        file.display(),
                        nodes[0],
                        args.anchor
                    )
                    .into());
                }
                TautTether::from_vertices(nodes, params).ok_or_else(|| {
                    format!("{}: a tether needs at least two points", file.display())
                })?
            }
            None => TautTether::new(Vector3::from(args.anchor), params),
        };
        let bus = Bus::from_env("tether")?;
        let checkpoint = Checkpoint::if_supervised(bus.namespace(), bus.node_id());
        let mut seq = 0;
        if let Some(checkpoint) = &checkpoint
            && let Some((saved, saved_seq)) = resume(checkpoint, tether.anchor(), params)?
        {
            tether = saved;
            seq = saved_seq;
        }
        let maps = bus.map_subscriber()?;
        let states = bus.subscriber(&ROV_STATE)?;
        let paths = bus.publisher(&TETHER_PATH)?;
        // The map stays borrowed in shared memory; the model queries it where it lies.
        let mut map = None;
        let mut rejected = Rejections::on(ROV_STATE.name);
        bus.event_loop().wake_on(&maps).wake_on(&states).run(|_| {
            if let Some(view) = maps.receive()? {
                SdfRef::new(view.header(), view.values())?;
                if map.is_none() {
                    tracing::info!(dims = ?view.header().dims, "received the map");
                    bus.set_ready()?;
                }
                map = Some(view);
            }
            let Some(view) = map.as_ref() else {
                return Ok(Flow::Continue);
            };
            let field = SdfRef::new(view.header(), view.values())?;
            while let Some(state) = states.receive()? {
                if let Some(why) = state.problem() {
                    rejected.reject(state.stamp.seq, &why);
                    continue;
                }
                let position = Vector3::from(state.position);
                tether.update(&field, position);
                seq += 1;
                if let Some(checkpoint) = &checkpoint {
                    checkpoint.save(&Saved {
                        seq,
                        vertices: tether.vertices().to_vec(),
                        slips: tether.slips(),
                        last_slip: tether.last_slip(),
                    })?;
                }
                paths.send_with(|path| {
                    path.stamp = Stamp::new(seq, state.stamp.mission_time_ns, state.stamp.seq);
                    tether.fill(path);
                    path.bend_offset = tether.bend_offset(&field);
                })?;
            }
            Ok(Flow::Continue)
        })?;
        Ok(())
    })
}
