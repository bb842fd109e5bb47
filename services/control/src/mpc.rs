//! Model predictive control of the BlueROV2: [Fx, Fy, Fz, Mz] from the 4-DOF model, solved
//! each tick as a sparse QP with clarabel.
//!
//! The model is linearised along the trajectory the previous solution predicted (shifted by
//! one step), so the QP is linear time-varying:
//! `x[k+1] = F(x̄[k], ū[k]) + A[k] (x[k] − x̄[k]) + B[k] (u[k] − ū[k])`, with F the sim's own
//! model (RK4) and A, B its Jacobians by finite differences. States and inputs are both variables (sparse, 12 N unknowns); the input
//! limits are constraints; yaw is continuous over the horizon and the reference yaw is
//! unwrapped onto it, so a turn across ±π takes the short way.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{Vector3, Vector4};
use react_vehicle::{Params, Surroundings, VehicleState, step, wrap_angle};

use crate::Error;

const NX: usize = 8;
const NU: usize = 4;

/// Horizon, step and weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcConfig {
    /// Steps in the horizon (≥ 20).
    pub horizon: usize,
    /// Length of one step (s).
    pub dt: f64,
    /// Weight of position error (per m²) and of yaw error (per rad²).
    pub position_weight: f64,
    pub yaw_weight: f64,
    /// Weight of velocity error against the reference's velocity.
    pub velocity_weight: f64,
    /// Weight of yaw rate (per (rad/s)²): the yaw axis is light (I_zz + N_ṙ = 0.525 kg m²
    /// against 160 N·m), so without it the optimum spins the vehicle.
    pub yaw_rate_weight: f64,
    /// Weight of effort, per N² (N·m² for yaw).
    pub input_weight: f64,
    /// The last step's state weights are multiplied by this.
    pub terminal_factor: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: 20,
            dt: 0.1,
            position_weight: 60.0,
            yaw_weight: 20.0,
            velocity_weight: 4.0,
            yaw_rate_weight: 10.0,
            input_weight: 2e-3,
            terminal_factor: 4.0,
        }
    }
}

/// Where the vehicle should be at one step of the horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub position: Vector3<f64>,
    pub yaw: f64,
    /// World-frame velocity along the reference (m/s).
    pub velocity: Vector3<f64>,
}

/// A command and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// [Fx, Fy, Fz] (N) and Mz (N·m), within the limits.
    pub force: [f64; 4],
    pub status: Status,
    pub iterations: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Solved,
    /// The solver failed; the command holds position (a damped hover).
    Fallback,
}

impl Status {
    /// The `status` field of `control/wrench`: 0 solved, 1 fallback.
    pub fn code(self) -> u32 {
        match self {
            Status::Solved => 0,
            Status::Fallback => 1,
        }
    }
}

/// The controller and what it carries from tick to tick: the last solution's inputs, along
/// which the next QP is linearised (its warm start).
pub struct Mpc {
    params: Params,
    config: MpcConfig,
    previous: Vec<[f64; NU]>,
    /// The last tick's solver, whose symbolic factorisation (ordering and elimination tree)
    /// the next tick reuses when its QP has the same sparsity, as every tick's QP does.
    solver: Option<Reused>,
    /// Ticks that fell back to holding position.
    pub failures: u64,
}

/// A solver and the sparsity of the QP it was set up for.
struct Reused {
    solver: DefaultSolver<f64>,
    pattern: [(Vec<usize>, Vec<usize>); 2],
}

impl Mpc {
    pub fn new(params: Params, config: MpcConfig) -> Result<Self, Error> {
        if config.horizon < 20 || config.dt.is_nan() || config.dt <= 0.0 {
            return Err(Error::UnusableMpc {
                horizon: config.horizon,
                dt: config.dt,
            });
        }
        Ok(Mpc {
            params,
            config,
            previous: Vec::new(),
            solver: None,
            failures: 0,
        })
    }

    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// The inputs the last solution planned, to restore after a restart.
    pub fn warm_start(&self) -> &[[f64; NU]] {
        &self.previous
    }

    pub fn set_warm_start(&mut self, inputs: Vec<[f64; NU]>) {
        self.previous = inputs;
    }

    /// The command for `state` to follow `reference` (one entry per horizon step; a shorter
    /// reference is held at its last entry).
    pub fn solve(&mut self, state: &VehicleState, reference: &[Reference]) -> Command {
        let n = self.config.horizon;
        let r = |k: usize| reference[k.min(reference.len().saturating_sub(1))];
        if reference.is_empty() || !state_is_finite(state) {
            return self.fallback(state);
        }
        // Linearisation inputs: the previous plan shifted by one, or a hover.
        let hover = [0.0, 0.0, -self.params.net_weight(), 0.0];
        let mut inputs: Vec<[f64; NU]> = (0..n)
            .map(|k| self.previous.get(k + 1).copied().unwrap_or(hover))
            .collect();
        inputs = inputs
            .into_iter()
            .map(|u| self.params.saturate(u))
            .collect();
        let mut nominal = vec![*state];
        for k in 0..n {
            let next = self.predict(&nominal[k], &inputs[k]);
            if !state_is_finite(&next) {
                return self.fallback(state);
            }
            nominal.push(next);
        }
        let qp = self.build(state, &nominal, &inputs, &r);
        let limits = self.params.limits;
        let Some(solver) = self.solver_for(&qp) else {
            return self.fallback(state);
        };
        solver.solve();
        let solved = matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        );
        let x = &solver.solution.x;
        if !solved || x.iter().any(|v| !v.is_finite()) {
            return self.fallback(state);
        }
        let offset = NX * n;
        let inputs: Vec<[f64; NU]> = (0..n)
            .map(|k| std::array::from_fn(|i| x[offset + NU * k + i] * limits[i]))
            .collect();
        let iterations = solver.solution.iterations;
        self.previous = inputs;
        Command {
            force: self.params.saturate(self.previous[0]),
            status: Status::Solved,
            iterations,
        }
    }

    /// A solver holding `qp`: the last one with its data overwritten when the sparsity is
    /// the same (no presolve and no equilibration, so the overwritten problem is the one a
    /// new solver would set up), else a new one.
    fn solver_for(&mut self, qp: &Qp) -> Option<&mut DefaultSolver<f64>> {
        let same_pattern = |r: &Reused| {
            let [(p_cols, p_rows), (a_cols, a_rows)] = &r.pattern;
            (p_cols, p_rows, a_cols, a_rows)
                == (&qp.p.colptr, &qp.p.rowval, &qp.a.colptr, &qp.a.rowval)
        };
        let reusable = self.solver.as_mut().is_some_and(|r| {
            same_pattern(r)
                && r.solver.update_P(&qp.p.nzval).is_ok()
                && r.solver.update_q(&qp.q).is_ok()
                && r.solver.update_A(&qp.a.nzval).is_ok()
                && r.solver.update_b(&qp.b).is_ok()
        });
        if !reusable {
            // Millinewton accuracy is plenty for thrust commands; the looser gap and
            // feasibility tolerances save about a third of the interior-point iterations.
            let settings = DefaultSettings {
                verbose: false,
                max_iter: 50,
                tol_gap_abs: 1e-5,
                tol_gap_rel: 1e-5,
                tol_feas: 1e-6,
                equilibrate_enable: false,
                presolve_enable: false,
                ..DefaultSettings::default()
            };
            let pattern = [
                (qp.p.colptr.clone(), qp.p.rowval.clone()),
                (qp.a.colptr.clone(), qp.a.rowval.clone()),
            ];
            self.solver = DefaultSolver::new(&qp.p, &qp.q, &qp.a, &qp.b, &qp.cones, settings)
                .ok()
                .map(|solver| Reused { solver, pattern });
        }
        self.solver.as_mut().map(|r| &mut r.solver)
    }

    /// Holds position: damping of the current velocity and buoyancy compensation.
    fn fallback(&mut self, state: &VehicleState) -> Command {
        self.failures += 1;
        self.previous.clear();
        let nu = if state_is_finite(state) {
            state.nu
        } else {
            Vector4::zeros()
        };
        let damping = 30.0;
        let force = self.params.saturate([
            -damping * nu[0],
            -damping * nu[1],
            -damping * nu[2] - self.params.net_weight(),
            -2.0 * nu[3],
        ]);
        Command {
            force,
            status: Status::Fallback,
            iterations: 0,
        }
    }

    /// The QP of one tick: the cost of following `reference`, and the model linearised along
    /// `nominal` as constraints.
    fn build(
        &self,
        state: &VehicleState,
        nominal: &[VehicleState],
        inputs: &[[f64; NU]],
        reference: &impl Fn(usize) -> Reference,
    ) -> Qp {
        let n = self.config.horizon;
        let vars = (NX + NU) * n;
        let (p_diag, q) = self.cost(state, nominal, reference);
        // Constraints: dynamics (equalities), then input limits (inequalities).
        let mut triplets = Triplets::default();
        let mut b = Vec::with_capacity(NX * n + 2 * NU * n);
        for k in 0..n {
            let rhs = self.dynamics_rows(k, state, nominal, inputs, &mut triplets);
            b.extend_from_slice(&rhs);
        }
        let equality_rows = NX * n;
        input_limit_rows(n, &mut triplets, &mut b);
        let m = b.len();
        let a = CscMatrix::new_from_triplets(m, vars, triplets.rows, triplets.cols, triplets.vals);
        let p = CscMatrix::new_from_triplets(
            vars,
            vars,
            (0..vars).collect(),
            (0..vars).collect(),
            p_diag,
        );
        Qp {
            p,
            q,
            a,
            b,
            cones: vec![ZeroConeT(equality_rows), NonnegativeConeT(2 * NU * n)],
        }
    }

    /// Cost: diagonal P (upper triangle is the diagonal) and q, from the reference's state
    /// at every step and the effort of every input.
    fn cost(
        &self,
        state: &VehicleState,
        nominal: &[VehicleState],
        reference: &impl Fn(usize) -> Reference,
    ) -> (Vec<f64>, Vec<f64>) {
        let c = &self.config;
        let n = c.horizon;
        let vars = (NX + NU) * n;
        let mut p_diag = vec![0.0; vars];
        let mut q = vec![0.0; vars];
        let psi0 = state.eta[3];
        let weights = [
            c.position_weight,
            c.position_weight,
            c.position_weight,
            c.yaw_weight,
            c.velocity_weight,
            c.velocity_weight,
            c.velocity_weight,
            c.yaw_rate_weight,
        ];
        for k in 1..=n {
            let rk = reference(k - 1);
            let factor = if k == n { c.terminal_factor } else { 1.0 };
            let target = step_target(psi0, &rk, &nominal[k]);
            for i in 0..NX {
                let w = weights[i] * factor;
                p_diag[state_index(k) + i] = 2.0 * w;
                q[state_index(k) + i] = -2.0 * w * target[i];
            }
        }
        // Inputs are variables in units of their limits (|ũ| ≤ 1), which keeps the QP well
        // scaled: forces of 160 N beside positions of metres.
        let limits = self.params.limits;
        for k in 0..n {
            for i in 0..NU {
                p_diag[input_index(n, k) + i] = 2.0 * c.input_weight * limits[i] * limits[i];
            }
        }
        (p_diag, q)
    }

    /// Step `k`'s dynamics as constraint rows, their entries added to `triplets`:
    /// x_{k+1} − A_k x_k − B_k u_k = F − A_k x̄_k − B_k ū_k (x_0 is known). Returns their
    /// right-hand side.
    fn dynamics_rows(
        &self,
        k: usize,
        state: &VehicleState,
        nominal: &[VehicleState],
        inputs: &[[f64; NU]],
        triplets: &mut Triplets,
    ) -> [f64; NX] {
        let n = self.config.horizon;
        let limits = self.params.limits;
        let (a_k, b_k, f_k) = self.linearise(&nominal[k], &inputs[k]);
        let row0 = NX * k;
        let xbar = state_vector(&nominal[k]);
        let mut rhs = f_k;
        for i in 0..NX {
            for j in 0..NX {
                rhs[i] -= a_k[i][j] * xbar[j];
            }
            for j in 0..NU {
                rhs[i] -= b_k[i][j] * inputs[k][j];
            }
        }
        for i in 0..NX {
            triplets.push(row0 + i, state_index(k + 1) + i, 1.0);
            if k == 0 {
                let x0 = state_vector(state);
                rhs[i] += a_k[i].iter().zip(&x0).map(|(a, x)| a * x).sum::<f64>();
            } else {
                for (j, &a) in a_k[i].iter().enumerate() {
                    if a != 0.0 {
                        triplets.push(row0 + i, state_index(k) + j, -a);
                    }
                }
            }
            for j in 0..NU {
                if b_k[i][j] != 0.0 {
                    triplets.push(row0 + i, input_index(n, k) + j, -b_k[i][j] * limits[j]);
                }
            }
        }
        rhs
    }

    /// One horizon step of the model: RK4 in sub-steps of at most 50 ms, since the light
    /// yaw axis with quadratic damping is stiff enough at high yaw rates to make a single
    /// 0.1 s RK4 step unstable.
    fn predict(&self, x: &VehicleState, u: &[f64; NU]) -> VehicleState {
        let substeps = (self.config.dt / 0.05).ceil().max(1.0) as usize;
        let h = self.config.dt / substeps as f64;
        let mut s = *x;
        for _ in 0..substeps {
            s = step(&self.params, &s, u, &Surroundings::default(), h);
        }
        s
    }

    /// One step's Jacobians (forward differences of the step) and its nominal result.
    fn linearise(
        &self,
        x: &VehicleState,
        u: &[f64; NU],
    ) -> ([[f64; NX]; NX], [[f64; NU]; NX], [f64; NX]) {
        let f = |s: &VehicleState, u: &[f64; NU]| state_vector(&self.predict(s, u));
        let f0 = f(x, u);
        let mut a = [[0.0; NX]; NX];
        let mut b = [[0.0; NU]; NX];
        let base = state_vector(x);
        for j in 0..NX {
            let h = 1e-6 * (1.0 + base[j].abs());
            let mut shifted = base;
            shifted[j] += h;
            let fj = f(&from_vector(&shifted), u);
            for i in 0..NX {
                a[i][j] = (fj[i] - f0[i]) / h;
            }
        }
        for j in 0..NU {
            let h = 1e-4 * (1.0 + u[j].abs());
            let mut shifted = *u;
            shifted[j] += h;
            let fj = f(x, &shifted);
            for i in 0..NX {
                b[i][j] = (fj[i] - f0[i]) / h;
            }
        }
        // Drop numerical dust so the sparse pattern stays sparse.
        for row in a.iter_mut() {
            for v in row.iter_mut() {
                if v.abs() < 1e-12 {
                    *v = 0.0;
                }
            }
        }
        (a, b, f0)
    }
}

struct Qp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// The input limits |ũ| ≤ 1 as two inequality rows per input, after the dynamics' rows:
/// their entries added to `triplets`, their right-hand sides to `b`.
fn input_limit_rows(n: usize, triplets: &mut Triplets, b: &mut Vec<f64>) {
    let equality_rows = NX * n;
    for k in 0..n {
        for i in 0..NU {
            let row = equality_rows + 2 * (NU * k + i);
            triplets.push(row, input_index(n, k) + i, 1.0);
            triplets.push(row + 1, input_index(n, k) + i, -1.0);
            b.push(1.0);
            b.push(1.0);
        }
    }
}

/// What the state should be at one step: the reference's position, its yaw on the
/// continuous branch nearest the vehicle's (yaw `psi0`), and its velocity in the body frame
/// the vehicle is `predicted` to have then.
fn step_target(psi0: f64, rk: &Reference, predicted: &VehicleState) -> [f64; NX] {
    // The reference yaw on the continuous branch nearest the vehicle's.
    let yaw = psi0 + wrap_angle(rk.yaw - psi0);
    // The reference velocity in the body frame the vehicle is predicted to have then.
    let (s, co) = predicted.eta[3].sin_cos();
    let body_velocity = [
        co * rk.velocity.x + s * rk.velocity.y,
        -s * rk.velocity.x + co * rk.velocity.y,
        rk.velocity.z,
        0.0,
    ];
    [
        rk.position.x,
        rk.position.y,
        rk.position.z,
        yaw,
        body_velocity[0],
        body_velocity[1],
        body_velocity[2],
        body_velocity[3],
    ]
}

/// The column of state `k` (1..=n) among the QP's variables; x_0 is known, not a variable.
fn state_index(k: usize) -> usize {
    NX * (k - 1)
}

/// The column of input `k` (0..n) among the QP's variables, after the `n` states.
fn input_index(n: usize, k: usize) -> usize {
    NX * n + NU * k
}

/// A sparse matrix as (row, column, value) entries, in the order they were pushed.
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    fn push(&mut self, row: usize, col: usize, val: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.vals.push(val);
    }
}

fn state_vector(s: &VehicleState) -> [f64; NX] {
    [
        s.eta[0], s.eta[1], s.eta[2], s.eta[3], s.nu[0], s.nu[1], s.nu[2], s.nu[3],
    ]
}

fn from_vector(v: &[f64; NX]) -> VehicleState {
    VehicleState {
        eta: Vector4::new(v[0], v[1], v[2], v[3]),
        nu: Vector4::new(v[4], v[5], v[6], v[7]),
    }
}

fn state_is_finite(s: &VehicleState) -> bool {
    s.eta.iter().chain(s.nu.iter()).all(|v| v.is_finite())
}

/// A reference over the horizon that approaches `target` in a straight line at no more than
/// `speed` (m/s) and stops there, facing `yaw`: what a single planner target becomes.
pub fn approach(
    position: Vector3<f64>,
    target: Vector3<f64>,
    yaw: f64,
    speed: f64,
    config: &MpcConfig,
) -> Vec<Reference> {
    let offset = target - position;
    let distance = offset.norm();
    let direction = if distance > 1e-9 {
        offset / distance
    } else {
        Vector3::zeros()
    };
    (1..=config.horizon)
        .map(|k| {
            let travelled = (speed * config.dt * k as f64).min(distance);
            let moving = travelled < distance;
            Reference {
                position: position + direction * travelled,
                yaw,
                velocity: if moving {
                    direction * speed
                } else {
                    Vector3::zeros()
                },
            }
        })
        .collect()
}
