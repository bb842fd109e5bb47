//! Fault injection for `react run --chaos SEED`: kills (SIGKILL) or stalls (SIGSTOP) the
//! graph's nodes at random times, so that restarts and state recovery are exercised on
//! purpose rather than waited for.
//!
//! Faults come at exponentially distributed intervals of wall time after the mission clock
//! starts. A fault only lands while every node is running and ready: faults do not pile up
//! on a graph that is still recovering from the last one, so every fault is one recovery to
//! be survived. The victim is drawn from a shuffled bag of all the graph's nodes, refilled
//! when empty, so that a dozen faults reach every service about equally rather than by luck.
//! The recorder is never a victim: it is the run's record of the faults, not a service.
//! Everything is drawn from the seed, so a seed names one sequence of faults.

use std::time::{Duration, Instant};

use shared_types::rng::SplitMix64;

use crate::Error;

/// What `--chaos` and its options ask for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChaosOptions {
    pub seed: u64,
    /// Mean wall time between faults.
    pub mean_interval: Duration,
    /// The fraction of faults that stall the node (SIGSTOP, until its liveness deadline
    /// kills it) instead of killing it at once.
    pub stall_fraction: f64,
    /// Stop injecting after this many faults.
    pub max_faults: Option<u32>,
}

impl ChaosOptions {
    pub fn check(&self) -> Result<(), Error> {
        if self.mean_interval.is_zero() {
            return Err(Error::ChaosInterval);
        }
        if !(0.0..=1.0).contains(&self.stall_fraction) {
            return Err(Error::ChaosStall {
                fraction: self.stall_fraction,
            });
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    Kill,
    Stall,
}

impl Fault {
    pub fn signal(self) -> libc::c_int {
        match self {
            Fault::Kill => libc::SIGKILL,
            Fault::Stall => libc::SIGSTOP,
        }
    }
}

/// The fault schedule of one run.
pub struct Chaos {
    options: ChaosOptions,
    rng: SplitMix64,
    next_at: Option<Instant>,
    bag: Vec<usize>,
    injected: u32,
}

impl Chaos {
    pub fn new(options: ChaosOptions) -> Self {
        Chaos {
            options,
            rng: SplitMix64::new(options.seed),
            next_at: None,
            bag: Vec::new(),
            injected: 0,
        }
    }

    pub fn injected(&self) -> u32 {
        self.injected
    }

    /// The fault due at `now`, if any: which of `nodes` (indices into the graph) and how.
    /// `whole` says whether every node is running and ready; `eligible(i)` whether node `i`
    /// may be a victim at all (the recorder and finished nodes may not).
    pub fn due(
        &mut self,
        now: Instant,
        nodes: usize,
        whole: bool,
        eligible: impl Fn(usize) -> bool,
    ) -> Option<(usize, Fault)> {
        if self
            .options
            .max_faults
            .is_some_and(|max| self.injected >= max)
        {
            return None;
        }
        let next_at = match self.next_at {
            Some(at) => at,
            None => {
                let at = now + self.interval();
                *self.next_at.insert(at)
            }
        };
        if now < next_at || !whole {
            return None;
        }
        let victim = self.next_victim(nodes, &eligible)?;
        self.injected += 1;
        self.next_at = Some(now + self.interval());
        let fault = if self.rng.unit() < self.options.stall_fraction {
            Fault::Stall
        } else {
            Fault::Kill
        };
        Some((victim, fault))
    }

    fn interval(&mut self) -> Duration {
        // Exponential: memoryless, as independent failures are.
        let u = self.rng.unit().max(1e-12);
        self.options.mean_interval.mul_f64(-u.ln())
    }

    fn next_victim(&mut self, nodes: usize, eligible: &impl Fn(usize) -> bool) -> Option<usize> {
        // Two passes at most: the rest of this bag, then a fresh one.
        for _ in 0..2 {
            while let Some(index) = self.bag.pop() {
                if eligible(index) {
                    return Some(index);
                }
            }
            self.bag = (0..nodes).filter(|&i| eligible(i)).collect();
            // Fisher-Yates.
            for i in (1..self.bag.len()).rev() {
                let j = self.rng.below(i + 1);
                self.bag.swap(i, j);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(seed: u64) -> ChaosOptions {
        ChaosOptions {
            seed,
            mean_interval: Duration::from_millis(100),
            stall_fraction: 0.25,
            max_faults: Some(60),
        }
    }

    /// Runs the schedule for a simulated minute with every node eligible except `skip`.
    fn schedule(seed: u64, skip: usize) -> Vec<(u64, usize, Fault)> {
        let mut chaos = Chaos::new(options(seed));
        let start = Instant::now();
        let mut faults = Vec::new();
        for ms in 0..60_000u64 {
            let now = start + Duration::from_millis(ms);
            if let Some((victim, fault)) = chaos.due(now, 7, true, |i| i != skip) {
                faults.push((ms, victim, fault));
            }
        }
        faults
    }

    #[test]
    fn a_seed_names_one_schedule_and_every_bag_reaches_every_eligible_node_once() {
        let faults = schedule(3, 0);
        assert_eq!(faults, schedule(3, 0));
        assert_ne!(faults, schedule(4, 0));
        assert_eq!(faults.len(), 60, "capped at --chaos-faults");
        for round in faults.chunks(6) {
            let mut victims: Vec<usize> = round.iter().map(|f| f.1).collect();
            victims.sort();
            assert_eq!(victims, vec![1, 2, 3, 4, 5, 6], "a bag is a permutation");
        }
        let stalls = faults.iter().filter(|f| f.2 == Fault::Stall).count();
        assert!((5..=25).contains(&stalls), "{stalls} stalls of 60 at 25 %");
        // Exponential intervals of mean 100 ms: the mean of 60 lies well within 60..160 ms.
        let mean = faults.last().unwrap().0 as f64 / 60.0;
        assert!((60.0..160.0).contains(&mean), "mean interval {mean} ms");
    }

    #[test]
    fn no_fault_lands_while_the_graph_is_recovering_or_on_an_ineligible_node() {
        let mut chaos = Chaos::new(options(1));
        let start = Instant::now();
        let late = start + Duration::from_secs(60);
        assert_eq!(chaos.due(start, 3, true, |_| true), None, "not due yet");
        assert_eq!(chaos.due(late, 3, false, |_| true), None, "graph not whole");
        assert_eq!(
            chaos.due(late, 3, true, |_| false),
            None,
            "no eligible node"
        );
        assert!(
            chaos.due(late, 3, true, |_| true).is_some(),
            "due once whole"
        );
        assert_eq!(chaos.injected(), 1);
    }
}
