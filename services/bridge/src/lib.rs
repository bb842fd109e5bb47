//! The bridge between the hosts of one graph: the topics whose publisher runs on one
//! computer and whose subscribers run on another cross over Zenoh, so that no service
//! knows it is remote.
//!
//! `react` decides which topics cross from the graph file and starts one `react-bridge`
//! per host with them (`--export` the ones this host publishes, `--import` the ones it
//! reads). Messages keep their exact fixed-layout bytes, stamp included; each travels
//! with an [`Envelope`] that lets the receiving host refuse a layout it does not share.

pub mod clock;
mod envelope;
mod error;
mod forward;
pub mod link;
mod senders;

use std::time::{SystemTime, UNIX_EPOCH};

pub use envelope::{Dedup, ENVELOPE_BYTES, Envelope, layout_digest};
pub use error::Error;
pub use forward::{Export, Imports, Pass};
use shared_types::Bus;

/// The command line of `react-bridge`.
#[derive(clap::Parser, Debug)]
#[command(name = "react-bridge", version, about)]
pub struct Args {
    /// The run both hosts share: it names the Zenoh keys (`react/<run>/<topic>`).
    #[arg(long)]
    pub run_id: String,
    /// Topics published on this host and read on another.
    #[arg(long, value_delimiter = ',')]
    pub export: Vec<String>,
    /// Topics read on this host and published on another.
    #[arg(long = "import", value_delimiter = ',')]
    pub imports: Vec<String>,
    /// Zenoh endpoints to listen on, e.g. `tcp/0.0.0.0:7447`.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Zenoh endpoints of the other hosts' bridges, e.g. `tcp/192.168.2.2:7447`.
    #[arg(long)]
    pub connect: Vec<String>,
    /// This host's name: its clock is answered to the other hosts, and theirs measured
    /// against it and published on `graph/clock`.
    #[arg(long)]
    pub host: Option<String>,
}

/// One host's bridge: its Zenoh session, the topics it sends and the thread that receives.
pub struct Bridge {
    pub exports: Vec<Export>,
    imports: Imports,
    session: zenoh::Session,
}

impl Bridge {
    /// Opens the session and every topic; `bus` is this host's, for the exports.
    pub fn open(args: &Args, bus: &Bus) -> Result<Bridge, Error> {
        let endpoints = link::Endpoints {
            listen: args.listen.clone(),
            connect: args.connect.clone(),
        };
        let session = link::open(&endpoints)?;
        let receiver_id = format!("{}-in", bus.node_id());
        let imports = Imports::start(
            &session,
            &args.run_id,
            bus.namespace(),
            &receiver_id,
            &args.imports,
            args.host.as_deref(),
        )?;
        let incarnation = incarnation();
        let best_effort = endpoints.has_udp();
        let mut exports: Vec<Export> = args
            .export
            .iter()
            .map(|name| Export::open(bus, &session, &args.run_id, name, incarnation, best_effort))
            .collect::<Result<_, _>>()?;
        // Commands last in every pass: the owner's STOP follows the mission's end, and must
        // not overtake it to the other host.
        exports.sort_by_key(|e| e.topic() == shared_types::topics::GRAPH_COMMAND.name);
        Ok(Bridge {
            exports,
            imports,
            session,
        })
    }

    /// Sends what arrived on the exported topics; fails once the receiving thread has.
    pub fn forward(&self, pass: Pass) -> Result<(), Error> {
        if self.imports.has_stopped() {
            return Err(Error::Receiver("it stopped".into()));
        }
        for export in &self.exports {
            export.forward(&self.imports.own, pass)?;
        }
        Ok(())
    }

    /// Stops receiving and closes the session; the receiving thread's error, if it had one.
    pub fn close(mut self) -> Result<(), Error> {
        let received = self.imports.finish();
        drop(self.exports);
        // Closed here, not at exit: zenoh's runtime cannot close a session while the process
        // tears down its thread-locals.
        let closed = self.session.close().wait();
        received?;
        closed.map_err(|e| Error::zenoh("closing the session", e))
    }
}

use zenoh::Wait;

/// A number that tells this bridge process from any earlier one of the run.
fn incarnation() -> u64 {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    nanos ^ (u64::from(std::process::id()) << 40)
}
