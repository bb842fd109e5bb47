//! Leaving nothing behind: stale iceoryx2 resources of dead nodes and of dead runs.
//!
//! Every run writes a marker file `rx_<run>_react.pid` into the iceoryx2 root with its pid.
//! A later `react run` (or `react clean`) that finds a marker whose process is gone removes
//! that run's stale node and service resources and then every file with its prefix. A
//! `react` killed with SIGKILL thus leaves nothing that outlives the next start.

use std::path::PathBuf;

use iceoryx2::prelude::*;
use shared_types::Namespace;

const MARKER_SUFFIX: &str = "react.pid";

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
    let mut alive = false;
    let listed = Node::<ipc::Service>::list(&namespace.iceoryx_config(), |state| {
        alive |= matches!(state, NodeState::Alive(_));
        CallbackProgression::Continue
    });
    if listed.is_ok() && !alive {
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

fn process_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks whether the process exists.
    let result = unsafe { libc::kill(pid, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}
