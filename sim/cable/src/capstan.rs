//! Static friction on a run of nodes that rest on a surface: whether the run holds still
//! under the tensions at its two ends.
//!
//! A stiff cable cannot slip along part of a wrap without stretching, so a run of resting
//! nodes slides as a whole or not at all, and the tensions inside it are whatever static
//! friction needs: statically indeterminate. It holds if some choice of them keeps every
//! node within its friction cone. Going node by node from one end, the highest tension each
//! node can pass on is a closed form of the tension it receives (below); the run holds
//! against a slip towards an end if the tension there is no higher than what the run can
//! pass on to it. Round a curve with no other force this is the capstan equation, a ratio of
//! ((1 + μ·tan(φ/2)) / (1 − μ·tan(φ/2))) per node turning by φ, which tends to e^{μθ}.

use nalgebra::Vector3;

/// One resting node, as the run check sees it.
#[derive(Debug, Clone, Copy)]
pub struct RestingNode {
    /// The direction of the segment that brings the tension in (towards this node).
    pub inward: Vector3<f64>,
    /// The direction of the segment that takes it on (away from this node); zero at a
    /// cable end.
    pub onward: Vector3<f64>,
    /// Every force on the node besides its segments and the surface (N): weight, drag, an
    /// end's pull, and its inertia over the substep.
    pub force: Vector3<f64>,
    /// The surface's outward normal.
    pub normal: Vector3<f64>,
}

impl RestingNode {
    /// The highest tension the node can pass on along `onward` while friction `mu` holds
    /// it, receiving `tension` along `inward`: infinite if any will do, `None` if it cannot
    /// be held at all.
    ///
    /// The surface's reaction is R(T) = tension·inward − force − T·onward, which must press
    /// (n·R ≥ 0) and lie in the cone |R − n(n·R)| ≤ μ·n·R. That is a concave condition on T,
    /// so the tensions that satisfy it form an interval, whose upper end is a root of the
    /// quadratic |R_t(T)|² = μ²(n·R(T))² (the roots on the cone's mirror image, where the
    /// reaction would pull, are not).
    pub fn highest_onward(&self, tension: f64, mu: f64) -> Option<f64> {
        let n = self.normal;
        let r0 = self.inward * tension - self.force;
        let (alpha, beta) = (n.dot(&r0), n.dot(&self.onward));
        let (u, v) = (r0 - n * alpha, self.onward - n * beta);
        let margin = |t: f64| mu * (alpha - t * beta) - (u - v * t).norm();
        if self.onward == Vector3::zeros() {
            // A cable end: nothing to pass on, only the node itself to hold.
            return (margin(0.0) >= -tolerance(tension)).then_some(f64::INFINITY);
        }
        if v.norm() < -mu * beta {
            // A larger tension only presses the node harder into the surface.
            return Some(f64::INFINITY);
        }
        let a = v.norm_squared() - mu * mu * beta * beta;
        let b = u.dot(&v) - mu * mu * alpha * beta;
        let c = u.norm_squared() - mu * mu * alpha * alpha;
        let roots = if a.abs() > 1e-12 {
            let mut disc = b * b - a * c;
            // A double root (no friction: only equal tensions) comes out a rounding off
            // zero, whose square root would move it far more than the rounding.
            if disc.abs() <= 1e-10 * (b * b + (a * c).abs()) {
                disc = 0.0;
            }
            if disc < 0.0 {
                return None;
            }
            [(b + disc.sqrt()) / a, (b - disc.sqrt()) / a]
        } else if b.abs() > 1e-12 {
            [c / (2.0 * b); 2]
        } else {
            return None;
        };
        roots
            .into_iter()
            .filter(|t| t.is_finite() && margin(*t) >= -tolerance(*t))
            .reduce(f64::max)
    }

    /// The same node seen from its other end.
    pub fn reversed(&self) -> RestingNode {
        RestingNode {
            inward: -self.onward,
            onward: -self.inward,
            ..*self
        }
    }
}

/// What rounding leaves of a margin at tension `t` (N).
fn tolerance(t: f64) -> f64 {
    1e-9 * (1.0 + t.abs())
}

/// Whether a run of resting nodes, from its first to its last, holds with `first` N coming
/// in at its first node and `last` N at its last (0 at a cable end), under friction `mu`:
/// neither end pulls harder than the run can pass on to it from the other.
pub fn run_holds(nodes: &[RestingNode], first: f64, last: f64, mu: f64) -> bool {
    let forward = nodes
        .iter()
        .try_fold(first, |tension, node| node.highest_onward(tension, mu));
    let backward = nodes.iter().rev().try_fold(last, |tension, node| {
        node.reversed().highest_onward(tension, mu)
    });
    let slack = |t: f64| 1e-6 * (1.0 + t.abs());
    matches!(forward, Some(most) if last <= most + slack(last))
        && matches!(backward, Some(most) if first <= most + slack(first))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A wrap of `turn` over the top of a circle in `nodes` equal turns: the ratio it holds is
    /// the discrete capstan ratio, which tends to e^{μθ}.
    fn wrap(turn: f64, nodes: usize) -> Vec<RestingNode> {
        let phi = turn / nodes as f64;
        // Node k at angle θ_k from the top, in the y–z plane, z down; the cable runs in +y.
        (0..nodes)
            .map(|k| {
                let at = -0.5 * turn + (k as f64 + 0.5) * phi;
                let normal = Vector3::new(0.0, at.sin(), -at.cos());
                let tangent = |a: f64| Vector3::new(0.0, a.cos(), a.sin());
                RestingNode {
                    inward: tangent(at - 0.5 * phi),
                    onward: tangent(at + 0.5 * phi),
                    force: Vector3::zeros(),
                    normal,
                }
            })
            .collect()
    }

    #[test]
    fn a_wrap_holds_up_to_the_discrete_capstan_ratio() {
        for (turn, nodes, mu) in [(0.5 * PI, 12, 0.2), (PI, 40, 0.4), (2.0 * PI, 6, 0.3)] {
            let phi = turn / nodes as f64;
            let per_node = (1.0 + mu * (0.5 * phi).tan()) / (1.0 - mu * (0.5 * phi).tan());
            let ratio = per_node.powi(nodes as i32);
            let run = wrap(turn, nodes);
            assert!(
                run_holds(&run, 10.0, 10.0 * ratio * 0.999, mu),
                "{turn} {nodes}"
            );
            assert!(
                !run_holds(&run, 10.0, 10.0 * ratio * 1.001, mu),
                "{turn} {nodes}"
            );
            assert!(
                run_holds(&run, 10.0 * ratio * 0.999, 10.0, mu),
                "{turn} {nodes}"
            );
            assert!(
                !run_holds(&run, 10.0 * ratio * 1.001, 10.0, mu),
                "{turn} {nodes}"
            );
            // Towards e^{μθ} with many nodes.
            if nodes == 40 {
                assert!((ratio / (mu * turn).exp() - 1.0).abs() < 2e-3, "{ratio}");
            }
        }
    }

    #[test]
    fn without_friction_only_equal_tensions_hold() {
        let run = wrap(0.5 * PI, 12);
        assert!(run_holds(&run, 10.0, 10.0, 0.0));
        assert!(!run_holds(&run, 10.0, 10.01, 0.0));
    }

    /// A heavy cable on a flat seabed: the tension can change by μ times the weight it rests
    /// with, and no more.
    #[test]
    fn weight_on_a_flat_bed_holds_a_difference_of_mu_times_the_weight() {
        let node = RestingNode {
            inward: Vector3::y(),
            onward: Vector3::y(),
            force: Vector3::new(0.0, 0.0, 2.0),
            normal: -Vector3::z(),
        };
        let run = vec![node; 5];
        let mu = 0.5;
        assert!(run_holds(&run, 3.0, 3.0 + 5.0 * mu * 2.0 - 1e-3, mu));
        assert!(!run_holds(&run, 3.0, 3.0 + 5.0 * mu * 2.0 + 1e-3, mu));
    }

    #[test]
    fn a_node_pulled_off_the_surface_is_not_held() {
        let node = RestingNode {
            inward: Vector3::y(),
            onward: Vector3::y(),
            force: Vector3::new(0.0, 0.0, -1.0),
            normal: -Vector3::z(),
        };
        assert!(!run_holds(&[node], 3.0, 3.0, 0.5));
    }
}
