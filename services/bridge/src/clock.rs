//! The offset between two hosts' monotonic clocks, NTP-style, from the bridge's own pings.
//!
//! Each bridge answers `react/<run>/_clock/<host>` with its clock, and asks the others
//! about once a second. A ping sent at `t0` and answered at `t2` (this host's clock) with
//! the peer's `t1` gives the offset `t1 − (t0 + t2) / 2`, right within half the round trip
//! `t2 − t0` whatever the two directions' delays. Of the last few pings the one with the
//! shortest round trip is kept: queueing only ever lengthens a round trip.

use std::collections::VecDeque;
use std::time::Duration;

use shared_types::monotonic_ns;
use zenoh::Wait;
use zenoh::query::ConsolidationMode;
use zenoh::sample::Locality;

use crate::Error;

/// How many recent pings the estimate is chosen from.
const WINDOW: usize = 16;
/// Pings at start-up come this often, until the window is full; then once a second.
pub const FIRST_PINGS: Duration = Duration::from_millis(100);
pub const PINGS: Duration = Duration::from_secs(1);

fn clock_key(run_id: &str, host: &str) -> String {
    format!("react/{run_id}/_clock/{host}")
}

/// One answered ping, all times in ns: `sent` and `received` on this host's clock, `remote`
/// on the peer's.
#[derive(Debug, Clone, PartialEq)]
pub struct Pong {
    pub peer: String,
    pub sent: u64,
    pub remote: u64,
    pub received: u64,
}

impl Pong {
    /// The peer's clock minus this host's, and the round trip.
    pub fn offset_and_round_trip(&self) -> (i64, u64) {
        let midpoint = self.sent as i128 + (self.received as i128 - self.sent as i128) / 2;
        let offset = (self.remote as i128 - midpoint) as i64;
        (offset, self.received.saturating_sub(self.sent))
    }
}

/// The estimate of one peer's offset.
#[derive(Debug, Default)]
pub struct Estimate {
    recent: VecDeque<(i64, u64)>,
    pings: u32,
}

impl Estimate {
    pub fn add(&mut self, pong: &Pong) {
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(pong.offset_and_round_trip());
        self.pings += 1;
    }

    /// The offset and round trip of the recent ping with the shortest round trip.
    pub fn best(&self) -> Option<(i64, u64)> {
        self.recent.iter().copied().min_by_key(|&(_, rtt)| rtt)
    }

    pub fn pings(&self) -> u32 {
        self.pings
    }

    pub fn warmed_up(&self) -> bool {
        self.recent.len() >= WINDOW / 2
    }
}

/// Answers pings on this host's key with its clock, from a thread that ends with the session.
pub fn answer(session: &zenoh::Session, run_id: &str, host: &str) -> Result<(), Error> {
    let key = clock_key(run_id, host);
    let queryable = session
        .declare_queryable(key.clone())
        .wait()
        .map_err(|e| Error::zenoh(format!("queryable {key}"), e))?;
    std::thread::Builder::new()
        .name("clock".into())
        .spawn(move || {
            while let Ok(query) = queryable.recv() {
                let now = monotonic_ns().to_le_bytes().to_vec();
                // Under this host's own key, not the query's `*`: it names the peer.
                let _ = query.reply(key.clone(), now).wait();
            }
        })
        .map_err(|e| Error::Receiver(e.to_string()))?;
    Ok(())
}

/// Pings every other host of the run; each answer goes to `on_pong`.
pub fn ping(
    session: &zenoh::Session,
    run_id: &str,
    host: &str,
    on_pong: impl Fn(Pong) + Send + Sync + 'static,
) -> Result<(), Error> {
    let own = clock_key(run_id, host);
    let prefix = clock_key(run_id, "");
    let sent = monotonic_ns();
    session
        .get(clock_key(run_id, "*"))
        // Each answer as it comes, and none from this host: a reply held back until the
        // others are in would be timed late.
        .consolidation(ConsolidationMode::None)
        .allowed_destination(Locality::Remote)
        .timeout(PINGS)
        .callback(move |reply| {
            let received = monotonic_ns();
            let Ok(sample) = reply.result() else { return };
            let key = sample.key_expr().as_str();
            let bytes = sample.payload().to_bytes();
            let (Some(peer), Ok(remote)) =
                (key.strip_prefix(&prefix), <[u8; 8]>::try_from(&bytes[..]))
            else {
                return;
            };
            if key != own {
                on_pong(Pong {
                    peer: peer.to_string(),
                    sent,
                    remote: u64::from_le_bytes(remote),
                    received,
                });
            }
        })
        .wait()
        .map_err(|e| Error::zenoh("pinging the other hosts", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ping to a peer whose clock is `offset` ahead, `out` ns on the way there and `back`
    /// ns on the way back, sent at `at` on this host's clock.
    fn pong(at: u64, offset: i64, out: u64, back: u64) -> Pong {
        Pong {
            peer: "vehicle".into(),
            sent: at,
            remote: (at + out).wrapping_add_signed(offset),
            received: at + out + back,
        }
    }

    #[test]
    fn a_symmetric_ping_gives_the_offset_exactly_either_way() {
        for offset in [1_000_000_000, -1_000_000_000, 0, 123_456_789] {
            let (estimate, rtt) =
                pong(5_000_000_000, offset, 40_000, 40_000).offset_and_round_trip();
            assert_eq!(estimate, offset);
            assert_eq!(rtt, 80_000);
        }
    }

    #[test]
    fn the_shortest_round_trip_wins_and_is_right_within_half_of_it() {
        let offset = 1_000_000_000;
        let mut estimate = Estimate::default();
        // Seeded queueing delays, one way longer than the other, as on a loaded link.
        let mut rng = shared_types::rng::SplitMix64::new(7);
        for k in 0..40u64 {
            let out = 20_000 + (rng.unit() * 2e6) as u64;
            let back = 20_000 + (rng.unit() * 5e5) as u64;
            estimate.add(&pong(k * 1_000_000_000, offset, out, back));
        }
        let (best, rtt) = estimate.best().unwrap();
        assert!(
            (best - offset).unsigned_abs() <= rtt / 2,
            "{best} vs {offset} (rtt {rtt})"
        );
        assert_eq!(estimate.pings(), 40);
        assert!(estimate.warmed_up());
    }
}
