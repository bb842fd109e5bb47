use iceoryx2::prelude::*;

use super::publisher::open_pubsub;
use super::{BusError, Message, connect_event_name, data_event_name, event_port};
use crate::namespace::Namespace;
use crate::service::Rejections;
use crate::topics::Topic;
use crate::validate::Valid;

type Port<T> = iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>;

/// A received message, read in place in shared memory.
pub type Sample<T> = iceoryx2::sample::Sample<ipc::Service, T, ()>;

/// A typed subscriber.
pub struct Subscriber<T: Message> {
    port: Port<T>,
    /// Wakes the event loop when a publisher sent; `None` on polled topics.
    listener: Option<iceoryx2::port::listener::Listener<ipc::Service>>,
    topic: &'static str,
    rejected: std::cell::RefCell<Rejections>,
}

pub(super) fn create<T: Message>(
    node: &Node<ipc::Service>,
    namespace: &Namespace,
    topic: &Topic<T>,
) -> Result<Subscriber<T>, BusError> {
    let service = open_pubsub(node, namespace, topic)?;
    let port = service
        .subscriber_builder()
        .create()
        .map_err(|e| BusError::new("subscriber", topic.name, e))?;
    let listener = if topic.qos.notify {
        let name = data_event_name(namespace, topic.name)?;
        Some(event_port(node, &name, topic.name, "listener", |events| {
            events.listener_builder().create()
        })?)
    } else {
        None
    };
    if topic.qos.history > 0 {
        request_history(node, namespace, topic.name)?;
    }
    Ok(Subscriber {
        port,
        listener,
        topic: topic.name,
        rejected: std::cell::RefCell::new(Rejections::on(topic.name)),
    })
}

/// Asks the publishers of a latched topic to deliver their history to new subscribers.
pub(super) fn request_history(
    node: &Node<ipc::Service>,
    namespace: &Namespace,
    topic: &str,
) -> Result<(), BusError> {
    let name = connect_event_name(namespace, topic)?;
    let notifier = event_port(node, &name, topic, "notifier", |events| {
        events.notifier_builder().create()
    })?;
    notifier
        .notify()
        .map_err(|e| BusError::new("notify", topic, e))?;
    Ok(())
}

impl<T: Message> Subscriber<T> {
    /// The next queued message, oldest first.
    pub fn receive(&self) -> Result<Option<Sample<T>>, BusError> {
        self.port
            .receive()
            .map_err(|e| BusError::new("receive", self.topic, e))
    }

    /// The next queued message that is valid, oldest first. One that is not (a NaN from a
    /// foreign peer, a count beyond the capacity) is logged with the running total of
    /// rejections and skipped: the service goes on with its last good input.
    pub fn receive_valid(&self) -> Result<Option<Sample<T>>, BusError>
    where
        T: Valid,
    {
        while let Some(sample) = self.receive()? {
            match sample.problem() {
                Some(why) => self.rejected.borrow_mut().reject(sample.stamp().seq, &why),
                None => return Ok(Some(sample)),
            }
        }
        Ok(None)
    }

    /// Drains the queue and returns a copy of the newest message, if any arrived.
    pub fn latest(&self) -> Result<Option<T>, BusError> {
        let mut newest = None;
        while let Some(sample) = self.receive()? {
            newest = Some(*sample.payload());
        }
        Ok(newest)
    }

    pub fn topic(&self) -> &'static str {
        self.topic
    }

    pub(super) fn listener(&self) -> Option<&iceoryx2::port::listener::Listener<ipc::Service>> {
        self.listener.as_ref()
    }
}
