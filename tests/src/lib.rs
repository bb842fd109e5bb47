//! Support for the end-to-end tests: the built binaries, throwaway folders, running `react`
//! with a time limit, finding a run's processes, and reading recordings.

pub mod fuzz;
pub mod link;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The folder holding `react` and the service binaries of this build.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target dir")
        .to_path_buf();
    for bin in [
        "react",
        "react-sim",
        "react-tether",
        "react-replanner",
        "react-control",
        "react-coverage",
        "react-mapping",
        "react-bridge",
    ] {
        assert!(
            dir.join(bin).exists(),
            "{bin} is not built in {}: run the tests with `cargo test --workspace`",
            dir.display()
        );
    }
    dir
}

/// The repository's root: the tests crate lies one level below it.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lies in the repository")
        .to_path_buf()
}

/// Every file below `dir` whose name ends in `.extension`, sorted.
pub fn files_below(dir: &Path, extension: &str) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut folders = vec![dir.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == extension) {
                found.push(path);
            }
        }
    }
    found.sort();
    found
}

pub fn react() -> PathBuf {
    bin_dir().join("react")
}

/// A run id unique to this test and process, so parallel tests never share a namespace.
pub fn run_id(test: &str) -> String {
    let id = format!("e{}-{test}", std::process::id() % 100_000);
    id.chars().take(24).collect()
}

/// A throwaway folder, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(test: &str) -> TempDir {
        let path = std::env::temp_dir().join(format!("react-e2e-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("create temp dir");
        TempDir(path)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, text).expect("write file");
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Starts `react` with `args`, output captured.
pub fn spawn_react(args: &[&str]) -> Child {
    Command::new(react())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start react")
}

/// Waits for `child` at most `limit`, killing it on time-out.
pub fn wait_with_limit(mut child: Child, limit: Duration) -> Output {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let output = child.wait_with_output().expect("output");
    panic!(
        "react did not finish within {limit:?}; stderr:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The JSON a command printed, once it has succeeded; `who` names it in the failure.
pub fn succeeded_json(out: &Output, who: &str) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{who}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{who}: {e}"))
}

/// Runs `react` with `args` to its end (at most two minutes).
pub fn run_react(args: &[&str]) -> Output {
    wait_with_limit(spawn_react(args), Duration::from_secs(120))
}

/// The pids of the processes started for run `run_id`, with their node ids.
pub fn processes_of_run(run_id: &str) -> Vec<(u32, String)> {
    shared_types::namespace::processes_of_run(run_id)
}

/// Polls until `condition` holds or `limit` passes; returns whether it held.
pub fn eventually(limit: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + limit;
    loop {
        if condition() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Files of run `run_id` in /dev/shm or under /tmp/iceoryx2.
pub fn leftover_files(run_id: &str) -> Vec<PathBuf> {
    shared_types::Namespace::new(run_id)
        .expect("valid run id")
        .leftover_files()
}

/// A pipe graph written for one test, with its own folder, run id and recording path.
pub struct TestGraph {
    pub dir: TempDir,
    pub graph: PathBuf,
    pub record: PathBuf,
    pub id: String,
}

impl TestGraph {
    /// The pipe graph with `clock` (`lockstep` or `realtime`), for test `name`.
    pub fn pipe(name: &str, clock: &str) -> TestGraph {
        TestGraph::pipe_with_planner(name, clock, "react")
    }

    /// As [`TestGraph::pipe`], with the replanner in `mode`.
    pub fn pipe_with_planner(name: &str, clock: &str, mode: &str) -> TestGraph {
        TestGraph::from_text(name, &pipe_graph_with_planner(clock, "0,-2.5,1.5", mode))
    }

    /// A run of the graph `text`, in its own directory and namespace.
    pub fn from_text(name: &str, text: &str) -> TestGraph {
        let dir = TempDir::new(name);
        let graph = dir.write("graph.toml", text);
        let record = dir.path().join("run.mcap");
        TestGraph {
            dir,
            graph,
            record,
            id: run_id(name),
        }
    }

    /// `react run` of this graph, recorded, in its namespace, with `extra` options.
    pub fn spawn(&self, extra: &[&str]) -> Child {
        let mut args = vec![
            "run",
            self.graph.to_str().expect("utf-8 path"),
            "--run-id",
            &self.id,
            "--record",
            self.record.to_str().expect("utf-8 path"),
        ];
        args.extend_from_slice(extra);
        spawn_react(&args)
    }

    /// The pid of node `node` of this run, if it is running.
    pub fn pid_of(&self, node: &str) -> Option<u32> {
        processes_of_run(&self.id)
            .into_iter()
            .find(|(_, n)| n == node)
            .map(|(pid, _)| pid)
    }

    /// Waits until the sim has saved the state of tick `tick` or a later one: the mission
    /// runs, whatever the machine's load made of its start-up.
    pub fn wait_until_sim_tick(&self, tick: u64, limit: Duration) {
        let namespace = shared_types::Namespace::new(&self.id).unwrap();
        let checkpoint = shared_types::checkpoint::Checkpoint::of(&namespace, "sim");
        let saved_tick = || {
            checkpoint
                .load::<serde_json::Value>()
                .ok()
                .flatten()
                .and_then(|state| state["tick"].as_u64())
        };
        assert!(
            eventually(limit, || saved_tick().is_some_and(|t| t >= tick)),
            "{}: the sim never got to tick {tick}",
            self.id
        );
    }

    /// Waits until all seven processes of the pipe graph (six nodes and the recorder) run.
    pub fn wait_until_up(&self) {
        assert!(
            eventually(Duration::from_secs(20), || processes_of_run(&self.id).len()
                == 7),
            "the graph never came up: {:?}",
            processes_of_run(&self.id)
        );
    }
}

/// Sends `signal` to `pid`.
pub fn send_signal(pid: u32, signal: i32) {
    // SAFETY: kill(2) has no memory-safety preconditions.
    assert_eq!(
        unsafe { libc::kill(pid as i32, signal) },
        0,
        "kill({pid}, {signal})"
    );
}

/// Runs `program` with `args` (and a namespace, in case it gets as far as the bus) and
/// checks it is refused: a non-zero exit and `expected` on stderr.
pub fn assert_cli_refused(program: &str, args: &[&str], expected: &str) {
    let out = Command::new(program)
        .args(args)
        .env("REACT_NAMESPACE", "cli-test")
        .output()
        .unwrap_or_else(|e| panic!("run {program}: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{program} {args:?} accepted");
    assert!(
        stderr.contains(expected),
        "{program} {args:?}: '{expected}' not in: {stderr}"
    );
}

/// One recorded message.
#[derive(Debug, Clone)]
pub struct Message {
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// What a test needs of a recording.
#[derive(Debug, Default)]
pub struct Recording {
    pub messages: Vec<Message>,
    /// Schema data (the JSON layout) per topic, for every graph topic in the file.
    pub schemas: BTreeMap<String, Vec<u8>>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl Recording {
    /// Reads a complete recording with the plain mcap crate, as an outside reader would.
    pub fn read(path: &Path) -> Recording {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut recording = Recording::default();
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("a finished file has a summary");
        for channel in summary.channels.values() {
            let schema = channel.schema.as_ref().expect("every channel has a schema");
            // The graph's topics; the visualisation channels carry Foxglove's schemas.
            if schema.encoding == "react.layout.v1+json" {
                recording
                    .schemas
                    .insert(channel.topic.clone(), schema.data.to_vec());
            }
        }
        // Messages are stored without their trailing zeros: pad them to the schema's size
        // (types with a variable-length tail are stored whole).
        let sizes: BTreeMap<String, Option<usize>> = recording
            .schemas
            .iter()
            .map(|(topic, schema)| {
                let layout: serde_json::Value =
                    serde_json::from_slice(schema).expect("JSON schema");
                let fixed = layout.get("trailing").is_none();
                (
                    topic.clone(),
                    fixed.then(|| layout["size"].as_u64().expect("size") as usize),
                )
            })
            .collect();
        for message in mcap::MessageStream::new(&bytes).expect("mcap stream") {
            let message = message.expect("message");
            let mut data = message.data.into_owned();
            if let Some(Some(size)) = sizes.get(&message.channel.topic) {
                assert!(
                    data.len() <= *size,
                    "{}: a message longer than its type",
                    message.channel.topic
                );
                data.resize(*size, 0);
            }
            recording.messages.push(Message {
                topic: message.channel.topic.clone(),
                log_time: message.log_time,
                data,
            });
        }
        for record in mcap::read::LinearReader::new(&bytes).expect("records") {
            if let Ok(mcap::records::Record::Metadata(m)) = record {
                recording.metadata.insert(m.name, m.metadata);
            }
        }
        recording
    }

    pub fn on(&self, topic: &str) -> Vec<&Message> {
        self.messages.iter().filter(|m| m.topic == topic).collect()
    }

    pub fn count(&self, topic: &str) -> usize {
        self.on(topic).len()
    }

    /// Every message of `topic`, decoded.
    pub fn decode<T: shared_types::PlainBytes>(&self, topic: &str) -> Vec<T> {
        self.on(topic)
            .iter()
            .map(|m| T::from_bytes(&m.data).unwrap_or_else(|| panic!("{topic}: wrong size")))
            .collect()
    }

    /// The tick whose state the planner declared the mission done on.
    pub fn done_tick(&self) -> u64 {
        self.decode::<shared_types::MissionStatus>("mission/status")
            .iter()
            .find(|s| s.phase == shared_types::MissionStatus::PHASE_DONE)
            .expect("the mission ended")
            .stamp
            .cause_seq
    }

    /// The states up to tick `last`, once each, as bytes with the send time (wall clock)
    /// cleared: what two lockstep runs of one graph and seed agree on to the bit.
    pub fn states_until(&self, last: u64) -> Vec<Vec<u8>> {
        use shared_types::PlainBytes;
        let mut states = self.decode::<shared_types::RovState>("rov/state");
        states.dedup_by_key(|s| s.stamp.seq);
        states
            .into_iter()
            .filter(|s| s.stamp.seq <= last)
            .map(|mut s| {
                s.stamp.send_time_ns = 0;
                s.as_bytes().to_vec()
            })
            .collect()
    }
}

/// The built-in pipe graph with a different clock, rewritten for a test.
pub fn pipe_graph(clock: &str, sim_start: &str) -> String {
    pipe_graph_with_planner(clock, sim_start, "react")
}

/// The pipe graph with the replanner in `mode` (`react` with L_max 6 m, or `baseline`).
pub fn pipe_graph_with_planner(clock: &str, sim_start: &str, mode: &str) -> String {
    format!(
        r#"
[graph]
name = "pipe"
clock = "{clock}"
seed = 7
grace_ms = 2000

[[node]]
id = "mapping"
run = "react-mapping"

[[node]]
id = "coverage"
run = "react-coverage"
args = ["--home={sim_start}", "--source", "helix", "--turns", "2", "--points-per-turn", "8"]

[[node]]
id = "sim"
run = "react-sim"
args = ["--start={sim_start}"]

[[node]]
id = "tether"
run = "react-tether"
args = ["--anchor={sim_start}", "--clearance", "0.2"]
restart = {{ policy = "on-failure", max = 3, backoff_ms = 50 }}
liveness_ms = 1000

[[node]]
id = "replanner"
run = "react-replanner"
args = ["--mode", "{mode}", "--lmax", "6"]

[[node]]
id = "control"
run = "react-control"
"#
    )
}
