//! The errors of recording a run and reading, printing and replaying recordings: one variant
//! per kind of failure, each displayed as the one-line message a user sees.

use std::path::PathBuf;

use shared_types::bus::LoopError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: cannot create: {source}", .path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer could not start the file (its magic and header).
    #[error("{}: {source}", .path.display())]
    Start {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// Writing a schema, channel, message, metadata or chunk of an open recording.
    #[error(transparent)]
    Write(#[from] mcap::McapError),
    /// A topic's layout that cannot be written as a schema.
    #[error(transparent)]
    Layout(#[from] serde_json::Error),
    #[error("no topic matches {patterns:?}")]
    NoTopic { patterns: Vec<String> },
    #[error("{}: cannot read: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not an MCAP file (no MCAP magic at the start)")]
    NoMagic { file: String },
    #[error("{file}: not an MCAP file: {source}")]
    NotMcap {
        file: String,
        #[source]
        source: mcap::McapError,
    },
    /// A channel's schema record that is not a layout.
    #[error("{file}: schema of {topic}: {source}")]
    Schema {
        file: String,
        topic: String,
        #[source]
        source: serde_json::Error,
    },
    /// The records (metadata) of a file past its magic.
    #[error("{file}: {source}")]
    Records {
        file: String,
        #[source]
        source: mcap::McapError,
    },
    /// A recorded message that does not fit its own schema.
    #[error("{}: {topic}: {source}", .path.display())]
    Decode {
        path: PathBuf,
        topic: String,
        #[source]
        source: shared_types::layout::DecodeError,
    },
    #[error("stdout: {0}")]
    Stdout(#[source] std::io::Error),
    #[error("{}: topic '{topic}' is not in the topic table", .path.display())]
    UnknownTopic { path: PathBuf, topic: String },
    #[error("the recording has no map/sdf")]
    NoMap,
    /// A failure of a crate below, passed on as that crate reported it (a recorded map that
    /// does not hold together, the live server, the bus).
    #[error(transparent)]
    Below(Box<dyn std::error::Error + Send + Sync>),
    /// Any other failure an event loop handed back (the bus's own, in the loop).
    #[error(transparent)]
    EventLoop(LoopError),
}

shared_types::passed_on!(Error: react_sdf::Error, react_viz::Error, shared_types::BusError);

impl Error {
    /// The error an event loop ended with: this crate's own error, returned by a callback,
    /// comes back as it was.
    pub(crate) fn from_loop(error: LoopError) -> Error {
        match error.downcast::<Error>() {
            Ok(own) => own,
            Err(other) => Error::EventLoop(other),
        }
    }
}
