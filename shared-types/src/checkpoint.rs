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

use crate::{Error, Namespace};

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
    pub fn load<T: DeserializeOwned>(&self) -> Result<Option<T>, Error> {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(Error::io_at(&self.path)(source)),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| Error::Json {
                path: self.path.clone(),
                source,
            })
    }

    /// The append-only list of points `name` beside this checkpoint.
    pub fn point_log(&self, name: &str) -> PointLog {
        PointLog {
            path: self.path.with_extension(format!("{name}.csv")),
        }
    }

    /// Replaces the saved state with `state`: written beside it, then renamed over it, so a
    /// crash mid-write leaves the previous state whole.
    pub fn save<T: Serialize>(&self, state: &T) -> Result<(), Error> {
        // Every failure names the checkpoint, not the partial file beside it.
        let fail = Error::io_at(&self.path);
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(fail)?;
        }
        let text = serde_json::to_vec(state).map_err(|source| Error::Json {
            path: self.path.clone(),
            source,
        })?;
        let mut partial = self.path.clone().into_os_string();
        partial.push(".partial");
        std::fs::write(&partial, text).map_err(fail)?;
        std::fs::rename(&partial, &self.path).map_err(fail)
    }
}

/// A node's state that outlives its process: what it saves before an answer goes out, and
/// how it goes on from that after a restart. Every stateful service implements it and keeps
/// it through one [`Persistence`], so saving, resuming and naming the file in an error are
/// written once.
pub trait Durable {
    /// What the checkpoint holds.
    type Saved: Serialize + DeserializeOwned;

    /// Why a saved state was refused: each node says it in its own crate's error.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The state to save now.
    fn saved(&self) -> Self::Saved;

    /// Goes on from `saved`. An error says what is wrong with it; the caller names the file.
    fn restore(&mut self, saved: Self::Saved) -> Result<(), Self::Error>;
}

/// Where a node keeps its [`Durable`] state: the run's checkpoint when the orchestrator
/// supervises it, nowhere when it was started by hand (its next start is a new mission).
#[derive(Debug, Clone, Default)]
pub struct Persistence {
    checkpoint: Option<Checkpoint>,
}

impl Persistence {
    /// The checkpoint of node `node_id` in `namespace`, if the process is supervised.
    pub fn if_supervised(namespace: &Namespace, node_id: &str) -> Persistence {
        Persistence {
            checkpoint: Checkpoint::if_supervised(namespace, node_id),
        }
    }

    /// State kept in `checkpoint`, supervised or not (tests, tools).
    pub fn at(checkpoint: Checkpoint) -> Persistence {
        Persistence {
            checkpoint: Some(checkpoint),
        }
    }

    /// Restores `node` from the saved state if a node of this run saved one, and says
    /// whether it did. A state that does not load or does not restore is an error naming
    /// the file.
    pub fn resume<N: Durable>(&self, node: &mut N) -> Result<bool, Error> {
        let Some(checkpoint) = &self.checkpoint else {
            return Ok(false);
        };
        let Some(saved) = checkpoint.load::<N::Saved>()? else {
            return Ok(false);
        };
        node.restore(saved).map_err(|source| Error::Restore {
            path: checkpoint.path().to_path_buf(),
            source: Box::new(source),
        })?;
        Ok(true)
    }

    /// Saves `node`'s state, replacing the last; nothing when unsupervised.
    pub fn save<N: Durable>(&self, node: &N) -> Result<(), Error> {
        match &self.checkpoint {
            Some(checkpoint) => checkpoint.save(&node.saved()),
            None => Ok(()),
        }
    }

    /// The append-only point log `name` beside the checkpoint, when there is one.
    pub fn point_log(&self, name: &str) -> Option<PointLog> {
        self.checkpoint.as_ref().map(|c| c.point_log(name))
    }
}

/// Points a node's state gains one by one and never loses (the baseline's track), kept apart
/// from its checkpoint: appending costs what the new points cost, where saving them with the
/// checkpoint would rewrite every point so far each time, O(n²) over a mission. One `x,y,z`
/// line a point, each value in Rust's shortest form that reads back exactly.
#[derive(Debug, Clone)]
pub struct PointLog {
    path: PathBuf,
}

impl PointLog {
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `points` to the log.
    pub fn append(&self, points: &[[f64; 3]]) -> Result<(), Error> {
        use std::io::Write;
        let text: String = points
            .iter()
            .map(|[x, y, z]| format!("{x},{y},{z}\n"))
            .collect();
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .and_then(|mut file| file.write_all(text.as_bytes()))
            .map_err(Error::io_at(&self.path))
    }

    /// The logged points; none when there is no log. A last line without its newline is a
    /// write the crash cut short and is left out; any other line that does not hold three
    /// finite numbers is an error naming the file and the line.
    pub fn load(&self) -> Result<Vec<[f64; 3]>, Error> {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => return Err(Error::io_at(&self.path)(source)),
        };
        let whole = &text[..text.rfind('\n').map_or(0, |end| end + 1)];
        whole
            .lines()
            .enumerate()
            .map(|(i, line)| {
                let values: Vec<f64> = line
                    .split(',')
                    .map(|v| v.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .unwrap_or_default();
                match values[..] {
                    [x, y, z] if values.iter().all(|v| v.is_finite()) => Ok([x, y, z]),
                    _ => Err(Error::PointLogLine {
                        path: self.path.clone(),
                        line: i + 1,
                        text: line.to_string(),
                    }),
                }
            })
            .collect()
    }

    /// Removes the log: a fresh start has no points.
    pub fn clear(&self) -> Result<(), Error> {
        match std::fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io_at(&self.path)(e)),
            _ => Ok(()),
        }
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
        let err = checkpoint.load::<Vec<u32>>().unwrap_err().to_string();
        assert!(
            err.starts_with(&format!("{}: ", checkpoint.path().display())),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A counter that refuses odd values, as a node refuses a state it cannot go on from.
    struct Counter(u32);

    /// The value a [`Counter`] refused.
    #[derive(Debug, thiserror::Error)]
    #[error("{0} is odd")]
    struct Odd(u32);

    impl Durable for Counter {
        type Saved = u32;
        type Error = Odd;
        fn saved(&self) -> u32 {
            self.0
        }
        fn restore(&mut self, saved: u32) -> Result<(), Odd> {
            if saved % 2 == 1 {
                return Err(Odd(saved));
            }
            self.0 = saved;
            Ok(())
        }
    }

    #[test]
    fn a_durable_node_resumes_what_it_saved_and_a_bad_state_is_refused_by_file() {
        let dir = std::env::temp_dir().join(format!("react-persistence-{}", std::process::id()));
        let checkpoint = Checkpoint::at(dir.join("node.json"));
        let kept = Persistence::at(checkpoint.clone());
        let mut node = Counter(0);
        assert!(!kept.resume(&mut node).unwrap(), "nothing saved yet");
        kept.save(&Counter(4)).unwrap();
        assert!(kept.resume(&mut node).unwrap());
        assert_eq!(node.0, 4);
        kept.save(&Counter(5)).unwrap();
        let err = kept.resume(&mut node).unwrap_err().to_string();
        assert_eq!(err, format!("{}: 5 is odd", checkpoint.path().display()));
        assert_eq!(node.0, 4, "a refused state leaves the node as it was");
        let unsupervised = Persistence::default();
        unsupervised.save(&Counter(6)).unwrap();
        assert!(!unsupervised.resume(&mut node).unwrap());
        assert!(unsupervised.point_log("track").is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_point_log_reads_back_what_was_appended_exactly_and_leaves_out_a_torn_last_line() {
        let dir = std::env::temp_dir().join(format!("react-point-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = Checkpoint::at(dir.join("node.json")).point_log("track");
        assert_eq!(log.path(), dir.join("node.track.csv"));
        assert_eq!(log.load().unwrap(), Vec::<[f64; 3]>::new());
        let points = [[0.1, -2.0 / 3.0, 1e-300], [f64::MAX, -0.0, 3.25]];
        log.append(&points[..1]).unwrap();
        log.append(&points[1..]).unwrap();
        assert_eq!(log.load().unwrap(), points);
        // A crash mid-append leaves part of a line.
        std::fs::OpenOptions::new()
            .append(true)
            .open(log.path())
            .and_then(|mut f| std::io::Write::write_all(&mut f, b"4.5,1"))
            .unwrap();
        assert_eq!(log.load().unwrap(), points);
        std::fs::write(log.path(), "1,2,3\n1,x,3\n").unwrap();
        let err = log.load().unwrap_err().to_string();
        assert!(
            err.ends_with("node.track.csv: line 2: expected x,y,z, found '1,x,3'"),
            "{err}"
        );
        log.clear().unwrap();
        log.clear().unwrap();
        assert_eq!(log.load().unwrap(), Vec::<[f64; 3]>::new());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
