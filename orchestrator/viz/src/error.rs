//! The errors of serving the visualisation channels live: one variant per kind of failure,
//! each displayed as the one-line message a user sees.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The WebSocket server could not start on the `--live` port.
    #[error("--live {port}: {source}")]
    Serve {
        port: u16,
        #[source]
        source: foxglove::FoxgloveError,
    },
    /// A visualisation channel the server refused.
    #[error("--live: channel {topic}: {source}")]
    Channel {
        topic: &'static str,
        #[source]
        source: foxglove::FoxgloveError,
    },
}
