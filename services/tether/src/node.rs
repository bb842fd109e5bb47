//! One taut-tether update per vehicle state, and the tether message it answers with.
//!
//! Supervised, the node's tether is saved before each path goes out; a restarted tether
//! service goes on from the wraps its predecessor had found rather than from a fresh tether
//! at the anchor, which would have forgotten every one of them.

use std::path::PathBuf;

use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;
use react_tether_model::taut::{TautTether, TetherParams};
use serde::{Deserialize, Serialize};
use shared_types::checkpoint::Durable;
use shared_types::service::{parse_vec3, require_positive};
use shared_types::{RovState, Stamp, TetherPath};

use crate::Error;

#[derive(clap::Parser, Debug)]
#[command(version, about = "Publishes the taut-tether estimate on tether/path")]
pub struct Args {
    /// Deployment point of the tether (m, NED).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, default_value = "0,-2.5,1.5")]
    pub anchor: [f64; 3],
    /// Node spacing δ of the published polyline (m).
    #[arg(long, default_value_t = 0.05)]
    pub delta: f64,
    /// Distance the tether keeps from surfaces (m).
    #[arg(long, default_value_t = 0.2)]
    pub clearance: f64,
    /// Start from this tether instead of a fresh one at the anchor: `x,y,z` rows from the
    /// anchor to the vehicle, e.g. written by `react tether simulate --out`.
    #[arg(long)]
    pub resume: Option<PathBuf>,
}

/// The tether estimate, the sequence of the last path it answered with, and the state it
/// answered.
pub struct TetherNode {
    tether: TautTether,
    seq: u64,
    /// `stamp.seq` of the last state the tether was moved to (0 before the first).
    answered: u64,
}

/// What the checkpoint holds.
#[derive(Serialize, Deserialize)]
pub struct Saved {
    seq: u64,
    /// Anchor first, vehicle last.
    vertices: Vec<Vector3<f64>>,
    /// The slip log, so that a restart neither forgets nor repeats a slip.
    #[serde(default)]
    slips: u32,
    #[serde(default)]
    last_slip: Option<Vector3<f64>>,
    #[serde(default)]
    answered: u64,
}

impl TetherNode {
    /// The node the arguments describe, checked before the bus is touched: a fresh tether at
    /// the anchor, or the one `--resume` names.
    pub fn from_args(args: &Args) -> Result<TetherNode, Error> {
        require_positive("--delta", args.delta)?;
        require_positive("--clearance", args.clearance)?;
        let params = TetherParams {
            clearance: args.clearance,
            delta: args.delta,
        };
        let anchor = Vector3::from(args.anchor);
        let tether = match &args.resume {
            Some(file) => {
                let nodes = react_tether_model::points::read_csv(file)?;
                if (nodes[0] - anchor).norm() > 1e-3 {
                    return Err(Error::ResumeOffAnchor {
                        path: file.clone(),
                        start: nodes[0],
                        anchor: args.anchor,
                    });
                }
                TautTether::from_vertices(nodes, params)
                    .ok_or_else(|| Error::ResumeTooShort { path: file.clone() })?
            }
            None => TautTether::new(anchor, params),
        };
        Ok(TetherNode {
            tether,
            seq: 0,
            answered: 0,
        })
    }

    /// Moves the tether's vehicle end to `state`'s position, unless it was moved there for
    /// this very state already: a sim sends a state again when its answer is late or when it
    /// restarts, and the model's tightening goes on with every update, so a second update
    /// would change the tether and, through the planner, the mission.
    pub fn update(&mut self, field: &SdfRef, state: &RovState) {
        if state.stamp.seq == 0 || state.stamp.seq != self.answered {
            self.tether.update(field, Vector3::from(state.position));
            self.answered = state.stamp.seq;
        }
        self.seq += 1;
    }

    /// The tether as it stands after the update for `state`, answering it.
    pub fn fill(&self, field: &SdfRef, state: &RovState, path: &mut TetherPath) {
        path.stamp = Stamp::new(self.seq, state.stamp.mission_time_ns, state.stamp.seq);
        self.tether.fill(path);
        path.bend_offset = self.tether.bend_offset(field);
    }
}

impl Durable for TetherNode {
    type Saved = Saved;
    type Error = Error;

    fn saved(&self) -> Saved {
        Saved {
            seq: self.seq,
            vertices: self.tether.vertices().to_vec(),
            slips: self.tether.slips(),
            last_slip: self.tether.last_slip(),
            answered: self.answered,
        }
    }

    fn restore(&mut self, saved: Saved) -> Result<(), Error> {
        if !saved
            .vertices
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()))
        {
            return Err(Error::NonFiniteVertex);
        }
        if saved.vertices.first() != Some(&self.tether.anchor()) {
            return Err(Error::SavedOffAnchor);
        }
        let params = self.tether.params();
        self.tether = TautTether::from_vertices(saved.vertices, params)
            .ok_or(Error::TooFewVertices)?
            .with_slips(saved.slips, saved.last_slip);
        self.seq = saved.seq;
        self.answered = saved.answered;
        tracing::info!(
            seq = saved.seq,
            bends = self.tether.vertices().len() - 2,
            "resumed from the last tether service's state"
        );
        Ok(())
    }
}
