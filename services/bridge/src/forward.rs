//! Moving messages between this host's iceoryx2 bus and Zenoh, byte for byte.
//!
//! - [`Export`]: a topic published on this host and read on another; each message goes out
//!   under its key with its [`Envelope`]. A latched topic's last message is also kept and
//!   served to late joiners through a queryable on the same key.
//! - [`Imports`]: topics read on this host and published on another, sent on this host's bus
//!   from Zenoh's callbacks as they were sent on theirs, stamp included; a thread of their
//!   own asks for latched topics, serves their late joiners and measures the clocks.

use std::cell::{Cell, RefCell};
use std::collections::{HashSet, VecDeque};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use shared_types::bus::ThreadSafe;
use shared_types::bus::raw::{AnyTopic, RawSubscriber, SharedPublisher, find_topic};
use shared_types::topics::{GRAPH_CLOCK, GRAPH_EVENTS, MAP_SDF};
use shared_types::{Bus, ClockOffset, Namespace, PlainBytes, Stamp};
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority, Reliability};
use zenoh::sample::Locality;

use crate::clock;
use crate::envelope::{ENVELOPE_BYTES, Envelope, layout_digest, pack, unpack};
use crate::link::{key, layout_key};
use crate::senders::Senders;
use crate::{Dedup, Error};

/// The ids of the publishers the receiving thread sends on: their messages are not
/// exported (sending them back would echo them forever).
pub type Own = Arc<Mutex<HashSet<u128>>>;

/// A message as it travels: its bytes on the wire and its envelope.
type Wire = (Vec<u8>, [u8; ENVELOPE_BYTES]);

fn topic(name: &str) -> Result<AnyTopic, Error> {
    find_topic(name).ok_or_else(|| Error::UnknownTopic {
        topic: name.to_string(),
    })
}

/// The map is large and rare: it crosses behind the streams.
fn is_map(topic: &AnyTopic) -> bool {
    topic.name == MAP_SDF.name
}

/// A topic whose last message a host that joins late is handed: one that keeps a history on
/// the bus and is not a stream (a stream keeps its last message for a subscriber that
/// restarts on the same host; across hosts the next one comes within a tick).
fn is_latched(topic: &AnyTopic) -> bool {
    topic.latched() && !topic.is_stream()
}

/// Messages from this size on cross compressed: the map, and the tethers, whose fixed
/// layout is mostly unused node slots. A 53 kB tether at 20 Hz would take 8.5 Mbit/s of a
/// tether modem's 20.
const COMPRESS_FROM_BYTES: usize = 4096;

/// One topic going out.
pub struct Export {
    topic: AnyTopic,
    subscriber: Box<dyn RawSubscriber>,
    publisher: zenoh::pubsub::Publisher<'static>,
    layout: u64,
    incarnation: u64,
    seq: Cell<u64>,
    /// Latched topics: the last message, for late joiners.
    latest: Option<Arc<Mutex<Option<Wire>>>>,
    /// The event log's topic: its unsent and recent events.
    log: Option<RefCell<EventLog>>,
}

/// The events of the graph on their way to the other host. Those not sent wait while no
/// other host listens; those sent are sent again every second for a while, since a message
/// Zenoh took while the link was cut can be lost. The receiving bridge delivers each once.
struct EventLog {
    /// By send time: a new subscriber gets a publisher's history only with the publisher's
    /// next event, and after it.
    unsent: VecDeque<(u64, Wire)>,
    /// When the newest unsent event came: they go out once none came for [`EVENTS_SETTLE`],
    /// so that a history arriving behind a newer event goes out before it.
    arrived_at: Instant,
    recent: VecDeque<Wire>,
    resent_at: Instant,
}

/// Which pass over the exports this is: the last, at exit, sends the unsent events without
/// waiting for them to settle, since nothing comes after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    Running,
    Last,
}

/// Events held for a host that is not there, at most: a link down for minutes, with a
/// node restarting every second, stays within it.
const UNSENT_LIMIT: usize = 4096;
/// Events sent again, at most: the newest.
const RECENT_LIMIT: usize = 64;
const RESEND_EVERY: Duration = Duration::from_secs(1);
const EVENTS_SETTLE: Duration = Duration::from_millis(50);

/// The graph's events are a log, not a stream: an event from a host whose link is down
/// (a restart, the failsafe holding station) must still reach the recording when it
/// returns. A state that old would only mislead, so streams are not held back.
fn keeps_backlog(topic: &AnyTopic) -> bool {
    topic.name == GRAPH_EVENTS.name
}

impl Export {
    pub fn open(
        bus: &Bus,
        session: &zenoh::Session,
        run_id: &str,
        name: &str,
        incarnation: u64,
        streams_best_effort: bool,
    ) -> Result<Export, Error> {
        let topic = topic(name)?;
        let subscriber = topic.subscribe(bus)?;
        let key = key(run_id, name);
        let priority = if is_map(&topic) {
            Priority::DataLow
        } else {
            Priority::RealTime
        };
        let publisher = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .priority(priority)
            .express(!is_map(&topic))
            // A stream's next message soon replaces one lost: over a UDP link, if the graph
            // gives one, a lost packet costs that message alone. Latched topics, commands and
            // the event log are not replaced, so they stay reliable. Over TCP alone streams
            // stay reliable too: TCP sends every packet again anyway, and Zenoh drops a
            // best-effort message its queue has no room for, which a lockstep graph's bursts
            // would hit.
            .reliability(if streams_best_effort && topic.is_stream() {
                Reliability::BestEffort
            } else {
                Reliability::Reliable
            })
            // Only to other hosts: this bridge's own subscribers would take it back.
            .allowed_destination(Locality::Remote)
            .wait()
            .map_err(|e| Error::zenoh(format!("publisher {key}"), e))?;
        let latest = is_latched(&topic)
            .then(|| serve_latest(session, key))
            .transpose()?;
        let layout_json =
            serde_json::to_vec(&(topic.layout)()).expect("a layout always serialises");
        serve(
            session,
            layout_key(run_id, name),
            Arc::new(Mutex::new(Some((layout_json, [0; ENVELOPE_BYTES])))),
        )?;
        Ok(Export {
            layout: layout_digest(&topic),
            log: keeps_backlog(&topic).then(|| {
                RefCell::new(EventLog {
                    unsent: VecDeque::new(),
                    arrived_at: Instant::now(),
                    recent: VecDeque::new(),
                    resent_at: Instant::now(),
                })
            }),
            topic,
            subscriber,
            publisher,
            incarnation,
            seq: Cell::new(0),
            latest,
        })
    }

    pub fn subscriber(&self) -> &dyn RawSubscriber {
        &*self.subscriber
    }

    pub fn topic(&self) -> &'static str {
        self.topic.name
    }

    /// Sends every queued message but those that `own` publishers of this bridge sent
    /// (imported ones: sending them back would echo them forever). Returns the count sent.
    pub fn forward(&self, own: &Own, pass: Pass) -> Result<usize, Error> {
        let mut outgoing = Vec::new();
        self.subscriber.drain(&mut |origin, bytes| {
            // Read as each message is: a publisher the receiving thread has just made for a
            // new sender is already in the set.
            if !own.lock().expect("never poisoned").contains(&origin) {
                outgoing.push((origin, bytes.to_vec()));
            }
        })?;
        for (origin, bytes) in &outgoing {
            self.seq.set(self.seq.get() + 1);
            let envelope = Envelope {
                layout: self.layout,
                incarnation: self.incarnation,
                seq: self.seq.get(),
                size: bytes.len() as u32,
                compressed: bytes.len() >= COMPRESS_FROM_BYTES,
                origin: *origin,
            };
            let wire = (pack(envelope.compressed, bytes)?, envelope.encode());
            match &self.log {
                Some(log) => {
                    let mut log = log.borrow_mut();
                    if log.unsent.len() == UNSENT_LIMIT {
                        tracing::warn!(
                            topic = self.topic.name,
                            "too many unsent: dropping the oldest"
                        );
                        log.unsent.pop_front();
                    }
                    let sent_at = Stamp::from_bytes(&bytes[..std::mem::size_of::<Stamp>()])
                        .map_or(0, |s| s.send_time_ns);
                    log.unsent.push_back((sent_at, wire.clone()));
                    log.arrived_at = Instant::now();
                }
                None => self.put(&wire)?,
            }
            if let Some(latest) = &self.latest {
                *latest.lock().expect("never poisoned: no panics hold it") = Some(wire);
            }
        }
        self.send_events(pass)?;
        Ok(outgoing.len())
    }

    /// Sends the unsent events once another host listens, and the recent ones again every
    /// second.
    fn send_events(&self, pass: Pass) -> Result<(), Error> {
        let Some(log) = &self.log else {
            return Ok(());
        };
        let mut log = log.borrow_mut();
        let resend = log.resent_at.elapsed() >= RESEND_EVERY && !log.recent.is_empty();
        let settled = !log.unsent.is_empty()
            && (pass == Pass::Last || log.arrived_at.elapsed() >= EVENTS_SETTLE);
        if !settled && !resend {
            return Ok(());
        }
        let listened = self
            .publisher
            .matching_status()
            .wait()
            .map_err(|e| Error::zenoh(format!("matching {}", self.topic.name), e))?
            .matching();
        if !listened {
            return Ok(());
        }
        if resend {
            for wire in &log.recent {
                self.put(wire)?;
            }
            log.resent_at = Instant::now();
        }
        if !settled {
            return Ok(());
        }
        log.unsent
            .make_contiguous()
            .sort_by_key(|(sent_at, _)| *sent_at);
        while let Some((_, wire)) = log.unsent.pop_front() {
            self.put(&wire)?;
            if log.recent.len() == RECENT_LIMIT {
                log.recent.pop_front();
            }
            log.recent.push_back(wire);
        }
        Ok(())
    }

    fn put(&self, wire: &Wire) -> Result<(), Error> {
        self.publisher
            .put(wire.0.clone())
            .attachment(wire.1.to_vec())
            .wait()
            .map_err(|e| Error::zenoh(format!("put {}", self.topic.name), e))
    }
}

/// Answers queries on `key` with the last message sent on it, from a thread of its own
/// that ends with the session.
fn serve_latest(session: &zenoh::Session, key: String) -> Result<Arc<Mutex<Option<Wire>>>, Error> {
    let latest: Arc<Mutex<Option<Wire>>> = Arc::default();
    serve(session, key, Arc::clone(&latest))?;
    Ok(latest)
}

/// Answers queries on `key` with what `answer` holds when asked (nothing while it is
/// empty), from a thread of its own that ends with the session.
fn serve(
    session: &zenoh::Session,
    key: String,
    answer: Arc<Mutex<Option<Wire>>>,
) -> Result<(), Error> {
    let queryable = session
        .declare_queryable(key.clone())
        .wait()
        .map_err(|e| Error::zenoh(format!("queryable {key}"), e))?;
    std::thread::Builder::new()
        .name(format!("answers {key}"))
        .spawn(move || {
            while let Ok(query) = queryable.recv() {
                let wire = answer.lock().expect("never poisoned").clone();
                if let Some((payload, envelope)) = wire {
                    let reply = query
                        .reply(query.key_expr().clone(), payload)
                        .attachment(envelope.to_vec())
                        .wait();
                    if let Err(e) = reply {
                        tracing::warn!(key = %key, "answering a query: {e}");
                    }
                }
            }
        })
        .map_err(|e| Error::Receiver(e.to_string()))?;
    Ok(())
}

/// The topics coming in: delivered by Zenoh's callbacks, with a thread for the latched
/// topics' requests and late joiners and for the clocks.
pub struct Imports {
    thread: Option<std::thread::JoinHandle<Result<(), Error>>>,
    stop: Arc<std::sync::atomic::AtomicBool>,
    pub own: Own,
}

/// How often late-joiner answers for latched topics not yet received are asked for again,
/// and how long a latched publisher's late subscribers may wait to be served.
const LATCHED_RETRY: Duration = Duration::from_secs(1);
const SERVE_EVERY: Duration = Duration::from_millis(50);

impl Imports {
    /// Starts receiving `names` of run `run_id` into `namespace` as iceoryx2 node `node_id`;
    /// with this host's name, also pings the other hosts and publishes their clocks'
    /// offsets on `graph/clock`.
    pub fn start(
        session: &zenoh::Session,
        run_id: &str,
        namespace: &Namespace,
        node_id: &str,
        names: &[String],
        host: Option<&str>,
    ) -> Result<Imports, Error> {
        let (ready_tx, ready_rx) = mpsc::channel();
        let own = Own::default();
        let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let receiver = Receiver {
            session: session.clone(),
            run_id: run_id.to_string(),
            namespace: namespace.clone(),
            node_id: node_id.to_string(),
            names: names.to_vec(),
            host: host.map(str::to_string),
            stop: Arc::clone(&stop),
            own: Arc::clone(&own),
        };
        let thread = std::thread::Builder::new()
            .name("imports".into())
            .spawn(move || receiver.run(ready_tx))
            .map_err(|e| Error::Receiver(e.to_string()))?;
        let mut imports = Imports {
            thread: Some(thread),
            stop,
            own,
        };
        match ready_rx.recv() {
            Ok(()) => {}
            // The thread failed before its publishers were up: its error says why.
            Err(_) => {
                return Err(imports.finish().err().unwrap_or(Error::Receiver(
                    "it ended before opening its publishers".into(),
                )));
            }
        }
        Ok(imports)
    }

    /// Whether the receiving thread has stopped (with an error: it runs until told to stop).
    pub fn has_stopped(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Stops the thread and returns how it ended.
    pub fn finish(&mut self) -> Result<(), Error> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(Error::Receiver("it panicked".into())),
            None => Ok(()),
        }
    }
}

struct Receiver {
    session: zenoh::Session,
    run_id: String,
    namespace: Namespace,
    node_id: String,
    names: Vec<String>,
    host: Option<String>,
    stop: Arc<std::sync::atomic::AtomicBool>,
    own: Own,
}

/// One imported topic on this host's bus.
struct Inbound {
    topic: AnyTopic,
    /// The publisher of the topic; of a topic many publish, one per sender on the other
    /// host, by the sender's id, made as each is first heard.
    publisher: SharedPublisher,
    per_sender: Option<Senders<SharedPublisher>>,
    layout: u64,
    dedup: Dedup,
    /// The event log: the messages delivered already, by sender and content. The other
    /// host's bridge sends recent events again, and a restarted one sends the history it
    /// finds, which holds what its predecessor sent as well as what happened while no
    /// bridge ran.
    delivered: Option<HashSet<(u128, u64)>>,
    /// Latched topics: when a late-joiner answer was last asked for; `None` once one came.
    asked: Option<Instant>,
}

/// Events remembered as delivered, at most; far more than a mission's.
const DELIVERED_LIMIT: usize = 1 << 16;

/// Where arrivals go: this host's bus and the imported topics' publishers. Zenoh's callback
/// threads deliver into it themselves, each holding the lock: handing each message to a
/// thread of the bus's own would cost one more wake-up per message, as much as the rest of
/// the hop on a loaded machine.
struct Delivery {
    bus: Bus<ThreadSafe>,
    inbound: Vec<Inbound>,
    own: Own,
    /// The first error a delivery met: the receiving thread stops with it.
    failed: Option<Error>,
}

type SharedDelivery = Arc<Mutex<Delivery>>;

/// Delivers one message from Zenoh for the topic at `index` of the imports.
fn arrive(delivery: &Mutex<Delivery>, index: usize, sample: &zenoh::sample::Sample) {
    let mut delivery = delivery.lock().expect("never poisoned");
    if delivery.failed.is_some() {
        return;
    }
    let Delivery {
        bus,
        inbound,
        own,
        failed,
    } = &mut *delivery;
    let attachment = sample.attachment().map(|a| a.to_bytes());
    let payload = sample.payload().to_bytes();
    if let Err(e) = deliver(
        &mut inbound[index],
        &payload,
        attachment.as_deref().unwrap_or_default(),
        bus,
        own,
    ) {
        *failed = Some(e);
    }
}

impl Receiver {
    fn run(self, ready: mpsc::Sender<()>) -> Result<(), Error> {
        let bus = Bus::<ThreadSafe>::open_as(&self.node_id, &self.namespace)?;
        let mut inbound = Vec::with_capacity(self.names.len());
        for name in &self.names {
            let topic = topic(name)?;
            inbound.push(Inbound {
                publisher: topic.publish_shared(&bus)?,
                // Half the topic's places, the rest being this host's own publishers'.
                per_sender: (topic.max_publishers() > MANY_PUBLISHERS || keeps_backlog(&topic))
                    .then(|| Senders::new(topic.max_publishers() / 2)),
                layout: layout_digest(&topic),
                dedup: Dedup::default(),
                delivered: keeps_backlog(&topic).then(HashSet::new),
                asked: is_latched(&topic).then(|| Instant::now() - LATCHED_RETRY),
                topic,
            });
        }
        self.own
            .lock()
            .expect("never poisoned")
            .extend(inbound.iter().map(|i| i.publisher.id()));
        let mut clocks = self.clocks(&bus, &inbound)?;
        let delivery: SharedDelivery = Arc::new(Mutex::new(Delivery {
            bus,
            inbound,
            own: Arc::clone(&self.own),
            failed: None,
        }));
        let _ = ready.send(());
        let subscribers = self.subscribe(&delivery)?;
        let (tx, rx) = mpsc::channel::<clock::Pong>();
        let mut last_serve = Instant::now();
        while !self.stop.load(std::sync::atomic::Ordering::Relaxed) {
            self.ask_latched(&delivery)?;
            if let Some(clocks) = &mut clocks {
                clocks.ping_if_due(&self.session, &self.run_id, &tx)?;
            }
            match rx.recv_timeout(SERVE_EVERY) {
                Ok(pong) => {
                    if let Some(clocks) = &mut clocks {
                        clocks.on_pong(&pong)?;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            if last_serve.elapsed() >= SERVE_EVERY {
                let mut delivery = delivery.lock().expect("never poisoned");
                if let Some(e) = delivery.failed.take() {
                    return Err(e);
                }
                for port in &delivery.inbound {
                    port.publisher.serve()?;
                }
                last_serve = Instant::now();
            }
        }
        drop(subscribers);
        Ok(())
    }

    /// One Zenoh subscriber per imported topic, each delivering what arrives.
    fn subscribe(
        &self,
        delivery: &SharedDelivery,
    ) -> Result<Vec<zenoh::pubsub::Subscriber<()>>, Error> {
        let names: Vec<&'static str> = (delivery.lock().expect("never poisoned").inbound)
            .iter()
            .map(|i| i.topic.name)
            .collect();
        let mut subscribers = Vec::with_capacity(names.len());
        for (index, name) in names.into_iter().enumerate() {
            let delivery = Arc::clone(delivery);
            let key = key(&self.run_id, name);
            let subscriber = self
                .session
                .declare_subscriber(key.clone())
                .allowed_origin(Locality::Remote)
                .callback(move |sample| arrive(&delivery, index, &sample))
                .wait()
                .map_err(|e| Error::zenoh(format!("subscriber {key}"), e))?;
            subscribers.push(subscriber);
        }
        Ok(subscribers)
    }

    /// With this host's name: its clock answered to the others, and their offsets measured.
    fn clocks(&self, bus: &Bus<ThreadSafe>, inbound: &[Inbound]) -> Result<Option<Clocks>, Error> {
        let Some(host) = &self.host else {
            return Ok(None);
        };
        clock::answer(&self.session, &self.run_id, host)?;
        let names: Vec<&str> = inbound.iter().map(|i| i.topic.name).collect();
        Ok(Some(Clocks {
            host: host.clone(),
            publisher: bus.publisher(&GRAPH_CLOCK)?,
            imported: names.join(","),
            peers: Default::default(),
            next_ping: Instant::now(),
            sent: 0,
        }))
    }

    /// Asks the other host for the last message of each latched topic not yet received.
    fn ask_latched(&self, delivery: &SharedDelivery) -> Result<(), Error> {
        let mut due = Vec::new();
        for (index, port) in delivery
            .lock()
            .expect("never poisoned")
            .inbound
            .iter_mut()
            .enumerate()
        {
            let Some(asked) = port.asked else { continue };
            if asked.elapsed() >= LATCHED_RETRY {
                port.asked = Some(Instant::now());
                due.push((index, port.topic.name));
            }
        }
        // Asked with the lock released: the answers are delivered under it.
        for (index, name) in due {
            let delivery = Arc::clone(delivery);
            let key = key(&self.run_id, name);
            self.session
                .get(key.clone())
                .allowed_destination(Locality::Remote)
                .timeout(LATCHED_RETRY)
                .callback(move |reply| {
                    if let Ok(sample) = reply.result() {
                        arrive(&delivery, index, sample);
                    }
                })
                .wait()
                .map_err(|e| Error::zenoh(format!("get {key}"), e))?;
        }
        Ok(())
    }
}

/// The other hosts' clocks, as this host's bridge measures them.
struct Clocks {
    host: String,
    publisher: shared_types::bus::Publisher<ClockOffset, ThreadSafe>,
    imported: String,
    peers: std::collections::BTreeMap<String, clock::Estimate>,
    next_ping: Instant,
    sent: u64,
}

impl Clocks {
    fn ping_if_due(
        &mut self,
        session: &zenoh::Session,
        run_id: &str,
        tx: &mpsc::Sender<clock::Pong>,
    ) -> Result<(), Error> {
        if Instant::now() < self.next_ping {
            return Ok(());
        }
        let warming = self.peers.values().all(|e| !e.warmed_up());
        self.next_ping = Instant::now()
            + if warming {
                clock::FIRST_PINGS
            } else {
                clock::PINGS
            };
        let tx = tx.clone();
        clock::ping(session, run_id, &self.host, move |pong| {
            let _ = tx.send(pong);
        })
    }

    /// Adds a ping to its peer's estimate and publishes the estimate.
    fn on_pong(&mut self, pong: &clock::Pong) -> Result<(), Error> {
        let estimate = self.peers.entry(pong.peer.clone()).or_default();
        estimate.add(pong);
        let Some((offset_ns, rtt_ns)) = estimate.best() else {
            return Ok(());
        };
        self.sent += 1;
        let pings = estimate.pings();
        let (imported, peer) = (&self.imported, &pong.peer);
        self.publisher.send_with(|m| {
            m.stamp = shared_types::Stamp::new(self.sent, 0, 0);
            m.offset_ns = offset_ns;
            m.rtt_ns = rtt_ns;
            m.pings = pings;
            m.peer = shared_types::encode_node_id(peer);
            let n = imported.len().min(m.imported.len());
            m.imported[..n].copy_from_slice(&imported.as_bytes()[..n]);
        })?;
        Ok(())
    }
}

/// Topics that allow more publishers than this are sent on by one publisher per sender, as
/// is the event log: a reader tells a sender's messages apart by publisher, and counts the
/// gaps in each one's sequence numbers.
const MANY_PUBLISHERS: usize = 8;

/// Checks one arrival and sends it on this host's bus, unless it was delivered already.
fn deliver(
    port: &mut Inbound,
    payload: &[u8],
    attachment: &[u8],
    bus: &Bus<ThreadSafe>,
    own: &Own,
) -> Result<(), Error> {
    let envelope = Envelope::decode(port.topic.name, attachment)?;
    let bytes = unpack(&port.topic, port.layout, &envelope, payload)?;
    // The event log is sent again on purpose, and told apart by content instead.
    if port.delivered.is_none() && !port.dedup.is_new(&envelope) {
        return Ok(());
    }
    if let Some(delivered) = &mut port.delivered {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        std::hash::Hash::hash(&bytes[..], &mut hasher);
        if delivered.len() == DELIVERED_LIMIT {
            delivered.clear();
        }
        // Every event's bytes hold its send time: equal bytes from one sender are the
        // same event.
        if !delivered.insert((envelope.origin, std::hash::Hasher::finish(&hasher))) {
            return Ok(());
        }
    }
    port.asked = None;
    let publisher = match &mut port.per_sender {
        None => &port.publisher,
        Some(senders) => senders.publisher(
            envelope.origin,
            Instant::now(),
            || {
                let publisher = port.topic.publish_shared(bus)?;
                own.lock().expect("never poisoned").insert(publisher.id());
                Ok::<_, Error>(publisher)
            },
            // Its id stays among this bridge's own: what it sent may still be read back
            // by the exports, and must not cross again.
            drop,
        )?,
    };
    publisher.send_bytes(&bytes)?;
    Ok(())
}
