//! Reading back what a recording says about its run: fixed-layout messages and the map the
//! run planned on.

use react_sdf::sdf::SdfGrid;
use shared_types::PlainBytes;
use shared_types::topics::MAP_SDF;

use crate::Error;
use crate::mcap_read::{Loaded, RecordedMessage};

/// The `stamp.cause_seq` of a recorded message (every message starts with its stamp), read
/// without decoding the rest.
pub fn cause_seq(message: &RecordedMessage) -> Option<u64> {
    let offset = std::mem::offset_of!(shared_types::Stamp, cause_seq);
    let bytes = message.data.get(offset..offset + 8)?;
    Some(u64::from_le_bytes(bytes.try_into().ok()?))
}

/// A fixed-layout message from its recorded bytes (stored without their trailing zeros), or
/// the leading part of one: a `Stamp` from any message, as every message starts with it.
pub fn decode<T: PlainBytes>(message: &RecordedMessage) -> Option<T> {
    let size = size_of::<T>();
    let mut bytes = message.data[..message.data.len().min(size)].to_vec();
    bytes.resize(size, 0);
    T::from_bytes(&bytes)
}

/// The map the run planned on: the recorded `map/sdf`.
pub fn map(loaded: &Loaded) -> Result<SdfGrid, Error> {
    let message = loaded
        .messages
        .iter()
        .find(|m| m.topic == MAP_SDF.name)
        .ok_or(Error::NoMap)?;
    Ok(SdfGrid::from_message_bytes(&message.data)?)
}
