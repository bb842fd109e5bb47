//! The order to visit viewpoints in: nearest neighbour from home, then 2-opt, on the lengths
//! of clear legs between them.
//!
//! A leg's length is a shortest path with clearance where the straight line is blocked, and
//! a large plan has tens of thousands of pairs. Legs are therefore measured lazily and kept:
//! the straight distance is a lower bound of every leg, so nearest neighbour measures legs in
//! order of distance only until the nearest measured one is closer than the next bound, and
//! 2-opt measures a move's new legs only when their bounds say it could shorten the tour.
//! The tour is the one all pairs measured would give.

use std::collections::HashMap;

use nalgebra::Vector3;

/// Leg lengths between nodes, measured on demand and kept.
pub struct Legs<'a, F: Fn(Vector3<f64>, Vector3<f64>) -> Option<f64>> {
    nodes: &'a [Vector3<f64>],
    measure: F,
    measured: HashMap<(usize, usize), f64>,
}

impl<'a, F: Fn(Vector3<f64>, Vector3<f64>) -> Option<f64>> Legs<'a, F> {
    /// `measure` gives the length of the clear leg between two points, `None` without one;
    /// it must never be shorter than the straight distance.
    pub fn new(nodes: &'a [Vector3<f64>], measure: F) -> Self {
        Legs {
            nodes,
            measure,
            measured: HashMap::new(),
        }
    }

    fn bound(&self, i: usize, j: usize) -> f64 {
        (self.nodes[i] - self.nodes[j]).norm()
    }

    fn length(&mut self, i: usize, j: usize) -> f64 {
        let key = (i.min(j), i.max(j));
        if let Some(&l) = self.measured.get(&key) {
            return l;
        }
        let l = (self.measure)(self.nodes[key.0], self.nodes[key.1]).unwrap_or(f64::INFINITY);
        self.measured.insert(key, l);
        l
    }

    /// How many legs have been measured.
    pub fn measured(&self) -> usize {
        self.measured.len()
    }
}

/// A closed tour from node 0 through every node: the order of nodes 1.., or `None` when a
/// node cannot be reached.
pub fn tour<F: Fn(Vector3<f64>, Vector3<f64>) -> Option<f64>>(
    legs: &mut Legs<'_, F>,
) -> Option<Vec<usize>> {
    let n = legs.nodes.len();
    let mut route = vec![0];
    let mut left: Vec<usize> = (1..n).collect();
    while !left.is_empty() {
        let last = *route.last().expect("starts at home");
        left.sort_by(|&a, &b| legs.bound(last, a).total_cmp(&legs.bound(last, b)));
        let mut best: Option<(usize, f64)> = None;
        for (k, &node) in left.iter().enumerate() {
            if best.is_some_and(|(_, l)| legs.bound(last, node) >= l) {
                break;
            }
            let l = legs.length(last, node);
            if best.is_none_or(|(_, b)| l < b) {
                best = Some((k, l));
            }
        }
        let (k, l) = best.expect("a node is left");
        if l.is_infinite() {
            return None;
        }
        route.push(left.remove(k));
    }
    // 2-opt on the closed tour (home fixed first): reverse route[i..=j] while it shortens.
    let at = |route: &[usize], i: usize| route[i % route.len()];
    let mut improved = true;
    while improved {
        improved = false;
        for i in 1..n.saturating_sub(1) {
            for j in i + 1..n {
                let (a, b) = (at(&route, i - 1), at(&route, i));
                let (c, d) = (at(&route, j), at(&route, j + 1));
                let kept = legs.length(a, b) + legs.length(c, d);
                if legs.bound(a, c) + legs.bound(b, d) - kept >= -1e-9 {
                    continue;
                }
                if legs.length(a, c) + legs.length(b, d) - kept < -1e-9 {
                    route[i..=j].reverse();
                    improved = true;
                }
            }
        }
    }
    Some(route[1..].to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::rng::SplitMix64;

    /// Legs around a wall: the straight line where it is clear, else round the wall's end.
    fn around_a_wall(a: Vector3<f64>, b: Vector3<f64>) -> Option<f64> {
        let end = Vector3::new(0.0, 5.0, 0.0);
        if (a.x < 0.0) == (b.x < 0.0) || a.y > 5.0 && b.y > 5.0 {
            Some((b - a).norm())
        } else {
            Some((end - a).norm() + (b - end).norm())
        }
    }

    fn length_of(order: &[usize], nodes: &[Vector3<f64>]) -> f64 {
        let mut route = vec![0];
        route.extend_from_slice(order);
        route.push(0);
        route
            .windows(2)
            .map(|w| around_a_wall(nodes[w[0]], nodes[w[1]]).unwrap())
            .sum()
    }

    /// The same tour, every pair measured up front.
    fn eager(nodes: &[Vector3<f64>]) -> Vec<usize> {
        let n = nodes.len();
        let cost: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| around_a_wall(nodes[i], nodes[j]).unwrap())
                    .collect()
            })
            .collect();
        let mut route = vec![0];
        let mut left: Vec<usize> = (1..n).collect();
        while !left.is_empty() {
            let last = *route.last().unwrap();
            let k = (0..left.len())
                .min_by(|&a, &b| cost[last][left[a]].total_cmp(&cost[last][left[b]]))
                .unwrap();
            route.push(left.remove(k));
        }
        let at = |route: &[usize], i: usize| route[i % route.len()];
        let mut improved = true;
        while improved {
            improved = false;
            for i in 1..n - 1 {
                for j in i + 1..n {
                    let (a, b) = (at(&route, i - 1), at(&route, i));
                    let (c, d) = (at(&route, j), at(&route, j + 1));
                    if cost[a][c] + cost[b][d] - cost[a][b] - cost[c][d] < -1e-9 {
                        route[i..=j].reverse();
                        improved = true;
                    }
                }
            }
        }
        route[1..].to_vec()
    }

    #[test]
    fn lazy_legs_give_the_tour_all_pairs_give_measuring_fewer() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..20 {
            let nodes: Vec<Vector3<f64>> = (0..40)
                .map(|_| Vector3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), 0.0))
                .collect();
            let mut legs = Legs::new(&nodes, around_a_wall);
            let order = tour(&mut legs).unwrap();
            let expected = eager(&nodes);
            assert!(
                (length_of(&order, &nodes) - length_of(&expected, &nodes)).abs() < 1e-9,
                "lazy {} against all pairs {}",
                length_of(&order, &nodes),
                length_of(&expected, &nodes)
            );
            assert!(legs.measured() < 40 * 39 / 2);
        }
    }

    #[test]
    fn an_unreachable_node_gives_no_tour() {
        let nodes = [Vector3::zeros(), Vector3::x(), Vector3::y()];
        let mut legs = Legs::new(&nodes, |a, b| {
            (b.y < 0.5 && a.y < 0.5).then(|| (b - a).norm())
        });
        assert_eq!(tour(&mut legs), None);
    }
}
