use std::mem::MaybeUninit;

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;

use super::{BusError, Message, connect_event_name, data_event_name, event_port, service_name};
use crate::namespace::Namespace;
use crate::stamp::monotonic_ns;
use crate::topics::{Qos, Topic};

type Port<T, S> = iceoryx2::port::publisher::Publisher<S, T, ()>;

/// A typed publisher. Sending stamps the monotonic send time and wakes the subscribers.
pub struct Publisher<T: Message, S: Service = ipc::Service> {
    port: Port<T, S>,
    notifier: Option<iceoryx2::port::notifier::Notifier<S>>,
    /// Latched topics: new subscribers ask for the history here (see [`Publisher::serve`]).
    connect_listener: Option<iceoryx2::port::listener::Listener<S>>,
    topic: &'static str,
}

pub(super) fn create<T: Message, S: Service>(
    node: &Node<S>,
    namespace: &Namespace,
    topic: &Topic<T>,
) -> Result<Publisher<T, S>, BusError> {
    let service = open_pubsub(node, namespace, topic)?;
    let port = service
        .publisher_builder()
        .max_loaned_samples(1)
        .create()
        .map_err(|e| BusError::new("publisher", topic.name, e))?;
    let (notify, latched) = (topic.qos.notify, topic.qos.history > 0);
    let notifier = notify
        .then(|| {
            let name = data_event_name(namespace, topic.name)?;
            event_port(node, &name, topic.name, "notifier", |events| {
                events.notifier_builder().create()
            })
        })
        .transpose()?;
    let connect_listener = latched
        .then(|| {
            let name = connect_event_name(namespace, topic.name)?;
            event_port(node, &name, topic.name, "listener", |events| {
                events.listener_builder().create()
            })
        })
        .transpose()?;
    Ok(Publisher {
        port,
        notifier,
        connect_listener,
        topic: topic.name,
    })
}

pub(super) fn open_pubsub<T: Message, S: Service>(
    node: &Node<S>,
    namespace: &Namespace,
    topic: &Topic<T>,
) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, T, ()>, BusError> {
    let Qos {
        history,
        buffer,
        max_publishers,
        max_subscribers,
        max_nodes,
        notify: _,
        stream: _,
    } = topic.qos;
    node.service_builder(&service_name(namespace, topic.name)?)
        .publish_subscribe::<T>()
        .history_size(history)
        .subscriber_max_buffer_size(buffer)
        .subscriber_max_borrowed_samples(2)
        .max_publishers(max_publishers)
        .max_subscribers(max_subscribers)
        .max_nodes(max_nodes)
        .open_or_create()
        .map_err(|e| BusError::new("topic", topic.name, e))
}

impl<T: Message, S: Service> Publisher<T, S> {
    /// Sends a copy of `value`, with the send time stamped.
    pub fn send(&self, value: &T) -> Result<(), BusError> {
        self.send_with(|slot| *slot = *value)
    }

    /// Sends a message built in place in shared memory: `fill` gets an all-zero message.
    /// Large messages (plans, tether paths) are never copied through the stack this way.
    pub fn send_with(&self, fill: impl FnOnce(&mut T)) -> Result<(), BusError> {
        let mut sample = self.loan_zeroed()?;
        fill(sample.payload_mut());
        sample.payload_mut().stamp_mut().send_time_ns = monotonic_ns();
        self.finish(sample)
    }

    /// Sends exactly `bytes`, stamp included, as a replay does. Fails if the length is not
    /// the message size.
    pub fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError> {
        let value = T::from_bytes(bytes).ok_or_else(|| {
            BusError::new(
                "message size",
                self.topic,
                format!("{} bytes, expected {}", bytes.len(), size_of::<T>()),
            )
        })?;
        let sample = self
            .port
            .loan_uninit()
            .map_err(|e| BusError::new("loan", self.topic, e))?;
        self.finish(sample.write_payload(value))
    }

    fn loan_zeroed(&self) -> Result<iceoryx2::sample_mut::SampleMut<S, T, ()>, BusError> {
        let mut sample = self
            .port
            .loan_uninit()
            .map_err(|e| BusError::new("loan", self.topic, e))?;
        let slot: &mut MaybeUninit<T> = sample.payload_mut();
        // SAFETY: T is plain data (`PlainBytes`), for which all-zero bytes are a valid value.
        unsafe {
            slot.as_mut_ptr().write_bytes(0, 1);
            Ok(sample.assume_init())
        }
    }

    fn finish(&self, sample: iceoryx2::sample_mut::SampleMut<S, T, ()>) -> Result<(), BusError> {
        sample
            .send()
            .map_err(|e| BusError::new("send", self.topic, e))?;
        self.wake_subscribers()
    }

    fn wake_subscribers(&self) -> Result<(), BusError> {
        if let Some(notifier) = &self.notifier {
            notifier
                .notify()
                .map_err(|e| BusError::new("notify", self.topic, e))?;
        }
        Ok(())
    }

    /// Delivers the history to subscribers that joined since the last send. The event loop
    /// calls this when a new subscriber of a latched topic asks; a publisher that sends once
    /// and then idles would otherwise never reach a late joiner.
    pub fn serve(&self) -> Result<(), BusError> {
        let Some(listener) = &self.connect_listener else {
            return Ok(());
        };
        let asked = listener
            .try_wait(|_| {})
            .map_err(|e| BusError::new("listener", self.topic, e))?;
        if asked > 0 {
            self.port
                .update_connections()
                .map_err(|e| BusError::new("update connections", self.topic, e))?;
            self.wake_subscribers()?;
        }
        Ok(())
    }

    pub(super) fn connect_listener(&self) -> Option<&iceoryx2::port::listener::Listener<S>> {
        self.connect_listener.as_ref()
    }

    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// The origin subscribers see on this publisher's messages.
    pub fn id(&self) -> u128 {
        self.port.id().value()
    }
}
