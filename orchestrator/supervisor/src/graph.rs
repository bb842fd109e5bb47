//! Graph files: which processes make up a graph, how to supervise them and what to record.
//!
//! Everything is checked before the first process starts, so a bad file is one clear error
//! and nothing is left running.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use serde::Deserialize;
use shared_types::ClockMode;

use crate::Error;

/// A parsed and validated graph file.
#[derive(Debug, Clone)]
pub struct Graph {
    pub settings: GraphSettings,
    pub nodes: Vec<NodeSpec>,
    pub record: Option<RecordSpec>,
    /// The computers the graph spans (`[[host]]`); none for a graph on one machine.
    pub hosts: Vec<HostSpec>,
    /// The file, or `builtin:NAME` for a built-in graph.
    pub path: PathBuf,
}

/// One computer of a graph that spans several (`[[host]]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostSpec {
    pub name: String,
    /// The host that owns the mission: it starts it, ends it and records it. Exactly one.
    #[serde(default)]
    pub owner: bool,
    /// Zenoh endpoints this host's bridge listens on, e.g. `tcp/0.0.0.0:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints of the other hosts' bridges this one dials, e.g. `tcp/192.168.2.2:7447`.
    #[serde(default)]
    pub connect: Vec<String>,
}

impl Graph {
    /// The host called `name`.
    pub fn host(&self, name: &str) -> Option<&HostSpec> {
        self.hosts.iter().find(|h| h.name == name)
    }

    /// The host that owns the mission, if the graph spans hosts.
    pub fn owner(&self) -> Option<&HostSpec> {
        self.hosts.iter().find(|h| h.owner)
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphSettings {
    pub name: String,
    #[serde(default)]
    pub clock: ClockMode,
    #[serde(default)]
    pub seed: u64,
    /// How long a stopping process may take after SIGTERM before it gets SIGKILL.
    #[serde(default = "default_grace_ms")]
    pub grace_ms: u64,
    /// How long every process may take to report ready.
    #[serde(default = "default_ready_timeout_ms")]
    pub ready_timeout_ms: u64,
    /// After handling messages, each service polls this long for the next before blocking
    /// (see `react bench bus`); 0 always blocks at once.
    #[serde(default = "default_spin_us")]
    pub spin_us: u64,
}

fn default_spin_us() -> u64 {
    50
}

fn default_grace_ms() -> u64 {
    2000
}
fn default_ready_timeout_ms() -> u64 {
    15000
}

/// When a process that exited is started again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    Never,
    /// After a non-zero exit, a signal, or a missed liveness deadline.
    #[default]
    OnFailure,
    Always,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    #[serde(default)]
    pub policy: RestartPolicy,
    /// Restarts allowed before the supervisor gives up on the node.
    #[serde(default = "default_max_restarts")]
    pub max: u32,
    /// Delay before the first restart; doubles with every further one, up to 10 s.
    #[serde(default = "default_backoff_ms")]
    pub backoff_ms: u64,
}

impl Default for Restart {
    fn default() -> Self {
        Restart {
            policy: RestartPolicy::default(),
            max: default_max_restarts(),
            backoff_ms: default_backoff_ms(),
        }
    }
}

fn default_max_restarts() -> u32 {
    5
}
fn default_backoff_ms() -> u64 {
    100
}

/// One process of the graph, as written in the file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    id: String,
    run: String,
    #[serde(default)]
    args: Vec<String>,
    #[serde(default)]
    env: BTreeMap<String, String>,
    #[serde(default)]
    restart: Restart,
    #[serde(default = "default_liveness_ms")]
    liveness_ms: u64,
    #[serde(default = "default_required")]
    required: bool,
    /// The `[[host]]` this node runs on, in a graph that spans hosts.
    host: Option<String>,
    /// The topics the node publishes and reads, for programs `react` does not know (a
    /// foreign service): what decides which topics cross between hosts.
    publishes: Option<Vec<String>>,
    subscribes: Option<Vec<String>>,
}

fn default_liveness_ms() -> u64 {
    3000
}
fn default_required() -> bool {
    true
}

/// One process of the graph, with its command resolved.
#[derive(Debug, Clone)]
pub struct NodeSpec {
    pub id: String,
    pub program: PathBuf,
    pub args: Vec<String>,
    pub env: BTreeMap<String, String>,
    pub restart: Restart,
    /// A ready node whose heartbeats stop for this long is killed and restarted.
    pub liveness_ms: u64,
    /// If the supervisor gives up on this node, the whole graph stops with an error.
    pub required: bool,
    /// The host it runs on, in a graph that spans hosts.
    pub host: Option<String>,
    /// The topics it publishes and reads, when the graph file says.
    pub publishes: Option<Vec<String>>,
    pub subscribes: Option<Vec<String>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSpec {
    /// Output file; `{name}` and `{run}` are replaced by the graph name and the run id.
    pub path: String,
    /// Topic patterns to record (`*` matches any run of characters).
    #[serde(default = "default_topics")]
    pub topics: Vec<String>,
}

fn default_topics() -> Vec<String> {
    vec!["*".into()]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGraph {
    graph: GraphSettings,
    #[serde(default, rename = "node")]
    nodes: Vec<RawNode>,
    record: Option<RecordSpec>,
    #[serde(default, rename = "host")]
    hosts: Vec<HostSpec>,
}

/// Graphs built into `react`, runnable by name.
const BUILTIN: &[(&str, &str)] = &[
    ("pipe", include_str!("../graphs/pipe.toml")),
    (
        "pipe-baseline",
        include_str!("../graphs/pipe-baseline.toml"),
    ),
    ("pipe-cable", include_str!("../graphs/pipe-cable.toml")),
];

/// The text of a graph: a built-in one by name (`pipe` or `builtin:pipe`), or a file.
pub fn source_text(path: &Path) -> Result<(PathBuf, String), Error> {
    let text = path.to_string_lossy();
    let name = text.strip_prefix("builtin:").unwrap_or(&text);
    if let Some((name, source)) = BUILTIN.iter().find(|(n, _)| *n == name)
        && (text.starts_with("builtin:") || !path.exists())
    {
        return Ok((PathBuf::from(format!("builtin:{name}")), source.to_string()));
    }
    let source = std::fs::read_to_string(path).map_err(|source| {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        Error::ReadGraph {
            path: path.to_path_buf(),
            builtins: names.join(", "),
            source,
        }
    })?;
    Ok((path.to_path_buf(), source))
}

/// The arguments of the first node of graph text `source` that runs `program`, without
/// resolving commands: for tools that read back how a recorded run was configured.
pub fn node_args(source: &str, program: &str) -> Result<Option<Vec<String>>, Error> {
    let raw: RawGraph = toml::from_str(source).map_err(|source| Error::GraphText {
        source: Box::new(source),
    })?;
    Ok(raw
        .nodes
        .into_iter()
        .find(|n| Path::new(&n.run).file_name() == Some(std::ffi::OsStr::new(program)))
        .map(|n| n.args))
}

/// Reads, parses and validates a graph file. `sibling_dir` is where `react` itself lives: a
/// bare command is looked up there first, then on `PATH`.
pub fn load(path: &Path, sibling_dir: &Path) -> Result<Graph, Error> {
    let (path, source) = source_text(path)?;
    parse(&path, &source, sibling_dir)
}

/// Parses and validates graph text `source` read from `path` (named in errors; commands
/// with a `/` are relative to its folder).
pub fn parse(path: &Path, source: &str, sibling_dir: &Path) -> Result<Graph, Error> {
    let file = || path.to_path_buf();
    let raw: RawGraph = toml::from_str(source).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|span| line_column(source, span.start))
            .unwrap_or((1, 1));
        Error::Syntax {
            path: file(),
            line,
            column,
            source: Box::new(e),
        }
    })?;
    if raw.nodes.is_empty() {
        return Err(Error::NoNodes { path: file() });
    }
    shared_types::Namespace::new(&sanitize(&raw.graph.name)).map_err(|_| Error::EmptyName {
        path: file(),
        name: raw.graph.name.clone(),
    })?;
    let graph_dir = path.parent().unwrap_or(Path::new("."));
    let mut seen = HashSet::new();
    let mut nodes = Vec::with_capacity(raw.nodes.len());
    for node in raw.nodes {
        check_node(path, &node, &mut seen)?;
        let program = resolve_command(&node.run, graph_dir, sibling_dir).ok_or_else(|| {
            Error::UnknownCommand {
                path: file(),
                node: node.id.clone(),
                command: node.run.clone(),
                sibling_dir: sibling_dir.to_path_buf(),
            }
        })?;
        nodes.push(NodeSpec {
            id: node.id,
            program,
            args: node.args,
            env: node.env,
            restart: node.restart,
            liveness_ms: node.liveness_ms,
            required: node.required,
            host: node.host,
            publishes: node.publishes,
            subscribes: node.subscribes,
        });
    }
    let graph = Graph {
        settings: raw.graph,
        nodes,
        record: raw.record,
        hosts: raw.hosts,
        path: path.to_path_buf(),
    };
    crate::hosts::check(&graph)?;
    Ok(graph)
}

/// Checks a node's id (its form, that it is not reserved and not in `seen` yet, and adds it
/// there) and its liveness deadline.
fn check_node(path: &Path, node: &RawNode, seen: &mut HashSet<String>) -> Result<(), Error> {
    let file = || path.to_path_buf();
    let id = || node.id.clone();
    if node.id.is_empty()
        || node.id.len() > shared_types::NODE_ID_BYTES
        || !node
            .id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
    {
        return Err(Error::BadNodeId {
            path: file(),
            id: id(),
            max: shared_types::NODE_ID_BYTES,
        });
    }
    if node.id == "react" || node.id == "recorder" || node.id == crate::hosts::BRIDGE_ID {
        return Err(Error::ReservedNodeId {
            path: file(),
            id: id(),
        });
    }
    if !seen.insert(id()) {
        return Err(Error::DuplicateNodeId {
            path: file(),
            id: id(),
        });
    }
    if node.liveness_ms < 500 {
        return Err(Error::LivenessTooShort {
            path: file(),
            node: id(),
            liveness_ms: node.liveness_ms,
        });
    }
    Ok(())
}

/// A graph name turned into something usable in a run id and a file name.
pub fn sanitize(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    cleaned.trim_matches('-').chars().take(24).collect()
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A command with a `/` is a path relative to the graph file; a bare name is looked up
/// beside `react`, then on `PATH`.
fn resolve_command(run: &str, graph_dir: &Path, sibling_dir: &Path) -> Option<PathBuf> {
    if run.is_empty() {
        return None;
    }
    if run.contains('/') {
        let path = graph_dir.join(run);
        return is_executable(&path).then_some(path);
    }
    let beside = sibling_dir.join(run);
    if is_executable(&beside) {
        return Some(beside);
    }
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|dir| dir.join(run))
            .find(|p| is_executable(p))
    })
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempdir::Dir, PathBuf) {
        let dir = tempdir::Dir::new();
        let path = dir.path().join("graph.toml");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    /// A throwaway directory, removed on drop.
    mod tempdir {
        pub struct Dir(std::path::PathBuf);
        impl Dir {
            pub fn new() -> Self {
                static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
                let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let path =
                    std::env::temp_dir().join(format!("react-graph-{}-{n}", std::process::id()));
                std::fs::create_dir_all(&path).unwrap();
                Dir(path)
            }
            pub fn path(&self) -> &std::path::Path {
                &self.0
            }
        }
        impl Drop for Dir {
            fn drop(&mut self) {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    const GOOD: &str = r#"
[graph]
name = "Pipe React"
clock = "realtime"

[[node]]
id = "a"
run = "sh"
restart = { policy = "always", max = 2 }

[record]
path = "out/{name}-{run}.mcap"
"#;

    #[test]
    fn a_good_file_parses_with_defaults() {
        let (_dir, path) = write(GOOD);
        let graph = load(&path, Path::new("/nonexistent")).unwrap();
        assert_eq!(graph.settings.clock, ClockMode::Realtime);
        assert_eq!(graph.nodes[0].restart.policy, RestartPolicy::Always);
        assert_eq!(graph.nodes[0].restart.backoff_ms, 100);
        assert_eq!(graph.nodes[0].liveness_ms, 3000);
        assert!(graph.nodes[0].program.ends_with("sh"));
        assert_eq!(graph.record.unwrap().topics, vec!["*"]);
        assert_eq!(sanitize(&graph.settings.name), "pipe-react");
    }

    #[test]
    fn syntax_errors_name_the_file_line_and_column() {
        let (_dir, path) = write("[graph]\nname = \"x\"\n[[node]\nid = 1\n");
        let err = load(&path, Path::new("/")).unwrap_err().to_string();
        assert!(err.starts_with(&format!("{}:3:", path.display())), "{err}");
        assert!(!err.contains('\n'), "one line: {err}");
    }

    #[test]
    fn unknown_fields_are_refused() {
        let (_dir, path) =
            write("[graph]\nname = \"x\"\n[[node]]\nid = \"a\"\nrun = \"sh\"\nrestrat = 1\n");
        let err = load(&path, Path::new("/")).unwrap_err().to_string();
        assert!(err.contains(":6:") && err.contains("restrat"), "{err}");
    }

    #[test]
    fn duplicate_ids_unknown_commands_and_bad_ids_are_refused() {
        let cases = [
            (
                "[graph]\nname = \"x\"\n[[node]]\nid = \"a\"\nrun = \"sh\"\n[[node]]\nid = \"a\"\nrun = \"sh\"\n",
                "duplicate node id 'a'",
            ),
            (
                "[graph]\nname = \"x\"\n[[node]]\nid = \"a\"\nrun = \"no-such-program-xyz\"\n",
                "command 'no-such-program-xyz' not found",
            ),
            (
                "[graph]\nname = \"x\"\n[[node]]\nid = \"a b\"\nrun = \"sh\"\n",
                "node id 'a b'",
            ),
            ("[graph]\nname = \"x\"\n", "no [[node]]"),
        ];
        for (text, expected) in cases {
            let (_dir, path) = write(text);
            let err = load(&path, Path::new("/")).unwrap_err().to_string();
            assert!(err.contains(expected), "{err}");
        }
    }

    /// A graph file's lines but its comments.
    fn without_comments(text: &str) -> String {
        text.lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn the_baseline_graph_is_the_pipe_graph_with_the_baseline_planner() {
        let pipe = without_comments(include_str!("../graphs/pipe.toml"))
            .replace("name = \"pipe\"", "name = \"pipe-baseline\"")
            .replace("\"--mode\", \"react\"", "\"--mode\", \"baseline\"");
        let baseline = without_comments(include_str!("../graphs/pipe-baseline.toml"));
        assert_eq!(pipe, baseline);
    }

    #[test]
    fn the_cable_graph_is_the_pipe_graph_with_the_physical_cable() {
        let pipe = without_comments(include_str!("../graphs/pipe.toml"))
            .replace("name = \"pipe\"", "name = \"pipe-cable\"")
            .replace(
                "\"--scene\", \"pipe\"]",
                "\"--scene\", \"pipe\", \"--cable\", \"--winch\", \"--tether-length\", \"30\", \"--friction\", \"0.3\"]",
            );
        let cable = without_comments(include_str!("../graphs/pipe-cable.toml"));
        assert_eq!(pipe, cable);
    }
}
