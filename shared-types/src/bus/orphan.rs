//! Supervised processes leave when their orchestrator does.
//!
//! The orchestrator sets `PR_SET_PDEATHSIG` to SIGTERM in every child, so the normal case is a
//! clean exit through the event loop. This watchdog covers what that misses: a parent that
//! died between fork and prctl, or a main loop stuck in computation that never reaches the
//! WaitSet to notice the signal. Either way the process is gone within about 0.7 s.

use std::time::Duration;

const POLL: Duration = Duration::from_millis(100);
/// Time the event loop gets to exit cleanly after the parent died.
const GRACE: Duration = Duration::from_millis(500);

pub(crate) fn exit_when_orphaned() {
    // SAFETY: getppid has no preconditions.
    let parent = unsafe { libc::getppid() };
    let spawned = std::thread::Builder::new()
        .name("orphan-watchdog".into())
        .spawn(move || {
            loop {
                std::thread::sleep(POLL);
                // SAFETY: as above.
                if unsafe { libc::getppid() } != parent {
                    std::thread::sleep(GRACE);
                    // SAFETY: _exit ends the process without running destructors in other
                    // threads that may be stuck; the next run's sweep removes what is left.
                    unsafe { libc::_exit(70) };
                }
            }
        });
    if let Err(e) = spawned {
        eprintln!("warning: cannot start the orphan watchdog: {e}");
    }
}
