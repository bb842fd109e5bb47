//! The direct projection of a chain's segments onto their lengths: the linearised distance
//! constraints of a chain couple each segment only to its two neighbours, so one XPBD
//! iteration over all of them at once is a tridiagonal system, solved exactly in O(n).

use nalgebra::Vector3;

/// Reusable storage for [`ChainSolver::project`].
#[derive(Debug, Clone, Default)]
pub struct ChainSolver {
    direction: Vec<Vector3<f64>>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
    /// The upper diagonal after forward elimination.
    eliminated: Vec<f64>,
    /// The change of each segment's Lagrange multiplier in the last pass.
    delta_lambda: Vec<f64>,
    /// Each segment's length after the last pass, which the next pass starts from.
    length: Vec<f64>,
}

/// Passes of [`ChainSolver::project`] at most per substep.
pub const MAX_PASSES: usize = 4;
/// A pass is repeated while a segment is further than this from its length (m).
pub const RESIDUAL: f64 = 1e-7;

/// The inputs of one projection besides the positions.
pub struct Chain<'a> {
    /// Positions at the start of the substep (for damping).
    pub previous: &'a [Vector3<f64>],
    /// Inverse mass of every node (0 for a held one, and for one friction holds still).
    pub inverse_mass: &'a [f64],
    /// Rest length of every segment. The first changes too when it is paid out by a winch
    /// ([`Chain::drum`]).
    pub rest: &'a mut [f64],
    /// XPBD compliance over the substep squared, α/dt² = rest/(EA·dt²), per segment.
    pub compliance: &'a [f64],
    /// XPBD damping γ = α·β/dt, the same for every segment.
    pub damping: f64,
    /// Inverse inertia of the first segment's rest length (1/kg): a winch's drum, which the
    /// first segment's tension turns (0: the length is fixed). Solving it with the chain
    /// keeps a stiff cable going taut on a reeling drum stable.
    pub drum: f64,
    /// Each segment's Lagrange multiplier over the substep so far (−tension · dt²), which
    /// the projection goes on from and adds to: projected again within a substep, a segment
    /// between two held nodes keeps its tension instead of counting it twice.
    pub lambda: &'a mut [f64],
}

impl ChainSolver {
    /// Moves `positions` so that every segment is projected onto its rest length (less its
    /// elastic stretch), and adds to [`Chain::lambda`] what each segment pulled. The
    /// projection is a Newton step, repeated (at most [`MAX_PASSES`]) while a segment is
    /// left off its length.
    ///
    /// The links are bilateral: a chain of short links folds freely, so it carries
    /// compression only along a perfectly straight run, which weight, drag or any bend
    /// relieves. Links that go slack instead (a constraint only while stretched) switch
    /// between taut and slack from one substep to the next and pump energy into a zig-zag
    /// that never comes to rest.
    pub fn project(&mut self, positions: &mut [Vector3<f64>], chain: &mut Chain) {
        let segments = positions.len() - 1;
        self.resize(segments);
        for pass in 0..MAX_PASSES {
            let residual = self.pass(positions, chain, pass == 0);
            if residual < RESIDUAL {
                break;
            }
        }
    }

    /// One Newton step of every taut segment at once (damping only in the first, as XPBD's
    /// damping term is of the motion over the substep); returns the largest residual left.
    fn pass(&mut self, positions: &mut [Vector3<f64>], chain: &mut Chain, first: bool) -> f64 {
        let segments = positions.len() - 1;
        let w = chain.inverse_mass;
        let gamma = if first { chain.damping } else { 0.0 };
        for k in 0..segments {
            let d = positions[k + 1] - positions[k];
            // The lengths the last pass left are the lengths now: only a pass moves nodes.
            let length = if first { d.norm() } else { self.length[k] };
            let stretch = length - chain.rest[k];
            if length < 1e-12 {
                self.direction[k] = Vector3::zeros();
                self.diagonal[k] = 1.0;
                self.rhs[k] = 0.0;
                continue;
            }
            let n = d * length.recip();
            let moved =
                (positions[k + 1] - chain.previous[k + 1]) - (positions[k] - chain.previous[k]);
            self.direction[k] = n;
            self.diagonal[k] = (1.0 + gamma) * (w[k] + w[k + 1]) + chain.compliance[k];
            self.rhs[k] = -stretch - chain.compliance[k] * chain.lambda[k] - gamma * n.dot(&moved);
        }
        if self.direction[0] != Vector3::zeros() {
            self.diagonal[0] += (1.0 + gamma) * chain.drum;
        }
        for k in 0..segments.saturating_sub(1) {
            // Zero beside a segment of no length (its direction is zero).
            self.upper[k] =
                -(1.0 + gamma) * w[k + 1] * self.direction[k].dot(&self.direction[k + 1]);
        }
        self.solve(segments);
        for (i, p) in positions.iter_mut().enumerate() {
            if w[i] == 0.0 {
                continue;
            }
            let mut correction = Vector3::zeros();
            if i < segments {
                correction -= self.direction[i] * self.delta_lambda[i];
            }
            if i > 0 {
                correction += self.direction[i - 1] * self.delta_lambda[i - 1];
            }
            *p += correction * w[i];
        }
        // The drum turns by what the first segment's constraint asks of its length.
        chain.rest[0] -= chain.drum * self.delta_lambda[0];
        for (l, dl) in chain.lambda.iter_mut().zip(&self.delta_lambda) {
            *l += dl;
        }
        let mut residual: f64 = 0.0;
        for k in 0..segments {
            self.length[k] = (positions[k + 1] - positions[k]).norm();
            let stretch = self.length[k] - chain.rest[k];
            residual = residual.max((stretch + chain.compliance[k] * chain.lambda[k]).abs());
        }
        residual
    }

    fn resize(&mut self, segments: usize) {
        self.direction.resize(segments, Vector3::zeros());
        self.diagonal.resize(segments, 0.0);
        self.upper.resize(segments, 0.0);
        self.rhs.resize(segments, 0.0);
        self.eliminated.resize(segments, 0.0);
        self.delta_lambda.resize(segments, 0.0);
        self.length.resize(segments, 0.0);
    }

    /// The Thomas algorithm on the symmetric tridiagonal system (`diagonal`, with `upper`
    /// above and below it), stable here because the matrix is diagonally dominant.
    fn solve(&mut self, segments: usize) {
        let (mut previous_c, mut previous_d) = (0.0, 0.0);
        for k in 0..segments {
            let lower = if k > 0 { self.upper[k - 1] } else { 0.0 };
            let inverse_pivot = (self.diagonal[k] - lower * previous_c).recip();
            let c = if k + 1 < segments {
                self.upper[k] * inverse_pivot
            } else {
                0.0
            };
            let d = (self.rhs[k] - lower * previous_d) * inverse_pivot;
            self.eliminated[k] = c;
            self.rhs[k] = d;
            (previous_c, previous_d) = (c, d);
        }
        let mut next = 0.0;
        for k in (0..segments).rev() {
            next = self.rhs[k] - self.eliminated[k] * next;
            self.delta_lambda[k] = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stretched straight chain held at one end comes back to its rest lengths in one
    /// projection when it is stiff, every segment pulling alike.
    #[test]
    fn one_projection_restores_a_straight_stiff_chain() {
        let mut p: Vec<_> = (0..5)
            .map(|i| Vector3::new(i as f64 * 1.1, 0.0, 0.0))
            .collect();
        let previous = p.clone();
        let w = [0.0, 1.0, 1.0, 1.0, 2.0];
        let mut rest = [1.0; 4];
        let compliance = [0.0; 4];
        let mut lambda = [0.0; 4];
        let mut solver = ChainSolver::default();
        solver.project(
            &mut p,
            &mut Chain {
                previous: &previous,
                inverse_mass: &w,
                rest: &mut rest,
                compliance: &compliance,
                damping: 0.0,
                drum: 0.0,
                lambda: &mut lambda,
            },
        );
        for k in 0..4 {
            assert!(
                ((p[k + 1] - p[k]).norm() - 1.0).abs() < 1e-9,
                "segment {k}: {p:?}"
            );
        }
        assert!(lambda.iter().all(|l| *l < 0.0));
    }
}
