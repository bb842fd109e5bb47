//! Type-erased access to every topic of the table, by name: what the recorder and the
//! replayer need to move exact message bytes without knowing the types.

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;

use super::event_loop::{ServesHistory, WakeSource};
use super::{
    Bus, BusError, MapPublisher, MapSubscriber, Message, Publisher, Subscriber, ThreadSafe,
    decode_map_message, encode_map_message,
};
use crate::layout::{HasLayout, Scalar, TypeLayout};
use crate::messages::*;
use crate::topics::{self, Topic, TopicVisitor};

/// Receives the exact bytes of a topic's messages.
pub trait RawSubscriber: WakeSource {
    /// Calls `sink` with the sending publisher's id and the bytes of every queued message,
    /// oldest first; returns the count.
    fn drain(&self, sink: &mut dyn FnMut(u128, &[u8])) -> Result<usize, BusError>;
}

/// Sends exact message bytes on a topic.
pub trait RawPublisher<S: Service = ipc::Service>: ServesHistory<S> {
    fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError>;
    /// The id a subscriber sees as the origin of this publisher's messages
    /// ([`RawSubscriber::drain`]): what lets a bridge tell its own sends from the graph's.
    fn id(&self) -> u128;
}

type OpenSubscriber =
    fn(&Bus, &'static str, topics::Qos) -> Result<Box<dyn RawSubscriber>, BusError>;
type OpenPublisher = fn(&Bus, &'static str, topics::Qos) -> Result<Box<dyn RawPublisher>, BusError>;
/// A publisher that may be used from any thread.
pub type SharedPublisher = Box<dyn RawPublisher<ThreadSafe> + Send>;
type OpenSharedPublisher =
    fn(&Bus<ThreadSafe>, &'static str, topics::Qos) -> Result<SharedPublisher, BusError>;

/// One topic of the table, with its type erased.
pub struct AnyTopic {
    pub name: &'static str,
    pub layout: fn() -> TypeLayout,
    qos: topics::Qos,
    subscribe: OpenSubscriber,
    publish: OpenPublisher,
    publish_shared: OpenSharedPublisher,
}

impl AnyTopic {
    /// Whether a late subscriber is handed the last message(s) sent.
    pub fn latched(&self) -> bool {
        self.qos.history > 0
    }

    /// Whether each message supersedes the one before ([`topics::Qos::stream`]).
    pub fn is_stream(&self) -> bool {
        self.qos.stream
    }

    /// How many publishers the topic allows at once.
    pub fn max_publishers(&self) -> usize {
        self.qos.max_publishers
    }

    pub fn subscribe(&self, bus: &Bus) -> Result<Box<dyn RawSubscriber>, BusError> {
        (self.subscribe)(bus, self.name, self.qos)
    }

    pub fn publish(&self, bus: &Bus) -> Result<Box<dyn RawPublisher>, BusError> {
        (self.publish)(bus, self.name, self.qos)
    }

    /// A publisher of the topic that any thread may send on.
    pub fn publish_shared(&self, bus: &Bus<ThreadSafe>) -> Result<SharedPublisher, BusError> {
        (self.publish_shared)(bus, self.name, self.qos)
    }
}

impl<T: Message> RawSubscriber for Subscriber<T> {
    fn drain(&self, sink: &mut dyn FnMut(u128, &[u8])) -> Result<usize, BusError> {
        let mut count = 0;
        while let Some(sample) = self.receive()? {
            sink(sample.origin().value(), sample.payload().as_bytes());
            count += 1;
        }
        Ok(count)
    }
}

impl<T: Message, S: Service> RawPublisher<S> for Publisher<T, S> {
    fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError> {
        Publisher::send_bytes(self, bytes)
    }

    fn id(&self) -> u128 {
        Publisher::id(self)
    }
}

impl RawSubscriber for MapSubscriber {
    fn drain(&self, sink: &mut dyn FnMut(u128, &[u8])) -> Result<usize, BusError> {
        match self.receive()? {
            Some(map) => {
                sink(
                    map.origin(),
                    &encode_map_message(map.header(), map.values()),
                );
                Ok(1)
            }
            None => Ok(0),
        }
    }
}

impl<S: Service> RawPublisher<S> for MapPublisher<S> {
    fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError> {
        let (header, values) = decode_map_message(bytes)
            .map_err(|e| BusError::new("message size", topics::MAP_SDF.name, e))?;
        self.send_exact(&header, |grid| grid.copy_from_slice(&values))
    }

    fn id(&self) -> u128 {
        MapPublisher::id(self)
    }
}

fn fixed<T: Message + HasLayout>(topic: &Topic<T>) -> AnyTopic {
    AnyTopic {
        name: topic.name,
        layout: T::type_layout,
        qos: topic.qos,
        subscribe: |bus, name, qos| Ok(Box::new(bus.subscriber(&Topic::<T>::new(name, qos))?)),
        publish: |bus, name, qos| Ok(Box::new(bus.publisher(&Topic::<T>::new(name, qos))?)),
        publish_shared: |bus, name, qos| Ok(Box::new(bus.publisher(&Topic::<T>::new(name, qos))?)),
    }
}

/// The layout of the map topic: the header, then the `f32` grid.
pub fn map_layout() -> TypeLayout {
    TypeLayout {
        type_name: "react::SdfMap".to_string(),
        trailing: Some(Scalar::F32),
        ..SdfHeader::layout()
    }
}

/// Every topic of the table, in the order of the table.
pub fn all_topics() -> Vec<AnyTopic> {
    struct Collect(Vec<AnyTopic>);
    impl TopicVisitor for Collect {
        fn visit<T: Message + HasLayout>(&mut self, topic: &Topic<T>) {
            self.0.push(fixed(topic));
        }
    }
    let mut all = Collect(Vec::new());
    topics::visit_fixed_topics(&mut all);
    all.0.push(AnyTopic {
        name: topics::MAP_SDF.name,
        layout: map_layout,
        qos: topics::Qos::LATCHED,
        subscribe: |bus, _, _| Ok(Box::new(bus.map_subscriber()?)),
        publish: |bus, _, _| Ok(Box::new(bus.map_publisher(1)?)),
        publish_shared: |bus, _, _| Ok(Box::new(bus.map_publisher(1)?)),
    });
    all.0
}

/// The topic of the table called `name`.
pub fn find_topic(name: &str) -> Option<AnyTopic> {
    all_topics().into_iter().find(|t| t.name == name)
}

impl WakeSource for Box<dyn RawSubscriber> {
    fn wake_listener(&self) -> Option<&Listener<ipc::Service>> {
        (**self).wake_listener()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-tick topics are streams, which a bridge may send best effort; what must
    /// arrive (plans, commands, the map, obstacle points, the event log) is not.
    #[test]
    fn the_per_tick_topics_are_streams_and_nothing_else_is() {
        let streams: Vec<_> = all_topics()
            .into_iter()
            .filter(AnyTopic::is_stream)
            .map(|t| t.name)
            .collect();
        assert_eq!(
            streams,
            [
                "rov/state",
                "tether/path",
                "planner/reference",
                "control/wrench",
                "sim/coverage",
                "sim/tether_truth",
                "graph/heartbeat",
            ]
        );
    }
}
