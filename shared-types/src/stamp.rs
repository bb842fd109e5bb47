//! The common stamp at the start of every message, and the clock it is read from.

use iceoryx2::prelude::ZeroCopySend;

use crate::fixed_layout;

fixed_layout! {
    #[layout(type_name = "react::Stamp", size = 32, align = 8)]
    /// Sequence and timing of one message.
    ///
    /// With the stamp alone, a recording tells the latency of every hop of the graph and of the
    /// whole `rov/state` → `control/wrench` path: follow `cause_seq` back to the state that
    /// triggered a message and subtract the send times.
    pub struct Stamp {
        /// Per-publisher sequence number; for `rov/state` the sim's tick.
        pub seq: u64,
        /// Mission time (ns since the mission clock started).
        pub mission_time_ns: u64,
        /// System-wide monotonic clock at send (ns), filled in by the bus.
        pub send_time_ns: u64,
        /// The `rov/state` sequence number that caused this message (0 if none).
        pub cause_seq: u64,
    }
}

impl Stamp {
    /// A stamp for message `seq` at `mission_time_ns`, caused by state `cause_seq`.
    /// `send_time_ns` is filled in when the bus sends it.
    pub fn new(seq: u64, mission_time_ns: u64, cause_seq: u64) -> Self {
        Stamp {
            seq,
            mission_time_ns,
            send_time_ns: 0,
            cause_seq,
        }
    }
}

/// For tests of graphs that span hosts only: an offset (ns, may be negative) added to
/// [`monotonic_ns`] in every process that has it, so that two hosts on one machine have
/// clocks as far apart as two computers' and the bridges' estimate of it can be checked.
pub const TEST_CLOCK_OFFSET_ENV: &str = "REACT_TEST_CLOCK_OFFSET_NS";

fn test_clock_offset() -> i64 {
    static OFFSET: std::sync::OnceLock<i64> = std::sync::OnceLock::new();
    *OFFSET.get_or_init(|| {
        std::env::var(TEST_CLOCK_OFFSET_ENV)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    })
}

/// Nanoseconds on `CLOCK_MONOTONIC`, which every process on the machine shares, so send times
/// from different processes can be subtracted (plus the test offset, if one is set).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always available on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64).wrapping_add_signed(test_clock_offset())
}

/// Messages that start with a [`Stamp`].
pub trait Stamped {
    fn stamp(&self) -> &Stamp;
    fn stamp_mut(&mut self) -> &mut Stamp;
}

macro_rules! impl_stamped {
    ($($t:ty),* $(,)?) => {
        $(impl $crate::stamp::Stamped for $t {
            fn stamp(&self) -> &$crate::stamp::Stamp {
                &self.stamp
            }
            fn stamp_mut(&mut self) -> &mut $crate::stamp::Stamp {
                &mut self.stamp
            }
        })*
    };
}
pub(crate) use impl_stamped;
