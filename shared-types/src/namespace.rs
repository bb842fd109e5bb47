//! Run namespaces: every graph run gets its own, so concurrent runs never see each other.
//!
//! A namespace is a short run id. It is both the prefix of every service name
//! (`react/<run>/rov/state`) and the iceoryx2 file prefix (`rx_<run>_`), so two runs share
//! no shared-memory segment, no node list and no service, and every file a run leaves in
//! `/dev/shm` or `/tmp/iceoryx2` can be recognised by its name.

use iceoryx2::prelude::*;

/// Environment variable through which the orchestrator hands the namespace to its children.
pub const NAMESPACE_ENV: &str = "REACT_NAMESPACE";
/// Environment variable carrying the node id from the graph file.
pub const NODE_ID_ENV: &str = "REACT_NODE_ID";
/// Set by the orchestrator for its children: exit when the orchestrator is gone.
pub const SUPERVISED_ENV: &str = "REACT_SUPERVISED";

const MAX_RUN_ID_LEN: usize = 24;

/// The namespace of one graph run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Namespace {
    run_id: String,
}

/// A run id that cannot serve as a namespace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InvalidRunId(pub String);

impl std::fmt::Display for InvalidRunId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "invalid run id '{}': use 1 to {MAX_RUN_ID_LEN} characters from a-z, 0-9 and '-'",
            self.0
        )
    }
}

impl std::error::Error for InvalidRunId {}

impl Namespace {
    /// A namespace from an explicit run id (lower-case letters, digits and `-`).
    pub fn new(run_id: &str) -> Result<Self, InvalidRunId> {
        let valid = !run_id.is_empty()
            && run_id.len() <= MAX_RUN_ID_LEN
            && run_id
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if valid {
            Ok(Namespace {
                run_id: run_id.to_string(),
            })
        } else {
            Err(InvalidRunId(run_id.to_string()))
        }
    }

    /// A fresh namespace, unique on this machine: the process id and the time.
    pub fn unique() -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let run_id = format!("{:x}-{:x}", std::process::id(), nanos & 0xffff_ffff_ffff);
        Namespace { run_id }
    }

    /// The namespace handed down by the orchestrator, or `None` outside a graph.
    pub fn from_env() -> Result<Option<Self>, InvalidRunId> {
        match std::env::var(NAMESPACE_ENV) {
            Ok(id) => Namespace::new(&id).map(Some),
            Err(_) => Ok(None),
        }
    }

    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    /// The full iceoryx2 service name of `topic` in this namespace.
    pub fn service_name(&self, topic: &str) -> String {
        format!("react/{}/{topic}", self.run_id)
    }

    /// The prefix of every file iceoryx2 creates for this namespace.
    pub fn file_prefix(&self) -> String {
        format!("rx_{}_", self.run_id)
    }

    /// The iceoryx2 configuration of this namespace: the default one with the run's prefix.
    pub fn iceoryx_config(&self) -> Config {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.file_prefix().as_bytes())
            .expect("a validated run id always forms a valid file name");
        config
    }
}

impl Namespace {
    /// Removes every file iceoryx2 left for this namespace in `/dev/shm` and under its root
    /// directory (`/tmp/iceoryx2`), returning how many it removed.
    ///
    /// iceoryx2 keeps a global management segment per prefix even after its last node exits
    /// cleanly, and a killed process leaves its node and service files. Call this only once
    /// no process of the namespace is alive.
    pub fn sweep_files(&self) -> std::io::Result<usize> {
        let prefix = self.file_prefix();
        let root = self.iceoryx_config().global.root_path().to_string();
        let mut removed = remove_matching(std::path::Path::new("/dev/shm"), &prefix, false)?;
        removed += remove_matching(std::path::Path::new(&root), &prefix, true)?;
        Ok(removed)
    }

    /// Whether any file of this namespace is left in `/dev/shm` or the iceoryx2 root.
    pub fn leftover_files(&self) -> Vec<std::path::PathBuf> {
        let prefix = self.file_prefix();
        let root = self.iceoryx_config().global.root_path().to_string();
        let mut found = Vec::new();
        collect_matching(std::path::Path::new("/dev/shm"), &prefix, false, &mut found);
        collect_matching(std::path::Path::new(&root), &prefix, true, &mut found);
        found
    }
}

fn collect_matching(
    dir: &std::path::Path,
    prefix: &str,
    recurse: bool,
    found: &mut Vec<std::path::PathBuf>,
) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let is_dir = entry.file_type().map(|t| t.is_dir()).unwrap_or(false);
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if recurse && is_dir {
            collect_matching(&path, prefix, recurse, found);
        }
    }
}

fn remove_matching(dir: &std::path::Path, prefix: &str, recurse: bool) -> std::io::Result<usize> {
    let mut found = Vec::new();
    collect_matching(dir, prefix, recurse, &mut found);
    for path in &found {
        let result = if path.is_dir() {
            std::fs::remove_dir_all(path)
        } else {
            std::fs::remove_file(path)
        };
        match result {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    Ok(found.len())
}

/// Environment variable carrying the graph's clock mode (`lockstep` or `realtime`).
pub const CLOCK_ENV: &str = "REACT_CLOCK";
/// Environment variable carrying the graph's spin budget before blocking (µs).
pub const SPIN_ENV: &str = "REACT_SPIN_US";
/// Environment variable carrying the graph's seed.
pub const SEED_ENV: &str = "REACT_SEED";

/// The graph's seed from the environment (0 when unset or not a number), for seeded
/// randomness that a run id and seed reproduce.
pub fn seed_from_env() -> u64 {
    std::env::var(SEED_ENV)
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(0)
}

/// How the mission clock advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// The sim steps only when the command for the current tick arrived: deterministic and
    /// as fast as the graph computes.
    #[default]
    Lockstep,
    /// The sim steps on the wall clock with whatever command arrived last.
    Realtime,
}

impl ClockMode {
    /// The clock mode from the environment, lockstep when unset.
    pub fn from_env() -> Result<Self, crate::Error> {
        match std::env::var(CLOCK_ENV).as_deref() {
            Err(_) | Ok("lockstep") => Ok(ClockMode::Lockstep),
            Ok("realtime") => Ok(ClockMode::Realtime),
            Ok(other) => Err(crate::Error::ClockMode {
                value: other.to_string(),
            }),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ClockMode::Lockstep => "lockstep",
            ClockMode::Realtime => "realtime",
        }
    }
}
/// The pids of the processes started for run `run_id` (by the environment `react` gave
/// them; Linux: read from /proc), with their node ids.
pub fn processes_of_run(run_id: &str) -> Vec<(u32, String)> {
    let wanted = format!("{NAMESPACE_ENV}={run_id}");
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(environ) = std::fs::read(entry.path().join("environ")) else {
            continue;
        };
        let vars: Vec<String> = environ
            .split(|&b| b == 0)
            .map(|v| String::from_utf8_lossy(v).into_owned())
            .collect();
        if vars.contains(&wanted) {
            let node = vars
                .iter()
                .find_map(|v| {
                    v.strip_prefix(NODE_ID_ENV)
                        .and_then(|v| v.strip_prefix('='))
                })
                .unwrap_or("")
                .to_string();
            // A zombie is gone in all but name.
            let state = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
            if state.split_whitespace().nth(2).is_none_or(|s| s != "Z") {
                found.push((pid, node));
            }
        }
    }
    found
}
