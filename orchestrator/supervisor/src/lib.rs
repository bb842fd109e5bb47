//! The supervisor of a REACT graph: graph files, processes, restarts, liveness, chaos and
//! cleanup. `react run` launches a graph with it, supervises it and stops it cleanly.
//!
//! One loop on the orchestrator's own bus node, woken by `mission/status` and a 50 ms tick:
//! it reaps exited children and restarts them by policy, kills nodes whose heartbeats stop,
//! starts the mission clock once every node is ready, and stops the graph when the mission is
//! done, on SIGINT/SIGTERM, or when a required node is lost for good.

pub mod chaos;
pub mod cleanup;
mod error;
pub mod graph;
pub mod hosts;
mod node;
pub mod process;

pub use error::Error;

#[cfg(test)]
mod fuzz_tests;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use shared_types::topics::{GRAPH_COMMAND, GRAPH_EVENTS, GRAPH_HEARTBEAT, MISSION_STATUS};
use shared_types::{
    Bus, Exit, Flow, GraphCommand, GraphEvent, MissionStatus, Namespace, NodeHeartbeat, Stamp,
    decode_node_id, encode_node_id,
};

use crate::graph::{Graph, NodeSpec, Restart, RestartPolicy};
use chaos::{Chaos, ChaosOptions};
use node::{Managed, NodeStatus};
use process::RunContext;

const TICK: Duration = Duration::from_millis(50);

/// Options of one run beyond the graph file.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stop after this much wall time, as if the mission were done.
    pub duration: Option<Duration>,
    /// Record here instead of the graph file's `[record] path`.
    pub record_path: Option<PathBuf>,
    /// Do not record.
    pub no_record: bool,
    /// Use this run id instead of a fresh one.
    pub run_id: Option<String>,
    /// Serve the visualisation channels live on this port (the recorder does).
    pub live: Option<u16>,
    /// Inject faults (`--chaos`).
    pub chaos: Option<ChaosOptions>,
    /// Run only this host's nodes of a graph that spans hosts, and its bridge (`--host`).
    pub host: Option<String>,
    /// For tests only: an offset (ns) added to the monotonic clock of every node started
    /// here, as if this host's clock were that far from the others'.
    pub test_clock_offset_ns: Option<i64>,
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    MissionDone,
    /// The host that owns the mission stopped it (on the other hosts of a graph).
    OwnerStopped,
    DurationElapsed,
    Signal,
    AllExited,
    Failed(String),
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub run_id: String,
    pub outcome: Outcome,
    pub recording: Option<PathBuf>,
    pub restarts: Vec<(String, u32)>,
    /// Faults injected by `--chaos`.
    pub faults: u32,
    /// Files of the run's namespace still in /dev/shm or /tmp/iceoryx2 at the end (none
    /// unless cleanup failed).
    pub leftovers: Vec<PathBuf>,
}

/// Runs `graph` to its end. Errors are problems found before anything started.
pub fn run(graph: &Graph, options: &RunOptions) -> Result<RunReport, Error> {
    let placement = Placement::of(graph, options)?;
    let namespace = placement.namespace.clone();
    let recording = if options.no_record || !placement.owner {
        None
    } else {
        options.record_path.clone().or_else(|| {
            graph
                .record
                .as_ref()
                .map(|r| expand_path(&r.path, graph, &namespace))
        })
    };
    if let Some(path) = &recording {
        check_writable(path)?;
    }
    cleanup::sweep_dead_runs();
    cleanup::sweep_unmarked_runs(cleanup::UNMARKED_QUIET);
    let marker =
        cleanup::RunMarker::create(&namespace).map_err(|source| Error::RunMarker { source })?;

    let context = RunContext {
        namespace: namespace.clone(),
        clock: graph.settings.clock,
        seed: graph.settings.seed,
        spin_us: graph.settings.spin_us,
    };
    let mut nodes: Vec<Managed> = Vec::new();
    if let Some(path) = &recording {
        nodes.push(Managed::new(recorder_spec(
            graph,
            &namespace,
            path,
            options.live,
        )?));
    }
    // Another host cannot know whether the owner was told not to record: the owner is taken
    // to record whatever its graph file records.
    nodes.extend(placement.nodes(graph, graph.record.is_some())?);
    if let Some(offset) = options.test_clock_offset_ns {
        for node in nodes.iter_mut().filter(|n| !n.remote) {
            node.spec.env.insert(
                shared_types::stamp::TEST_CLOCK_OFFSET_ENV.to_string(),
                offset.to_string(),
            );
        }
    }

    let faults;
    let outcome = {
        let bus = Bus::open("react", &namespace)?;
        let mut supervisor = Supervisor::new(&bus, &context, graph, nodes, options.duration)?;
        supervisor.owner = placement.owner;
        supervisor.chaos = options.chaos.map(Chaos::new);
        let outcome = supervisor.supervise();
        supervisor.shutdown(&outcome);
        faults = supervisor.chaos.as_ref().map_or(0, Chaos::injected);
        nodes = supervisor.nodes;
        outcome
    };
    cleanup::remove_namespace(&namespace);
    let leftovers = namespace.leftover_files();
    drop(marker);
    Ok(RunReport {
        run_id: namespace.run_id().to_string(),
        outcome,
        recording,
        restarts: nodes
            .iter()
            .map(|n| (n.spec.id.clone(), n.restarts))
            .collect(),
        faults,
        leftovers,
    })
}

struct Supervisor<'a> {
    bus: &'a Bus,
    context: &'a RunContext,
    graph: &'a Graph,
    nodes: Vec<Managed>,
    commands: shared_types::bus::Publisher<GraphCommand>,
    events: shared_types::bus::Publisher<GraphEvent>,
    heartbeats: shared_types::bus::Subscriber<NodeHeartbeat>,
    started_at: Instant,
    mission_started: Option<Instant>,
    duration: Option<Duration>,
    event_seq: u64,
    chaos: Option<Chaos>,
    /// Whether this `react` owns the mission: on the other hosts of a graph it follows the
    /// owner's commands instead of giving its own.
    owner: bool,
}

impl<'a> Supervisor<'a> {
    fn new(
        bus: &'a Bus,
        context: &'a RunContext,
        graph: &'a Graph,
        nodes: Vec<Managed>,
        duration: Option<Duration>,
    ) -> Result<Self, Error> {
        Ok(Supervisor {
            bus,
            context,
            graph,
            nodes,
            commands: bus.publisher(&GRAPH_COMMAND)?,
            events: bus.publisher(&GRAPH_EVENTS)?,
            heartbeats: bus.subscriber(&GRAPH_HEARTBEAT)?,
            started_at: Instant::now(),
            mission_started: None,
            duration,
            event_seq: 0,
            chaos: None,
            owner: true,
        })
    }

    fn supervise(&mut self) -> Outcome {
        // The recorder first, and ready before anything else starts: then it sees every
        // message of the run.
        let (recorders, workers): (Vec<usize>, Vec<usize>) =
            (0..self.nodes.len()).partition(|&i| self.nodes[i].spec.id == node::RECORDER_ID);
        for index in recorders {
            if let Err(e) = self.start(index) {
                return Outcome::Failed(e.to_string());
            }
            if let Err(e) = self.wait_ready(index) {
                return Outcome::Failed(e.to_string());
            }
        }
        for index in workers {
            if self.nodes[index].remote {
                continue;
            }
            if let Err(e) = self.start(index) {
                return Outcome::Failed(e.to_string());
            }
        }
        let mut outcome = None;
        let bus = self.bus;
        let status = match bus.subscriber(&MISSION_STATUS) {
            Ok(status) => status,
            Err(e) => return Outcome::Failed(e.to_string()),
        };
        let owner_commands = match bus.subscriber(&GRAPH_COMMAND) {
            Ok(commands) => commands,
            Err(e) => return Outcome::Failed(e.to_string()),
        };
        let exit = bus.event_loop().wake_on(&status).tick_every(TICK).run(|_| {
            // The mission's own end first: the owner's STOP that follows it may have
            // arrived in the same wake-up.
            outcome = self.step(&status).or_else(|| {
                (!self.owner)
                    .then(|| self.follow_owner(&owner_commands))
                    .flatten()
            });
            Ok(if outcome.is_some() {
                Flow::Stop
            } else {
                Flow::Continue
            })
        });
        match exit {
            Ok(Exit::Signal) => Outcome::Signal,
            Ok(Exit::Stopped) => outcome.unwrap_or(Outcome::Signal),
            Err(e) => Outcome::Failed(e.to_string()),
        }
    }

    /// One supervision pass; `Some` when the run is over.
    fn step(&mut self, status: &shared_types::bus::Subscriber<MissionStatus>) -> Option<Outcome> {
        let now = Instant::now();
        // A restarted node asks for the latched START here, the recorder for early events.
        if let Err(e) = self.commands.serve().and_then(|()| self.events.serve()) {
            return Some(Outcome::Failed(e.to_string()));
        }
        self.read_heartbeats(now);
        if let Some(outcome) = self.reap_and_restart(now) {
            return Some(outcome);
        }
        self.enforce_liveness(now);
        if self.mission_started.is_some() {
            self.inject_fault(now);
        }
        if self.mission_started.is_none() && self.owner {
            if self
                .nodes
                .iter()
                .all(|n| n.ready || n.status == NodeStatus::Finished)
            {
                if let Err(e) = self.start_mission() {
                    return Some(Outcome::Failed(e.to_string()));
                }
            } else if now - self.started_at
                > Duration::from_millis(self.graph.settings.ready_timeout_ms)
            {
                let waiting: Vec<&str> = self
                    .nodes
                    .iter()
                    .filter(|n| !n.ready)
                    .map(|n| n.spec.id.as_str())
                    .collect();
                return Some(Outcome::Failed(format!(
                    "not ready after {} ms: {}",
                    self.graph.settings.ready_timeout_ms,
                    waiting.join(", ")
                )));
            }
        }
        match status.latest() {
            Ok(Some(status)) if status.phase == MissionStatus::PHASE_DONE => {
                self.event(None, GraphEvent::KIND_MISSION_DONE, 0, 0);
                return Some(Outcome::MissionDone);
            }
            Ok(Some(status)) if status.phase == MissionStatus::PHASE_FAILED => {
                return Some(Outcome::Failed(
                    "the planner reported the mission failed".into(),
                ));
            }
            Err(e) => return Some(Outcome::Failed(e.to_string())),
            _ => {}
        }
        if let (Some(limit), Some(started)) = (self.duration, self.mission_started)
            && now - started >= limit
        {
            return Some(Outcome::DurationElapsed);
        }
        if self.nodes.iter().all(|n| n.status == NodeStatus::Finished) {
            return Some(Outcome::AllExited);
        }
        None
    }

    fn start(&mut self, index: usize) -> Result<(), Error> {
        let node = &mut self.nodes[index];
        let env: Vec<(String, String)> = node.spec.env.clone().into_iter().collect();
        let child = process::spawn(
            self.context,
            &node.spec.id,
            &node.spec.program,
            &node.spec.args,
            &env,
        )
        .map_err(|source| Error::Start {
            node: node.spec.id.clone(),
            program: node.spec.program.clone(),
            source,
        })?;
        let pid = child.id();
        node.started(child);
        tracing::info!(node = %node.spec.id, pid, "started");
        self.event(Some(index), GraphEvent::KIND_STARTED, 0, pid);
        Ok(())
    }

    /// Blocks until node `index` reports ready (before the graph's event loop runs).
    fn wait_ready(&mut self, index: usize) -> Result<(), Error> {
        let deadline = Instant::now() + Duration::from_millis(self.graph.settings.ready_timeout_ms);
        while !self.nodes[index].ready {
            if let Some(status) = self.nodes[index].try_reap() {
                return Err(Error::ExitedWhileStarting {
                    node: self.nodes[index].spec.id.clone(),
                    status,
                });
            }
            if Instant::now() > deadline {
                return Err(Error::NotReady {
                    node: self.nodes[index].spec.id.clone(),
                    timeout_ms: self.graph.settings.ready_timeout_ms,
                });
            }
            // node.wait keeps the orchestrator responsive to SIGINT/SIGTERM meanwhile.
            if self.bus.node().wait(Duration::from_millis(10)).is_err() {
                return Err(Error::Interrupted);
            }
            self.read_heartbeats(Instant::now());
        }
        Ok(())
    }

    fn start_mission(&mut self) -> Result<(), Error> {
        self.commands.send(&GraphCommand {
            stamp: Stamp::new(1, 0, 0),
            command: GraphCommand::COMMAND_START,
            ..GraphCommand::zeroed()
        })?;
        self.mission_started = Some(Instant::now());
        tracing::info!(
            nodes = self.nodes.len(),
            after_ms = self.started_at.elapsed().as_millis() as u64,
            "every node is ready: mission clock started"
        );
        self.event(None, GraphEvent::KIND_MISSION_STARTED, 0, 0);
        Ok(())
    }

    /// On a host that does not own the mission: the owner's START starts the mission clock
    /// here, its STOP ends the run.
    fn follow_owner(
        &mut self,
        commands: &shared_types::bus::Subscriber<GraphCommand>,
    ) -> Option<Outcome> {
        loop {
            match commands.receive() {
                Ok(Some(sample)) if sample.payload().command == GraphCommand::COMMAND_START => {
                    if self.mission_started.is_none() {
                        self.mission_started = Some(Instant::now());
                        tracing::info!("the owner started the mission");
                        self.event(None, GraphEvent::KIND_MISSION_STARTED, 0, 0);
                    }
                }
                Ok(Some(sample)) if sample.payload().command == GraphCommand::COMMAND_STOP => {
                    return Some(Outcome::OwnerStopped);
                }
                Ok(Some(_)) => {}
                Ok(None) => return None,
                Err(e) => return Some(Outcome::Failed(e.to_string())),
            }
        }
    }

    fn read_heartbeats(&mut self, now: Instant) {
        while let Ok(Some(beat)) = self.heartbeats.receive() {
            let id = decode_node_id(&beat.node_id);
            let Some(index) = self.nodes.iter().position(|n| n.spec.id == id) else {
                continue;
            };
            let node = &mut self.nodes[index];
            // A heartbeat of a process that was already replaced says nothing. Another
            // host's nodes are known by their heartbeats alone.
            if !node.remote && node.pid() != Some(beat.pid) {
                continue;
            }
            node.last_heartbeat = Some(now);
            if beat.state == NodeHeartbeat::STATE_READY && !node.ready {
                node.ready = true;
                tracing::info!(node = %id, "ready");
                self.event(Some(index), GraphEvent::KIND_READY, 0, beat.pid);
            }
        }
    }

    fn reap_and_restart(&mut self, now: Instant) -> Option<Outcome> {
        for index in 0..self.nodes.len() {
            if let Some(status) = self.nodes[index].try_reap() {
                let code = process::status_code(&status);
                let pid = self.nodes[index].last_pid;
                let failed = !status.success() || self.nodes[index].killed_as_hung;
                tracing::warn!(node = %self.nodes[index].spec.id, status = %process::describe(&status), "exited");
                self.event(Some(index), GraphEvent::KIND_EXITED, code, pid);
                if let Some(outcome) = self.schedule_restart(index, failed, now) {
                    return Some(outcome);
                }
            }
            let due = self.nodes[index].restart_at.is_some_and(|at| now >= at);
            if due {
                self.nodes[index].restart_at = None;
                self.event(Some(index), GraphEvent::KIND_RESTARTING, 0, 0);
                if let Err(e) = self.start(index) {
                    return Some(Outcome::Failed(e.to_string()));
                }
            }
        }
        None
    }

    fn schedule_restart(&mut self, index: usize, failed: bool, now: Instant) -> Option<Outcome> {
        let node = &mut self.nodes[index];
        let Restart {
            policy,
            max,
            backoff_ms,
        } = node.spec.restart;
        let wanted = match policy {
            RestartPolicy::Never => false,
            RestartPolicy::OnFailure => failed,
            RestartPolicy::Always => true,
        };
        if !wanted {
            node.status = NodeStatus::Finished;
            if failed && node.spec.required {
                return Some(Outcome::Failed(format!(
                    "required node '{}' failed",
                    node.spec.id
                )));
            }
            return None;
        }
        if node.restarts >= max {
            node.status = NodeStatus::Finished;
            let id = node.spec.id.clone();
            tracing::error!(node = %id, restarts = max, "giving up");
            self.event(Some(index), GraphEvent::KIND_GAVE_UP, 0, 0);
            return self.nodes[index].spec.required.then(|| {
                Outcome::Failed(format!("required node '{id}' gave up after {max} restarts"))
            });
        }
        node.restarts += 1;
        let delay =
            Duration::from_millis(backoff_ms.saturating_mul(1 << (node.restarts - 1).min(16)))
                .min(Duration::from_secs(10));
        node.restart_at = Some(now + delay);
        tracing::info!(node = %node.spec.id, attempt = node.restarts, max, delay_ms = delay.as_millis() as u64, "restarting");
        None
    }

    /// Kills running nodes whose heartbeats stopped; their exit is then handled (and the
    /// node restarted) like any failure.
    fn enforce_liveness(&mut self, now: Instant) {
        let ready_timeout = Duration::from_millis(self.graph.settings.ready_timeout_ms);
        for index in 0..self.nodes.len() {
            let node = &mut self.nodes[index];
            let Some(silent_for) = node.silence(now) else {
                continue;
            };
            let limit = if node.last_heartbeat.is_some() {
                Duration::from_millis(node.spec.liveness_ms)
            } else {
                ready_timeout
            };
            if silent_for > limit {
                tracing::error!(node = %node.spec.id, silent_ms = silent_for.as_millis() as u64, "missed its liveness deadline: killing it");
                let pid = node.pid().unwrap_or(0);
                node.kill_as_hung();
                self.event(Some(index), GraphEvent::KIND_HUNG_KILLED, 0, pid);
            }
        }
    }

    /// The chaos schedule's fault, if one is due: the signal, and an event that records it.
    fn inject_fault(&mut self, now: Instant) {
        let Some(chaos) = self.chaos.as_mut() else {
            return;
        };
        let nodes = &self.nodes;
        let live = |n: &Managed| n.status == NodeStatus::Running && n.ready;
        let whole = nodes
            .iter()
            .all(|n| n.status == NodeStatus::Finished || live(n));
        let eligible = |i: usize| nodes[i].spec.id != node::RECORDER_ID && live(&nodes[i]);
        let Some((index, fault)) = chaos.due(now, nodes.len(), whole, eligible) else {
            return;
        };
        let count = chaos.injected();
        let node = &self.nodes[index];
        let (Some(child), Some(pid)) = (node.child.as_ref(), node.pid()) else {
            return;
        };
        tracing::warn!(node = %node.spec.id, pid, ?fault, count, "chaos: injecting a fault");
        process::signal(child, fault.signal());
        self.event(
            Some(index),
            GraphEvent::KIND_FAULT_INJECTED,
            fault.signal(),
            pid,
        );
    }

    fn event(&mut self, index: Option<usize>, kind: u32, exit_status: i32, pid: u32) {
        self.event_seq += 1;
        let (node_id, restart_count) = match index {
            Some(i) => (self.nodes[i].spec.id.as_str(), self.nodes[i].restarts),
            None => ("react", 0),
        };
        let mission_time_ns = self
            .mission_started
            .map_or(0, |t| t.elapsed().as_nanos() as u64);
        let sent = self.events.send(&GraphEvent {
            stamp: Stamp::new(self.event_seq, mission_time_ns, 0),
            node_id: encode_node_id(node_id),
            kind,
            pid,
            exit_status,
            restart_count,
            ..GraphEvent::zeroed()
        });
        if let Err(e) = sent {
            tracing::warn!("cannot publish a graph event: {e}");
        }
    }

    /// Stops the graph: STOP command, SIGTERM, grace, SIGKILL; the recorder last, so that it
    /// records everything up to the end.
    fn shutdown(&mut self, outcome: &Outcome) {
        tracing::info!(?outcome, "stopping the graph");
        let _ = self.commands.send(&GraphCommand {
            stamp: Stamp::new(2, 0, 0),
            command: GraphCommand::COMMAND_STOP,
            ..GraphCommand::zeroed()
        });
        let grace = Duration::from_millis(self.graph.settings.grace_ms);
        // The bridge goes with the recorder, after the rest: the STOP just sent must still
        // cross to the other host.
        let (recorder, workers): (Vec<&mut Managed>, Vec<&mut Managed>) = self
            .nodes
            .iter_mut()
            .partition(|n| n.spec.id == node::RECORDER_ID || n.spec.id == hosts::BRIDGE_ID);
        let mut children: Vec<&mut std::process::Child> = workers
            .into_iter()
            .filter_map(|n| n.child.as_mut())
            .collect();
        process::stop_all(&mut children, grace);
        let mut children: Vec<&mut std::process::Child> = recorder
            .into_iter()
            .filter_map(|n| n.child.as_mut())
            .collect();
        for status in process::stop_all(&mut children, grace)
            .into_iter()
            .flatten()
        {
            if !status.success() {
                tracing::error!(status = %process::describe(&status), "the recorder did not exit cleanly");
            }
        }
    }
}

/// Where this `react` runs the graph: all of it, or one host's share of it.
struct Placement {
    namespace: Namespace,
    /// `--host`: this host's name and the run id both hosts share.
    host: Option<(String, String)>,
    owner: bool,
}

impl Placement {
    fn of(graph: &Graph, options: &RunOptions) -> Result<Placement, Error> {
        let Some(host) = &options.host else {
            let namespace = match &options.run_id {
                Some(id) => Namespace::new(id)?,
                None => fresh_namespace(&graph.settings.name),
            };
            return Ok(Placement {
                namespace,
                host: None,
                owner: true,
            });
        };
        let spec = hosts::named_host(graph, host)?;
        let run_id = options.run_id.clone().ok_or(Error::HostWithoutRunId)?;
        // Two hosts started on one machine share no shared memory: each has a namespace of
        // its own, and they meet only through their bridges.
        let namespace = Namespace::new(&format!("{run_id}-{host}"))?;
        Ok(Placement {
            namespace,
            owner: spec.owner,
            host: Some((host.clone(), run_id)),
        })
    }

    /// The nodes this `react` supervises: its host's, its bridge, and on the owner the other
    /// hosts' nodes as remote ones, whose readiness the mission waits for.
    fn nodes(&self, graph: &Graph, records: bool) -> Result<Vec<Managed>, Error> {
        let Some((host, run_id)) = &self.host else {
            return Ok(graph.nodes.iter().cloned().map(Managed::new).collect());
        };
        let exe = std::env::current_exe().map_err(|source| Error::CurrentExe { source })?;
        let sibling_dir = exe.parent().unwrap_or(std::path::Path::new("."));
        let mut nodes = vec![Managed::new(hosts::bridge_spec(
            graph,
            host,
            run_id,
            records,
            sibling_dir,
        )?)];
        for node in &graph.nodes {
            if node.host.as_deref() == Some(host) {
                nodes.push(Managed::new(node.clone()));
            } else if self.owner {
                nodes.push(Managed::remote(node.clone()));
            }
        }
        Ok(nodes)
    }
}

fn recorder_spec(
    graph: &Graph,
    namespace: &Namespace,
    path: &std::path::Path,
    live: Option<u16>,
) -> Result<NodeSpec, Error> {
    let exe = std::env::current_exe().map_err(|source| Error::CurrentExe { source })?;
    let mut args = vec![
        "record".to_string(),
        "--namespace".into(),
        namespace.run_id().into(),
        "--output".into(),
        path.display().to_string(),
        "--graph".into(),
        graph.path.display().to_string(),
    ];
    if let Some(port) = live {
        args.extend(["--live".to_string(), port.to_string()]);
    }
    for topic in graph
        .record
        .as_ref()
        .map(|r| r.topics.clone())
        .unwrap_or_else(|| vec!["*".into()])
    {
        args.push("--topic".into());
        args.push(topic);
    }
    Ok(NodeSpec {
        id: node::RECORDER_ID.into(),
        program: exe,
        args,
        env: Default::default(),
        restart: Restart {
            policy: RestartPolicy::Never,
            max: 0,
            backoff_ms: 0,
        },
        liveness_ms: 5000,
        required: true,
        host: None,
        publishes: None,
        subscribes: None,
    })
}

fn fresh_namespace(name: &str) -> Namespace {
    let unique = Namespace::unique();
    let short: String = crate::graph::sanitize(name).chars().take(10).collect();
    let suffix: String = unique
        .run_id()
        .chars()
        .rev()
        .take(8)
        .collect::<String>()
        .chars()
        .rev()
        .collect();
    let id = format!(
        "{}-{}",
        short.trim_end_matches('-'),
        suffix.trim_start_matches('-')
    );
    Namespace::new(&id).unwrap_or(unique)
}

fn expand_path(template: &str, graph: &Graph, namespace: &Namespace) -> PathBuf {
    PathBuf::from(
        template
            .replace("{name}", &crate::graph::sanitize(&graph.settings.name))
            .replace("{run}", namespace.run_id()),
    )
}

/// Creates the recording's folder and file up front, so an unwritable path fails before any
/// process starts.
fn check_writable(path: &std::path::Path) -> Result<(), Error> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| Error::RecordingFolder {
            path: path.to_path_buf(),
            source,
        })?;
    }
    std::fs::File::create(path).map_err(|source| Error::RecordingFile {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(())
}
