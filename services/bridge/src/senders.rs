//! The publishers one imported topic is sent on when each sender on the other host gets a
//! publisher of its own: a reader tells the senders apart by publisher.

use std::collections::HashMap;
use std::time::{Duration, Instant};

/// A publisher unused for this long may give its place to a new sender: by then every
/// reader on this host has taken what it sent.
pub const IDLE: Duration = Duration::from_secs(1);

/// One publisher per sender, by the sender's id, at most `limit` at once. A node on the
/// other host that restarts is a new sender each time; its old publisher, never used
/// again, would otherwise hold one of the topic's publisher places for good, and a node
/// restarted often enough would at last leave none for anyone.
pub struct Senders<P> {
    limit: usize,
    ports: HashMap<u128, (P, Instant)>,
}

impl<P> Senders<P> {
    pub fn new(limit: usize) -> Self {
        Senders {
            limit: limit.max(1),
            ports: HashMap::new(),
        }
    }

    /// The publisher of `sender`, used at `now`. A new sender's is made with `open`; at the
    /// limit the publisher used longest ago, if idle for [`IDLE`], is first handed to
    /// `retire` (to be dropped), so that its place is free. Past the limit with none idle
    /// the new one is opened anyway, and the bus says whether the topic has room.
    pub fn publisher<E>(
        &mut self,
        sender: u128,
        now: Instant,
        open: impl FnOnce() -> Result<P, E>,
        retire: impl FnOnce(P),
    ) -> Result<&P, E> {
        if !self.ports.contains_key(&sender) {
            if self.ports.len() >= self.limit
                && let Some((&oldest, &(_, used))) =
                    self.ports.iter().min_by_key(|(_, (_, used))| *used)
                && now.saturating_duration_since(used) >= IDLE
                && let Some((port, _)) = self.ports.remove(&oldest)
            {
                retire(port);
            }
            self.ports.insert(sender, (open()?, now));
        }
        let (port, used) = self.ports.get_mut(&sender).expect("inserted above");
        *used = now;
        Ok(port)
    }

    #[cfg(test)]
    fn len(&self) -> usize {
        self.ports.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Opens publishers numbered in order, and keeps the retired ones.
    #[derive(Default)]
    struct Bus {
        opened: u32,
        retired: Vec<u32>,
    }

    fn send(senders: &mut Senders<u32>, bus: &mut Bus, sender: u128, at: Instant) -> u32 {
        let opened = &mut bus.opened;
        let retired = &mut bus.retired;
        *senders
            .publisher::<()>(
                sender,
                at,
                || {
                    *opened += 1;
                    Ok(*opened)
                },
                |p| retired.push(p),
            )
            .unwrap()
    }

    #[test]
    fn a_sender_keeps_its_publisher() {
        let mut senders = Senders::new(4);
        let mut bus = Bus::default();
        let t = Instant::now();
        assert_eq!(send(&mut senders, &mut bus, 7, t), 1);
        assert_eq!(send(&mut senders, &mut bus, 8, t), 2);
        assert_eq!(send(&mut senders, &mut bus, 7, t + IDLE * 10), 1);
        assert_eq!(senders.len(), 2);
        assert!(bus.retired.is_empty());
    }

    /// A node restarted a hundred times takes no more than the limit of places, each new
    /// sender taking the place of the one that went quiet longest ago.
    #[test]
    fn a_sender_restarted_many_times_takes_no_more_than_the_limit() {
        let mut senders = Senders::new(4);
        let mut bus = Bus::default();
        let t = Instant::now();
        // Three senders that stay.
        for s in 0..3 {
            send(&mut senders, &mut bus, s, t);
        }
        for restart in 0..100u32 {
            let at = t + IDLE * 2 * (restart + 1);
            for s in 0..3 {
                send(&mut senders, &mut bus, s, at);
            }
            send(&mut senders, &mut bus, 1_000 + u128::from(restart), at);
            assert!(senders.len() <= 4, "{} publishers", senders.len());
        }
        // The three that stay were never retired: the restarted one's publishers were.
        assert_eq!(bus.retired.len(), 99);
        assert!(bus.retired.iter().all(|p| *p > 3), "{:?}", bus.retired);
    }

    /// A publisher that sent within [`IDLE`] is not retired: a reader may not have taken
    /// its message yet. The new sender is opened beside it, and the bus decides.
    #[test]
    fn a_recent_sender_is_not_retired() {
        let mut senders = Senders::new(2);
        let mut bus = Bus::default();
        let t = Instant::now();
        send(&mut senders, &mut bus, 1, t);
        send(&mut senders, &mut bus, 2, t);
        send(&mut senders, &mut bus, 3, t + IDLE / 2);
        assert_eq!(senders.len(), 3);
        assert!(bus.retired.is_empty());
        // Once the first two are idle, a fourth sender takes the place of one of them.
        send(&mut senders, &mut bus, 3, t + IDLE * 2);
        send(&mut senders, &mut bus, 4, t + IDLE * 2);
        assert_eq!(bus.retired.len(), 1);
        assert!(bus.retired[0] <= 2);
    }
}
