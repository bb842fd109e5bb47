//! `react run --live`: the visualisation channels served to the Foxglove app over its
//! WebSocket protocol while the graph runs.

use std::sync::Arc;

use foxglove::{Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use super::{Error, VizMessage, channels};

/// A running server and its channels; stopped on drop.
pub struct LiveServer {
    server: Option<WebSocketServerHandle>,
    channels: Vec<(&'static str, Arc<RawChannel>)>,
    // Keeps the channels registered while the server runs.
    _context: Arc<Context>,
}

impl LiveServer {
    /// Listens on 127.0.0.1:`port` (0 picks a free one).
    pub fn start(port: u16) -> Result<LiveServer, Error> {
        let context = Context::new();
        let server = WebSocketServer::new()
            .context(&context)
            .name("react")
            .bind("127.0.0.1", port)
            .start_blocking()
            .map_err(|source| Error::Serve { port, source })?;
        let mut live = Vec::new();
        for c in channels() {
            let channel = context
                .channel_builder(c.topic)
                .message_encoding(c.message_encoding.as_str())
                .schema(Schema::new(c.schema_name, c.schema_encoding, c.schema))
                .build_raw()
                .map_err(|source| Error::Channel {
                    topic: c.topic,
                    source,
                })?;
            live.push((c.topic, channel));
        }
        tracing::info!(
            port = server.port(),
            "serving the visualisation channels to Foxglove: open ws://127.0.0.1:{}",
            server.port()
        );
        Ok(LiveServer {
            server: Some(server),
            channels: live,
            _context: context,
        })
    }

    pub fn log(&self, message: &VizMessage) {
        if let Some((_, channel)) = self.channels.iter().find(|(t, _)| *t == message.topic) {
            channel.log(&message.bytes);
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}
