//! Many shortest paths to one goal, as Algorithm 3 asks them: one from every pivot it tries.
//!
//! One A* search runs *backwards*, from the goal's lattice node, and is kept between queries.
//! A query for a new start retargets it: the open list is re-keyed with the distance to the
//! new start as heuristic, and the search goes on from where it stopped. Nodes it closed hold
//! their exact cost-to-go (a consistent heuristic never closes a node early, whichever target
//! it aimed at), so they stay closed; a start already closed costs nothing. The search grows
//! only as far as the starts asked for so far need: a cost-to-go field from the goal, built
//! on demand and shared by every pivot.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::Vector3;
use react_sdf::sdf::SdfRef;

use crate::lattice::{Lattice, Node};
use crate::shortest::{PathError, pull_strings, pull_taut};

/// Shortest paths with clearance from any start to one goal, sharing the work between them.
pub struct PathsTo<'a> {
    lattice: Lattice<'a>,
    goal: Vector3<f64>,
    /// The backward search, once a start needed the lattice.
    search: Option<BackwardSearch>,
}

impl<'a> PathsTo<'a> {
    /// Paths to `goal` keeping `clearance`; fails if the goal is off the map or too close to
    /// a surface.
    pub fn new(
        field: &'a SdfRef<'a>,
        goal: Vector3<f64>,
        clearance: f64,
    ) -> Result<Self, PathError> {
        let lattice = Lattice::new(field, clearance);
        lattice.check_goal(goal)?;
        Ok(PathsTo {
            lattice,
            goal,
            search: None,
        })
    }

    /// An any-angle path from `start` to the goal: the lattice path, string-pulled. Its
    /// segments keep the clearance; its bends are not yet on the clearance surface.
    pub fn rough_from(&mut self, start: Vector3<f64>) -> Result<Vec<Vector3<f64>>, PathError> {
        self.lattice.check_start(start)?;
        if self.lattice.sees(start, self.goal) {
            return Ok(vec![start, self.goal]);
        }
        let from = self.lattice.nearest(start).ok_or(PathError::Unreachable)?;
        self.started()?;
        let (lattice, search) = (&self.lattice, self.search.as_mut().expect("started"));
        if !search.reach(lattice, from) {
            return Err(PathError::Unreachable);
        }
        let mut points = vec![start];
        points.extend(search.way_to_root(from).map(|n| lattice.at(n)));
        points.push(self.goal);
        Ok(pull_strings(&points, |a, b| lattice.sees(a, b)))
    }

    /// The cost-to-go field at lattice node `node`: the length of the shortest lattice path
    /// from it to the goal's node (m), `None` if there is none.
    pub fn cost_to_go(&mut self, node: Node) -> Result<Option<f64>, PathError> {
        self.started()?;
        let search = self.search.as_mut().expect("started");
        Ok(search
            .reach(&self.lattice, node)
            .then(|| search.cost[node as usize]))
    }

    /// The lattice the paths are searched on.
    pub fn lattice(&self) -> &Lattice<'a> {
        &self.lattice
    }

    /// Starts the backward search from the goal's lattice node, if it is not running.
    fn started(&mut self) -> Result<(), PathError> {
        if self.search.is_none() {
            let root = self
                .lattice
                .nearest(self.goal)
                .ok_or(PathError::Unreachable)?;
            self.search = Some(BackwardSearch::new(self.lattice.node_count(), root));
        }
        Ok(())
    }

    /// `path` pulled taut (see [`pull_taut`]).
    pub fn taut(&self, path: Vec<Vector3<f64>>) -> Vec<Vector3<f64>> {
        pull_taut(&self.lattice, path)
    }
}

/// An open-list entry: estimated total cost (µm) first, so the heap pops the cheapest.
type Open = Reverse<(u64, Node)>;

/// A* from `root`, retargetable.
struct BackwardSearch {
    root: Node,
    /// Cost from the root (m), valid where `parent` is set.
    cost: Vec<f64>,
    /// One plus the node a node was reached from; 0 while unreached.
    parent: Vec<u32>,
    closed: Vec<bool>,
    open: BinaryHeap<Open>,
    target: Option<Node>,
}

impl BackwardSearch {
    fn new(nodes: usize, root: Node) -> Self {
        let mut search = BackwardSearch {
            root,
            cost: vec![0.0; nodes],
            parent: vec![0; nodes],
            closed: vec![false; nodes],
            open: BinaryHeap::new(),
            target: None,
        };
        search.parent[root as usize] = root + 1;
        search.open.push(Reverse((0, root)));
        search
    }

    /// Searches until `target` is closed; false if it cannot be reached.
    fn reach(&mut self, lattice: &Lattice, target: Node) -> bool {
        if self.closed[target as usize] {
            return true;
        }
        let goal = lattice.at(target);
        let key = |cost: f64, n: Node| ((cost + (lattice.at(n) - goal).norm()) * 1e6) as u64;
        if self.target != Some(target) {
            self.target = Some(target);
            // Re-key the open nodes for the new target, one entry each.
            let mut open: Vec<Node> = self.open.drain().map(|Reverse((_, n))| n).collect();
            open.sort_unstable();
            open.dedup();
            self.open = open
                .into_iter()
                .filter(|&n| !self.closed[n as usize])
                .map(|n| Reverse((key(self.cost[n as usize], n), n)))
                .collect();
        }
        while let Some(Reverse((_, n))) = self.open.pop() {
            if self.closed[n as usize] {
                continue;
            }
            self.closed[n as usize] = true;
            if n == target {
                return true;
            }
            let here = self.cost[n as usize];
            lattice.for_each_neighbour(n, |m, length| {
                let i = m as usize;
                let cost = here + length;
                if !self.closed[i] && (self.parent[i] == 0 || cost < self.cost[i]) {
                    self.cost[i] = cost;
                    self.parent[i] = n + 1;
                    self.open.push(Reverse((key(cost, m), m)));
                }
            });
        }
        false
    }

    /// The nodes from `n` (closed) back to the root, both included.
    fn way_to_root(&self, n: Node) -> impl Iterator<Item = Node> + '_ {
        std::iter::successors(Some(n), |&m| {
            (m != self.root).then(|| self.parent[m as usize] - 1)
        })
    }
}
