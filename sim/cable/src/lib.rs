//! A physical tether: a cable from the deployment point (a fixed length, or paid out by a
//! winch) to the vehicle, with axial
//! elasticity and damping, weight in water, hydrodynamic drag, contact with the scene (through
//! its signed distance field) and the seabed, and Coulomb friction at every contact. It is
//! the sim's ground truth for the tether, independent of the taut-tether model the planner
//! uses; no IPC here.
//!
//! # The solver
//!
//! The cable is a chain of nodes joined by segments that resist stretching only. Each step is
//! split into substeps of extended position-based dynamics (XPBD, Macklin et al. 2016):
//! predict every node from its velocity and the forces on it, project the segments onto
//! their lengths, project the nodes out of the scene with friction, and take the velocity
//! from the change of position. The segment projection is not the usual Gauss–Seidel sweep,
//! which needs hundreds of iterations on a stiff 300-node chain, but a direct solve: the
//! linearised constraints of a chain form a tridiagonal system, solved exactly in O(n) by the
//! Thomas algorithm ([`chain`]). A substep is thus stable at any stiffness and any step (an
//! explicit lumped-mass integrator, MoorDyn's kind, would need ≈20 µs steps for EA = 2·10⁵ N
//! on 3 cm segments), and costs a few hundred nanoseconds per node.
//!
//! Friction has two parts. **Static:** a node that starts a substep resting on a surface and
//! not sliding is held still through the chain solve, as a held end is, so that the tensions
//! come out of the solve exactly as they are with it held. Then every run of consecutive
//! held nodes is checked against Coulomb's law ([`capstan`]): it holds if some tensions
//! inside it keep each node's reaction within its friction cone, which round a curve is the
//! capstan ratio e^{μθ} (to within 1 % at the default segments, `tests/closed_form.rs`). A
//! run that cannot hold is let go, and the substep's projection starts again. **Kinetic:**
//! a node that slides is pushed out of the surface with friction as positions (Macklin et
//! al. 2014): its slide over the substep is shortened by μₖ times the depth it was pushed
//! out by, the normal impulse. Contact and the chain solve are iterated a few rounds per
//! substep for that. A sliding node is held again once it has stopped.
//!
//! Each node's mass carries the geometric stiffness of its segments (see `cable.rs`), which
//! keeps a taut chain of short links stable at 10 ms substeps.

pub mod cable;
pub mod capstan;
pub mod chain;
pub mod contact;
mod error;
pub mod params;
pub mod settle;

pub use cable::{Cable, CableState, End, NoScene, Surroundings};
pub use error::Error;
pub use params::{CableParams, Payout};
