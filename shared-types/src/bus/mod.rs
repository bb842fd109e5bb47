//! The typed bus: iceoryx2 nodes, publishers, subscribers and the blocking event loop, all
//! within one run's [`Namespace`].
//!
//! A service's `main` opens a [`Bus`], creates its ports from the [topic table](crate::topics)
//! and hands them to an [`EventLoop`], which blocks on an iceoryx2 WaitSet (no busy polling),
//! sends the node's heartbeats, serves late joiners of latched topics and returns when the
//! process is asked to terminate.

mod error;
mod event_loop;
mod map;
mod orphan;
mod publisher;
pub mod raw;
mod subscriber;

use std::cell::Cell;

use iceoryx2::prelude::*;

pub use error::BusError;
pub use event_loop::{EventLoop, Exit, Flow, LoopError, Wake, WakeReason, WakeSource};
pub use map::{MapPublisher, MapSubscriber, MapView, decode_map_message, encode_map_message};
pub use publisher::Publisher;
pub use subscriber::Subscriber;

use crate::layout::PlainBytes;
use crate::messages::{NodeHeartbeat, encode_node_id};
use crate::namespace::{NODE_ID_ENV, Namespace, SUPERVISED_ENV};
use crate::stamp::{Stamp, Stamped};
use crate::topics::{GRAPH_HEARTBEAT, Topic};

/// A message that can travel on the bus.
pub trait Message: std::fmt::Debug + ZeroCopySend + PlainBytes + Stamped {}
impl<T: std::fmt::Debug + ZeroCopySend + PlainBytes + Stamped> Message for T {}

/// The ports of a bus that may be moved to and shared between threads, each behind a mutex.
/// They interoperate with the ports of every other process's bus: only the locking differs.
/// A bridge's imports publish from Zenoh's own callback threads with them, with no hand-off
/// to the thread that made them.
pub type ThreadSafe = ipc_threadsafe::Service;

/// One process's connection to the graph. Its ports belong to the thread that made them,
/// unless it is a `Bus<ThreadSafe>`.
pub struct Bus<S: Service = ipc::Service> {
    node: Node<S>,
    namespace: Namespace,
    node_id: String,
    heartbeat: Publisher<NodeHeartbeat, S>,
    heartbeat_seq: Cell<u64>,
    ready: Cell<bool>,
}

impl Bus {
    /// Opens a node called `node_id` in `namespace`.
    pub fn open(node_id: &str, namespace: &Namespace) -> Result<Bus, BusError> {
        Bus::open_as(node_id, namespace)
    }

    /// Opens the node a graph process is meant to be: namespace and node id from the
    /// environment the orchestrator sets, `default_id` and the `default` namespace otherwise.
    ///
    /// Under the orchestrator, the process also exits on its own once the orchestrator is gone.
    pub fn from_env(default_id: &str) -> Result<Bus, BusError> {
        let namespace = Namespace::from_env()
            .map_err(|e| BusError::new("namespace", "REACT_NAMESPACE", e))?
            .unwrap_or_else(|| Namespace::new("default").expect("'default' is a valid run id"));
        let node_id = std::env::var(NODE_ID_ENV).unwrap_or_else(|_| default_id.to_string());
        Bus::open_supervised(&node_id, &namespace)
    }

    /// As [`Bus::open`]; under the orchestrator, the process also exits on its own once the
    /// orchestrator is gone.
    pub fn open_supervised(node_id: &str, namespace: &Namespace) -> Result<Bus, BusError> {
        if std::env::var_os(SUPERVISED_ENV).is_some() {
            orphan::exit_when_orphaned();
        }
        Bus::open(node_id, namespace)
    }

    /// A subscriber on `topic`. On a latched topic it asks the publisher for its history.
    pub fn subscriber<T: Message>(&self, topic: &Topic<T>) -> Result<Subscriber<T>, BusError> {
        subscriber::create(&self.node, &self.namespace, topic)
    }

    /// A subscriber of the SDF map.
    pub fn map_subscriber(&self) -> Result<MapSubscriber, BusError> {
        map::create_subscriber(&self.node, &self.namespace)
    }

    /// An event loop over this bus.
    pub fn event_loop(&self) -> EventLoop<'_> {
        EventLoop::new(self)
    }
}

impl<S: Service> Bus<S> {
    /// Opens a node called `node_id` in `namespace`, its ports of kind `S`.
    pub fn open_as(node_id: &str, namespace: &Namespace) -> Result<Bus<S>, BusError> {
        let config = namespace.iceoryx_config();
        let name = NodeName::new(node_id).map_err(|e| BusError::new("node name", node_id, e))?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .create::<S>()
            .map_err(|e| BusError::new("node", node_id, e))?;
        let heartbeat = publisher::create(&node, namespace, &GRAPH_HEARTBEAT)?;
        Ok(Bus {
            node,
            namespace: namespace.clone(),
            node_id: node_id.to_string(),
            heartbeat,
            heartbeat_seq: Cell::new(0),
            ready: Cell::new(false),
        })
    }

    pub fn namespace(&self) -> &Namespace {
        &self.namespace
    }

    pub fn node_id(&self) -> &str {
        &self.node_id
    }

    /// A publisher on `topic`.
    pub fn publisher<T: Message>(&self, topic: &Topic<T>) -> Result<Publisher<T, S>, BusError> {
        publisher::create(&self.node, &self.namespace, topic)
    }

    /// The publisher of the SDF map, able to send grids of up to `max_voxels` voxels.
    pub fn map_publisher(&self, max_voxels: usize) -> Result<MapPublisher<S>, BusError> {
        map::create_publisher(&self.node, &self.namespace, max_voxels)
    }

    /// Reports this node ready: the orchestrator starts the mission clock once every node is.
    pub fn set_ready(&self) -> Result<(), BusError> {
        self.ready.set(true);
        self.send_heartbeat()
    }

    pub(crate) fn send_heartbeat(&self) -> Result<(), BusError> {
        let seq = self.heartbeat_seq.get() + 1;
        self.heartbeat_seq.set(seq);
        let state = if self.ready.get() {
            NodeHeartbeat::STATE_READY
        } else {
            NodeHeartbeat::STATE_STARTING
        };
        self.heartbeat.send(&NodeHeartbeat {
            stamp: Stamp::new(seq, 0, 0),
            node_id: encode_node_id(&self.node_id),
            pid: std::process::id(),
            state,
        })
    }

    /// The underlying iceoryx2 node, for what the typed bus does not cover.
    pub fn node(&self) -> &Node<S> {
        &self.node
    }
}

pub(crate) fn service_name(namespace: &Namespace, topic: &str) -> Result<ServiceName, BusError> {
    let full = namespace.service_name(topic);
    ServiceName::new(&full).map_err(|e| BusError::new("service name", &full, e))
}

/// The event service that carries "a sample was sent" wake-ups of `topic`.
pub(crate) fn data_event_name(namespace: &Namespace, topic: &str) -> Result<ServiceName, BusError> {
    service_name(namespace, topic)
}

/// The event service on which a latched topic's new subscribers ask for its history.
pub(crate) fn connect_event_name(
    namespace: &Namespace,
    topic: &str,
) -> Result<ServiceName, BusError> {
    service_name(namespace, &format!("{topic}.connect"))
}

pub(crate) fn open_event<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, BusError> {
    node.service_builder(name)
        .event()
        .max_notifiers(16)
        .max_listeners(16)
        .max_nodes(64)
        .open_or_create()
        .map_err(|e| BusError::new("event service", name.as_str(), e))
}

/// A port of the event service `name`, made by `create` (a notifier or a listener, `what`);
/// errors name `topic`, the topic the service serves.
pub(crate) fn event_port<S: Service, P, E: std::fmt::Debug>(
    node: &Node<S>,
    name: &ServiceName,
    topic: &str,
    what: &'static str,
    create: impl FnOnce(&iceoryx2::service::port_factory::event::PortFactory<S>) -> Result<P, E>,
) -> Result<P, BusError> {
    create(&open_event(node, name)?).map_err(|e| BusError::new(what, topic, e))
}
