//! The blocking event loop every service runs.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use iceoryx2_bb_posix::signal::SignalHandler;

use super::{Bus, BusError, MapPublisher, MapSubscriber, Message, Publisher, Subscriber};

/// How often every node tells the orchestrator it is alive.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(250);

/// Something whose arrivals wake the loop.
pub trait WakeSource {
    fn wake_listener(&self) -> Option<&Listener<ipc::Service>>;
}

/// A latched publisher that delivers its history when a new subscriber asks.
pub trait ServesHistory<S: Service = ipc::Service> {
    fn connect_listener(&self) -> Option<&Listener<S>>;
    fn serve(&self) -> Result<(), BusError>;
}

impl<T: Message> WakeSource for Subscriber<T> {
    fn wake_listener(&self) -> Option<&Listener<ipc::Service>> {
        self.listener()
    }
}

impl WakeSource for MapSubscriber {
    fn wake_listener(&self) -> Option<&Listener<ipc::Service>> {
        Some(self.listener())
    }
}

impl<T: Message, S: Service> ServesHistory<S> for Publisher<T, S> {
    fn connect_listener(&self) -> Option<&Listener<S>> {
        Publisher::connect_listener(self)
    }
    fn serve(&self) -> Result<(), BusError> {
        Publisher::serve(self)
    }
}

impl<S: Service> ServesHistory<S> for MapPublisher<S> {
    fn connect_listener(&self) -> Option<&Listener<S>> {
        Some(MapPublisher::connect_listener(self))
    }
    fn serve(&self) -> Result<(), BusError> {
        MapPublisher::serve(self)
    }
}

/// The graph's spin budget, handed down by the orchestrator (`[graph] spin_us`).
fn spin_from_env() -> Option<Duration> {
    std::env::var(crate::namespace::SPIN_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .filter(|&us| us > 0)
        .map(Duration::from_micros)
}

/// What a callback may fail with; the loop ends and hands it back. Any error of the bus or
/// of a node's own crate converts into it with `?`, and so does it into a service body's
/// `anyhow::Result` (a boxed `dyn Error` would not: anyhow takes only sized errors).
pub type LoopError = anyhow::Error;

/// Why the loop called back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WakeReason {
    /// Once, before the first wait: the place to send initial messages.
    Started,
    /// At least one watched subscriber has new messages (poll them all).
    Messages,
    /// The period set with [`EventLoop::tick_every`] elapsed.
    Tick,
    /// The deadline set with [`Wake::set_deadline`] passed.
    Deadline,
}

/// What the callback sees on each wake-up.
#[derive(Debug)]
pub struct Wake {
    pub reason: WakeReason,
    deadline: Option<Instant>,
}

impl Wake {
    /// Asks for a [`WakeReason::Deadline`] call at `at` (replacing any earlier deadline),
    /// unless cleared first. Messages arriving before it do not cancel it.
    pub fn set_deadline(&mut self, at: Instant) {
        self.deadline = Some(at);
    }

    pub fn clear_deadline(&mut self) {
        self.deadline = None;
    }
}

/// Whether the loop goes on after a callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Why the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// SIGINT or SIGTERM.
    Signal,
    /// The callback returned [`Flow::Stop`].
    Stopped,
}

/// A blocking loop over a WaitSet: wakes on messages, ticks and deadlines, sends heartbeats,
/// serves latched topics and notices termination signals.
pub struct EventLoop<'a> {
    bus: &'a Bus,
    sources: Vec<&'a Listener<ipc::Service>>,
    latched: Vec<&'a dyn ServesHistory>,
    tick: Option<Duration>,
    spin: Option<Duration>,
}

impl<'a> EventLoop<'a> {
    pub(super) fn new(bus: &'a Bus) -> Self {
        EventLoop {
            bus,
            sources: Vec::new(),
            latched: Vec::new(),
            tick: None,
            spin: spin_from_env(),
        }
    }

    /// After handling messages, polls for the next one for up to `budget` (yielding the CPU
    /// between polls) before blocking. Trades a little CPU during bursts for skipping the
    /// wake-up latency of a sleeping core; an idle loop still blocks.
    pub fn spin(mut self, budget: Duration) -> Self {
        self.spin = (!budget.is_zero()).then_some(budget);
        self
    }

    /// Polls the watched listeners until one has an event or `budget` (capped by `timeout`)
    /// ran out. Returns whether messages arrived.
    fn spin_for(&self, budget: Duration, timeout: Duration) -> Result<bool, BusError> {
        let until = Instant::now() + budget.min(timeout);
        loop {
            let mut arrived = false;
            for listener in &self.sources {
                let events = listener
                    .try_wait(|_| {})
                    .map_err(|e| BusError::new("listener", "wake-up", e))?;
                arrived |= events > 0;
            }
            if arrived {
                return Ok(true);
            }
            if Instant::now() >= until {
                return Ok(false);
            }
            std::thread::yield_now();
        }
    }

    /// Wakes the loop when `source` receives a message. Polled topics (heartbeats) have no
    /// wake-ups and are ignored here.
    pub fn wake_on(mut self, source: &'a dyn WakeSource) -> Self {
        if let Some(listener) = source.wake_listener() {
            self.sources.push(listener);
        }
        self
    }

    /// Serves late subscribers of a latched publisher from this loop.
    pub fn serve(mut self, publisher: &'a dyn ServesHistory) -> Self {
        if publisher.connect_listener().is_some() {
            self.latched.push(publisher);
        }
        self
    }

    /// Calls back with [`WakeReason::Tick`] every `period`.
    pub fn tick_every(mut self, period: Duration) -> Self {
        self.tick = Some(period);
        self
    }

    /// Runs until a termination signal, until the callback returns [`Flow::Stop`], or until
    /// it fails (the error is returned).
    pub fn run(
        self,
        mut on_wake: impl FnMut(&mut Wake) -> Result<Flow, LoopError>,
    ) -> Result<Exit, LoopError> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| BusError::new("waitset", self.bus.node_id(), e))?;
        let attach = |l: &'a Listener<ipc::Service>| {
            waitset
                .attach_notification(l)
                .map_err(|e| BusError::new("waitset attach", self.bus.node_id(), e))
        };
        let source_guards = self
            .sources
            .iter()
            .map(|l| attach(l))
            .collect::<Result<Vec<_>, _>>()?;
        let latched_guards = self
            .latched
            .iter()
            .map(|p| attach(p.connect_listener().expect("filtered in serve()")))
            .collect::<Result<Vec<_>, _>>()?;
        // The WaitSet refuses to wait with nothing attached; the heartbeat interval is always
        // there, and it also bounds how late a termination signal is noticed.
        let _heartbeat_guard = waitset
            .attach_interval(HEARTBEAT_PERIOD)
            .map_err(|e| BusError::new("waitset attach", self.bus.node_id(), e))?;

        let mut wake = Wake {
            reason: WakeReason::Started,
            deadline: None,
        };
        self.bus.send_heartbeat()?;
        let mut next_heartbeat = Instant::now() + HEARTBEAT_PERIOD;
        let mut next_tick = self.tick.map(|p| Instant::now() + p);
        let mut handled_messages = false;
        if on_wake(&mut wake)? == Flow::Stop {
            return Ok(Exit::Stopped);
        }

        loop {
            let now = Instant::now();
            let wake_at = [Some(next_heartbeat), next_tick, wake.deadline]
                .into_iter()
                .flatten()
                .min()
                .expect("the heartbeat is always scheduled");
            let timeout = wake_at.saturating_duration_since(now);

            let Some(messages) = self.wait(
                &waitset,
                &source_guards,
                &latched_guards,
                handled_messages,
                timeout,
            )?
            else {
                return Ok(Exit::Signal);
            };
            handled_messages = messages;

            let now = Instant::now();
            if now >= next_heartbeat {
                self.bus.send_heartbeat()?;
                next_heartbeat = now + HEARTBEAT_PERIOD;
            }
            let due = self.due(now, messages, &mut next_tick, &mut wake);
            for reason in due.into_iter().flatten() {
                wake.reason = reason;
                if on_wake(&mut wake)? == Flow::Stop {
                    return Ok(Exit::Stopped);
                }
            }
        }
    }

    /// Waits for the next wake-up, polling for a while first if messages were just handled,
    /// else blocking on the WaitSet for up to `timeout`, and serves the latched topics' late
    /// subscribers. Returns whether messages arrived; `None` on a termination signal.
    fn wait(
        &self,
        waitset: &WaitSet<ipc::Service>,
        source_guards: &[WaitSetGuard<'_, '_, ipc::Service>],
        latched_guards: &[WaitSetGuard<'_, '_, ipc::Service>],
        handled_messages: bool,
        timeout: Duration,
    ) -> Result<Option<bool>, BusError> {
        let mut history_asked = false;
        // Right after handling messages, the next one is likely close behind: poll for it
        // a little before paying for a blocking wake-up (tens of µs on an idle vCPU).
        let mut messages = match self.spin {
            Some(budget) if handled_messages => self.spin_for(budget, timeout)?,
            _ => false,
        };
        if messages {
            if SignalHandler::termination_requested() {
                return Ok(None);
            }
        } else {
            let mut failure = None;
            let result = waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        for (guard, listener) in source_guards.iter().zip(&self.sources) {
                            if id.has_event_from(guard) {
                                messages = true;
                                if let Err(e) = listener.try_wait(|_| {}) {
                                    failure = Some(BusError::new("listener", "wake-up", e));
                                }
                            }
                        }
                        if latched_guards.iter().any(|g| id.has_event_from(g)) {
                            history_asked = true;
                        }
                        CallbackProgression::Continue
                    },
                    timeout,
                )
                .map_err(|e| BusError::new("waitset wait", self.bus.node_id(), e))?;
            if let Some(e) = failure {
                return Err(e);
            }
            if matches!(
                result,
                WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt
            ) {
                return Ok(None);
            }
        }
        if history_asked {
            for publisher in &self.latched {
                publisher.serve()?;
            }
        }
        Ok(Some(messages))
    }

    /// Why to call back at `now`, in order: messages, the tick (scheduling the next one in
    /// `next_tick`) and the deadline (clearing it from `wake`).
    fn due(
        &self,
        now: Instant,
        messages: bool,
        next_tick: &mut Option<Instant>,
        wake: &mut Wake,
    ) -> [Option<WakeReason>; 3] {
        // No allocation on this path: it runs for every message.
        let mut due = [None; 3];
        if messages {
            due[0] = Some(WakeReason::Messages);
        }
        if let (Some(at), Some(period)) = (*next_tick, self.tick)
            && now >= at
        {
            due[1] = Some(WakeReason::Tick);
            // Skip missed ticks rather than bursting to catch up.
            let mut next = at + period;
            while next <= now {
                next += period;
            }
            *next_tick = Some(next);
        }
        if wake.deadline.is_some_and(|at| now >= at) {
            wake.deadline = None;
            due[2] = Some(WakeReason::Deadline);
        }
        due
    }
}
