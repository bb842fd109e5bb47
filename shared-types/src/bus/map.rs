//! The SDF map topic: a [`SdfHeader`] plus a `[f32]` grid that consumers read in place.

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;

use super::subscriber::request_history;
use super::{BusError, connect_event_name, data_event_name, open_event, service_name};
use crate::layout::PlainBytes;
use crate::messages::SdfHeader;
use crate::namespace::Namespace;
use crate::stamp::monotonic_ns;
use crate::topics::MAP_SDF;

type PortFactory<S> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, [f32], SdfHeader>;

/// Samples of the map a publisher keeps: the current map, the previous one still borrowed by a
/// slow consumer, and the one being written. iceoryx2's worst-case default (subscribers ×
/// buffers) would reserve hundreds of MB for a large grid.
const MAP_SAMPLES: usize = 4;
const MAX_MAP_SUBSCRIBERS: usize = 8;

fn open<S: Service>(node: &Node<S>, namespace: &Namespace) -> Result<PortFactory<S>, BusError> {
    node.service_builder(&service_name(namespace, MAP_SDF.name)?)
        .publish_subscribe::<[f32]>()
        .user_header::<SdfHeader>()
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(2)
        .max_publishers(2)
        .max_subscribers(MAX_MAP_SUBSCRIBERS)
        .max_nodes(20)
        .open_or_create()
        .map_err(|e| BusError::new("topic", MAP_SDF.name, e))
}

/// Publishes SDF grids; a new grid is a new sample.
pub struct MapPublisher<S: Service = ipc::Service> {
    port: iceoryx2::port::publisher::Publisher<S, [f32], SdfHeader>,
    notifier: iceoryx2::port::notifier::Notifier<S>,
    connect_listener: iceoryx2::port::listener::Listener<S>,
}

pub(super) fn create_publisher<S: Service>(
    node: &Node<S>,
    namespace: &Namespace,
    max_voxels: usize,
) -> Result<MapPublisher<S>, BusError> {
    let service = open(node, namespace)?;
    let port = service
        .publisher_builder()
        .initial_max_slice_len(max_voxels.max(1))
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .max_loaned_samples(1)
        .override_sample_preallocation(|_| MAP_SAMPLES)
        .create()
        .map_err(|e| BusError::new("publisher", MAP_SDF.name, e))?;
    let notifier = open_event(node, &data_event_name(namespace, MAP_SDF.name)?)?
        .notifier_builder()
        .create()
        .map_err(|e| BusError::new("notifier", MAP_SDF.name, e))?;
    let connect_listener = open_event(node, &connect_event_name(namespace, MAP_SDF.name)?)?
        .listener_builder()
        .create()
        .map_err(|e| BusError::new("listener", MAP_SDF.name, e))?;
    Ok(MapPublisher {
        port,
        notifier,
        connect_listener,
    })
}

impl<S: Service> MapPublisher<S> {
    /// The origin subscribers see on this publisher's grids.
    pub fn id(&self) -> u128 {
        self.port.id().value()
    }

    /// Sends a grid of `header.voxel_count()` values, written in place by `fill` (which gets
    /// the zero-initialised slice in shared memory).
    pub fn send_with(
        &self,
        header: &SdfHeader,
        fill: impl FnOnce(&mut [f32]),
    ) -> Result<(), BusError> {
        let mut header = *header;
        header.stamp.send_time_ns = monotonic_ns();
        self.send_exact(&header, fill)
    }

    /// As [`MapPublisher::send_with`], but with the header exactly as given (replay).
    pub fn send_exact(
        &self,
        header: &SdfHeader,
        fill: impl FnOnce(&mut [f32]),
    ) -> Result<(), BusError> {
        let sample = self
            .port
            .loan_slice_uninit(header.voxel_count())
            .map_err(|e| BusError::new("loan", MAP_SDF.name, e))?;
        let mut sample = sample.write_from_fn(|_| 0.0);
        fill(sample.payload_mut());
        *sample.user_header_mut() = *header;
        sample
            .send()
            .map_err(|e| BusError::new("send", MAP_SDF.name, e))?;
        self.notifier
            .notify()
            .map_err(|e| BusError::new("notify", MAP_SDF.name, e))?;
        Ok(())
    }

    /// Delivers the map to subscribers that joined since it was sent.
    pub fn serve(&self) -> Result<(), BusError> {
        let asked = self
            .connect_listener
            .try_wait(|_| {})
            .map_err(|e| BusError::new("listener", MAP_SDF.name, e))?;
        if asked > 0 {
            self.port
                .update_connections()
                .map_err(|e| BusError::new("update connections", MAP_SDF.name, e))?;
            self.notifier
                .notify()
                .map_err(|e| BusError::new("notify", MAP_SDF.name, e))?;
        }
        Ok(())
    }

    pub(super) fn connect_listener(&self) -> &iceoryx2::port::listener::Listener<S> {
        &self.connect_listener
    }
}

/// Receives SDF grids.
pub struct MapSubscriber {
    port: iceoryx2::port::subscriber::Subscriber<ipc::Service, [f32], SdfHeader>,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
}

pub(super) fn create_subscriber(
    node: &Node<ipc::Service>,
    namespace: &Namespace,
) -> Result<MapSubscriber, BusError> {
    let service = open(node, namespace)?;
    let port = service
        .subscriber_builder()
        .create()
        .map_err(|e| BusError::new("subscriber", MAP_SDF.name, e))?;
    let listener = open_event(node, &data_event_name(namespace, MAP_SDF.name)?)?
        .listener_builder()
        .create()
        .map_err(|e| BusError::new("listener", MAP_SDF.name, e))?;
    request_history(node, namespace, MAP_SDF.name)?;
    Ok(MapSubscriber { port, listener })
}

impl MapSubscriber {
    /// The newest grid received since the last call, if any.
    pub fn receive(&self) -> Result<Option<MapView>, BusError> {
        let mut newest = None;
        while let Some(sample) = self
            .port
            .receive()
            .map_err(|e| BusError::new("receive", MAP_SDF.name, e))?
        {
            newest = Some(MapView { sample });
        }
        Ok(newest)
    }

    pub(super) fn listener(&self) -> &iceoryx2::port::listener::Listener<ipc::Service> {
        &self.listener
    }
}

/// A received grid, borrowed in place from the publisher's shared memory: nobody copies it.
pub struct MapView {
    sample: iceoryx2::sample::Sample<ipc::Service, [f32], SdfHeader>,
}

impl MapView {
    pub fn header(&self) -> &SdfHeader {
        self.sample.user_header()
    }

    /// The id of the publisher that sent this grid.
    pub fn origin(&self) -> u128 {
        self.sample.origin().value()
    }

    /// The grid values, x fastest, then y, then z.
    pub fn values(&self) -> &[f32] {
        self.sample.payload()
    }
}

/// The bytes of a `map/sdf` message as it is recorded and replayed: the header's bytes,
/// then every voxel as a little-endian f32. The one place the map's encoding is written.
pub fn encode_map_message(header: &SdfHeader, values: &[f32]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(size_of::<SdfHeader>() + values.len() * 4);
    bytes.extend_from_slice(header.as_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes
}

/// The header and voxels of a `map/sdf` message from [`encode_map_message`]'s bytes; an
/// error, naming the topic, when they are shorter than the header or do not fill its dims.
pub fn decode_map_message(bytes: &[u8]) -> Result<(SdfHeader, Vec<f32>), crate::Error> {
    let header_len = size_of::<SdfHeader>();
    let header = bytes
        .get(..header_len)
        .and_then(SdfHeader::from_bytes)
        .ok_or(crate::Error::MapTooShort)?;
    let values = &bytes[header_len..];
    if values.len() != header.voxel_count() * 4 {
        return Err(crate::Error::MapSize {
            bytes: values.len(),
            dims: header.dims,
        });
    }
    let values = values
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("chunks of 4")))
        .collect();
    Ok((header, values))
}
