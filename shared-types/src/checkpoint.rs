//! State a node recovers after a restart: one JSON file per node and run, replaced atomically.
//!
//! A latched topic does not serve: the history of a killed publisher dies with it. The file
//! lies in `/dev/shm` beside the run's shared-memory segments, with the run's file prefix, so
//! it lives exactly as long as the run's other resources, and the run's cleanup (or
//! `react clean` after a crash) removes it with them. tmpfs, because the sim, the tether and
//! the controller save every tick: on a disk file system each replacing rename costs a
//! journal commit (it halved the speed of a lockstep mission).

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::Namespace;

/// Where checkpoints live: the shared-memory file system, which the run's sweep covers.
const CHECKPOINT_DIR: &str = "/dev/shm";

/// A node's checkpoint file.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    path: PathBuf,
}

impl Checkpoint {
    /// The checkpoint of node `node_id` in `namespace`.
    pub fn of(namespace: &Namespace, node_id: &str) -> Checkpoint {
        Checkpoint {
            path: Path::new(CHECKPOINT_DIR)
                .join(format!("{}state_{node_id}.json", namespace.file_prefix())),
        }
    }

    /// The checkpoint of node `node_id` if the process runs under the orchestrator, which
    /// restarts it and cleans up after the run; a process started by hand has none (its next
    /// start is a new mission, not a restart).
    pub fn if_supervised(namespace: &Namespace, node_id: &str) -> Option<Checkpoint> {
        std::env::var_os(crate::namespace::SUPERVISED_ENV)
            .is_some()
            .then(|| Checkpoint::of(namespace, node_id))
    }

    /// A checkpoint at an explicit path.
    pub fn at(path: PathBuf) -> Checkpoint {
        Checkpoint { path }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The saved state: `Ok(None)` when there is none yet, an error naming the file when it
    /// cannot be read or does not parse as `T`.
    pub fn load<T: DeserializeOwned>(&self) -> Result<Option<T>, String> {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("{}: {e}", self.path.display())),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| format!("{}: {e}", self.path.display()))
    }

    /// Replaces the saved state with `state`: written beside it, then renamed over it, so a
    /// crash mid-write leaves the previous state whole.
    pub fn save<T: Serialize>(&self, state: &T) -> Result<(), String> {
        let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", self.path.display());
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| fail(&e))?;
        }
        let text = serde_json::to_vec(state).map_err(|e| fail(&e))?;
        let mut partial = self.path.clone().into_os_string();
        partial.push(".partial");
        std::fs::write(&partial, text).map_err(|e| fail(&e))?;
        std::fs::rename(&partial, &self.path).map_err(|e| fail(&e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_state_loads_back_and_a_missing_one_is_none() {
        let dir = std::env::temp_dir().join(format!("react-checkpoint-{}", std::process::id()));
        let checkpoint = Checkpoint::at(dir.join("node.json"));
        assert_eq!(checkpoint.load::<Vec<u32>>().unwrap(), None);
        checkpoint.save(&vec![3u32, 1, 4]).unwrap();
        checkpoint.save(&vec![1u32, 5]).unwrap();
        assert_eq!(checkpoint.load::<Vec<u32>>().unwrap(), Some(vec![1, 5]));
        std::fs::write(checkpoint.path(), "{not json").unwrap();
        let err = checkpoint.load::<Vec<u32>>().unwrap_err();
        assert!(
            err.starts_with(&format!("{}: ", checkpoint.path().display())),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
