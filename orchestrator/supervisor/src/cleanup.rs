//! Leaving nothing behind: stale iceoryx2 resources of dead nodes and of dead runs.
//!
//! Every run writes a marker file `rx_<run>_react.pid` into the iceoryx2 root with its pid.
//! A later `react run` (or `react clean`) that finds a marker whose process is gone removes
//! that run's stale node and service resources and then every file with its prefix. A
//! `react` killed with SIGKILL thus leaves nothing that outlives the next start. Files of a
//! run with no marker (its `react` was gone before they were made, or it never had one)
//! are removed once none of its nodes is alive and they have been quiet for a while.

use std::path::PathBuf;

use iceoryx2::prelude::*;
use shared_types::Namespace;

const MARKER_SUFFIX: &str = "react.pid";

/// How long the files of a run without a marker must have been left alone before they are
/// taken for a dead run's.
pub const UNMARKED_QUIET: std::time::Duration = std::time::Duration::from_secs(10);

/// The marker file of a live run; removed on drop.
pub struct RunMarker(PathBuf);

impl RunMarker {
    pub fn create(namespace: &Namespace) -> std::io::Result<RunMarker> {
        let root = root_dir(namespace);
        std::fs::create_dir_all(&root)?;
        let path = root.join(format!("{}{MARKER_SUFFIX}", namespace.file_prefix()));
        std::fs::write(&path, std::process::id().to_string())?;
        Ok(RunMarker(path))
    }
}

impl Drop for RunMarker {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn root_dir(namespace: &Namespace) -> PathBuf {
    PathBuf::from(namespace.iceoryx_config().global.root_path().to_string())
}

/// Removes the stale resources of the namespace's dead nodes, then every file left with its
/// prefix. Call only when none of its processes is alive.
pub fn remove_namespace(namespace: &Namespace) -> usize {
    let config = namespace.iceoryx_config();
    let mut dead = Vec::new();
    let listed = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    if let Err(e) = listed {
        tracing::warn!("cannot list the nodes of {}: {e:?}", namespace.run_id());
    }
    for view in dead {
        if let Err(e) = view.try_remove_stale_resources() {
            tracing::warn!("cannot remove a dead node's resources: {e:?}");
        }
    }
    match namespace.sweep_files() {
        Ok(removed) => removed,
        Err(e) => {
            tracing::warn!("cannot remove the files of {}: {e}", namespace.run_id());
            0
        }
    }
}

/// As [`remove_namespace`], but only if no node of the namespace is alive: what a standalone
/// `react record` or `react replay` does on its way out, being perhaps the last one there.
pub fn remove_namespace_if_unused(namespace: &Namespace) {
    if !any_node_alive(namespace) {
        remove_namespace(namespace);
    }
}

/// Cleans up after every run whose orchestrator is gone. Returns the run ids cleaned.
pub fn sweep_dead_runs() -> Vec<String> {
    let probe = Namespace::new("probe").expect("valid run id");
    let root = root_dir(&probe);
    let Ok(entries) = std::fs::read_dir(&root) else {
        return Vec::new();
    };
    let mut cleaned = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(run_id) = name
            .strip_prefix("rx_")
            .and_then(|rest| rest.strip_suffix(&format!("_{MARKER_SUFFIX}")))
        else {
            continue;
        };
        let Ok(namespace) = Namespace::new(run_id) else {
            continue;
        };
        let pid: Option<i32> = std::fs::read_to_string(entry.path())
            .ok()
            .and_then(|t| t.trim().parse().ok());
        if pid.is_some_and(process_alive) {
            continue;
        }
        let removed = remove_namespace(&namespace);
        let _ = std::fs::remove_file(entry.path());
        tracing::info!(
            run = run_id,
            files = removed,
            "cleaned up after a run that died"
        );
        cleaned.push(run_id.to_string());
    }
    cleaned
}

/// Cleans up after runs that left files but no marker: a process of theirs that crashed
/// after `react` had removed the marker, a standalone `react record` killed with SIGKILL, a
/// test harness that died. Such a run is gone if none of its nodes is alive and none of its
/// files changed for `quiet_for` (the margin covers a process that is just starting and
/// has made files before its node). Returns the run ids cleaned.
pub fn sweep_unmarked_runs(quiet_for: std::time::Duration) -> Vec<String> {
    let probe = Namespace::new("probe").expect("valid run id");
    let root = root_dir(&probe);
    let mut newest: std::collections::BTreeMap<String, std::time::SystemTime> = Default::default();
    let mut marked = std::collections::BTreeSet::new();
    for dir in [
        std::path::Path::new("/dev/shm"),
        &root,
        &root.join("nodes"),
        &root.join("services"),
    ] {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(run_id) = run_of_file(&name) else {
                continue;
            };
            if name.ends_with(MARKER_SUFFIX) {
                marked.insert(run_id.to_string());
            }
            let modified = entry
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or_else(|_| std::time::SystemTime::now());
            let slot = newest
                .entry(run_id.to_string())
                .or_insert(std::time::SystemTime::UNIX_EPOCH);
            *slot = (*slot).max(modified);
        }
    }
    let now = std::time::SystemTime::now();
    let mut cleaned = Vec::new();
    for (run_id, modified) in newest {
        let quiet = now.duration_since(modified).unwrap_or_default() >= quiet_for;
        let Ok(namespace) = Namespace::new(&run_id) else {
            continue;
        };
        if marked.contains(&run_id) || !quiet || any_node_alive(&namespace) {
            continue;
        }
        let removed = remove_namespace(&namespace);
        tracing::info!(
            run = run_id,
            files = removed,
            "cleaned up after a run that left no marker"
        );
        cleaned.push(run_id);
    }
    cleaned
}

/// The run id in an iceoryx2 file name `rx_<run>_...` (run ids have no `_`).
fn run_of_file(name: &str) -> Option<&str> {
    let rest = name.strip_prefix("rx_")?;
    let (run_id, _) = rest.split_once('_')?;
    Some(run_id)
}

fn any_node_alive(namespace: &Namespace) -> bool {
    let mut alive = false;
    let listed = Node::<ipc::Service>::list(&namespace.iceoryx_config(), |state| {
        alive |= !matches!(state, NodeState::Dead(_));
        CallbackProgression::Continue
    });
    // If the nodes cannot be listed, leave the files alone.
    listed.is_err() || alive
}

fn process_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks whether the process exists.
    let result = unsafe { libc::kill(pid, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_is_read_off_every_kind_of_file_name() {
        assert_eq!(run_of_file("rx_pipe-1a2b_react.pid"), Some("pipe-1a2b"));
        assert_eq!(
            run_of_file("rx_e1-stall_state_replanner.json"),
            Some("e1-stall")
        );
        assert_eq!(run_of_file("rx_x_iox2_4f3a.data_segment"), Some("x"));
        assert_eq!(run_of_file("iox2_other"), None);
        assert_eq!(run_of_file("rx_nounderscore"), None);
    }
}
