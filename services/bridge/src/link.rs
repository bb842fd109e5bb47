//! The Zenoh session between hosts, configured from the graph's endpoints alone: peer mode,
//! and multicast scouting off (a tether's Ethernet is a point-to-point link, and multicast
//! would reach other runs on the same network); the peers dial the endpoints the graph
//! gives. A TCP endpoint carries everything; with a UDP endpoint beside it, the streams
//! go over UDP, where a lost packet loses one message instead of holding back every later
//! one until TCP has sent it again.

use zenoh::Wait;

use crate::Error;

/// Where this host's bridge listens and which bridges it dials.
#[derive(Debug, Clone, Default)]
pub struct Endpoints {
    /// E.g. `tcp/0.0.0.0:7447`, and `udp/0.0.0.0:7447` for the streams.
    pub listen: Vec<String>,
    /// E.g. `tcp/192.168.2.2:7447`.
    pub connect: Vec<String>,
}

impl Endpoints {
    /// Whether the streams have a UDP link: an endpoint, listened on or dialled, is one.
    pub fn has_udp(&self) -> bool {
        self.listen
            .iter()
            .chain(&self.connect)
            .any(|e| e.starts_with("udp/"))
    }
}

/// Opens the session. A peer that dials keeps retrying in the background, so the two hosts
/// may start in either order.
pub fn open(endpoints: &Endpoints) -> Result<zenoh::Session, Error> {
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| Error::zenoh(format!("config {key} = {value}"), e))
    };
    set(&mut config, "mode", "\"peer\"".into())?;
    set(&mut config, "scouting/multicast/enabled", "false".into())?;
    // One TCP and one UDP link to the same peer form one transport: Zenoh sends each
    // message on the link whose reliability matches its publisher's.
    set(&mut config, "transport/unicast/max_links", "2".into())?;
    set(
        &mut config,
        "listen/endpoints",
        json_list(&endpoints.listen),
    )?;
    set(
        &mut config,
        "connect/endpoints",
        json_list(&endpoints.connect),
    )?;
    zenoh::open(config)
        .wait()
        .map_err(|e| Error::zenoh("opening the session", e))
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).expect("strings always serialise")
}

/// The key on which a host's bridge answers with the layout of `topic` it sends, as JSON
/// (the `TypeLayout` the recorder writes as the MCAP schema): what a client in another
/// language needs to decode the topic, and nothing else.
pub fn layout_key(run_id: &str, topic: &str) -> String {
    format!("react/{run_id}/_layout/{topic}")
}

/// The key of `topic` in run `run_id`: `react/<run>/<topic>`. The host is not part of it:
/// both hosts of a run meet on the same keys.
pub fn key(run_id: &str, topic: &str) -> String {
    format!("react/{run_id}/{topic}")
}
