//! The replanner's command line as a library type, so that tools which replay a recorded run
//! (`react bench recovery --from`) configure the planner exactly as the recorded graph did.

use react_tether_model::taut::TetherParams;
use shared_types::service::require_positive;

use crate::Error;
use crate::planner::{BaselineHome, PlannerConfig, PlannerKind};
use crate::recovery::SoftLimit;
use crate::refine::RefineParams;

/// `react-replanner`'s flags.
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct PlannerArgs {
    /// `react` (entanglement-aware) or `baseline` (the conventional CPP, ignoring the tether).
    #[arg(long, value_enum, default_value_t = PlannerKind::React)]
    pub mode: PlannerKind,
    /// Tether length limit L_max (m).
    #[arg(long, default_value_t = 10.0)]
    pub lmax: f64,
    /// Clearance of the vehicle's paths (m). Keep it above the tether's: a vehicle that
    /// retraces its tether on the tether's own clearance surface cannot unwind it.
    #[arg(long, default_value_t = 0.3)]
    pub clearance: f64,
    /// Clearance the tether model keeps (as `react-tether --clearance`) (m).
    #[arg(long, default_value_t = 0.2)]
    pub tether_clearance: f64,
    /// Distance at which a waypoint counts as reached (m).
    #[arg(long, default_value_t = 0.15)]
    pub tolerance: f64,
    /// Follow Algorithm 3's raw recovery paths, without the refinement (offset,
    /// perturbation, smoothing).
    #[arg(long)]
    pub no_refine: bool,
    /// Before heading for each waypoint, simulate the tether along the straight way there;
    /// if it would end beyond L_max, search for the recovery at once, from where the vehicle
    /// is, instead of flying on until the limit is crossed and backtracking from there.
    #[arg(long)]
    pub look_ahead: bool,
    /// Where to go when no pivot keeps the tether within L_max: straight to the waypoint (the
    /// paper), or the way that ends with the least tether.
    #[arg(long, value_enum, default_value_t = SoftLimit::Direct)]
    pub soft_limit: SoftLimit,
    /// Follow recovery paths and the way home by a carrot up to 1 m ahead that stops at
    /// corners, instead of point by point, 0.3 m apart, braking for each (not in the paper).
    #[arg(long)]
    pub carrot: bool,
    /// The baseline's way home: back along its own track (a planner without a tether
    /// estimate knows no other way that unwinds it), or back along the modelled tether, as
    /// REACT goes.
    #[arg(long, value_enum, default_value_t = BaselineHome::Track)]
    pub baseline_home: BaselineHome,
    /// Report the mission failed after this much mission time without progress (s): no
    /// waypoint reached and the target no closer. 0 never gives up.
    #[arg(long, default_value_t = 60.0)]
    pub stuck_after: f64,
}

impl PlannerArgs {
    /// The planner's settings; `seed` seeds the refinement's perturbation.
    pub fn config(&self, seed: u64) -> Result<PlannerConfig, Error> {
        require_positive("--lmax", self.lmax)?;
        require_positive("--clearance", self.clearance)?;
        require_positive("--tether-clearance", self.tether_clearance)?;
        require_positive("--tolerance", self.tolerance)?;
        if !(self.stuck_after.is_finite() && self.stuck_after >= 0.0) {
            return Err(Error::NegativeStuckAfter {
                value: self.stuck_after,
            });
        }
        Ok(PlannerConfig {
            kind: self.mode,
            l_max: self.lmax,
            clearance: self.clearance,
            tolerance: self.tolerance,
            look_ahead: self.look_ahead,
            soft_limit: self.soft_limit,
            carrot: self.carrot,
            baseline_home: self.baseline_home,
            refine: (!self.no_refine).then(|| RefineParams {
                seed,
                ..RefineParams::default()
            }),
        })
    }

    /// The tether model's parameters on a map of `voxel` m.
    pub fn tether_params(&self, voxel: f64) -> TetherParams {
        TetherParams {
            clearance: self.tether_clearance,
            delta: voxel,
        }
    }
}
