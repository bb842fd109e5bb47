use shared_types::BusError;

/// Why the bridge stopped; each is one line naming the topic or the endpoint.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(
        "topic '{topic}': the other host's message layout differs from this host's \
         ({type_name}, {size} bytes; theirs is {their_size} bytes): both hosts must run the same build"
    )]
    LayoutMismatch {
        topic: String,
        type_name: String,
        size: usize,
        their_size: u32,
    },
    #[error("topic '{topic}': bad envelope: {why}")]
    BadEnvelope { topic: String, why: String },
    #[error("topic '{topic}' is not in the topic table")]
    UnknownTopic { topic: String },
    #[error("compressing a message: {source}")]
    Compress { source: std::io::Error },
    #[error("topic '{topic}': decompressing a message: {source}")]
    Decompress {
        topic: String,
        source: std::io::Error,
    },
    #[error("zenoh: {what}: {message}")]
    Zenoh { what: String, message: String },
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("the bridge's receiving thread stopped: {0}")]
    Receiver(String),
}

impl Error {
    pub(crate) fn zenoh(what: impl Into<String>, e: impl std::fmt::Display) -> Error {
        Error::Zenoh {
            what: what.into(),
            message: e.to_string(),
        }
    }
}
